"""`mera calibrate` (issue 15): fit a design to measured positions."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

import typer

from .options import Commands, DesignOpt, JsonOpt, Model, ModelOpt, QuietOpt
from .paths import check_output_path, figure_bytes, write_outputs
from ..design import resolve_design
from ..errors import MeraError
from ..present.output import MISSING, TABLE_DIGITS, dumps, table
from ..design.units import parse_quantity

commands = Commands()

# how each unit is shown in the text table: (unit, factor, label)
_SHOWN = {
    "m": (1e6, "µm"),
    "Pa": (1e-9, "GPa"),
    "kg": (1e3, "g"),
    "deg": (1.0, "deg"),
    "1": (1.0, ""),
    "kg/m^3": (1.0, "kg/m³"),
}


def _shown(value: float, unit: str) -> str:
    factor, label = _SHOWN.get(unit, (1.0, unit))
    if value is None or not math.isfinite(value):
        return MISSING
    return f"{value * factor:.{TABLE_DIGITS}g}{' ' + label if label else ''}"


#: The most row resamplings `--bootstrap` takes: a few minutes of refits at most.
MAX_BOOTSTRAP = 500
#: The largest `--seed` (numpy's generators take any non-negative integer; 2^32 - 1 is
#: what every seeding convention accepts).
MAX_SEED = 2**32 - 1


@commands.command()
def calibrate(
    design: DesignOpt,
    data: Annotated[Path, typer.Option("--data", help="Measurement CSV (docs/calibration.md).")],
    fit: Annotated[
        str,
        typer.Option(
            "--fit",
            help="Parameters to fit, comma separated: "
            "clearance, clearance_base, clearance_outer, clearance_crossing, "
            "clearance_tip, youngs_modulus, ei_scale, density, mass_outer, "
            "mass_center, mass_tip, q1_offset, q2_offset, "
            "length_scale.",
        ),
    ],
    model: ModelOpt = Model.nonlinear,
    sigma: Annotated[
        Optional[str],
        typer.Option(
            "--sigma",
            help="Measurement noise (m, or e.g. 0.1mm) for files without sigma_m; "
            "default: estimated from the residuals.",
        ),
    ] = None,
    out: Annotated[
        Optional[Path], typer.Option("--out", help="Write the calibrated design (TOML).")
    ] = None,
    plot: Annotated[
        Optional[Path], typer.Option("--plot", help="Residual figure (.png/.svg/.pdf).")
    ] = None,
    bootstrap: Annotated[
        int,
        typer.Option(
            "--bootstrap",
            help=(
                f"Row resamplings for bootstrap intervals (0: none; at most {MAX_BOOTSTRAP}). Each "
                "one is a refit: about 0.3 s for two parameters on 30 rows with the nonlinear "
                "model."
            ),
        ),
    ] = 0,
    seed: Annotated[
        int, typer.Option("--seed", help=f"Seed of the bootstrap, 0 to {MAX_SEED}.")
    ] = 0,
    quiet: QuietOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """Fit design parameters to measured tip (and joint) positions: values with 95 %
    intervals, correlations, residuals before and after, identifiability and misfit
    warnings, and the calibrated design as TOML (`--out`)."""
    from ..calibration import calibrate as run_calibration
    from ..calibration import load_measurements, parse_fit
    from ..calibration.measurements import check_sigma

    d = resolve_design(design)
    names = parse_fit(fit)
    if not 0 <= bootstrap <= MAX_BOOTSTRAP:
        raise MeraError(f"--bootstrap: need 0 to {MAX_BOOTSTRAP} resamplings")
    if not 0 <= seed <= MAX_SEED:
        raise MeraError(f"--seed: need an integer from 0 to {MAX_SEED}")
    sigma_m = None
    if sigma is not None:
        sigma_m = check_sigma(parse_quantity(sigma, "length", "--sigma"), "--sigma")
    check_output_path(plot, "--plot", (".png", ".svg", ".pdf"))
    check_output_path(out, "--out", (".toml",))
    if out is not None and plot is not None and out.resolve() == plot.resolve():
        raise MeraError("--out and --plot name the same file")
    measurements = load_measurements(data, d)
    if sigma_m is not None and measurements.sigma is not None:
        raise MeraError(
            f"--sigma: {data} has a sigma_m column, which the fit uses; "
            "--sigma is for files without one"
        )
    from ..compute.progress import Progress

    what = f"{len(names)} parameters to {len(measurements)} rows ({model.value} model)"
    if bootstrap:  # the bootstrap refits the model once per resampling: minutes at most
        what += f", then {bootstrap} bootstrap resamplings (seed {seed})"
    with Progress("calibrate", not quiet).stage("the fit", detail=what):
        result = run_calibration(
            d,
            measurements,
            names,
            model=model.value,
            sigma=sigma_m,
            bootstrap=bootstrap,
            seed=seed,
        )
    outputs = []  # every output produced before any is written
    if plot is not None:
        from ..present.plotting import calibration_figure

        outputs.append((plot, figure_bytes(calibration_figure(result), plot)))
    if out is not None:
        fitted = ", ".join(f"{p.name} = {p.value:.6g} {p.unit}" for p in result.parameters)
        header = (
            f"# calibrated by `mera calibrate` from {data} ({result.model} model, "
            f"{len(result.data)} rows)\n# starting design: {d.name}; fitted: {fitted}\n"
            f"# RMS residual {result.rms_before * 1e3:.4g} mm -> "
            f"{result.rms_after * 1e3:.4g} mm\n"
        )
        outputs.append((out, header + result.design.to_toml()))
    write_outputs(outputs)
    report = result.to_dict()
    if json_out:
        typer.echo(dumps(report | {"calibrated_design": result.design.to_dict()}))
        return
    noise = (
        f"sigma_m {report['sigma_m'] * 1e3:.3g} mm"
        if report["sigma_m"] is not None
        else f"noise estimated {report['sigma_estimated_m'] * 1e3:.3g} mm"
    )
    typer.echo(
        f"{d.name}: calibration from {data} ({len(result.data)} "
        f"row{'s' if len(result.data) != 1 else ''}, points "
        f"{', '.join(measurements.points)}), {result.model} model, {noise}"
    )
    rows = []
    for p in result.parameters:
        row = [
            p.name,
            _shown(p.initial, p.unit),
            _shown(p.value, p.unit),
            f"{_shown(p.low, p.unit)} .. {_shown(p.high, p.unit)}",
        ]
        if bootstrap:
            row.append(f"{_shown(p.bootstrap_low, p.unit)} .. {_shown(p.bootstrap_high, p.unit)}")
        rows.append(row)
    header = ["parameter", "start", "fitted", "95 % interval"]
    if bootstrap:
        header.append(f"bootstrap 95 % ({result.bootstrap_converged}/{bootstrap} refits)")
    typer.echo(table(rows, header, missing="no bootstrap refit converged"))
    typer.echo(
        f"RMS residual {result.rms_before * 1e3:.4g} mm -> {result.rms_after * 1e3:.4g} mm"
        f", largest {result.max_before * 1e3:.4g} mm -> {result.max_after * 1e3:.4g} mm "
        f"(row {report['worst_row']})"
    )
    if len(result.parameters) > 1:
        names = [p.name for p in result.parameters]
        typer.echo("correlation:")
        typer.echo(
            table(
                [[a, *result.correlation[i]] for i, a in enumerate(names)],
                ["", *names],
                missing="a parameter that moves no measurement",
            )
        )
    status = "converged" if result.converged else "NOT converged"
    typer.echo(
        f"fit {status} after {result.evaluations} model evaluations ({result.seconds:.2f} s)"
    )
    groups = result.clearance_groups
    if groups is not None:
        typer.echo(_groups_text(groups))
    for w in result.warnings:
        typer.echo(f"warning: {w}")
    if out is not None:
        typer.echo(f"calibrated design written to {out}")


def _groups_text(groups: dict) -> str:
    """Which fitted clearances the data tell apart, in one line."""
    parts = []
    if groups["separated"]:
        parts.append("the data separate " + ", ".join(groups["separated"]))
    for a, b, c in groups["not_separated"]:
        parts.append(f"{a} and {b} cannot be told apart (correlation {c:+.3f})")
    if groups["undetermined"]:
        parts.append("undetermined: " + ", ".join(groups["undetermined"]))
    return "clearances: " + "; ".join(parts)
