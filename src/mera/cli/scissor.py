"""The scissor commands: kinematics, statics, deformation, the torque curve, the extension, the
verdict and the design summary. Angles in degrees here; SI everywhere else."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer

from .. import kinematics as kin
from ..analysis.verdict import DEFAULT_POINTS
from ..design import ScissorDesign, resolve_design
from ..errors import MeraError
from ..analysis.strength import strength_line
from ..deformation.clearance import describe as describe_clearance
from ..present.output import describe_load, dumps, table, vector_text
from ..strength import DEFAULT_SAFETY
from .options import (
    LOADS_HELP,
    ClearanceOpt,
    Commands,
    DesignOpt,
    JsonOpt,
    LoadOpt,
    Model,
    PayloadOpt,
    ModelOpt,
    check_model_clearance,
    PlotOpt,
    Q1Opt,
    Q2Opt,
    check_extension_points,
    check_points,
    check_figure_path,
    limits_note,
    parse_clearance,
    parse_load,
    point,
    posture,
    repeated_loads,
    tip_load,
    status_word,
    listing_extra_options,
)
from .strength import SafetyOpt, StrengthOpt, check_safety

commands = Commands()

PointsOpt = Annotated[
    int, typer.Option("--points", help="Postures along the extension (2 to 1000).")
]


@commands.command()
def kinematics(
    design: DesignOpt,
    q1: Q1Opt = None,
    q2: Q2Opt = None,
    ik: Annotated[
        Optional[tuple[float, float]], typer.Option("--ik", help="Target tip X Y, m.")
    ] = None,
    compensate: Annotated[
        bool,
        typer.Option(
            "--compensate",
            help="With --ik: the motor commands whose deformed tip (nonlinear "
            "model, clearance seated by the load) lands on the target.",
        ),
    ] = False,
    load: Annotated[
        Optional[tuple[float, float]],
        typer.Option(
            "--load",
            help="With --compensate: tip load WX WY at C_n, N (default: the design's payload).",
        ),
    ] = None,
    payload: Annotated[
        Optional[float],
        typer.Option("--payload", help="With --compensate: payload at the tip pin, kg."),
    ] = None,
    clearance: ClearanceOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Forward kinematics of a posture, or inverse kinematics of a tip target (eqs. 1-4);
    `--ik X Y --compensate` aims the deformed tip instead (docs/calibration.md)."""
    d = resolve_design(design)
    if not compensate and (load is not None or payload is not None or clearance is not None):
        raise MeraError("--load, --payload and --clearance go with --ik X Y --compensate")
    if compensate and ik is None:
        raise MeraError("--compensate needs a target: --ik X Y")
    extra = {}
    if ik is not None:
        if q1 is not None or q2 is not None:
            raise MeraError("give either --q1/--q2 or --ik, not both")
        x, y = ik
        if not (math.isfinite(x) and math.isfinite(y)):
            raise MeraError("--ik: target must be finite")
        if compensate:
            extra = _compensated(d, x, y, tip_load(d, load, payload).force, clearance)
            q1r, q2r = extra.pop("_base")
        else:
            a, b = kin.solve_ik(d, x, y)
            q1r, q2r = float(a), float(b)
    else:
        q1r, q2r = posture(d, q1, q2)
    outside = limits_note(d, q1r, q2r)
    L = d.total_length
    tip = kin.forward_kinematics(L, q1r, q2r)
    tilt, length = kin.tilt_and_length(L, q1r, q2r)
    jac = kin.tip_jacobian(L, q1r, q2r)
    joints = kin.joint_positions(d, q1r, q2r).named()
    data = {
        "design": d.name,
        "q1_deg": math.degrees(q1r),
        "q2_deg": math.degrees(q2r),
        "tip": point(tip),
        "tilt_deg": math.degrees(float(tilt)),
        "length": float(length),
        "base_angle_deg": math.degrees(q2r - q1r),
        "jacobian": jac,
        "jacobian_det": float(np.linalg.det(jac)),
        "within_limits": not outside,
        "limit_violations": outside,
        "joints": {name: {"position": point(p)} for name, p in joints.items()},
    } | extra
    if json_out:
        typer.echo(dumps(data))
        return
    if extra:
        typer.echo(
            f"{d.name}: compensated IK of ({x:g}, {y:g}) m, {describe_load(extra['load'])}, "
            f"clearance {extra['clearance'] * 1e6:g} µm (nonlinear model)"
        )
        residual_mm = extra["residual_m"] * 1e3
        # below 1 µm the residual is the solver's tolerance, not a distance worth digits
        residual = "< 0.001 mm" if residual_mm < 1e-3 else f"{residual_mm:.3g} mm"
        typer.echo(
            f"command q1 = {extra['q1_deg']:.4f}°, q2 = {extra['q2_deg']:.4f}°: deformed tip "
            f"{residual} from the target"
        )
        miss = extra["rigid_ik_error_m"]
        rigid = (
            "the rigid command locks under this load"
            if miss is None or not math.isfinite(miss)
            else f"its deformed tip misses by {miss * 1e3:.4g} mm"
        )
        typer.echo(
            f"rigid IK  q1 = {extra['rigid_q1_deg']:.4f}°, q2 = "
            f"{extra['rigid_q2_deg']:.4f}°: {rigid}"
        )
        return
    typer.echo(
        f"{d.name}: q1 = {data['q1_deg']:.4f}°, q2 = {data['q2_deg']:.4f}°, "
        f"tilt = {data['tilt_deg']:.4f}°, length = {data['length']:.4g} m"
    )
    typer.echo(f"tip = {vector_text(tip)} m, det J = {data['jacobian_det']:.4g} m²")
    typer.echo(
        table([[n, p["position"]] for n, p in data["joints"].items()], ["joint", "position (m)"])
    )


def _compensated(d: ScissorDesign, x: float, y: float, load, clearance) -> dict:
    """The `--compensate` keys of `mera kinematics --ik` (and the base-link angles)."""
    from ..calibration.compensation import compensated_ik, require_ok

    w = parse_load(load)
    ga = parse_clearance(d, clearance)
    r = compensated_ik(d, (x, y), w, clearance=ga)
    require_ok(r)
    return {
        "_base": (float(r.base_q1[0]), float(r.base_q2[0])),
        "q1_deg": math.degrees(r.q1[0]),
        "q2_deg": math.degrees(r.q2[0]),
        "rigid_q1_deg": math.degrees(r.rigid_q1[0]),
        "rigid_q2_deg": math.degrees(r.rigid_q2[0]),
        "target": [x, y],
        "load": w,
        "clearance": ga,
        "model": "nonlinear",
        "deformed_tip": r.deformed_tip[0],
        "rigid_deformed_tip": r.rigid_tip[0],
        "rigid_ik_error_m": float(r.rigid_error[0]),
        "residual_m": float(r.residual[0]),
        "tolerance_m": r.tolerance,
        "iterations": r.iterations,
    }


@commands.command()
def statics(
    design: DesignOpt,
    q1: Q1Opt = None,
    q2: Q2Opt = None,
    load: LoadOpt = None,
    payload: PayloadOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Joint forces and motor torques at a posture (eqs. 5-15).

    `force` at D_k/E_k: the pin's force on the forward link; at C_k: on link b_k from a_k;
    at O: the shaft's force on both base links together (see docs/model.md).
    """
    from ..friction import CONTRACTING, EXTENDING, friction_torques
    from ..statics import solve_statics

    d = resolve_design(design)
    q1r, q2r = posture(d, q1, q2)
    tl = tip_load(d, load, payload)
    w = tl.force
    outside = limits_note(d, q1r, q2r)
    st = solve_statics(d, q1r, q2r, w)
    friction = {
        name: friction_torques(d, q1r, q2r, w, rates, statics=st)
        for name, rates in (("extending", EXTENDING), ("contracting", CONTRACTING))
    }
    pos = st.positions.named()
    forces = kin.named_joints(
        st.force_D, st.force_E, np.concatenate([st.reaction_O.sum(0)[None], st.force_C])
    )
    tau = st.motor_torque
    limit = d.motors.continuous_torque
    data = {
        "design": d.name,
        "q1_deg": math.degrees(q1r),
        "q2_deg": math.degrees(q2r),
        "load": w,
        "motor_torque": tau,
        "motor_limit": limit,
        "torque_ratio": None if limit is None else float(np.max(np.abs(tau)) / limit),
        "tip": point(st.positions.tip),
        "within_limits": not outside,
        "limit_violations": outside,
        "reaction_O_per_base_link": st.reaction_O,
        "friction_coefficient": d.joints.friction_coefficient,
        "friction_torque_extending": friction["extending"],
        "friction_torque_contracting": friction["contracting"],
        "joints": {n: {"position": point(pos[n]), "force": point(forces[n])} for n in pos},
    }
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(f"{d.name}: q1 = {data['q1_deg']:.4f}°, q2 = {data['q2_deg']:.4f}°, {tl.words}")
    lim = (
        ""
        if limit is None
        else f"   (motor limit {limit:g} N·m, {100 * data['torque_ratio']:.1f} % used)"
    )
    typer.echo(f"motor torque: τ1 = {tau[0]:.4g} N·m, τ2 = {tau[1]:.4g} N·m{lim}")
    if d.joints.friction_coefficient > 0:
        f = friction["extending"]
        typer.echo(
            f"joint friction (mu = {d.joints.friction_coefficient:g} at r = "
            f"{d.joints.pin_radius * 1e3:g} mm): extending adds {f[0]:+.4g} / "
            f"{f[1]:+.4g} N·m, contracting the opposite"
        )
    typer.echo(
        table(
            [
                [n, j["position"], j["force"], float(np.hypot(*j["force"]))]
                for n, j in data["joints"].items()
            ],
            ["joint", "position (m)", "force (N)", "|force| (N)"],
        )
    )


def _deform(d: ScissorDesign, q1: float, q2: float, w, clearance_m, model: Model):
    from ..deformation.models import get_model

    return get_model(model.value).solve(d, q1, q2, w, clearance_m)


@commands.command()
def deform(
    design: DesignOpt,
    q1: Q1Opt = None,
    q2: Q2Opt = None,
    load: LoadOpt = None,
    payload: PayloadOpt = None,
    clearance: ClearanceOpt = None,
    model: ModelOpt = Model.paper,
    plot: PlotOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Deformed joint positions, tip displacement and segment opening angles.

    `--model paper`: the paper's eqs. 16-23; `--model nonlinear`: the large-deflection
    frame with pin clearance (holding torques on the deformed frame).
    """
    d = resolve_design(design)
    q1r, q2r = posture(d, q1, q2)
    tl = tip_load(d, load, payload)
    w = tl.force
    check_model_clearance(model.value, clearance)
    ga = parse_clearance(d, clearance)
    check_figure_path(plot)
    outside = limits_note(d, q1r, q2r)
    r = _deform(d, q1r, q2r, w, ga, model)
    pos = r.positions.named()
    disp = r.named_displacements()
    data = {
        "design": d.name,
        "model": r.model,
        "q1_deg": math.degrees(q1r),
        "q2_deg": math.degrees(q2r),
        "load": w,
        "clearance": ga,
        "status": status_word(bool(r.closed), int(r.failed_segment)),
        "closed": bool(r.closed),
        "failed_segment": None if int(r.failed_segment) < 0 else int(r.failed_segment),
        "within_limits": not outside,
        "limit_violations": outside,
        "tip_displacement": r.tip_displacement,
        "motor_torque": r.motor_torque,
        "rigid_motor_torque": r.rigid_motor_torque,
        "segments": [
            {"k": k + 1, "opening_angle_deg": math.degrees(a), "margin_deg": 180 - math.degrees(a)}
            for k, a in enumerate(r.opening_angle)
        ],
        "joints": {n: {"position": pos[n], "displacement": disp[n]} for n in pos},
    }
    if plot is not None:
        from ..present.plotting import mechanism_figure, save_figure

        save_figure(mechanism_figure(d, r, w), plot)
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(
        f"{d.name}: {r.model} model, q1 = {data['q1_deg']:.4f}°, q2 = {data['q2_deg']:.4f}°, "
        f"{tl.words}" + ("" if r.model == "rigid" else f", clearance = {describe_clearance(ga)}")
    )
    if data["status"] == "no_equilibrium":
        # every displacement and torque is undefined (NaN in the result, null in the JSON)
        typer.echo(
            "no equilibrium: the frame has no stable equilibrium at this posture (it "
            "snaps through: it locks); where the lock starts: `mera critical --vary "
            "clearance` or `--vary payload` at this posture"
        )
        return
    if data["status"] == "singular":
        typer.echo(
            f"the frame does not close: segment {data['failed_segment']} is driven past 180°"
        )
    tip = r.tip_displacement * 1e3
    if np.all(np.isfinite(tip)):
        typer.echo(f"tip displacement = {vector_text(tip)} mm")
    if np.all(np.isfinite(r.motor_torque)):
        typer.echo(
            f"motor torque: τ1 = {r.motor_torque[0]:.4g} N·m, τ2 = {r.motor_torque[1]:.4g} N·m"
        )
    typer.echo(
        table(
            [[s["k"], s["opening_angle_deg"], s["margin_deg"]] for s in data["segments"]],
            ["segment", "opening angle (deg)", "margin to 180° (deg)"],
            missing="no opening angle: the frame does not close",
        )
    )


@commands.command(
    "torque-curve",
    context_settings={"allow_extra_args": True, "ignore_unknown_options": True},
    cls=listing_extra_options(LOADS_HELP),
)
def torque_curve_cmd(
    ctx: typer.Context,
    design: DesignOpt,
    points: Annotated[int, typer.Option("--points", help="Postures along the path.")] = 50,
    plot: PlotOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Both motor torques along the vertical extension, contracted to extended (Fig. 13).

    Loads: `--load WX WY` (N) or `--payload KG`, repeated for several; default self-weight
    only and the design's payload.
    """
    from ..analysis.extension import torque_curve

    loads = repeated_loads(list(ctx.args))
    d = resolve_design(design)
    from ..design.limits import MAX_CURVE_POINTS

    check_points(points, MAX_CURVE_POINTS)
    if loads is None:
        loads = np.array([(0.0, 0.0), tip_load(d, None, None).force])
    parse_load(loads)
    check_figure_path(plot)
    c = torque_curve(d, loads, points)
    if plot is not None:
        from ..present.plotting import save_figure, torque_curve_figure

        save_figure(torque_curve_figure(d, c), plot)
    data = {
        "design": d.name,
        "motor_limit": d.motors.continuous_torque,
        "base_angle_deg": np.degrees(c.base_angle),
        "q1_deg": np.degrees(c.q1),
        "q2_deg": np.degrees(c.q2),
        "length": c.length,
        "curves": [
            {"load": w, "tau1": c.torque[k, :, 0], "tau2": c.torque[k, :, 1], "peak": c.peak[k]}
            for k, w in enumerate(c.loads)
        ],
    }
    if json_out:
        typer.echo(dumps(data))
        return
    header = ["Δ = q2 − q1 (deg)", "length (m)"]
    for w in c.loads:
        header += [f"τ1 (N·m), load ({w[0]:g}, {w[1]:g}) N", "τ2 (N·m)"]
    rows = []
    for i in range(points):
        row = [float(np.degrees(c.base_angle[i])), float(c.length[i])]
        for k in range(len(c.loads)):
            row += [float(c.torque[k, i, 0]), float(c.torque[k, i, 1])]
        rows.append(row)
    typer.echo(table(rows, header))


def _run_extension(design: str, load, payload, clearance: str | None, points: int, model: Model):
    from ..analysis.verdict import simulate_extension

    from ..design.limits import MAX_EXTENSION_POINTS, check_segment_work

    d = resolve_design(design)
    check_model_clearance(model.value, clearance)
    check_extension_points(points)
    check_segment_work(d, points, MAX_EXTENSION_POINTS, "--points")
    return simulate_extension(
        d, tip_load(d, load, payload).force, parse_clearance(d, clearance), points, model.value
    )


@commands.command()
def extend(
    design: DesignOpt,
    load: LoadOpt = None,
    payload: PayloadOpt = None,
    clearance: ClearanceOpt = None,
    points: PointsOpt = DEFAULT_POINTS,
    model: ModelOpt = Model.nonlinear,
    safety: SafetyOpt = DEFAULT_SAFETY,
    strength: StrengthOpt = True,
    plot: PlotOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Simulate the extension from the contracted posture: opening angles, holding torque
    (rigid and deformed; with joint friction also the torque to extend) against the motor
    limit, and the lost motion from clearance."""
    check_figure_path(plot)
    factor = check_safety(safety, strength)
    run = _run_extension(design, load, payload, clearance, points, model)
    friction = run.friction_torque  # zero without a friction coefficient
    with_friction = run.design.joints.friction_coefficient > 0
    steps = []
    for i in range(points):
        steps.append(
            {
                "q1_deg": math.degrees(run.q1[i]),
                "q2_deg": math.degrees(run.q2[i]),
                "base_angle_deg": math.degrees(run.base_angle[i]),
                "length": run.length[i],
                "solved": bool(run.solved[i]),
                "rigid_motor_torque": run.rigid_torque[i],
                "motor_torque": run.torque[i],
                "friction_torque": friction[i],
                "extending_torque": run.torque[i] + friction[i],
                "opening_angle_deg": np.degrees(run.result.opening_angle[i]),
                "tip_displacement": run.result.tip_displacement[i],
                "lost_motion": run.lost_motion[i],
            }
        )
    from ..analysis.verdict import judge

    verdict = judge(run, safety=factor)  # the verdict engine of `mera singularity`
    if plot is not None:
        from ..present.plotting import extension_figure, save_figure

        save_figure(extension_figure(run, verdict.to_dict()), plot)
    data = {
        "design": run.design.name,
        "model": run.model,
        "load": run.load,
        "clearance": run.clearance,
        "motor_limit": run.design.motors.continuous_torque,
        "verdict": verdict.verdict,
        "peak_torque": verdict.peak_torque,
        "min_margin_deg": None if verdict.min_margin is None else math.degrees(verdict.min_margin),
        "strength": verdict.strength,
        "steps": steps,
    }
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(
        f"{run.design.name}: extension with the {run.model} model, "
        f"{describe_load(run.load)}, clearance {describe_clearance(run.clearance)}"
    )
    rows = []
    for st in steps:
        rows.append(
            [
                st["base_angle_deg"],
                st["length"],
                float(st["rigid_motor_torque"][0]),
                float(st["motor_torque"][0]),
                *([float(st["extending_torque"][0])] if with_friction else []),
                # a one-segment scissor has no crossing segment, hence no opening angle
                float(np.nanmax(st["opening_angle_deg"]))
                if st["solved"] and np.size(st["opening_angle_deg"])
                else math.nan,
                float(st["lost_motion"][1] * 1e3),
                "yes" if st["solved"] else "no",
            ]
        )
    why = [
        *(["no stable equilibrium at this posture"] if not np.all(run.solved) else []),
        *(["one segment: no crossing segment, no opening angle"] if run.design.n == 1 else []),
    ]
    typer.echo(
        table(
            rows,
            [
                "Δ = q2 − q1 (deg)",
                "length (m)",
                "τ1 rigid (N·m)",
                "τ1 deformed (N·m)",
                *(["τ1 extending, + friction (N·m)"] if with_friction else []),
                "max opening (deg)",
                "lost motion y (mm)",
                "equilibrium",
            ],
            missing="; ".join(why) or None,
        )
    )
    typer.echo(f"verdict: {data['verdict']}; " + _branch_summary(data))
    if data["strength"] is not None:
        typer.echo(strength_line(data["strength"]))


def _branch_summary(data: dict) -> str:
    """Peak torque and smallest margin on the stable branch, as every command words them."""
    if data["peak_torque"] is None:
        return "no stable branch from the contracted posture (it locks there: `mera critical`)"
    if data["min_margin_deg"] is None:  # one segment: no crossing segment, no margin
        return (
            f"peak torque {data['peak_torque']:.3f} N·m on the stable branch (no crossing "
            "segment to take a margin on)"
        )
    return (
        f"peak torque {data['peak_torque']:.3f} N·m, smallest margin to 180° "
        f"{data['min_margin_deg']:.3f}° on the stable branch"
    )


@commands.command()
def singularity(
    design: DesignOpt,
    load: LoadOpt = None,
    payload: PayloadOpt = None,
    clearance: ClearanceOpt = None,
    reserve: Annotated[
        float,
        typer.Option(
            "--reserve", help="Torque reserve, fraction of the motor's continuous torque kept free."
        ),
    ] = 0.0,
    points: PointsOpt = DEFAULT_POINTS,
    model: ModelOpt = Model.nonlinear,
    safety: SafetyOpt = DEFAULT_SAFETY,
    strength: StrengthOpt = True,
    json_out: JsonOpt = False,
) -> None:
    """Will the design extend? Margins to 180°, peak motor torque, the most loaded part and a
    verdict: extends, over_torque, singular, no_equilibrium or overstressed."""
    from ..analysis.verdict import judge

    if not (0.0 <= reserve < 1.0) or not math.isfinite(reserve):
        raise MeraError("--reserve: must be a fraction in [0, 1)")
    factor = check_safety(safety, strength)
    run = _run_extension(design, load, payload, clearance, points, model)
    data = judge(run, reserve, explain=True, safety=factor).to_dict()
    if json_out:
        typer.echo(dumps(data))
        return
    words = {
        "extends": "EXTENDS: stable, within torque and away from 180° all the way",
        "over_torque": "OVER TORQUE: a motor torque exceeds the motor limit",
        "singular": "SINGULAR: a segment is driven to 180°",
        "no_equilibrium": "LOCKS: no stable equilibrium (the frame snaps through)",
        "overstressed": "OVERSTRESSED: a part is loaded beyond its capacity over the safety "
        "factor (`mera strength`)",
    }
    typer.echo(f"{data['design']}: {words[data['verdict']]}")
    fp = data["failure_posture"]
    if fp:
        typer.echo(f"  first failure at q1 = {fp['q1_deg']:.2f}°, q2 = {fp['q2_deg']:.2f}°")
    if data["allowed_torque"] is not None:
        typer.echo(f"  allowed torque {data['allowed_torque']:.3f} N·m")
    typer.echo(f"  {_branch_summary(data)}")
    if data["strength"] is not None:
        typer.echo(f"  {strength_line(data['strength'])}")
    if data["peak_torque"] is not None and data["segments"]:
        typer.echo(
            table(
                [
                    [s["k"], s["margin_contracted_deg"], s["min_margin_deg"]]
                    for s in data["segments"]
                ],
                ["segment", "margin contracted (deg)", "min margin along (deg)"],
            )
        )
    if data["critical"]:
        typer.echo(format_lock(data["critical"]))


def format_lock(critical: dict) -> str:
    """The critical values of a design that does not extend
    (:func:`mera.analysis.verdict.explain_lock`)."""

    def value(entry, fmt):
        return entry["reason"] if entry["critical"] is None else fmt(entry["critical"])

    lines = ["why, at the contracted posture (located by continuation, `mera critical`):"]
    lines.append(
        "  critical clearance, self-weight only: "
        + value(critical["clearance_self_weight"], lambda v: f"{v * 1e6:.3f} µm")
    )
    lines.append(
        "  critical clearance under the load: "
        + value(critical["clearance_under_load"], lambda v: f"{v * 1e6:.3f} µm")
    )
    if critical["payload"] is not None:
        lines.append(
            "  limit payload at this clearance: "
            + value(critical["payload"], lambda v: f"{v:.4f} × the load")
        )
    ang = critical["angle"]
    lines.append(
        "  largest contracted angle that extends: "
        + value(ang, lambda v: f"{v:.2f}° (limited by {ang['limited_by']})")
    )
    if critical["mode_segment"]:
        lines.append(f"  the snap is led by segment {critical['mode_segment']}")
    return "\n".join(lines)


@commands.command()
def analyze(
    design: DesignOpt = "iros2019",
    out: Annotated[Optional[Path], typer.Option("--out", help="Directory for figures.")] = None,
    load: LoadOpt = None,
    payload: PayloadOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """A short text summary of a design at its contracted posture, figures to --out: the
    rigid torques and the paper model's deformation, and for each load the nonlinear model's
    verdict (the numbers of `mera singularity`). The full analysis is `mera report`."""
    from ..analysis.summary import summarize

    d = resolve_design(design)
    w = tip_load(d, load, payload).force
    if out is not None:
        from ..analysis.summary import OUTPUT_FILES
        from ..present.output import check_directory_target

        check_directory_target(out, OUTPUT_FILES)
    summary = summarize(d, w)
    if out is not None:
        from ..analysis.summary import write_figures

        write_figures(d, w, out, summary)
    if json_out:
        typer.echo(dumps(summary))
        return
    from ..analysis.summary import format_summary

    typer.echo(format_summary(summary))
