"""The analysis report: one HTML page with its figures beside it (``mera report``).

Everything on the page is computed when the report is built: the design, the torque curves
(rigid and deformed, motor limit drawn), the deformed shape at the contracted posture, the
per-segment margins, the sweep maps and the table of design solutions. The page and its figures
are written into a scratch directory and moved into place only when complete.
"""

from __future__ import annotations

import datetime as _dt
import html
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..design import ScissorDesign
from .output import SOLUTION_HEADER, beside_limit, dumps, format_cells, solution_cells
from .output import describe_load, staged_directory
from ..deformation.clearance import describe as describe_clearance, resolve_clearance
from ..deformation.clearance import uniform_value
from ..analysis.verdict import DEFAULT_POINTS, explain_lock, judge, lock_values, simulate_extension
from ..analysis.solutions import evaluate_solutions, standard_solutions, stroke
from ..analysis.sweeps import SweepResult, SweepSpec, run_sweep
from ..strength import DEFAULT_SAFETY

#: The files every report writes (its figures depend on the design): an existing one must be
#: vouched for by the folder's marker before the work starts (mera.present.output).
PAGE_FILES = ("report.html", "report.json")

FULL_SWEEP = SweepSpec(
    max_base_angle_deg=(140.0, 150.0, 160.0, 165.0, 170.0, 175.0),
    clearance=(0.0, 5e-6, 10e-6, 20e-6),
    payload=(0.0, 1.0, 2.0),
)
QUICK_SWEEP = SweepSpec(
    max_base_angle_deg=(150.0, 170.0), clearance=(0.0, 10e-6), payload=(0.0, 1.0)
)


def _cell(value: Any) -> str:
    """One number in running text, by the tables' rule."""
    return html.escape(format_cells([[value]])[0][0])


def _table(header: list[str], rows: list[list[Any]]) -> str:
    """An HTML table whose numbers read as in the CLI's tables (:func:`format_cells`)."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
        for row in format_cells(rows)
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def build_report(
    design: ScissorDesign,
    out: str | Path,
    load=None,
    clearance: float | None = None,
    sweep_spec: SweepSpec = FULL_SWEEP,
    progress: bool = False,
    mapper=None,
) -> Path:
    """Compute everything and write ``out/report.html`` with its figures; returns the page.

    The page, its JSON and its figures are written together into a staged directory, moved
    into ``out`` only when complete; each batch of figures is drawn by a worker process as
    soon as its data exist, beside the rest of the computation
    (:class:`mera.present.drawing.FigureWorkers`)."""
    from .drawing import FigureWorkers

    with staged_directory(out, PAGE_FILES) as scratch, FigureWorkers(scratch) as drawing:
        _build(design, scratch, drawing, load, clearance, sweep_spec, progress, mapper)
    return Path(out) / "report.html"


def _build(design, scratch: Path, drawing, load, clearance, sweep_spec, progress, mapper) -> None:
    """The report's work (:func:`build_report`), its files written into ``scratch``."""
    from ..deformation import deform_paper
    from ..deformation.nonlinear import deform_nonlinear
    from ..analysis.extension import torque_curve
    from ..analysis.strength import strength_along
    from ..analysis.sensitivity import lock_tornadoes

    from ..compute.progress import Progress
    from ..deformation.memo import SolverPool
    from ..analysis.verdict import past_branch_end

    load = design.payload_force if load is None else np.asarray(load, dtype=float)
    ga = resolve_clearance(design, clearance)
    q1, q2 = design.contracted_posture
    # one remembering solver of the design's frame for every part of the report: a posture
    # solved for one section is not solved again for another
    pool = SolverPool()
    solver = pool.solver(design)
    work = Progress("report", progress, stages=5)
    with work.stage("verdict and critical values", detail="the extension, by continuation"):
        lock = lock_values(design, load, ga, solver=solver)
        under = lock["clearance_under_load"]
        if uniform_value(ga) is not None and past_branch_end(under.kind, under.critical, ga):
            solver.solve_past_branch_end([q1], [q2], [load], ga)  # it locks there (verdict.py)
        run = simulate_extension(design, load, ga, points=DEFAULT_POINTS, solver=solver)
        verdict = judge(run, safety=DEFAULT_SAFETY).to_dict()
        verdict["critical"] = explain_lock(design, load, ga, values=lock)
    with work.stage("strength, torque curves, shape and frequencies"):
        strength_paths = [
            strength_along(design, w, ga, DEFAULT_POINTS, run.model, DEFAULT_SAFETY, solver=solver)
            for w in ((0.0, 0.0), load)
        ]
        curve = torque_curve(design, [(0.0, 0.0), load], points=61)
        shape = deform_nonlinear(design, q1, q2, load, ga, solver=solver)
        shape_note = ""
        if not bool(shape.closed):
            shape = deform_paper(design, q1, q2, load, ga)
            shape_note = (
                "The large-deflection model finds no stable equilibrium at the contracted "
                "posture under this load; the shape drawn is the paper model's."
            )
        vibration = _first_frequency(design, load, ga, solver)
    with work.stage("sensitivities", detail="of each located critical value"):
        tornadoes = lock_tornadoes(design, lock)
    # the figures of the extension and the sensitivities, drawn while the sweep and the
    # solutions are computed
    drawing.add("extension.png", "extension_figure", run, verdict)
    drawing.add("torque_curve.png", "torque_curve_figure", design, curve)
    drawing.add("deformed_contracted.png", "mechanism_figure", design, shape, load)
    drawing.add("margins.png", "margins_figure", verdict, design)
    drawing.add("strength.png", "strength_figure", strength_paths)
    mode_source = next(
        (
            v
            for v in (lock["clearance_under_load"], lock["payload"], lock["clearance_self_weight"])
            if v is not None and v.kind in ("fold", "bifurcation")
        ),
        None,
    )
    if mode_source is not None:
        drawing.add("critical_mode.png", "critical_mode_figure", design, mode_source)
    drawing.add(
        "first_frequency.png",
        "frequency_figure",
        np.degrees(vibration["base_angle"]),
        vibration["curves"],
        f"{design.name}: first natural frequency along the upright extension, clearance "
        f"{ga * 1e6:g} µm, {len(vibration['base_angle'])} postures",
    )
    if tornadoes:
        drawing.add(
            "sensitivity.png",
            "tornado_figure",
            [(label, ranked) for label, ranked, _ in tornadoes],
            f"{design.name}: the five design values that move each critical value most",
        )
    drawing.start()
    sweep: SweepResult = run_sweep(
        design,
        replace(sweep_spec, safety=DEFAULT_SAFETY),
        progress=progress,
        mapper=mapper,
        solver=solver,
    )
    # the four maps in two workers: once the solutions are done, nothing but the maps is
    # left, and one worker would leave the other core idle for the last second or two
    for pair in (
        (("sweep_verdict.png", "verdict"), ("sweep_mechanism.png", "mechanism_verdict")),
        (("sweep_peak_torque.png", "peak_torque"), ("sweep_margin.png", "min_margin_deg")),
    ):
        for name, quantity in pair:
            drawing.add(name, "sweep_figure", sweep, quantity)
        drawing.start()
    with work.stage("design solutions", detail="seven, under the same load and clearance"):
        solutions = evaluate_solutions(
            standard_solutions(design, load, clearance=ga, pool=pool, located_angle=lock["angle"]),
            load,
            ga,
            safety=DEFAULT_SAFETY,
            pool=pool,
        )
    rho_c, rho_e, travel = stroke(design)
    words = {
        "extends": "extends",
        "over_torque": "exceeds the motor torque",
        "singular": "drives a segment to 180°",
        "no_equilibrium": "locks (no stable equilibrium)",
        "overstressed": "overloads a part (overstressed)",
    }
    d = design
    design_rows = [
        ["segments n", d.n],
        ["half-link lengths (mm)", ", ".join(f"{v * 1e3:g}" for v in d.half_lengths)],
        ["total length L (m)", d.total_length],
        ["section area (mm²)", d.section.cross_section_area * 1e6],
        ["second moment I (mm⁴)", d.section.in_plane_second_moment * 1e12],
        ["Young's modulus (GPa)", d.material.youngs_modulus / 1e9],
        ["density (kg/m³)", d.material.density],
        [
            "joint parts: outer / centre / tip (g)",
            f"{d.joints.mass_outer * 1e3:g} / "
            f"{d.joints.mass_center * 1e3:g} / {d.joints.mass_tip * 1e3:g}",
        ],
        ["joint clearance Ga", describe_clearance(ga)],
        ["motor continuous torque (N·m)", d.motors.continuous_torque],
        [
            "contracted / extended base angle (deg)",
            f"{d.limits.max_base_angle_deg:g} / {d.limits.min_base_angle_deg:g}",
        ],
        ["length contracted → extended (m)", f"{rho_c:.3f} → {rho_e:.3f} (stroke {travel:.3f})"],
        ["mass (kg)", d.total_mass],
    ]
    fp = verdict["failure_posture"]
    where = "" if fp is None else f" (first at q1 = {fp['q1_deg']:.2f}°, q2 = {fp['q2_deg']:.2f}°)"
    solution_rows = solution_cells(solutions, d.motors.continuous_torque)
    lock_rows, fix_text = _lock_section(verdict, lock, solutions, d, ga)
    sweep_rows = [
        [
            r["max_base_angle_deg"],
            r["clearance"] * 1e6,
            r["payload_kg"],
            r["verdict"],
            r["mechanism_verdict"],
            beside_limit(r["peak_torque"], sweep.allowed_torque),
            r["min_margin_deg"],
            r["utilization"],
            r["limiting"] or "—",
        ]
        for r in sweep.rows()
    ]

    def fig(name: str, caption: str) -> str:
        return (
            f'<figure><img src="{name}" alt="{html.escape(caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )

    # the template's longer pieces, so that its lines stay within 100 columns
    kind = verdict["verdict"]
    verdict_line = f'<p class="verdict {kind}">The design {words[kind]}{html.escape(where)}.</p>'
    mode_figure = (
        ""
        if mode_source is None
        else fig("critical_mode.png", "The frame at the located fold and its critical mode")
    )
    extension_figure = fig(
        "extension.png",
        "Opening beyond the ideal angle, holding torque (rigid "
        "and deformed, motor limit) and lost motion along the extension",
    )
    sweep_header = [
        "contracted angle (deg)",
        "clearance (µm)",
        "payload (kg)",
        "verdict",
        "mechanism",
        "peak torque (N·m)",
        "min margin (deg)",
        "utilisation",
        "most loaded part",
    ]
    strength_text, strength_rows = _strength_section(strength_paths, verdict)
    sensitivity_block = _sensitivity_block(tornadoes, fig)

    ga_words = describe_clearance(ga)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>mera report: {html.escape(d.name)}</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }}
th, td {{ border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: left; }}
th {{ background: #f3f3f3; }}
figure {{ margin: 1.5em 0; }} img {{ max-width: 100%; }}
.verdict {{ font-size: 1.3em; padding: 0.6em 1em; border-radius: 6px; display: inline-block; }}
.extends {{ background: #e8f5e9; }} .over_torque {{ background: #fff3e0; }}
.singular {{ background: #f3e5f5; }} .no_equilibrium {{ background: #ffebee; }}
.overstressed {{ background: #fce4ec; }}
</style></head><body>
<h1>mera report: {html.escape(d.name)}</h1>
<p>Load: {html.escape(describe_load(load))}; joint clearance {html.escape(ga_words)}. Built
{_dt.datetime.now().isoformat(timespec="seconds")} by mera {__version__}. Models: Teshigawara &amp;
Asada, IROS 2019 (rigid statics, eqs. 5–15), and mera's large-deflection frame with joint
clearance (docs/model.md).</p>
<h2>Verdict</h2>
{verdict_line}
<p>{_branch_text(verdict)}</p>
<p>{html.escape(fix_text)}</p>
<h2>Where it locks</h2>
<p>Each value is the end of the stable branch of the large-deflection frame, followed by
pseudo-arc-length continuation from a stable start and located to 0.001 µm, 0.02 % or 0.002°
(docs/model.md, "Critical values"), at the contracted posture
q1 = {math.degrees(q1):.2f}°, q2 = {math.degrees(q2):.2f}°.</p>
{_table(["quantity", "value", "event", "segment leading the mode"], lock_rows)}
{mode_figure}
{sensitivity_block}
<h2>Design</h2>
{_table(["quantity", "value"], design_rows)}
<h2>Torque along the extension</h2>
{extension_figure}
{fig("torque_curve.png", "Rigid-body motor torques along the extension (paper Fig. 13)")}
<h2>Deformed shape at the contracted posture</h2>
<p>{html.escape(shape_note)}</p>
{fig("deformed_contracted.png", "Undeformed and deformed mechanism at the contracted posture")}
<h2>How it vibrates</h2>
<p>{html.escape(vibration["text"])}</p>
{fig("first_frequency.png", "First natural frequency along the extension (docs/dynamics.md)")}
<h2>Segment margins</h2>
{fig("margins.png", "Margin of each crossing segment to the singular 180°")}
<h2>Strength</h2>
{strength_text}
{fig("strength.png", "Utilisation of every link and pin along the extension")}
<details><summary>The worst along the extension, per part</summary>
{_table(STRENGTH_HEADER, strength_rows)}
</details>
<h2>Sweeps</h2>
<p>Each cell's verdict is the one <code>mera singularity</code> gives that case, the strength
checks included (safety factor {DEFAULT_SAFETY:g}); the second map is the mechanism's own (the
lock and the torque). The cells follow from the lock boundary (the critical clearance of each
contracted angle and payload, located by continuation) and one extension path per angle and
payload (docs/model.md, "Sweeps").</p>
{fig("sweep_verdict.png", "Verdict over contracted angle, clearance and payload")}
{fig("sweep_mechanism.png", "Verdict of the mechanism alone (the lock and the torque)")}
{fig("sweep_peak_torque.png", "Peak holding torque over contracted angle, clearance and payload")}
{fig("sweep_margin.png", "Smallest margin to 180° over contracted angle, clearance and payload")}
<details><summary>Sweep table</summary>
{_table(sweep_header, sweep_rows)}
</details>
<h2>Design solutions under the same load and clearance</h2>
{_table(SOLUTION_HEADER, solution_rows)}
{_notes(solutions)}
</body></html>
"""
    data = {
        "design": d.to_dict(),
        "load": load,
        "clearance": ga,
        "verdict": verdict,
        "strength": [path.to_dict() for path in strength_paths],
        "solutions": solutions,
        "sweep": sweep.rows(),
        "first_frequency": {
            "base_angle_deg": np.degrees(vibration["base_angle"]),
            "frequencies_hz": vibration["curves"],
        },
        "sensitivity": {
            label: {s.name: s.to_dict() for s in ranked} for label, ranked, _ in tornadoes
        },
        "figures": list(drawing.names),
    }
    with work.stage("figures and the page", total=len(drawing.names), unit="figure") as bar:
        drawing.wait(bar.update)
        (scratch / "report.html").write_text(page, encoding="utf-8")
        (scratch / "report.json").write_text(dumps(data) + "\n", encoding="utf-8")


#: Postures of the report's first-frequency curve along the extension.
FREQUENCY_POINTS = 25


def carried_mass(load) -> tuple[np.ndarray, float]:
    """A tip load read as a carried payload: (the force left without inertia, N; the mass, kg).

    The report's load is a force (the paper's 9.8 N for its 1 kg); for the frequencies its
    downward part is a mass |Wy| / g that vibrates with the tip. The one place this reading is
    made (issue 24): a design-level payload mass replaces it."""
    from ..design import GRAVITY

    w = np.asarray(load, dtype=float)
    mass = max(-float(w[1]), 0.0) / GRAVITY
    return w + np.array([0.0, mass * GRAVITY]), mass


def _first_frequency(design, load, ga: float, solver=None) -> dict:
    """The first natural frequency along the extension, self-weight only and with the load
    as a carried mass (:func:`mera.deformation.modes.along_extension`)."""
    from ..deformation.modes import along_extension
    from ..deformation.nonlinear import FrameSolver

    solver = solver or FrameSolver(design)
    force, mass = carried_mass(load)
    delta, bare = along_extension(design, clearance=ga, points=FREQUENCY_POINTS, solver=solver)
    curves = {"self-weight only": bare}
    if mass > 0 or np.any(force != 0):
        _, loaded = along_extension(design, force, ga, mass, FREQUENCY_POINTS, solver)
        curves[f"with {mass:.3g} kg at the tip"] = loaded
    parts = []
    for label, values in curves.items():
        finite = np.isfinite(values)
        if not finite.any():
            parts.append(f"{label}: no stable equilibrium along the extension")
            continue
        first = int(np.flatnonzero(finite)[0])  # the most contracted posture that holds
        peak = int(np.nanargmax(values))
        parts.append(
            f"{label}: {_cell(float(values[first]))} Hz at Δ = "
            f"{_cell(float(np.degrees(delta[first])))}°"
            + ("" if first == 0 else f" (locked from {_cell(float(np.degrees(delta[0])))}°)")
            + f", up to {_cell(float(values[peak]))} Hz at Δ = "
            f"{_cell(float(np.degrees(delta[peak])))}°, {_cell(float(values[-1]))} Hz extended"
        )
    text = (
        "The frame linearised about its deformed equilibrium, motors held (mera modes): the "
        "first frequency falls towards zero where the stiffness vanishes at the lock. "
        + "; ".join(parts)
        + "."
    )
    return {"base_angle": delta, "curves": curves, "text": text}


STRENGTH_HEADER = [
    "part",
    "load",
    "force or max |N| (N)",
    "max |M| (N·m)",
    "stress (MPa)",
    "utilisation",
    "check that limits it",
]


def _strength_section(paths, verdict: dict) -> tuple[str, list[list[Any]]]:
    """The Strength section's text (HTML) and the rows of its table: the worst of each part
    along the extension, for each load."""
    from ..analysis.strength import strength_line
    from ..strength import CHECKS

    first = paths[0]
    design = first.design
    k = design.joints.buckling_length_factor
    length = (
        "the pin-to-pin length with pinned ends (K = 1)"
        if k is None
        else f"K = {k:g} times the pin-to-pin length ([joints] buckling_length_factor)"
    )
    worst = first.worst()
    skipped = " Not checked: " + "; ".join(worst.skipped) + "." if worst.skipped else ""
    along = []
    for path in paths:
        w = path.worst()
        data = w.to_dict()
        summary = {
            "utilization": data["utilization"],
            "safety_factor": data["safety_factor"],
            "required_safety_factor": data["required_safety_factor"],
            "limiting": data["limiting"],
            "skipped": [],
        }
        missing = int((~path.evaluated).sum())
        note = f" ({missing} postures without an equilibrium)" if missing else ""
        along.append(
            f"<li>{html.escape(describe_load(path.load))}{note}: "
            f"{html.escape(strength_line(summary))}</li>"
        )
    text = (
        f"<p>On the verdict's branch: {html.escape(strength_line(verdict['strength']))} "
        f"({html.escape(verdict['model'])} model).</p>"
        f"<p>The worst along the whole extension:</p><ul>{''.join(along)}</ul>"
        "<p>Forces from the "
        + html.escape(
            "deformed frame's member forces"
            if first.model == "nonlinear"
            else "rigid statics' joint forces (eqs. 5–15)"
        )
        + f", at {len(first.q1)} postures of the verdict's path. Links: combined fibre "
        "stress |N|/A + |M| c/I against the yield strength. Pins: double shear "
        "F/(2·πd²/4) against the pin's shear yield (von Mises); the tube wall's bearing "
        "stress F/(d·t), one wall taking the whole force; the bearing's load against its "
        "static and dynamic ratings. Out-of-plane buckling of each link as a column over "
        + html.escape(length)
        + " (Euler, or Johnson below the transition slenderness). Assumptions: docs/model.md, "
        f'"Strength".{html.escape(skipped)}</p>'
    )
    rows: list[list[Any]] = []
    words = dict(CHECKS)
    for path in paths:
        w = path.worst()
        f = w.forces
        load = "self-weight" if not np.any(path.load) else f"({path.load[0]:g}, {path.load[1]:g}) N"
        for i, name in enumerate(f.links):
            stress, buckling = w.member_utilization[i], w.buckling_ratio[i]
            u = np.fmax(stress, buckling)
            which = "stress" if not (buckling > stress) else "buckling"
            rows.append(
                [
                    name,
                    load,
                    float(np.nanmax(np.abs(f.axial[i]))) if np.isfinite(f.axial[i]).any() else None,
                    f.max_moment[i],
                    w.member_stress[i] / 1e6,
                    u,
                    words[which] if np.isfinite(u) else "—",
                ]
            )
        for i, name in enumerate(f.pins):
            checks = {
                "shear": w.shear_utilization[i],
                "wall": w.wall_utilization[i],
                "bearing": w.bearing_utilization[i],
            }
            finite = {key: v for key, v in checks.items() if np.isfinite(v)}
            key = max(finite, key=finite.get) if finite else None
            rows.append(
                [
                    name,
                    load,
                    w.pin_force[i],
                    None,
                    w.bearing_stress[i] / 1e6,
                    None if key is None else finite[key],
                    "—" if key is None else words[key],
                ]
            )
    return text, rows


def _sensitivity_block(tornadoes, fig) -> str:
    """The tornado chart of the critical values and how it was computed."""
    if not tornadoes:
        return ""
    methods = ", ".join(sorted({method for _, _, method in tornadoes}))
    return (
        "<p>What moves each located value most: its elasticity, the per cent change of the "
        "value per per cent of a design value, from the located state ("
        + html.escape(methods)
        + "; mera critical --sensitivity gives every design value, docs/model.md, "
        '"Sensitivities").</p>\n'
        + fig("sensitivity.png", "The five largest elasticities of each critical value")
    )


def _notes(solutions: list[dict]) -> str:
    """How each solution's change was chosen, under the table (as `mera solutions` says)."""
    items = "".join(
        f"<li>{html.escape(r['name'])}: {html.escape(r['note'])}</li>"
        for r in solutions
        if r["note"]
    )
    return f"<ul>{items}</ul>" if items else ""


def _branch_text(verdict: dict) -> str:
    if verdict["peak_torque"] is None:
        return (
            "It locks at its contracted posture: there is no stable branch to take a peak "
            "torque or a margin on (the critical values below say how far it is from one)."
        )
    return (
        f"Peak holding torque {_cell(verdict['peak_torque'])} N·m on the deformed frame "
        f"(rigid {_cell(verdict['peak_rigid_torque'])} N·m) against "
        f"{_cell(verdict['allowed_torque'])} N·m; smallest margin to 180° "
        f"{_cell(verdict['min_margin_deg'])}°, on the stable branch from the contracted "
        "posture."
    )


def _lock_section(verdict: dict, lock: dict, solutions: list[dict], design, ga: float):
    """Rows of the critical-value table and the sentence that names the fix."""

    def row(name, value, text):
        if value is None:
            return None
        shown = value.reason if value.critical is None else text(value.critical)
        return [name, shown, value.kind, value.mode_segment]

    ang = lock["angle"]
    rows = [
        r
        for r in (
            row(
                "critical clearance, self-weight only",
                lock["clearance_self_weight"],
                lambda v: f"{v * 1e6:.3f} µm (the design has {describe_clearance(ga)})",
            ),
            row(
                "critical clearance under the load",
                lock["clearance_under_load"],
                lambda v: f"{v * 1e6:.3f} µm (the design has {describe_clearance(ga)})",
            ),
            row(
                "limit payload at the design's clearance",
                lock["payload"],
                lambda v: f"{v:.4f} × the load",
            ),
            row(
                "largest contracted angle that extends",
                ang,
                lambda v: (
                    f"{v:.2f}° (limited by {ang.extra['limited_by']}; stable up to "
                    + (
                        "–"
                        if ang.extra["stability_limit"] is None
                        else f"{ang.extra['stability_limit']:.2f}°"
                    )
                    + ")"
                ),
            ),
        )
        if r is not None
    ]
    allowed = design.motors.continuous_torque
    # the fixes of the lock: the changes whose mechanism extends (a part may still be
    # overstressed; the row says so)
    fixes = [r for r in solutions[1:] if r["mechanism_verdict"] == "extends"]
    if verdict["verdict"] == "extends":
        text = "No fix is needed."
    elif verdict["verdict"] == "overstressed" and solutions[0]["mechanism_verdict"] == "extends":
        text = (
            "The mechanism extends; a part is overstressed: the design changes below fix the "
            "lock, not the part (section Strength)."
        )
    elif not fixes:
        text = "None of the design changes below extends under this load and clearance."
    else:
        best = fixes[0]
        peak = (
            ""
            if best["peak_torque"] is None
            else f", peak {_cell(beside_limit(best['peak_torque'], allowed))}"
        )
        limit = "" if allowed is None else f" of {allowed:g} N·m"
        change = (
            f"a stopper at {best['max_base_angle_deg']:g}°"
            if best["name"] == "stopper"
            else best["change"]
        )
        text = f"Fix: {change}: it extends{peak}{limit}" + (
            f" (also extending: {', '.join(r['name'] for r in fixes[1:])})."
            if len(fixes) > 1
            else "."
        )
        if best["verdict"] == "overstressed":
            text += (
                f" But {best['limiting']} is then at {_cell(best['utilization'])} of its "
                "capacity: overstressed (section Strength)."
            )
    return rows, text
