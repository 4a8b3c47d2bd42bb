"""`mera strength`: are the links, pins and bearings strong enough, and does a link buckle?

At one posture (`--q1 --q2`), or along the whole extension, the verdict engine's path, where
it gives the worst over the path. The physics is :mod:`mera.strength`, the path is
:mod:`mera.analysis.strength`.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
import typer

from ..analysis.verdict import DEFAULT_POINTS
from ..design import ScissorDesign, resolve_design
from ..errors import MeraError
from ..deformation.clearance import describe as describe_clearance, to_data
from ..present.output import describe_load, dumps, table
from ..strength import DEFAULT_SAFETY
from .options import (
    ClearanceOpt,
    Commands,
    DesignOpt,
    JsonOpt,
    LoadOpt,
    Model,
    ModelOpt,
    check_model_clearance,
    PayloadOpt,
    Q1Opt,
    Q2Opt,
    check_extension_points,
    limits_note,
    parse_clearance,
    posture,
    tip_load,
)

commands = Commands()

#: Where each model's forces come from, as the output says it.
FORCES_OF = {
    "rigid": "the rigid statics' joint forces (eqs. 5-15)",
    "paper": "the rigid statics' joint forces (eqs. 5-15; the paper model's)",
    "nonlinear": "the deformed frame's member forces",
}

SafetyOpt = Annotated[
    float,
    typer.Option(
        "--safety",
        help="Required safety factor: capacity over demand of the part that fails first "
        f"(at least 1; default {DEFAULT_SAFETY:g}).",
    ),
]


StrengthOpt = Annotated[
    bool,
    typer.Option(
        "--strength/--no-strength",
        help="Check the links, pins and bearings too (`mera strength`); --no-strength judges "
        "the mechanism alone (the lock and the torque).",
    ),
]


def check_safety_factor(value: float) -> float:
    """`--safety`: a finite factor from 1 to 100, else one `error:` line."""
    if not (math.isfinite(value) and 1.0 <= value <= 100.0):
        raise MeraError("--safety: a safety factor from 1 to 100")
    return float(value)


def check_safety(value: float, strength: bool = True) -> float | None:
    """The safety factor the verdict engine is given: `--safety`, or None with
    `--no-strength` (the mechanism alone)."""
    factor = check_safety_factor(value)
    return factor if strength else None


@commands.command()
def strength(
    design: DesignOpt,
    q1: Q1Opt = None,
    q2: Q2Opt = None,
    load: LoadOpt = None,
    payload: PayloadOpt = None,
    clearance: ClearanceOpt = None,
    model: ModelOpt = Model.nonlinear,
    safety: SafetyOpt = DEFAULT_SAFETY,
    points: Annotated[
        int,
        typer.Option(
            "--points", help="Postures along the extension without --q1/--q2 (2 to 1000)."
        ),
    ] = DEFAULT_POINTS,
    json_out: JsonOpt = False,
) -> None:
    """Strength of the links, pins, walls and bearings, and out-of-plane buckling, against the
    design's yield strengths and bearing ratings, with a required safety factor. Without
    --q1/--q2: the worst along the extension (the verdict's path)."""
    d = resolve_design(design)
    w = tip_load(d, load, payload).force  # the one rule of every command
    check_model_clearance(model.value, clearance)
    ga = parse_clearance(d, clearance)
    factor = check_safety_factor(safety)
    if (q1 is None) != (q2 is None):
        raise MeraError("give both --q1 and --q2 (degrees), or neither for the whole extension")
    if q1 is not None:
        data = _at_posture(d, q1, q2, w, ga, model.value, factor)
    else:
        check_extension_points(points)
        from ..analysis.strength import strength_along

        data = strength_along(d, w, ga, points, model.value, factor).to_dict()
    data["forces_from"] = FORCES_OF.get(data["model"], data["model"])
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(format_strength(data))


def _at_posture(d: ScissorDesign, q1_deg, q2_deg, w, ga, model: str, factor: float) -> dict:
    """The JSON of one posture."""
    from ..strength import evaluate_strength

    a, b = posture(d, q1_deg, q2_deg)
    limits_note(d, a, b)
    result = evaluate_strength(d, a, b, w, model, ga, factor)
    out = {
        "design": d.name,
        "model": result.forces.model,
        "load": w,
        "clearance": to_data(ga),
        "posture": {"q1_deg": math.degrees(a), "q2_deg": math.degrees(b)},
        "solved": bool(result.forces.solved),
        **result.to_dict(),
    }
    return out


def format_strength(data: dict) -> str:
    """The readable text of `mera strength` (stresses in MPa, forces in N)."""
    w = data["load"]
    where = (
        f"at q1 = {data['posture']['q1_deg']:g}°, q2 = {data['posture']['q2_deg']:g}°"
        if "posture" in data
        else (
            f"the worst along the extension ({data['points']} postures, the verdict's path"
            + (
                f"; {data['not_evaluated']} without an equilibrium, not checked)"
                if data["not_evaluated"]
                else ")"
            )
        )
    )
    lines = [
        f"{data['design']}: strength, {where}, {data['model']} model ({data['forces_from']}), "
        f"{describe_load(w)}, clearance {describe_clearance(data['clearance'])}"
    ]
    if not data.get("solved", data.get("not_evaluated", 0) < data.get("points", 1)):
        lines.append(
            "no equilibrium here: no forces to check (the frame locks: `mera singularity`, "
            "`mera critical`)"
        )
        return "\n".join(lines)

    def mpa(value):
        return None if value is None or not np.isfinite(value) else value / 1e6

    lines.append("links:")
    lines.append(
        table(
            [
                [
                    m["link"],
                    m["max_axial_n"],
                    m["max_moment_nm"],
                    mpa(m["max_stress_pa"]),
                    m["utilization"],
                ]
                for m in data["members"]
            ],
            ["link", "max |N| (N)", "max |M| (N·m)", "fibre stress (MPa)", "utilisation"],
            missing="not checked (see below)",
        )
    )
    lines.append("pins:")
    lines.append(
        table(
            [
                [
                    p["pin"],
                    p["force_n"],
                    mpa(p["shear_stress_pa"]),
                    p["shear_utilization"],
                    mpa(p["bearing_stress_pa"]),
                    p["wall_utilization"],
                    p["bearing_utilization"],
                ]
                for p in data["pins"]
            ],
            [
                "pin",
                "force (N)",
                "shear (MPa)",
                "utilisation",
                "wall bearing (MPa)",
                "utilisation",
                "bearing rating used",
            ],
            missing="not checked (see below)",
        )
    )
    lines.append("out-of-plane buckling (pinned-pinned, between the link's end pins):")
    lines.append(
        table(
            [
                [b["link"], b["length_m"], b["axial_n"], b["critical_n"], b["ratio"]]
                for b in data["buckling"]
            ],
            ["link", "length K L (m)", "compression (N)", "critical load (N)", "ratio"],
            missing="not checked (see below)",
        )
    )
    from ..analysis.strength import strength_line

    summary = {
        "utilization": data["utilization"],
        "safety_factor": data["safety_factor"],
        "required_safety_factor": data["required_safety_factor"],
        "limiting": data["limiting"],
        "skipped": data["skipped"],
    }
    word = {"ok": "OK", "overstressed": "OVERSTRESSED", "unchecked": "UNCHECKED"}[data["verdict"]]
    at = data.get("limiting_posture")
    at_text = f", at q1 = {at['q1_deg']:.2f}°, q2 = {at['q2_deg']:.2f}°" if at else ""
    lines.append(f"verdict: {word}; " + strength_line(summary) + at_text)
    return "\n".join(lines)
