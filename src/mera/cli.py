"""The ``mera`` command line. Angles in degrees here; SI everywhere else.

Every user mistake (bad file, impossible target, out-of-range value, bad option) prints one
``error: ...`` line on stderr and exits with status 2; output files are written atomically.
"""

from __future__ import annotations

import math
import sys
from enum import Enum
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer

from . import kinematics as kin
from .design import ScissorDesign, resolve_design
from .errors import MeraError
from .output import dumps, table
from .units import parse_quantity

app = typer.Typer(
    name="mera",
    help="Design, analyse and plan 2-DOF scissor robot arms (MERA, IROS 2019).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
design_app = typer.Typer(help="Built-in designs and design files.", no_args_is_help=True)
app.add_typer(design_app, name="design")

DesignOpt = Annotated[str, typer.Option("--design", "-d", help="Preset name or TOML file.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")]
Q1Opt = Annotated[Optional[float], typer.Option("--q1", help="Base link 1 angle, deg.")]
Q2Opt = Annotated[Optional[float], typer.Option("--q2", help="Base link 2 angle, deg.")]
def _model_names() -> tuple[str, ...]:
    from .deformation.models import MODELS

    return tuple(MODELS)


LoadOpt = Annotated[
    tuple[float, float], typer.Option("--load", help="Tip load WX WY at C_n, N.")
]


# the deformation models of the registry (mera.deformation.models): one name set everywhere
Model = Enum("Model", {name: name for name in _model_names()}, type=str)


def _status(closed: bool, failed_segment: int) -> str:
    from .deformation.models import Status, status_of

    return Status(int(status_of(closed, failed_segment))).word


def _posture(design: ScissorDesign, q1_deg: float | None, q2_deg: float | None):
    if q1_deg is None or q2_deg is None:
        raise MeraError("give both --q1 and --q2 (degrees)")
    q1, q2 = kin.check_postures(math.radians(q1_deg), math.radians(q2_deg))
    return float(q1), float(q2)


def _load(load) -> np.ndarray:
    from .limits import MAX_LOAD

    w = np.asarray(load, dtype=float)
    if not np.all(np.isfinite(w)):
        raise MeraError("--load: values must be finite")
    if np.any(np.abs(w) > MAX_LOAD):
        raise MeraError(f"--load: each component at most {MAX_LOAD:g} N (docs/limits.md)")
    return w


def _limits_note(design: ScissorDesign, q1: float, q2: float) -> list[str]:
    outside = kin.describe_limit_violations(design, q1, q2)
    if outside:
        typer.echo(f"note: posture outside the design's limits: {'; '.join(outside)}", err=True)
    return outside


def _pos(p) -> list[float]:
    return [float(p[0]), float(p[1])]


# ---- design ---------------------------------------------------------------------------------
@design_app.command("list")
def design_list() -> None:
    """List the built-in designs."""
    from .presets import PRESETS

    for name in sorted(PRESETS):
        d = resolve_design(name)
        typer.echo(f"{name}\tn = {d.n}, L = {d.total_length:g} m, mass {d.total_mass:.3g} kg")


@design_app.command("show")
def design_show(
    name: Annotated[str, typer.Argument(help="Preset name or TOML file.")],
    toml: Annotated[bool, typer.Option("--toml", help="Print a complete TOML file.")] = False,
    json_out: JsonOpt = False,
) -> None:
    """Show a design (``--toml`` prints a file that ``--design FILE`` reads back)."""
    d = resolve_design(name)
    if toml:
        typer.echo(d.to_toml(), nl=False)
        return
    summary = {
        "name": d.name,
        "segments": d.n,
        "half_link_length_m": d.half_lengths,
        "total_length_m": d.total_length,
        "area_m2": d.section.cross_section_area,
        "second_moment_m4": d.section.in_plane_second_moment,
        "bending_stiffness_Nm2": d.bending_stiffness,
        "mass_kg": d.total_mass,
        "clearance_m": d.joints.clearance,
        "continuous_torque_Nm": d.motors.continuous_torque,
        "max_base_angle_deg": d.limits.max_base_angle_deg,
        "min_base_angle_deg": d.limits.min_base_angle_deg,
    }
    if json_out:
        typer.echo(dumps(summary | {"design": d.to_dict()}))
        return
    typer.echo(table([[k, v] for k, v in summary.items()]))


@design_app.command("placements")
def design_placements(
    design: DesignOpt = "iros2019",
    mass: Annotated[float, typer.Option(help="Mass of one joint part, kg.")] = 0.021,
    json_out: JsonOpt = False,
) -> None:
    """Motor torque at the contracted posture for each placement of the joint parts."""
    from .analysis import joint_placement_torques

    d = resolve_design(design)
    rows = joint_placement_torques(d, mass)
    if json_out:
        typer.echo(dumps({"placements": rows}))
        return
    typer.echo(
        table(
            [[r["placement"], r["torque_no_payload"], r["torque_1kg"]] for r in rows],
            header=["joint parts at", "tau1 no payload (N m)", "tau1 with 9.8 N (N m)"],
        )
    )


# ---- kinematics -----------------------------------------------------------------------------
@app.command()
def kinematics(
    design: DesignOpt,
    q1: Q1Opt = None,
    q2: Q2Opt = None,
    ik: Annotated[
        Optional[tuple[float, float]], typer.Option("--ik", help="Target tip X Y, m.")
    ] = None,
    compensate: Annotated[bool, typer.Option(
        "--compensate", help="With --ik: the motor commands whose deformed tip (nonlinear "
        "model, clearance seated by the load) lands on the target.")] = False,
    load: Annotated[Optional[tuple[float, float]], typer.Option(
        "--load", help="With --compensate: tip load WX WY at C_n, N.")] = None,
    clearance: Annotated[Optional[str], typer.Option(
        "--clearance", help="With --compensate: joint clearance Ga (m, or e.g. 10um).")] = None,
    json_out: JsonOpt = False,
) -> None:
    """Forward kinematics of a posture, or inverse kinematics of a tip target (eqs. 1-4);
    ``--ik X Y --compensate`` aims the deformed tip instead (docs/calibration.md)."""
    d = resolve_design(design)
    if not compensate and (load is not None or clearance is not None):
        raise MeraError("--load and --clearance go with --ik X Y --compensate")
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
            extra = _compensated(d, x, y, load, clearance)
            q1r, q2r = extra.pop("_base")
        else:
            a, b = kin.solve_ik(d, x, y)
            q1r, q2r = float(a), float(b)
    else:
        q1r, q2r = _posture(d, q1, q2)
    outside = _limits_note(d, q1r, q2r)
    L = d.total_length
    tip = kin.forward_kinematics(L, q1r, q2r)
    tilt, length = kin.tilt_and_length(L, q1r, q2r)
    jac = kin.tip_jacobian(L, q1r, q2r)
    joints = kin.joint_positions(d, q1r, q2r).named()
    data = {
        "design": d.name,
        "q1_deg": math.degrees(q1r),
        "q2_deg": math.degrees(q2r),
        "tip": _pos(tip),
        "tilt_deg": math.degrees(float(tilt)),
        "length": float(length),
        "base_angle_deg": math.degrees(q2r - q1r),
        "jacobian": jac,
        "jacobian_det": float(np.linalg.det(jac)),
        "within_limits": not outside,
        "limit_violations": outside,
        "joints": {name: {"position": _pos(p)} for name, p in joints.items()},
    } | extra
    if json_out:
        typer.echo(dumps(data))
        return
    if extra:
        typer.echo(
            f"{d.name}: compensated IK of ({x:g}, {y:g}) m under load ({extra['load'][0]:g}, "
            f"{extra['load'][1]:g}) N, clearance {extra['clearance'] * 1e6:g} µm "
            "(nonlinear model)")
        typer.echo(
            f"command q1 = {extra['q1_deg']:.4f}°, q2 = {extra['q2_deg']:.4f}°: deformed tip "
            f"{extra['residual_m'] * 1e3:.3g} mm from the target")
        miss = extra["rigid_ik_error_m"]
        rigid = ("the rigid command locks under this load" if miss is None or not
                 math.isfinite(miss) else f"its deformed tip misses by {miss * 1e3:.4g} mm")
        typer.echo(f"rigid IK  q1 = {extra['rigid_q1_deg']:.4f}°, q2 = "
                   f"{extra['rigid_q2_deg']:.4f}°: {rigid}")
        return
    typer.echo(
        f"{d.name}: q1 = {data['q1_deg']:.4f}°, q2 = {data['q2_deg']:.4f}°, "
        f"tilt = {data['tilt_deg']:.4f}°, length = {data['length']:.6g} m"
    )
    typer.echo(f"tip = ({tip[0]:.6g}, {tip[1]:.6g}) m, det J = {data['jacobian_det']:.6g} m²")
    typer.echo(table([[n, p["position"]] for n, p in data["joints"].items()], ["joint", "position (m)"]))


def _compensated(d: ScissorDesign, x: float, y: float, load, clearance) -> dict:
    """The ``--compensate`` keys of ``mera kinematics --ik`` (and the base-link angles)."""
    from .compensation import compensated_ik, require_ok

    w = _load((0.0, 0.0) if load is None else load)
    ga = _clearance(d, clearance)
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


# ---- statics --------------------------------------------------------------------------------
@app.command()
def statics(
    design: DesignOpt,
    q1: Q1Opt = None,
    q2: Q2Opt = None,
    load: LoadOpt = (0.0, 0.0),
    json_out: JsonOpt = False,
) -> None:
    """Joint forces and motor torques at a posture (eqs. 5-15).

    ``force`` at D_k/E_k: the pin's force on the forward link; at C_k: on link b_k from a_k;
    at O: the shaft's force on both base links together (see docs/model.md).
    """
    from .friction import CONTRACTING, EXTENDING, friction_torques
    from .statics import solve_statics

    d = resolve_design(design)
    q1r, q2r = _posture(d, q1, q2)
    w = _load(load)
    outside = _limits_note(d, q1r, q2r)
    st = solve_statics(d, q1r, q2r, w)
    friction = {name: friction_torques(d, q1r, q2r, w, rates, statics=st)
                for name, rates in (("extending", EXTENDING), ("contracting", CONTRACTING))}
    pos = st.positions.named()
    forces = kin.named_joints(st.force_D, st.force_E, np.concatenate([st.reaction_O.sum(0)[None], st.force_C]))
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
        "tip": _pos(st.positions.tip),
        "within_limits": not outside,
        "limit_violations": outside,
        "reaction_O_per_base_link": st.reaction_O,
        "friction_coefficient": d.joints.friction_coefficient,
        "friction_torque_extending": friction["extending"],
        "friction_torque_contracting": friction["contracting"],
        "joints": {n: {"position": _pos(pos[n]), "force": _pos(forces[n])} for n in pos},
    }
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(
        f"{d.name}: q1 = {data['q1_deg']:.4f}°, q2 = {data['q2_deg']:.4f}°, load = ({w[0]:g}, {w[1]:g}) N"
    )
    lim = "" if limit is None else f"   (motor limit {limit:g} N·m, {100 * data['torque_ratio']:.1f} % used)"
    typer.echo(f"motor torque: τ1 = {tau[0]:.6g} N·m, τ2 = {tau[1]:.6g} N·m{lim}")
    if d.joints.friction_coefficient > 0:
        f = friction["extending"]
        typer.echo(f"joint friction (mu = {d.joints.friction_coefficient:g} at r = "
                   f"{d.joints.pin_radius * 1e3:g} mm): extending adds {f[0]:+.4g} / "
                   f"{f[1]:+.4g} N·m, contracting the opposite")
    typer.echo(
        table(
            [[n, j["position"], j["force"], float(np.hypot(*j["force"]))] for n, j in data["joints"].items()],
            ["joint", "position (m)", "force (N)", "|force| (N)"],
        )
    )


# ---- deformation ----------------------------------------------------------------------------
def _deform(d: ScissorDesign, q1: float, q2: float, w, clearance_m, model: Model):
    from .deformation.models import get_model

    return get_model(model.value).solve(d, q1, q2, w, clearance_m)


def _clearance(d: ScissorDesign, text: str | None) -> float:
    if text is None:
        return d.joints.clearance
    from .limits import check_clearance

    value = parse_quantity(text, "length", "--clearance")
    if value < 0:
        raise MeraError("--clearance: must not be negative")
    return check_clearance(value, "--clearance")


@app.command()
def deform(
    design: DesignOpt,
    q1: Q1Opt = None,
    q2: Q2Opt = None,
    load: LoadOpt = (0.0, 0.0),
    clearance: Annotated[
        Optional[str], typer.Option("--clearance", help="Joint clearance Ga (m, or e.g. 10um).")
    ] = None,
    model: Annotated[Model, typer.Option("--model", help="Deformation model.")] = Model.paper,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="Figure file (.png/.svg).")] = None,
    json_out: JsonOpt = False,
) -> None:
    """Deformed joint positions, tip displacement and segment opening angles.

    ``--model paper``: the paper's eqs. 16-23; ``--model nonlinear``: the large-deflection
    frame with pin clearance (holding torques on the deformed frame).
    """
    d = resolve_design(design)
    q1r, q2r = _posture(d, q1, q2)
    w = _load(load)
    ga = _clearance(d, clearance)
    _check_figure_path(plot)
    outside = _limits_note(d, q1r, q2r)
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
        "status": _status(bool(r.closed), int(r.failed_segment)),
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
        from .plotting import mechanism_figure, save_figure

        save_figure(mechanism_figure(d, r, w), plot)
    if json_out:
        typer.echo(dumps(data))
        return
    tip = r.tip_displacement * 1e3
    typer.echo(
        f"{d.name}: {r.model} model, q1 = {data['q1_deg']:.4f}°, q2 = {data['q2_deg']:.4f}°, "
        f"load = ({w[0]:g}, {w[1]:g}) N, clearance = {ga * 1e6:g} µm"
    )
    if data["status"] == "no_equilibrium":
        typer.echo("no stable equilibrium: the frame snaps through (it locks) at this posture")
    elif data["status"] == "singular":
        typer.echo(f"the frame does not close: segment {data['failed_segment']} is driven past 180°")
    typer.echo(f"tip displacement = ({tip[0]:.4g}, {tip[1]:.4g}) mm")
    typer.echo(f"motor torque: τ1 = {r.motor_torque[0]:.6g} N·m, τ2 = {r.motor_torque[1]:.6g} N·m")
    typer.echo(
        table(
            [[s["k"], s["opening_angle_deg"], s["margin_deg"]] for s in data["segments"]],
            ["segment", "opening angle (deg)", "margin to 180 (deg)"],
        )
    )


def _check_figure_path(path: Path | None) -> None:
    from .output import check_file_target

    if path is not None and path.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise MeraError(f"--plot: {path} must end in .png, .svg or .pdf")
    if path is not None:
        check_file_target(path)  # before the work, not after it


# ---- torque curve ---------------------------------------------------------------------------
def _repeated_loads(extra: list[str]) -> np.ndarray | None:
    """Parse ``--load WX WY [--load WX WY ...]`` from a command's extra arguments."""
    if not extra:
        return None
    loads = []
    i = 0
    while i < len(extra):
        if extra[i] != "--load":
            raise MeraError(f"unexpected argument {extra[i]!r}")
        if len(extra) - i < 3:
            raise MeraError("--load needs two values: WX WY (N)")
        try:
            loads.append((float(extra[i + 1]), float(extra[i + 2])))
        except ValueError:
            raise MeraError(f"--load: {extra[i + 1]!r} {extra[i + 2]!r} are not numbers") from None
        i += 3
    return np.array(loads)


@app.command(
    "torque-curve",
    context_settings={"allow_extra_args": True, "ignore_unknown_options": True},
)
def torque_curve_cmd(
    ctx: typer.Context,
    design: DesignOpt,
    points: Annotated[int, typer.Option("--points", help="Postures along the path.")] = 50,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="Figure file (.png/.svg).")] = None,
    json_out: JsonOpt = False,
) -> None:
    """Both motor torques along the vertical extension, contracted to extended (Fig. 13).

    Loads: ``--load WX WY`` (N), repeated for several; default self-weight only and 9.8 N.
    """
    from .extension import torque_curve

    loads = _repeated_loads(list(ctx.args))
    d = resolve_design(design)
    from .limits import MAX_CURVE_POINTS

    if not 2 <= points <= MAX_CURVE_POINTS:
        raise MeraError(f"--points: need 2 to {MAX_CURVE_POINTS} postures")
    if loads is None:
        loads = np.array([(0.0, 0.0), (0.0, -9.8)])
    _load(loads)
    _check_figure_path(plot)
    c = torque_curve(d, loads, points)
    if plot is not None:
        from .plotting import save_figure, torque_curve_figure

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
    header = ["Δ (deg)", "length (m)"]
    for w in c.loads:
        header += [f"τ1 @({w[0]:g},{w[1]:g}) N", "τ2"]
    rows = []
    for i in range(points):
        row = [float(np.degrees(c.base_angle[i])), float(c.length[i])]
        for k in range(len(c.loads)):
            row += [float(c.torque[k, i, 0]), float(c.torque[k, i, 1])]
        rows.append(row)
    typer.echo(table(rows, header))


# ---- singularity analysis ---------------------------------------------------------------
def _run_extension(design: str, load, clearance: str | None, points: int, model: Model):
    from .singularity import simulate_extension

    d = resolve_design(design)
    _check_extension_points(points)
    return simulate_extension(d, _load(load), _clearance(d, clearance), points, model.value)


def _check_extension_points(points: int) -> None:
    from .limits import MAX_EXTENSION_POINTS

    if not 2 <= points <= MAX_EXTENSION_POINTS:
        raise MeraError(f"--points: need 2 to {MAX_EXTENSION_POINTS} postures (docs/limits.md)")


ClearanceOpt = Annotated[
    Optional[str], typer.Option("--clearance", help="Joint clearance Ga (m, or e.g. 10um).")
]
ExtModelOpt = Annotated[Model, typer.Option("--model", help="Deformation model.")]
from .singularity import DEFAULT_POINTS  # noqa: E402  (one resolution everywhere)

PointsOpt = Annotated[int, typer.Option("--points", help="Postures along the extension.")]


@app.command()
def extend(
    design: DesignOpt,
    load: LoadOpt = (0.0, 0.0),
    clearance: ClearanceOpt = None,
    points: PointsOpt = DEFAULT_POINTS,
    model: ExtModelOpt = Model.nonlinear,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="Figure file (.png/.svg).")] = None,
    json_out: JsonOpt = False,
) -> None:
    """Simulate the extension from the contracted posture: opening angles, holding torque
    (rigid and deformed; with joint friction also the torque to extend) against the motor
    limit, and the lost motion from clearance."""
    _check_figure_path(plot)
    run = _run_extension(design, load, clearance, points, model)
    if plot is not None:
        from .plotting import extension_figure, save_figure

        save_figure(extension_figure(run), plot)
    friction = run.friction_torque  # zero without a friction coefficient
    with_friction = run.design.joints.friction_coefficient > 0
    steps = []
    for i in range(points):
        steps.append({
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
        })
    from .singularity import judge

    verdict = judge(run)  # the verdict engine of `mera singularity`: the same numbers
    data = {
        "design": run.design.name,
        "model": run.model,
        "load": run.load,
        "clearance": run.clearance,
        "motor_limit": run.design.motors.continuous_torque,
        "verdict": verdict.verdict,
        "peak_torque": verdict.peak_torque,
        "min_margin_deg": None if verdict.min_margin is None else math.degrees(verdict.min_margin),
        "steps": steps,
    }
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(
        f"{run.design.name}: extension with the {run.model} model, load ({run.load[0]:g}, "
        f"{run.load[1]:g}) N, clearance {run.clearance * 1e6:g} µm"
    )
    rows = []
    for st in steps:
        rows.append([
            st["base_angle_deg"], st["length"], float(st["rigid_motor_torque"][0]),
            float(st["motor_torque"][0]),
            *([float(st["extending_torque"][0])] if with_friction else []),
            # a one-segment scissor has no crossing segment, hence no opening angle
            float(np.nanmax(st["opening_angle_deg"]))
            if st["solved"] and np.size(st["opening_angle_deg"]) else math.nan,
            float(st["lost_motion"][1] * 1e3), "yes" if st["solved"] else "NO EQUILIBRIUM",
        ])
    typer.echo(table(rows, ["Δ (deg)", "length (m)", "τ1 rigid", "τ1 deformed",
                            *(["τ1 extending (+ friction)"] if with_friction else []),
                            "max opening (deg)", "lost motion y (mm)", "equilibrium"]))
    typer.echo(f"verdict: {data['verdict']}; " + _branch_summary(data))


def _branch_summary(data: dict) -> str:
    """Peak torque and smallest margin on the stable branch, as every command words them."""
    if data["peak_torque"] is None:
        return "no stable branch from the contracted posture (it locks there: `mera critical`)"
    if data["min_margin_deg"] is None:  # one segment: no crossing segment, no margin
        return (f"peak torque {data['peak_torque']:.3f} N·m on the stable branch (no crossing "
                "segment to take a margin on)")
    return (f"peak torque {data['peak_torque']:.3f} N·m, smallest margin to 180° "
            f"{data['min_margin_deg']:.3f}° on the stable branch")


@app.command()
def singularity(
    design: DesignOpt,
    load: LoadOpt = (0.0, 0.0),
    clearance: ClearanceOpt = None,
    reserve: Annotated[float, typer.Option("--reserve", help="Torque reserve, fraction of the motor's continuous torque kept free.")] = 0.0,
    points: PointsOpt = DEFAULT_POINTS,
    model: ExtModelOpt = Model.nonlinear,
    json_out: JsonOpt = False,
) -> None:
    """Will the design extend? Margins to 180°, peak motor torque and a verdict:
    extends, over_torque, singular or no_equilibrium."""
    from .singularity import judge

    if not (0.0 <= reserve < 1.0) or not math.isfinite(reserve):
        raise MeraError("--reserve: must be a fraction in [0, 1)")
    run = _run_extension(design, load, clearance, points, model)
    data = judge(run, reserve, explain=True).to_dict()
    if json_out:
        typer.echo(dumps(data))
        return
    words = {
        "extends": "EXTENDS: stable, within torque and away from 180° all the way",
        "over_torque": "OVER TORQUE: a motor torque exceeds the motor limit",
        "singular": "SINGULAR: a segment is driven to 180°",
        "no_equilibrium": "LOCKS: no stable equilibrium (the frame snaps through)",
    }
    typer.echo(f"{data['design']}: {words[data['verdict']]}")
    fp = data["failure_posture"]
    if fp:
        typer.echo(f"  first failure at q1 = {fp['q1_deg']:.2f}°, q2 = {fp['q2_deg']:.2f}°")
    if data["allowed_torque"] is not None:
        typer.echo(f"  allowed torque {data['allowed_torque']:.3f} N·m")
    typer.echo(f"  {_branch_summary(data)}")
    if data["peak_torque"] is not None and data["segments"]:
        typer.echo(table(
            [[s["k"], s["margin_contracted_deg"], s["min_margin_deg"]] for s in data["segments"]],
            ["segment", "margin contracted (deg)", "min margin along (deg)"],
        ))
    if data["critical"]:
        typer.echo(format_lock(data["critical"]))


def format_lock(critical: dict) -> str:
    """The critical values of a design that does not extend (:func:`mera.singularity.explain_lock`)."""
    def value(entry, fmt):
        return entry["reason"] if entry["critical"] is None else fmt(entry["critical"])

    lines = ["why, at the contracted posture (located by continuation, `mera critical`):"]
    lines.append("  critical clearance, self-weight only: "
                 + value(critical["clearance_self_weight"], lambda v: f"{v * 1e6:.3f} µm"))
    lines.append("  critical clearance under the load: "
                 + value(critical["clearance_under_load"], lambda v: f"{v * 1e6:.3f} µm"))
    if critical["payload"] is not None:
        lines.append("  limit payload at this clearance: " + value(
            critical["payload"], lambda v: f"{v:.4f} × the load"))
    ang = critical["angle"]
    lines.append("  largest contracted angle that extends: " + value(
        ang, lambda v: f"{v:.2f}° (limited by {ang['limited_by']})"))
    if critical["mode_segment"]:
        lines.append(f"  the snap is led by segment {critical['mode_segment']}")
    return "\n".join(lines)


# ---- analyze --------------------------------------------------------------------------------
@app.command()
def analyze(
    design: DesignOpt = "iros2019",
    out: Annotated[Optional[Path], typer.Option("--out", help="Directory for figures.")] = None,
    load: LoadOpt = (0.0, -9.8),
    json_out: JsonOpt = False,
) -> None:
    """The main job: a summary of a design at its contracted posture, figures to --out."""
    from .analysis import summarize

    d = resolve_design(design)
    w = _load(load)
    if out is not None:
        from .output import check_directory_target

        check_directory_target(out)
    summary = summarize(d, w)
    if out is not None:
        from .analysis import write_figures

        write_figures(d, w, out, summary)
    if json_out:
        typer.echo(dumps(summary))
        return
    from .analysis import format_summary

    typer.echo(format_summary(summary))


# ---- commands that live in their own modules (registered here, after the shared options) ---
from . import cli_design_tools  # noqa: E402,F401  (sweep, solutions, search, report)
from . import cli_app  # noqa: E402,F401
from . import cli_critical  # noqa: E402,F401  (critical)
from . import cli_dynamics  # noqa: E402,F401  (mera dynamics)
from . import cli_calibrate  # noqa: E402,F401  (calibrate)
from .cli_arm import arm_app  # noqa: E402
app.add_typer(arm_app, name="arm")


def _is_click_error(err: BaseException) -> bool:
    # Usage errors come from click, which newer typer releases vendor privately: recognise
    # them by their interface instead of importing a private module.
    return hasattr(err, "format_message") and hasattr(err, "exit_code")


def _on_signal(signum, frame) -> None:
    """SIGINT/SIGTERM: raise :class:`~mera.errors.Interrupted` where the program is, so that
    every ``finally`` (the atomic writers' scratch files) runs; a second signal during that
    cleanup is ignored."""
    import signal

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    from .errors import Interrupted

    raise Interrupted(signum)


def _signal_handlers():
    """Install :func:`_on_signal` for SIGINT and SIGTERM (main thread only); returns the
    previous handlers, to restore."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}
    return {sig: signal.signal(sig, _on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the app, turning user mistakes into one ``error:`` line, exit 2;
    SIGINT and SIGTERM into ``error: interrupted`` / ``error: terminated``, exit 130 / 143,
    after every scratch file is removed."""
    import signal

    from .errors import Interrupted

    previous = _signal_handlers()
    try:
        _main(argv)
    except Interrupted as err:
        name = "interrupted" if err.signum == signal.SIGINT else "terminated (SIGTERM)"
        typer.echo(f"error: {name}", err=True)
        sys.exit(128 + err.signum)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _print_design_warnings() -> None:
    """Inside ``catch_warnings``: a design that stretches a model prints ``warning: ...``."""
    import warnings

    from .limits import DesignWarning

    warnings.simplefilter("always", DesignWarning)
    warnings.showwarning = (lambda message, *args, **kwargs:
                            typer.echo(f"warning: {message}", err=True))


def _main(argv: list[str] | None) -> None:
    import warnings

    try:
        # Results say where a model has no answer (NaN, a verdict); numerical warnings from
        # such postures would only add lines to stderr.
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            _print_design_warnings()
            code = app(args=argv, standalone_mode=False, prog_name="mera")
    except MeraError as err:
        typer.echo(f"error: {err}", err=True)
        sys.exit(2)
    except OSError as err:  # an output path that cannot be written (--out FILE, --plot DIR/x)
        where = f"{err.filename}: " if err.filename else ""
        typer.echo(f"error: {where}{err.strerror or err}", err=True)
        sys.exit(2)
    except typer.Exit as err:
        sys.exit(err.exit_code)
    except MemoryError:
        typer.echo("error: not enough memory for this request: ask for fewer points, draws "
                   "or samples", err=True)
        sys.exit(2)
    except typer.Abort:
        typer.echo("error: interrupted", err=True)
        sys.exit(130)
    except Exception as err:
        if not _is_click_error(err):
            raise
        if type(err).__name__ == "NoArgsIsHelpError":  # bare ``mera``: show the help
            typer.echo(err.format_message())
            sys.exit(2)
        message = " ".join(err.format_message().split())
        typer.echo(f"error: {message}", err=True)
        sys.exit(2)
    sys.exit(code if isinstance(code, int) else 0)
