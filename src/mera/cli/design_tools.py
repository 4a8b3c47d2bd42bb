"""`mera sweep`, `mera solutions`, `mera search` and `mera report` (issue: sweeps, design
solutions, design search and the analysis report)."""

from __future__ import annotations

import math
from enum import Enum
from pathlib import Path
from typing import Annotated, Optional

import typer

from .options import (
    ClearanceOpt,
    Commands,
    DesignOpt,
    JsonOpt,
    LoadOpt,
    PayloadOpt,
    QuietOpt,
    check_extension_points,
    parse_clearance,
    parse_payload,
    tip_load,
)
from ..design import GRAVITY, resolve_design
from ..design.limits import (
    MAX_DRAWS,
    MAX_LOAD,
    MAX_NONLINEAR_DRAWS,
    MAX_SEARCH_CANDIDATES,
    MAX_SEGMENTS,
    MAX_SWEEP_CELLS,
    REPORT_SLOW_SEGMENTS,
    check_analysis_segments,
    check_clearance,
)
from ..present.output import STDOUT, check_directory_target, check_file_target
from ..errors import MeraError
from ..present.output import beside_limit, describe_load, dumps, table, write_text_atomic
from ..analysis.verdict import DEFAULT_POINTS
from ..strength import DEFAULT_SAFETY
from .strength import SafetyOpt, StrengthOpt, check_safety
from ..design.units import parse_number, parse_quantity

commands = Commands()


def _number_list(text: str, name: str, kind: str | None = None) -> tuple[float, ...]:
    """`"140:170:10"` (start:stop:step, stop included) or `"0,5um,10um"`."""
    text = text.strip()
    try:
        if ":" in text:
            start, stop, step = (parse_number(v, name) for v in text.split(":"))
            if not all(math.isfinite(v) for v in (start, stop, step)):
                raise MeraError(f"{name}: values must be finite")
            if step <= 0 or stop < start:
                raise MeraError(
                    f"{name}: the range {text!r} must go upwards: start <= stop and step > 0"
                )
            count = int(math.floor((stop - start) / step + 1e-9)) + 1
            if count > 1000:
                raise MeraError(f"{name}: more than 1000 values")
            out = tuple(float(start + i * step) for i in range(count))
        else:
            values = [v for v in text.split(",") if v.strip()]
            if not values:
                raise ValueError
            out = tuple(
                parse_quantity(v, kind, name) if kind else parse_number(v, name) for v in values
            )
    except MeraError:
        raise
    except ValueError:
        raise MeraError(
            f"{name}: {text!r} is not a list (a,b,c) or a range (start:stop:step)"
        ) from None
    if not all(math.isfinite(v) for v in out):
        raise MeraError(f"{name}: values must be finite")
    return out


def _mapper(scheduler: str | None):
    if scheduler is None:
        return None
    from ..compute.distributed import dask_mapper

    return dask_mapper(scheduler)


class MonteCarloModel(str, Enum):
    nonlinear = "nonlinear"
    paper = "paper"


class Distribution(str, Enum):
    uniform = "uniform"
    normal = "normal"


class DrawPer(str, Enum):
    pin = "pin"
    group = "group"


#: Draws of a Monte Carlo by default: the nonlinear one follows each draw to its lock (about
#: 25 ms a draw on one core), the paper's only solves it.
DEFAULT_DRAWS = {"nonlinear": 1000, "paper": 100_000}


SchedulerOpt = Annotated[
    Optional[str],
    typer.Option("--scheduler", help="Dask: 'local' for a local cluster, or a scheduler address."),
]


#: The quantities of `sweep --plot-dir`'s heat maps, one figure each.
SWEEP_FIGURES = ("verdict", "peak_torque", "min_margin_deg")


def _sweep_figures() -> tuple[str, ...]:
    return tuple(f"sweep_{q}.png" for q in SWEEP_FIGURES)


@commands.command()
def sweep(
    design: DesignOpt,
    angles: Annotated[
        str, typer.Option("--angles", help="Contracted base angles, deg: a,b,c or start:stop:step.")
    ] = "140:175:5",
    clearances: Annotated[
        str, typer.Option("--clearances", help="Joint clearances (m or with unit): a,b,c.")
    ] = "0,5um,10um,15um,20um",
    payloads: Annotated[
        str, typer.Option("--payloads", help="Payloads, kg: a,b,c or a range.")
    ] = "0,1,2",
    points: Annotated[
        int, typer.Option("--points", help="Postures per extension path.")
    ] = DEFAULT_POINTS,
    reserve: Annotated[float, typer.Option("--reserve", help="Torque reserve fraction.")] = 0.0,
    plot_dir: Annotated[
        Optional[Path], typer.Option("--plot-dir", help="Write the heat maps here.")
    ] = None,
    csv: Annotated[
        Optional[Path],
        typer.Option(
            "--csv", help="Write the table as CSV ('-': to standard output, instead of the table)."
        ),
    ] = None,
    scheduler: SchedulerOpt = None,
    safety: SafetyOpt = DEFAULT_SAFETY,
    strength: StrengthOpt = True,
    quiet: QuietOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """Maps of verdict, peak torque and margin over contracted angle × clearance × payload:
    each cell's verdict is `mera singularity`'s for that case (the strength checks included),
    with the mechanism's own and the lock boundary (the critical clearance)."""
    from ..analysis.sweeps import SweepSpec, run_sweep

    d = resolve_design(design)
    spec = SweepSpec(
        max_base_angle_deg=_number_list(angles, "--angles"),
        clearance=_number_list(clearances, "--clearances", "length"),
        payload=_number_list(payloads, "--payloads"),
        points=points,
        reserve=reserve,
        safety=check_safety(safety, strength),
    )
    check_extension_points(points)
    cells = len(spec.max_base_angle_deg) * len(spec.clearance) * len(spec.payload)
    if cells > MAX_SWEEP_CELLS:
        raise MeraError(
            f"{cells} sweep cells (angles x clearances x payloads) is more than "
            f"{MAX_SWEEP_CELLS}: sweep in parts (docs/limits.md)"
        )
    from ..design.limits import MAX_EXTENSION_POINTS, check_segment_work

    check_segment_work(d, cells, MAX_SWEEP_CELLS, "sweep cells (angles x clearances x payloads)")
    check_segment_work(d, points, MAX_EXTENSION_POINTS, "--points")
    if plot_dir is not None:
        check_directory_target(plot_dir, _sweep_figures())  # before the sweep, not after it
    if csv is not None and str(csv) == STDOUT and json_out:
        raise MeraError("--csv - and --json both write to standard output: choose one")
    if csv is not None and str(csv) != STDOUT:
        check_file_target(csv)
    if any(c < 0 for c in spec.clearance) or any(p < 0 for p in spec.payload):
        raise MeraError("--clearances and --payloads must not be negative")
    for c in spec.clearance:
        check_clearance(c, "--clearances")
    if any(p * GRAVITY > MAX_LOAD for p in spec.payload):
        raise MeraError(f"--payloads: at most {MAX_LOAD / GRAVITY:.0f} kg (docs/limits.md)")
    if not 0 <= reserve < 1:
        raise MeraError("--reserve: must be a fraction in [0, 1)")
    for a in spec.max_base_angle_deg:
        if not d.limits.min_base_angle_deg < a < 180:
            raise MeraError(
                f"--angles: {a:g} is outside ({d.limits.min_base_angle_deg:g}, 180) deg"
            )
    result = run_sweep(d, spec, progress=not quiet, mapper=_mapper(scheduler))
    rows = result.rows()
    header = list(rows[0])
    csv_text = (
        "\n".join(
            [",".join(header)]
            + [",".join("" if r[h] is None else str(r[h]) for h in header) for r in rows]
        )
        + "\n"
    )
    # the CSV and the heat maps appear together or not at all (issue 25): both are staged,
    # then renamed into place at once
    from ..present.output import output_set

    with output_set() as outputs:
        if plot_dir is not None:
            from ..present.plotting import save_figure, sweep_figure

            scratch = outputs.directory(plot_dir, _sweep_figures())
            for q, name in zip(SWEEP_FIGURES, _sweep_figures(), strict=True):
                save_figure(sweep_figure(result, q), scratch / name)
        if csv is not None and str(csv) != STDOUT:
            outputs.file(csv).write_text(csv_text, encoding="utf-8")
    if csv is not None and str(csv) == STDOUT:
        write_text_atomic(csv, csv_text)
        return
    if json_out:
        typer.echo(dumps({"design": d.name, "safety_factor": spec.safety, "cells": rows}))
        return
    header = [
        "contracted (deg)",
        "Ga (µm)",
        "payload (kg)",
        "verdict",
        "mechanism",
        "peak torque (N·m)",
        "min margin (deg)",
        "critical Ga (µm)",
    ]
    if spec.safety is not None:
        header += ["utilisation", "most loaded part"]
    body = []
    for r in rows:
        row = [
            r["max_base_angle_deg"],
            r["clearance"] * 1e6,
            r["payload_kg"],
            r["verdict"],
            r["mechanism_verdict"],
            beside_limit(r["peak_torque"], result.allowed_torque),
            r["min_margin_deg"],
            _critical_um(r["critical_clearance"]),
        ]
        if spec.safety is not None:
            row += [r["utilization"], r["limiting"] or "—"]
        body.append(row)
    typer.echo(table(body, header, missing=_sweep_missing(rows)))
    for line in sweep_notes(result):
        typer.echo(line)


def _critical_um(value: float | None) -> float | None:
    """A critical clearance in µm for a table (∞: stable up to the search's bound, 1 mm)."""
    return None if value is None else value * 1e6


def _sweep_missing(rows: list[dict]) -> str | None:
    """Why cells of the sweep table are empty, each reason once."""
    why = []
    if any(not math.isfinite(r["peak_torque"]) for r in rows):
        why.append(_NO_BRANCH)
    if any(r["critical_clearance"] is None for r in rows):
        why.append("no lock boundary (the nonlinear model has one)")
    return "; ".join(why) or None


def sweep_notes(result) -> list[str]:
    """What the table's words mean where a cell locks, and how the cells were found."""
    from ..analysis.sweeps import VERDICT_NOTES

    seen = set(result.verdict_names().ravel().tolist())
    lines = [f"{name}: {VERDICT_NOTES[name]}" for name in VERDICT_NOTES if name in seen]
    if result.critical_clearance is not None:
        lines.append(
            "critical Ga: the largest clearance at which the contracted posture keeps a stable "
            "equilibrium (located by continuation; ∞: stable up to 1 mm); a cell of larger "
            "clearance locks there"
        )
    return lines


#: Why a verdict row has no peak torque or margin.
_NO_BRANCH = (
    "no stable branch from the contracted posture to take a peak torque or margin on "
    "(it locks there, or a segment reaches 180°)"
)


def solutions_table(rows: list[dict], torque_limit: float | None) -> str:
    """The solutions as the CLI prints them (the report's table, in text)."""
    from ..present.output import SOLUTION_HEADER, solution_cells

    return table(
        solution_cells(rows, torque_limit), SOLUTION_HEADER, missing=_solutions_missing(rows)
    )


def _solutions_missing(rows: list[dict]) -> str | None:
    """Why cells of the solutions table are empty, each reason once (None: none is)."""
    why = []
    if any(r["peak_torque"] is None or r["min_margin_deg"] is None for r in rows):
        why.append(_NO_BRANCH)
    critical = [r["critical_clearance"] for r in rows] + [r["limit_payload"] for r in rows]
    if any(v is None for v in critical):
        why.append("no critical value found by the continuation (`mera critical` says why)")
    if any(r["utilization"] is None for r in rows):
        why.append("no posture with an equilibrium to check the strength at")
    return "; ".join(why) or None


@commands.command()
def solutions(
    design: DesignOpt,
    load: LoadOpt = None,
    payload: PayloadOpt = None,
    clearance: ClearanceOpt = None,
    points: Annotated[
        int, typer.Option("--points", help="Postures per extension path.")
    ] = DEFAULT_POINTS,
    stopper: Annotated[
        Optional[float],
        typer.Option("--stopper", help="Stopper angle, deg (default: the largest that extends)."),
    ] = None,
    safety: SafetyOpt = DEFAULT_SAFETY,
    strength: StrengthOpt = True,
    quiet: QuietOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """Design changes that fix the lock, side by side under the same load and clearance,
    each with its most loaded part (`mera strength`)."""
    from ..analysis.solutions import evaluate_solutions, standard_solutions
    from ..compute.progress import Progress
    from ..deformation.memo import SolverPool

    from ..design.limits import MAX_SOLUTION_POINTS, check_segment_work

    d = resolve_design(design)
    w = tip_load(d, load, payload).force
    check_extension_points(points)
    factor = check_safety(safety, strength)
    check_analysis_segments(d, "solutions")
    check_segment_work(d, points, MAX_SOLUTION_POINTS, "--points")
    if stopper is not None and not (
        d.limits.min_base_angle_deg < stopper <= d.limits.max_base_angle_deg
    ):
        raise MeraError(
            f"--stopper: {stopper:g} is outside ({d.limits.min_base_angle_deg:g}, "
            f"{d.limits.max_base_angle_deg:g}] deg (a stopper can only narrow the "
            "design's range)"
        )
    ga = parse_clearance(d, clearance)
    pool = SolverPool()
    with Progress("solutions", not quiet).stage("the stopper and the tilt that extend, located"):
        fixes = standard_solutions(
            d, w, stopper_deg=stopper, clearance=ga, points=points, pool=pool
        )
    rows = evaluate_solutions(fixes, w, ga, points, safety=factor, pool=pool, progress=not quiet)
    if json_out:
        typer.echo(dumps({"design": d.name, "load": w, "safety_factor": factor, "solutions": rows}))
        return
    typer.echo(solutions_table(rows, d.motors.continuous_torque))
    for r in rows:
        if r["note"]:
            typer.echo(f"{r['name']}: {r['note']}")
    if factor is not None:
        typer.echo(
            f"utilisation: the most loaded part's demand over its capacity on the branch "
            f"(`mera strength`); above 1/{factor:g} = {1 / factor:.4g} it is overstressed"
        )


def _failure_counts(tried: list[dict]) -> str:
    """How many candidates failed which check, and the part that limits the overstressed."""
    from collections import Counter

    failed = Counter(t["failed"] for t in tried if not t["feasible"])
    parts = Counter(t.get("limiting") for t in tried if t["failed"] == "overstressed")
    words = []
    for check, count in failed.most_common():
        extra = ""
        if check == "overstressed" and parts:
            extra = f" (most often {parts.most_common(1)[0][0]})"
        words.append(f"{check} {count}{extra}")
    return "failed checks: " + ", ".join(words)


@commands.command()
def search(
    design: DesignOpt,
    reach: Annotated[float, typer.Option("--reach", help="Required extended length, m.")] = ...,
    payload: Annotated[
        Optional[float],
        typer.Option("--payload", help="Payload, kg (default: the design's [payload] mass)."),
    ] = None,
    reserve: Annotated[float, typer.Option("--reserve", help="Torque reserve fraction.")] = 0.2,
    margin: Annotated[float, typer.Option("--margin", help="Required margin to 180°, deg.")] = 5.0,
    segments: Annotated[
        str, typer.Option("--segments", help="Segment counts: a,b or start:stop:step.")
    ] = "6:12:1",
    lengths: Annotated[
        str, typer.Option("--lengths", help="Half-link lengths (m or with unit).")
    ] = "100mm,110mm,120mm,125mm,130mm,140mm,150mm",
    angles: Annotated[
        str, typer.Option("--angles", help="Contracted angles (stoppers), deg.")
    ] = "150,155,160,165,170",
    tubes: Annotated[
        Optional[str],
        typer.Option("--tubes", help="Tube names from the catalogue, comma separated."),
    ] = None,
    clearance: ClearanceOpt = None,
    safety: SafetyOpt = DEFAULT_SAFETY,
    strength: StrengthOpt = True,
    toml: Annotated[
        Optional[Path],
        typer.Option(
            "--toml",
            help="Write the best design as TOML ('-': to standard output, instead of the summary).",
        ),
    ] = None,
    quiet: QuietOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """The lightest design in the bounds that reaches, carries the payload, extends and is
    strong enough (`mera strength`, with the base design's pins and bearings)."""
    from ..analysis.search import TUBES, Bounds, Requirements, search as run_search

    if toml is not None and str(toml) == STDOUT and json_out:
        raise MeraError("--toml - and --json both write to standard output: choose one")
    if toml is not None and str(toml) != STDOUT:
        check_file_target(toml)
    d = resolve_design(design)
    names = tuple(TUBES) if tubes is None else tuple(t.strip() for t in tubes.split(","))
    unknown = [t for t in names if t not in TUBES]
    if unknown:
        raise MeraError(f"--tubes: unknown tube {unknown[0]!r} (catalogue: {', '.join(TUBES)})")
    n_raw = _number_list(segments, "--segments")
    if any(v != int(v) or v < 1 for v in n_raw):
        raise MeraError("--segments: whole numbers of at least 1")
    n_values = tuple(int(v) for v in n_raw)
    l_values = _number_list(lengths, "--lengths", "length")
    if any(v <= 0 for v in l_values):
        raise MeraError("--lengths: must be positive")
    payload = d.payload.mass if payload is None else parse_payload(payload)
    if not all(math.isfinite(v) for v in (reach, reserve, margin)):
        raise MeraError("--reach, --reserve and --margin must be finite")
    if reach <= 0 or not 0 <= reserve < 1 or margin < 0:
        raise MeraError("--reach > 0, --reserve in [0, 1), --margin >= 0")
    bounds = Bounds(
        segments=n_values,
        half_link_length=l_values,
        tubes=names,
        max_base_angle_deg=_number_list(angles, "--angles"),
    )
    if max(n_values) > MAX_SEGMENTS:
        raise MeraError(f"--segments: at most {MAX_SEGMENTS} (docs/limits.md)")
    combos = len(n_values) * len(l_values) * len(names) * len(bounds.max_base_angle_deg)
    if combos > MAX_SEARCH_CANDIDATES:
        raise MeraError(
            f"{combos} candidate designs (segments x lengths x tubes x angles) is "
            f"more than {MAX_SEARCH_CANDIDATES}: narrow the bounds "
            "(docs/limits.md)"
        )
    req = Requirements(
        reach=reach,
        payload=payload,
        reserve=reserve,
        margin_deg=margin,
        clearance=parse_clearance(d, clearance),
        safety=check_safety(safety, strength),
    )
    result = run_search(d, req, bounds, progress=not quiet)
    best = result["best"]
    if toml is not None:
        if best is None:
            raise MeraError("no design in the bounds satisfies the requirements: nothing to write")
        write_text_atomic(toml, best.to_toml())
        if str(toml) == STDOUT:
            return
    data = {
        "best": None if best is None else best.to_dict(),
        "best_check": result["best_check"],
        "checked": len(result["tried"]),
        "candidates": result["candidates"],
        "lighter_failures": [t for t in result["tried"] if not t["feasible"]][-5:],
    }
    if json_out:
        typer.echo(dumps(data))
        return
    if best is None:
        typer.echo(f"no feasible design among {result['candidates']} candidates")
        typer.echo(_failure_counts(result["tried"]))
        return
    c = result["best_check"]
    typer.echo(
        f"lightest feasible design: {best.name}, {best.total_mass:.3f} kg, "
        f"reach {c['reach']:.3f} m, "
        f"peak torque {c['peak_torque']:.2f} of {c['allowed_torque']:.2f} N·m allowed, "
        f"margin {c['min_margin_deg']:.2f}°"
        + (
            ""
            if c.get("utilization") is None
            else f", most loaded part {c['limiting']} at {c['utilization']:.4g} of its capacity"
        )
    )
    typer.echo(f"({len(result['tried']) - 1} lighter candidates checked and rejected)")


@commands.command()
def montecarlo(
    design: DesignOpt,
    draws: Annotated[
        Optional[int],
        typer.Option(
            "--draws",
            help="Number of random clearance sets (default 1000 with the nonlinear model, "
            "100000 with the paper's).",
        ),
    ] = None,
    low: Annotated[
        str, typer.Option("--low", help="Smallest joint clearance (m or with unit).")
    ] = "5um",
    high: Annotated[
        str, typer.Option("--high", help="Largest joint clearance (m or with unit).")
    ] = "10um",
    load: LoadOpt = None,
    payload: PayloadOpt = None,
    q1: Annotated[
        Optional[float], typer.Option("--q1", help="Base link 1 angle, deg (default: contracted).")
    ] = None,
    q2: Annotated[
        Optional[float], typer.Option("--q2", help="Base link 2 angle, deg (default: contracted).")
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="Random seed.")] = 0,
    out: Annotated[
        Optional[Path], typer.Option("--out", help="Write every draw to this .npz file.")
    ] = None,
    scheduler: SchedulerOpt = None,
    model: Annotated[
        MonteCarloModel,
        typer.Option(
            "--model",
            help="nonlinear (the frame that can lock: the chance of a lock) or paper (eqs. "
            "16-23: linear, it cannot show a lock).",
        ),
    ] = MonteCarloModel.nonlinear,
    distribution: Annotated[
        Distribution,
        typer.Option(
            "--distribution",
            help="How a gap is drawn in [--low, --high): uniform, or normal (the band as "
            "the mean ± 3σ, truncated to it).",
        ),
    ] = Distribution.uniform,
    per: Annotated[
        DrawPer,
        typer.Option(
            "--per",
            help="One draw per pin, or per pin group (base, outer, crossing, tip: one "
            "bearing lot each).",
        ),
    ] = DrawPer.pin,
    quiet: QuietOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """Monte Carlo of per-joint clearance (uniform in [low, high), the paper's bearing data by
    default): the chance that a build locks (nonlinear model) with its 95 % interval, and the
    tip displacement, lost motion and margin percentiles."""
    from ..kinematics import check_postures
    from ..analysis.montecarlo import clearance_monte_carlo

    d = resolve_design(design)
    if seed < 0:
        raise MeraError("--seed: must not be negative")
    nonlinear = model is MonteCarloModel.nonlinear
    cap = MAX_NONLINEAR_DRAWS if nonlinear else MAX_DRAWS
    draws = DEFAULT_DRAWS[model.value] if draws is None else draws
    if not 1 <= draws <= cap:
        raise MeraError(
            f"--draws: need 1 to {cap} draws with the {model.value} model (use the Python "
            "API, chunked, for more)"
        )
    lo = check_clearance(parse_quantity(low, "length", "--low"), "--low")
    hi = check_clearance(parse_quantity(high, "length", "--high"), "--high")
    if (q1 is None) != (q2 is None):
        raise MeraError("give both --q1 and --q2, or neither (the contracted posture)")
    posture = None
    if q1 is not None:
        posture = tuple(float(v) for v in check_postures(math.radians(q1), math.radians(q2)))
    if out is not None and out.suffix != ".npz":
        raise MeraError(f"--out: {out} must end in .npz")
    if out is not None:
        check_file_target(out)
    result = clearance_monte_carlo(
        d,
        draws,
        lo,
        hi,
        tip_load(d, load, payload).force,
        seed,
        posture=posture,
        model=model.value,
        distribution=distribution.value,
        per=per.value,
        progress=not quiet,
        scheduler=scheduler,
    )
    if out is not None:
        result.save(out)
    summary = result.summary()
    if json_out:
        typer.echo(
            dumps(
                {
                    "design": d.name,
                    "model": result.model,
                    "low": lo,
                    "high": hi,
                    "load": result.load,
                    "q1_deg": math.degrees(result.q1),
                    "q2_deg": math.degrees(result.q2),
                    "summary": summary,
                }
            )
        )
        return
    where = (
        f"{summary['draws']} draws of {distribution.value} clearance per {per.value} in "
        f"[{lo * 1e6:g}, {hi * 1e6:g}) µm "
        f"at q1 = {math.degrees(result.q1):.2f}°, q2 = {math.degrees(result.q2):.2f}°, "
        f"{describe_load(result.load)}"
    )
    lock = summary["lock_probability"]
    if lock is None:  # the paper's model: say first that it cannot lock
        typer.echo(
            "note: the paper's linear model cannot show a lock (use --model nonlinear); its "
            f"redraw closes in {100 * summary['closed_fraction']:.2f} % of the draws"
        )
        typer.echo(f"{d.name}: paper model, {where}")
    else:
        typer.echo(
            f"{d.name}: nonlinear model, {where}: locks in {lock['locked']} draws, "
            f"P(lock) = {100 * lock['value']:.4g} % (95 % interval "
            f"{100 * lock['low']:.3g}–{100 * lock['high']:.3g} %, a sample estimate that "
            "narrows as 1/√draws)"
        )
        typer.echo(_scale_text(summary))
    rows = []
    for name, label, scale in (
        ("tip_dy", "tip displacement y (mm)", 1e3),
        ("lost_motion_norm", "lost motion |u| (mm)", 1e3),
        ("min_margin", "smallest margin to 180° (deg)", 180 / math.pi),
    ):
        st = summary[name]
        rows.append([label] + [st[k] * scale for k in ("p1", "p5", "p50", "p95", "p99")])
    if summary["closed_fraction"] == 0:
        typer.echo("every draw locks: no equilibrium to take a percentile of")
        return
    if summary["closed_fraction"] < 1:
        typer.echo(
            "percentiles over the draws that "
            + ("do not lock" if lock is not None else "close")
            + f" ({100 * summary['closed_fraction']:.4g} %):"
        )
    typer.echo(table(rows, ["quantity", "p1", "p5", "p50", "p95", "p99"]))


@commands.command()
def report(
    design: DesignOpt = "iros2019",
    out: Annotated[
        Path, typer.Option("--out", help="Directory for report.html and its figures.")
    ] = Path("mera-report"),
    load: LoadOpt = None,
    payload: PayloadOpt = None,
    clearance: ClearanceOpt = None,
    quick: Annotated[bool, typer.Option("--quick", help="A coarse sweep (a smaller map).")] = False,
    scheduler: SchedulerOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """The analysis report: one HTML page with the design, torque curves, deformed shape,
    margins, sweep maps and design solutions."""
    from ..present.report import FULL_SWEEP, PAGE_FILES, QUICK_SWEEP, build_report

    d = resolve_design(design)
    w = tip_load(d, load, payload).force
    check_analysis_segments(d, "report")
    check_directory_target(out, PAGE_FILES)  # before the analysis, not after it
    if d.n > REPORT_SLOW_SEGMENTS:  # said up front (the progress bars show on a terminal)
        typer.echo(
            f"note: {d.n} segments: the report takes minutes, not seconds (measured on a "
            "shared 2-core machine: --quick 85 s at 16 segments and 113 s at 24, the full "
            "report 371 s at 24; docs/limits.md)",
            err=True,
        )
    page = build_report(
        d,
        out,
        w,
        parse_clearance(d, clearance),
        QUICK_SWEEP if quick else FULL_SWEEP,
        progress=not quiet,
        mapper=_mapper(scheduler),
    )
    typer.echo(f"report written: {page}")


def _scale_text(summary: dict) -> str:
    """The lock scale s*'s percentiles and the first-order estimate, in words."""
    from ..analysis.critical import CLEARANCE_BOUND

    st, first = summary["lock_scale"], summary.get("first_order")
    lines = [
        "lock scale s* (the factor the drawn clearances may grow by before it locks; "
        "a draw locks where s* < 1): "
        + ", ".join(f"p{p} {st[f'p{p}']:.4g}" for p in (1, 5, 50, 95, 99))
    ]
    if st["p1"] == float("inf"):
        lines.append(
            f"  inf: 99 % of the draws or more are stable up to Ga = {CLEARANCE_BOUND * 1e3:g} mm "
            "on their largest gap (the search's bound)"
        )
    if summary["undecided"]:
        lines.append(
            f"  {summary['undecided']} draws' paths gave no s* (contact or stalled): the "
            "direct solve at their drawn clearances decided them"
        )
    if first is not None:
        err = first["relative_error"]
        off = (
            f"s* off by {100 * err['median']:.2g} % (median), {100 * err['max']:.2g} % (largest)"
            if math.isfinite(err["median"])
            else "no finite s* to compare it with"
        )
        lines.append(
            f"first-order estimate (Ga* = {first['uniform_critical_clearance'] * 1e6:.4g} µm with "
            f"every gap equal, over each draw's effective clearance): P(lock) = "
            f"{100 * first['lock_probability']:.4g} %, {first['disagree']} draws judged "
            f"otherwise; {off}"
        )
    return "\n".join(lines)
