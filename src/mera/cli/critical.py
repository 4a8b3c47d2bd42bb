"""`mera critical`: the critical clearance, limit payload or largest contracted angle, located
by continuation (:mod:`mera.analysis.critical`)."""

from __future__ import annotations

import math
from enum import Enum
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
    parse_clearance,
    posture,
    tip_load,
)
from ..analysis.critical import ANGLE_BOUND_DEG
from ..design import resolve_design
from ..errors import MeraError
from ..present.output import dumps, table

commands = Commands()


class Vary(str, Enum):
    clearance = "clearance"
    payload = "payload"
    angle = "angle"


@commands.command()
def critical(
    design: DesignOpt,
    vary: Annotated[Vary, typer.Option("--vary", help="The parameter to follow to its limit.")],
    q1: Annotated[
        Optional[float],
        typer.Option(
            "--q1",
            help="Base link 1 angle, deg (clearance, payload; default the contracted posture).",
        ),
    ] = None,
    q2: Annotated[Optional[float], typer.Option("--q2", help="Base link 2 angle, deg.")] = None,
    load: LoadOpt = None,
    payload: PayloadOpt = None,
    clearance: ClearanceOpt = None,
    reserve: Annotated[
        float,
        typer.Option(
            "--reserve",
            help="Torque reserve for --vary angle, fraction of the continuous torque kept free.",
        ),
    ] = 0.0,
    model: Annotated[
        str,
        typer.Option(
            "--model", help="Deformation model to follow: nonlinear (the only one with folds)."
        ),
    ] = "nonlinear",
    sensitivity: Annotated[
        bool,
        typer.Option(
            "--sensitivity",
            help="Also give the value's derivative with respect to each design value "
            '(the fold\'s null vector; docs/model.md, "Sensitivities").',
        ),
    ] = False,
    quiet: QuietOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """Where the design locks: the largest clearance (--vary clearance) or load multiplier
    (--vary payload) with a stable equilibrium at a posture, or the largest contracted angle
    that extends (--vary angle), located by pseudo-arc-length continuation of the
    large-deflection frame (docs/model.md, "Critical values")."""
    from ..analysis import critical as crit

    from ..deformation.models import ModelError, get_model

    entry = get_model(model)
    if not entry.follows_folds:
        raise ModelError(
            f"--model {model}: the {entry.name} model has no equilibrium branch to "
            "follow to a fold (use nonlinear)"
        )
    d = resolve_design(design)
    w = tip_load(d, load, payload).force
    if not (0.0 <= reserve < 1.0) or not math.isfinite(reserve):
        raise MeraError("--reserve: must be a fraction in [0, 1)")
    from ..compute.progress import Progress

    stage = Progress("critical", not quiet).stage(
        f"the {vary.value} followed to its limit", detail="pseudo-arc-length continuation"
    )
    if vary is Vary.angle:
        if q1 is not None or q2 is not None:
            raise MeraError("--vary angle follows the vertical extension: give no --q1/--q2")
        ga = parse_clearance(d, clearance)
        with stage:
            value = crit.critical_angle(d, w, ga, reserve=reserve)[0]
    else:
        # no posture given: the design's contracted one, where the lock is feared
        qa, qb = d.contracted_posture if q1 is None and q2 is None else posture(d, q1, q2)
        if reserve:
            raise MeraError("--reserve applies to --vary angle only")
        if vary is Vary.clearance:
            if clearance is not None:
                raise MeraError("--vary clearance follows the clearance: give no --clearance")
            with stage:
                value = crit.critical_clearance(d, qa, qb, w)[0]
        else:
            if not any(w):
                raise MeraError(
                    "--vary payload needs a non-zero load to scale (--load or --payload)"
                )
            ga = parse_clearance(d, clearance)
            with stage:
                value = crit.limit_payload(d, qa, qb, w, ga)[0]
    data = {"design": d.name, **value.to_dict()}
    if sensitivity:
        data.update(sensitivity_data(d, value))
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(format_critical(data))


def sensitivity_data(design, value) -> dict:
    """The JSON fields of ``--sensitivity``: ``sensitivity`` {name: {value, derivative,
    unit, elasticity}} (null without a located value), ``sensitivity_method``, and for a
    clearance ``clearance_weights`` (each pin group's share of the fold)."""
    from ..analysis.sensitivity import sensitivities

    if value.located is None:
        return {"sensitivity": None, "sensitivity_method": None}
    found, info = sensitivities(design, value)
    out = {
        "sensitivity": {name: s.to_dict() for name, s in found.items()},
        "sensitivity_method": info["method"],
        "sensitivity_unit": info["unit"],
    }
    if "clearance_weights" in info:
        out["clearance_weights"] = info["clearance_weights"]
    return out


def format_sensitivity(data: dict) -> list[str]:
    """The ``--sensitivity`` table, largest elasticity first (the same numbers as the JSON)."""
    found = data.get("sensitivity")
    if "sensitivity" not in data:
        return []
    if found is None:
        return ["  sensitivities: none (no located critical value)"]
    unit = data["sensitivity_unit"]
    rows = [
        [
            name,
            f"{s['value']:.4g}",
            s["unit"],
            f"{s['derivative']:.4g}",
            f"{unit}/{s['unit']}",
            f"{s['elasticity']:+.4f}",
        ]
        for name, s in sorted(found.items(), key=lambda kv: -abs(kv[1]["elasticity"]))
    ]
    lines = [f"  sensitivities ({data['sensitivity_method']}; elasticity = % per %):"]
    lines.append(table(rows, ["design value", "value", "unit", "derivative", "per", "elasticity"]))
    weights = data.get("clearance_weights")
    if weights:
        shares = ", ".join(f"{g} {w:.3f}" for g, w in weights.items())
        lines.append(f"  each pin group's share of the fold: {shares}")
    return lines


def format_critical(data: dict) -> str:
    """The critical value as text (the same numbers as the JSON)."""
    vary, value = data["vary"], data["critical"]
    if value is None:
        head = f"{data['design']}: no critical {vary} found ({data['reason']})"
    elif vary == "clearance":
        head = f"{data['design']}: critical clearance {value * 1e6:.4f} µm"
    elif vary == "payload":
        cl = data["critical_load"]
        head = f"{data['design']}: limit load {value:.4f} × the load = ({cl[0]:.4g}, {cl[1]:.4g}) N"
    else:
        head = f"{data['design']}: largest contracted angle that extends {value:.3f}°"
    lines = [head]
    if value is not None and data["reason"]:
        lines.append(f"  {data['reason']}")
    if vary == "angle":
        stab = data.get("stability_limit")
        words = {
            "bound": f"no limit up to {ANGLE_BOUND_DEG:g}°",
            "stalled": "the continuation stalled: no answer",
            "unstable_start": "no stable equilibrium even fully extended",
        }
        lines.append(
            f"  limited by: {data.get('limited_by')}; stable up to "
            + (words.get(data.get("stability_kind"), "–") if stab is None else f"{stab:.3f}°")
        )
    if data["mode_segment"]:
        lines.append(f"  the critical mode is led by segment {data['mode_segment']}")
    if data["torque"] is not None:
        t, tip = data["torque"], data["tip_displacement"]
        # the tip as one vector: a component that is round-off of the other reads 0
        lines.append(
            table(
                [[t[0], t[1], [tip[0] * 1e3, tip[1] * 1e3]]],
                ["τ1 (N·m)", "τ2 (N·m)", "tip displacement x, y (mm)"],
            )
        )
    lines.extend(format_sensitivity(data))
    return "\n".join(lines)
