"""`mera arm ...`: the whole MERA arm on the command line (angles in degrees, else SI).

Joints (`--joints`) are given as `name=value` pairs separated by spaces or commas, or as a
JSON object; `mera arm ik` prints each solution's `joints` in both forms, so either can be
pasted back:

    yaw=30 l1q1=40 l1q2=100 l2q1=20 l2q2=120          (degrees)
    '{"yaw": 30, "l1q1": 40, "l1q2": 100, "l2q1": 20, "l2q2": 120}'

A layer may instead be given by its tilt (deg) and length (m): `l1tilt=70 l1length=1.5`.
`yaw` defaults to 0.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer

from ..errors import MeraError
from .dynamics import ExportOpt, RateOpt, export_rate, refuse_exceedance
from .options import Commands, JsonOpt, QuietOpt
from .paths import write_outputs
from ..present.trajectory_file import trajectory_text
from ..present.output import dumps, table, vector_text

HELP = (
    "The whole MERA arm: two scissor layers on a rotation table and a vehicle (FK, statics, "
    "IK, planning, URDF)."
)
commands = Commands()

ArmOpt = Annotated[
    Optional[str],
    typer.Option(
        "--arm", "-a", help="Arm preset or TOML file (default: the scene's arm, else 'mera')."
    ),
]
#: The arm of the commands without a scene (statics, modes, urdf, mjcf): no scene to take it
#: from (issue 23: `arm urdf --help` named a scene default it has no option for).
ArmOnlyOpt = Annotated[
    Optional[str], typer.Option("--arm", "-a", help="Arm preset or TOML file (default: 'mera').")
]
SceneOpt = Annotated[Optional[Path], typer.Option("--scene", help="Scene TOML file.")]
JointsOpt = Annotated[
    str,
    typer.Option(
        "--joints",
        help="Joints, e.g. 'yaw=30 l1q1=40 l1q2=100 l2q1=20 l2q2=120' (deg) or a JSON object.",
    ),
]
VehicleOpt = Annotated[
    Optional[tuple[float, float, float]],
    typer.Option(
        "--vehicle", help="Vehicle pose X Y (m) HEADING (deg); default the scene's, else 0 0 0."
    ),
]


def _context(arm: str | None, scene_path: Path | None, vehicle=None):
    from ..arm.design import resolve_arm
    from ..arm.scene import EMPTY_SCENE, check_scene, load_scene

    if scene_path is not None:
        scene, scene_arm = load_scene(scene_path)
        a = resolve_arm(arm) if arm is not None else scene_arm
    else:
        scene, a = EMPTY_SCENE, resolve_arm(arm or "mera")
    if vehicle is not None:
        from pydantic import ValidationError

        from ..arm.scene import SCENE_EXTENT, VehiclePose

        try:  # validated as a scene file's [vehicle] (model_copy would not check it)
            pose = VehiclePose(x=vehicle[0], y=vehicle[1], heading_deg=vehicle[2])
        except ValidationError:
            raise MeraError(
                f"--vehicle: X and Y finite within {SCENE_EXTENT:g} m, HEADING within 360 deg"
            ) from None
        scene = scene.model_copy(update={"vehicle": pose})
    check_scene(a, scene)
    return a, scene


def parse_joints(text: str, arm) -> np.ndarray:
    """`--joints` text -> joints (5,), rad (module notes)."""
    from ..kinematics import angles_from_tilt_length, check_postures

    text = text.strip()
    if text.startswith("{"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise MeraError(f"--joints: not valid JSON: {err.msg}") from None
        if isinstance(data, dict) and isinstance(data.get("joints"), dict):
            data = data["joints"]
        if not isinstance(data, dict):
            raise MeraError("--joints: a JSON object of joint names is needed")
    else:
        data = {}
        for token in text.replace(",", " ").split():
            name, sep, value = token.partition("=")
            if not sep:
                raise MeraError(f"--joints: {token!r} is not name=value")
            if name.strip() in data:
                raise MeraError(f"--joints: {name.strip()} is given twice")
            data[name.strip()] = value
    values = {}
    for name, value in data.items():
        is_json = text.startswith("{")
        if isinstance(value, bool) or (is_json and not isinstance(value, (int, float))):
            # JSON true is not 1 degree, nor "30" a number: only JSON numbers
            raise MeraError(f"--joints: {name}: {json.dumps(value)} is not a number")
        try:
            values[name.strip().lower()] = float(value)
        except (TypeError, ValueError):
            raise MeraError(f"--joints: {name}: {value!r} is not a number") from None
        if not math.isfinite(values[name.strip().lower()]):
            raise MeraError(f"--joints: {name} must be finite")
        if not name.strip().lower().endswith("length") and abs(values[name.strip().lower()]) > 360:
            # an angle of 1e300 deg is a finite float but no joint angle (issue 25)
            raise MeraError(
                f"--joints: {name}: {values[name.strip().lower()]:g} deg is not within one "
                "turn (±360 deg)"
            )
    known = {"yaw", "l1q1", "l1q2", "l2q1", "l2q2", "l1tilt", "l1length", "l2tilt", "l2length"}
    unknown = sorted(set(values) - known)
    if unknown:
        raise MeraError(
            f"--joints: unknown joint {unknown[0]!r} (use yaw, l1q1, l1q2, l2q1, l2q2, "
            "or l1tilt/l1length, l2tilt/l2length)"
        )
    q = [math.radians(values.get("yaw", 0.0))]
    for k, layer in enumerate(arm.layers, start=1):
        angles = f"l{k}q1" in values or f"l{k}q2" in values
        tl = f"l{k}tilt" in values or f"l{k}length" in values
        if angles and tl:
            raise MeraError(
                f"--joints: give layer {k} as l{k}q1/l{k}q2 or as l{k}tilt/l{k}length, not both"
            )
        if angles:
            if f"l{k}q1" not in values or f"l{k}q2" not in values:
                raise MeraError(f"--joints: layer {k} needs both l{k}q1 and l{k}q2")
            if not values[f"l{k}q1"] < values[f"l{k}q2"]:
                raise MeraError(f"--joints: l{k}q1 must be smaller than l{k}q2")
            q += [math.radians(values[f"l{k}q1"]), math.radians(values[f"l{k}q2"])]
        elif tl:
            if f"l{k}tilt" not in values or f"l{k}length" not in values:
                raise MeraError(f"--joints: layer {k} needs both l{k}tilt and l{k}length")
            L = layer.scissor.total_length
            length = values[f"l{k}length"]
            if not 0 < length < L:
                raise MeraError(f"--joints: l{k}length must be in (0, {L:g}) m")
            a, b = angles_from_tilt_length(L, math.radians(values[f"l{k}tilt"]), length)
            q += [float(a), float(b)]
        else:
            raise MeraError(f"--joints: layer {k} is missing (l{k}q1 and l{k}q2)")
        try:  # what no model evaluates is refused, as by `mera kinematics`
            check_postures(q[-2], q[-1])
        except MeraError as err:
            raise MeraError(f"--joints: layer {k}: {err} (in the layer's own frame)") from None
    return np.array(q)


def joints_dict(q) -> dict[str, float]:
    from ..arm.kinematics import JOINT_NAMES

    return {n: float(math.degrees(v)) for n, v in zip(JOINT_NAMES, q, strict=True)}


def joints_text(q) -> str:
    return " ".join(f"{k}={v:.9g}" for k, v in joints_dict(q).items())


def _v(p) -> list[float]:
    return [float(x) for x in np.asarray(p).ravel()]


def fk_data(arm, scene, q) -> dict:
    from ..arm.kinematics import arm_fk, describe_violations, table_axis
    from ..arm.scene import vehicle_body
    from ..arm.urdf import URDF_JOINTS, urdf_joint_values
    from ..kinematics import named_joints

    st = arm_fk(arm, q, scene.pose)
    pl = st.planar
    viol = describe_violations(arm, q)
    layers = {}
    for k, layer in enumerate(arm.layers, start=1):
        a, b = q[2 * k - 1], q[2 * k]
        jp = st.world(k)
        entry = {
            "design": layer.scissor.name,
            "q1_deg": math.degrees(a),
            "q2_deg": math.degrees(b),
            "tilt_deg": math.degrees(0.5 * (a + b)),
            "length": float(layer.scissor.total_length * math.cos(0.5 * (b - a))),
            "base_angle_deg": math.degrees(b - a),
            "joints": {n: _v(p) for n, p in named_joints(jp.D, jp.E, jp.C).items()},
        }
        if k == 2:
            entry["axis_deg"] = math.degrees(float(pl.phi2))
            entry["frame_deg"] = math.degrees(float(pl.frame2))
        layers[f"layer{k}"] = entry
    axis = table_axis(arm, scene.pose)
    pose = scene.pose
    return {
        "arm": arm.name,
        "joints": joints_dict(q),
        "tip": _v(st.tool),
        "approach": _v(st.approach),
        "within_limits": not viol,
        "limit_violations": viol,
        "vehicle": {
            "pose": [float(pose[0]), float(pose[1]), math.degrees(pose[2])],
            "corners": vehicle_body(arm, pose).vertices.tolist(),
        },
        "table": {
            "axis": [float(axis[0]), float(axis[1])],
            "shaft": _v(st.frame.origin),
            "yaw_deg": math.degrees(q[0]),
            "azimuth_deg": math.degrees(pose[2] + q[0]),
        },
        **layers,
        "bracket": {
            "layer1_tip": _v(st.frame.to_world(pl.tip1)),
            "layer2_base": _v(st.frame.to_world(pl.O2)),
        },
        "urdf_joints": dict(zip(URDF_JOINTS, _v(urdf_joint_values(arm, q)), strict=True)),
    }


@commands.command("fk")
def fk_cmd(
    joints: JointsOpt,
    arm: ArmOpt = None,
    scene: SceneOpt = None,
    vehicle: VehicleOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Forward kinematics: every joint of both layers, the table and the vehicle, in 3D."""
    a, sc = _context(arm, scene, vehicle)
    q = parse_joints(joints, a)
    data = fk_data(a, sc, q)
    if data["limit_violations"]:
        typer.echo("note: outside the limits: " + "; ".join(data["limit_violations"]), err=True)
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(f"{a.name}: {joints_text(q)}")
    typer.echo(f"tool = {vector_text(data['tip'])} m, approach = {vector_text(data['approach'])}")
    rows = [
        [
            f"layer {k}",
            data[f"layer{k}"]["tilt_deg"],
            data[f"layer{k}"]["length"],
            data[f"layer{k}"]["base_angle_deg"],
        ]
        for k in (1, 2)
    ]
    typer.echo(table(rows, ["", "tilt (deg)", "length (m)", "base angle (deg)"]))


@commands.command("statics")
def statics_cmd(
    joints: JointsOpt,
    arm: ArmOnlyOpt = None,
    payload: Annotated[
        Optional[float], typer.Option(help="Payload at the tool, kg (default: the arm's).")
    ] = None,
    deformation: Annotated[
        str, typer.Option(help="Singularity margins: rigid, paper or nonlinear.")
    ] = "rigid",
    json_out: JsonOpt = False,
) -> None:
    """Holding torques of the five motors, their margins, each layer's singularity margin."""
    from ..arm.design import resolve_arm
    from ..arm.statics import MOTOR_NAMES, arm_statics

    a = resolve_arm(arm or "mera")
    q = parse_joints(joints, a)
    if deformation not in ("rigid", "paper", "nonlinear"):
        raise MeraError("--deformation: use rigid, paper or nonlinear")
    from ..arm.design import ARM_VALUE_MAX

    if payload is not None and not (math.isfinite(payload) and 0 <= payload <= ARM_VALUE_MAX):
        # the bound of an arm file's payload mass (docs/limits.md): 1e300 kg is no payload
        raise MeraError(f"--payload: must be a mass from 0 to {ARM_VALUE_MAX:g} kg")
    st = arm_statics(a, q, deformation, payload)
    data = {
        "arm": a.name,
        "joints": joints_dict(q),
        "deformation": deformation,
        "payload_kg": a.payload.mass if payload is None else payload,
        "motors": {
            n: {"torque": float(t), "limit": float(lim), "margin": float(m)}
            for n, t, lim, m in zip(
                MOTOR_NAMES, st.motor_torque, st.torque_limit, st.torque_margin, strict=True
            )
        },
        "mount_force": _v(st.mount_force),
        "mount_moment": float(st.mount_moment),
        "tool_force": _v(st.tool_force),
        "tool_moment": float(st.tool_moment),
        "singularity_margin_deg": _v(np.degrees(st.singularity_margin)),
        "within_torque": bool(st.within_torque),
    }
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(f"{a.name}: {joints_text(q)}, payload {data['payload_kg']:g} kg")
    typer.echo(
        table(
            [[n, m["torque"], m["limit"], 100 * m["margin"]] for n, m in data["motors"].items()],
            ["motor", "torque (N·m)", "limit (N·m)", "margin (%)"],
        )
    )
    typer.echo(
        f"mount on layer 1: force ({data['mount_force'][0]:.4g}, {data['mount_force'][1]:.4g}) N, "
        f"moment {data['mount_moment']:.4g} N·m"
    )
    typer.echo(
        f"singularity margin ({deformation}): layer 1 {data['singularity_margin_deg'][0]:.3g}°, "
        f"layer 2 {data['singularity_margin_deg'][1]:.3g}°"
    )


def _solution_dict(sol, i: int) -> dict:
    return {
        "joints": joints_dict(sol.joints[i]),
        "joints_text": joints_text(sol.joints[i]),
        "tip": _v(sol.tool[i]),
        "approach": _v(sol.approach[i]),
        "collision_free": bool(sol.collision_free[i]),
        "clearance_m": float(sol.clearance[i]),
        "torque_margin": float(sol.torque_margin[i]),
        "motor_torque": _v(sol.motor_torque[i]),
        "singularity_margin_deg": _v(np.degrees(sol.singularity_margin[i])),
        "joint_travel_deg": float(np.degrees(sol.travel[i])),
        "score": float(sol.score[i]),
    }


def _compensated_solutions(a, sol, solutions: list[dict]):
    """The IK solutions with compensated joints (mera.arm.compensation): those whose
    compensation succeeds (their dicts and joint arrays, rad), and the reasons for the
    others; all failing is an error."""
    from ..arm.compensation import compensate_joints
    from ..errors import ReachError

    comp = compensate_joints(a, sol.joints)
    kept, dropped, joints = [], [], []
    for i, s in enumerate(solutions):
        if comp.status[i] != "ok":
            dropped.append(
                {"rank": i + 1, "status": str(comp.status[i]), "reason": comp.explain(i)}
            )
            continue
        kept.append(
            s
            | {
                "rigid_joints": s["joints"],
                "rigid_joints_text": s["joints_text"],
                "joints": joints_dict(comp.joints[i]),
                "joints_text": joints_text(comp.joints[i]),
                "rigid_tool_error_m": float(comp.tool_error[i]),
                "residual_m": float(comp.residual[i]),
                "approach_error_deg": float(np.degrees(comp.approach_error[i])),
            }
        )
        joints.append(comp.joints[i])
    if not kept:
        raise ReachError(f"no compensated IK solution: {dropped[0]['reason']}")
    return kept, dropped, joints


def _target(target, scene, approach):
    if target is None:
        if scene.target is None:
            raise MeraError("give --target X Y Z (or a --scene that has a [target])")
        target = scene.target.point
        if approach is None:
            approach = scene.target.approach
    if approach is None:
        approach = "any"
    from ..arm.scene import SCENE_EXTENT

    t = np.asarray(target, dtype=float)
    if not np.all(np.isfinite(t)):
        raise MeraError("--target: values must be finite")
    if np.abs(t).max() > SCENE_EXTENT:  # as a scene file's points (docs/limits.md)
        raise MeraError(f"--target: coordinates must be within ±{SCENE_EXTENT:g} m")
    return t, approach


TargetOpt = Annotated[
    Optional[tuple[float, float, float]], typer.Option("--target", help="Target X Y Z, m (world).")
]
ApproachOpt = Annotated[
    Optional[str], typer.Option("--approach", help="down, up, horizontal, any, or a vector x,y,z.")
]


@commands.command("ik")
def ik_cmd(
    target: TargetOpt = None,
    approach: ApproachOpt = None,
    arm: ArmOpt = None,
    scene: SceneOpt = None,
    vehicle: VehicleOpt = None,
    count: Annotated[int, typer.Option(min=1, help="Solutions to print.")] = 5,
    samples: Annotated[
        int,
        typer.Option(
            min=4, max=20_000, help="Samples of layer 2's length (at most 20000, docs/limits.md)."
        ),
    ] = 200,
    deformation: Annotated[
        str, typer.Option(help="Singularity margins: rigid, paper or nonlinear.")
    ] = "rigid",
    compensate: Annotated[
        bool,
        typer.Option(
            "--compensate",
            help="Correct each solution so that the deformed arm's tool "
            "(nonlinear layers under the loads of the arm statics) lands on the target.",
        ),
    ] = False,
    json_out: JsonOpt = False,
) -> None:
    """Redundant IK: solutions over the two redundant DOF, ranked."""
    from ..arm.ik import solve_arm_ik

    a, sc = _context(arm, scene, vehicle)
    t, app = _target(target, sc, approach)
    if deformation not in ("rigid", "paper", "nonlinear"):
        raise MeraError("--deformation: use rigid, paper or nonlinear")
    sol = solve_arm_ik(a, t, app, sc, samples=samples, count=count, deformation=deformation)
    solutions = [_solution_dict(sol, i) for i in range(len(sol.joints))]
    dropped = []
    if compensate:
        solutions, dropped, _ = _compensated_solutions(a, sol, solutions)
    data = {
        "arm": a.name,
        "scene": sc.name,
        "target": _v(t),
        "approach_spec": app if isinstance(app, str) else _v(app),
        "candidates": sol.candidates,
        "stages": sol.stages,
        "compensated": compensate,
        "solutions": solutions,
    }
    if compensate:
        data["not_compensated"] = dropped
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(
        f"{a.name}: {len(solutions)} solutions for target ({', '.join(f'{v:.4g}' for v in t)}) m, "
        f"approach {data['approach_spec']} ({sol.candidates} sampled)"
        + (", compensated for the layers' deformation" if compensate else "")
    )
    for d in dropped:
        typer.echo(f"note: rigid solution {d['rank']} dropped: {d['reason']}")
    for i, s in enumerate(data["solutions"], start=1):
        typer.echo(f"{i}. {s['joints_text']}")
        if compensate:
            typer.echo(
                f"   rigid {s['rigid_joints_text']}: its deformed tool misses by "
                f"{s['rigid_tool_error_m'] * 1e3:.3g} mm; compensated residual "
                f"{s['residual_m'] * 1e3:.2g} mm"
            )
        typer.echo(
            f"   clearance {s['clearance_m']:.3g} m, "
            f"torque margin {100 * s['torque_margin']:.1f} %, "
            f"singularity margin {min(s['singularity_margin_deg']):.3g}°, travel "
            f"{s['joint_travel_deg']:.1f}°, approach {vector_text(s['approach'])}"
        )


@commands.command("plan")
def plan_cmd(
    scene: Annotated[Path, typer.Option("--scene", help="Scene TOML file.")],
    target: TargetOpt = None,
    approach: ApproachOpt = None,
    arm: ArmOpt = None,
    vehicle: VehicleOpt = None,
    animate: Annotated[
        Optional[Path], typer.Option("--animate", help="Write a GIF of the motion.")
    ] = None,
    time_limit: Annotated[
        float, typer.Option("--time-limit", help="Planner time per attempt, s.")
    ] = 10.0,
    seed: Annotated[int, typer.Option(min=0, help="Random seed of the planner.")] = 1,
    lock_check: Annotated[
        str,
        typer.Option(
            "--lock-check",
            help="Reject postures where a layer's deformed frame locks: "
            "nonlinear (default), paper or none.",
        ),
    ] = "nonlinear",
    dynamics: Annotated[
        bool,
        typer.Option(
            "--dynamics",
            help="Check the motors along the motion with the arm's "
            "dynamics: torque, speed, current, RMS (docs/dynamics.md).",
        ),
    ] = False,
    timing: Annotated[
        str,
        typer.Option(
            "--timing",
            help="trapezoid (default), optimal: the fastest timing within "
            "the torque, current, speed and acceleration limits (needs toppra), or jerk: "
            "jerk-limited by the motors' max_jerk (needs ruckig), each segment slowed until "
            "the torque and current limits hold.",
        ),
    ] = "trapezoid",
    compensate: Annotated[
        bool,
        typer.Option(
            "--compensate",
            help="Plan to compensated goals: IK solutions corrected so "
            "that the deformed arm's tool lands on the target.",
        ),
    ] = False,
    export: ExportOpt = None,
    rate: RateOpt = None,
    settle_within: SettleOpt = None,
    quiet: QuietOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """Plan a collision-free motion from the stowed posture to the best reachable IK solution
    that no layer locks on (the deformed frame with clearance, under the load it carries)."""
    from ..compute.progress import Progress

    from ..arm.ik import solve_arm_ik
    from ..arm.kinematics import JOINT_NAMES
    from ..arm.planning import LOCK_MODELS, check_endpoint, plan_motion
    from ..arm.statics import arm_statics
    from ..arm.trajectory import layer_rates, time_parametrize
    from ..extras import require

    require("ompl", "plan", "mera arm plan")
    if animate is not None and animate.suffix.lower() != ".gif":
        raise MeraError(f"--animate: {animate} must end in .gif")
    if animate is not None:
        from ..present.output import check_file_target

        check_file_target(animate)
    if not (math.isfinite(time_limit) and time_limit > 0):
        raise MeraError("--time-limit must be positive")
    if lock_check not in LOCK_MODELS:
        raise MeraError(f"--lock-check: use {', '.join(LOCK_MODELS)}")
    if timing not in ("trapezoid", "optimal", "jerk"):
        raise MeraError("--timing: use trapezoid, optimal or jerk")
    hz = export_rate(export, rate)
    within = parse_settle(settle_within)
    a, sc = _context(arm, scene, vehicle)
    t, app = _target(target, sc, approach)
    start = np.array([a.stowed_joints[k] for k in JOINT_NAMES])
    work = Progress("arm plan", not quiet, stages=3)
    with work.stage("the goal", detail="IK solutions of the target"):
        check_endpoint(a, sc, start, "start", lock_check)  # no goal helps a start that fails
        sol = solve_arm_ik(a, t, app, sc, count=5, start=start)
    goals = [_solution_dict(sol, i) for i in range(len(sol.joints))]
    goal_joints = list(sol.joints)
    if compensate:
        goals, _, goal_joints = _compensated_solutions(a, sol, goals)
    plan, goal, errors = None, None, []
    with work.stage("the motion", detail=f"straight if free, else RRT-Connect (seed {seed})"):
        for i, q_goal in enumerate(goal_joints):  # the best-ranked one the planner can reach
            try:
                plan = plan_motion(
                    a, sc, start, q_goal, time_limit=time_limit, seed=seed, lock_model=lock_check
                )
                goal = goals[i]
                break
            except MeraError as err:
                errors.append(str(err))
    if plan is None:
        raise MeraError(f"no motion to any of the {len(goals)} IK solutions: {errors[-1]}")
    if timing == "optimal":
        from ..arm.motors import optimal_trajectory

        traj = optimal_trajectory(a, plan.waypoints)
    elif timing == "jerk":
        from ..arm.motors import jerk_trajectory

        traj = jerk_trajectory(a, plan.waypoints, rates=() if hz is None else (hz,))
    else:
        traj = time_parametrize(a, plan.waypoints)
    st = arm_statics(a, plan.checked)
    rates = layer_rates(a, traj)
    accel = np.abs(np.diff(traj.rates, axis=0) / np.diff(traj.time)[:, None]).max(axis=0)
    data = {
        "arm": a.name,
        "scene": sc.name,
        "target": _v(t),
        "approach_spec": app if isinstance(app, str) else _v(app),
        "goal": goal,
        "compensated": compensate,
        "collision_free": plan.collision_free,
        "duration_s": traj.duration,
        "waypoints": [
            {"joints": joints_dict(w), "time_s": float(tw)}
            for w, tw in zip(plan.waypoints, traj.waypoint_times, strict=True)
        ],
        "planner": plan.planner,
        "checked_postures": int(len(plan.checked)),
        "check_resolution_m": plan.check_resolution,
        "peak_motor_speed": _v(traj.peak_rates),
        "motor_speed_limit": _v(traj.speed_limit),
        "peak_motor_accel": _v(accel),
        "motor_accel_limit": _v(traj.accel_limit),
        "peak_holding_torque": _v(np.abs(st.motor_torque).max(axis=0)),
        "motor_torque_limit": _v(st.torque_limit),
        "peak_extension_rate": [
            float(np.abs(rates[f"layer{k}_extension_rate"]).max()) for k in (1, 2)
        ],
        "lock_check": plan.lock_model,
        "min_deformed_margin_deg": None
        if plan.lock_margin is None
        else [float(np.degrees(v)) for v in plan.lock_margin],
        "timing": timing,
    }
    with work.stage("the wait before a picture", detail="the arm's first frequency at the goal"):
        data["settle"] = settle_data(a, traj, within)
    if dynamics:
        from ..arm.motors import arm_lock_along, arm_motor_runs, describe_arm_lock, dynamics_summary

        data["dynamics"] = dynamics_summary(arm_motor_runs(a, traj))
        # the lock along the motion, with its inertia (the rigid check above is at rest)
        lock = arm_lock_along(a, traj)
        data["dynamics"].update(lock)
        if lock["lock"] is not None:
            data["dynamics"]["verdict"] = describe_arm_lock(lock)
    if export is not None and hz is not None:
        samples = arm_samples(a, traj, hz)
        write_outputs([(export, trajectory_text(samples, export.suffix))])
        data["export"] = {"path": str(export), "rate_hz": hz, "samples": len(samples.time)}
    if animate is not None:
        from ..arm.plotting import save_animation

        save_animation(a, sc, traj.time, traj.joints, animate, target=t)
        data["animation"] = str(animate)
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(
        f"{a.name} in {sc.name}: collision-free motion, motion duration {traj.duration:.2f} s, "
        f"{len(plan.waypoints)} waypoints, {len(plan.checked)} postures checked every "
        f"{1e3 * plan.check_resolution:.0f} mm"
    )
    typer.echo(f"goal: {data['goal']['joints_text']}")
    if plan.lock_margin is not None:
        m1, m2 = data["min_deformed_margin_deg"]
        typer.echo(
            f"no layer locks ({plan.lock_model} model with the designs' clearance): "
            f"smallest deformed margin {m1:.1f}° on layer 1, {m2:.1f}° on layer 2"
        )
    for w in data["waypoints"]:
        typer.echo(
            f"  t = {w['time_s']:7.3f} s  "
            + " ".join(f"{k}={v:.3f}" for k, v in w["joints"].items())
        )
    if dynamics:
        for name, g in data["dynamics"]["groups"].items():
            current = (
                ""
                if g["peak_current"] is None
                else f", peak current {max(g['peak_current']):.3g} A"
            )
            typer.echo(
                f"{name}: peak torque {max(g['peak_torque']):.4g} N·m, RMS "
                f"{max(g['rms_torque']):.4g} N·m, peak speed {max(g['peak_speed']):.3g} "
                f"rad/s{current}"
            )
        if data["dynamics"]["lock"] is None:
            typer.echo(describe_arm_lock(data["dynamics"]))
        typer.echo(f"dynamics verdict: {data['dynamics']['verdict']}")
    settle = data["settle"]
    if settle["wait_s"] is None:
        typer.echo(f"note: no wait before a picture: {settle['why']}")
    else:
        typer.echo(
            f"wait before a picture: {settle['wait_s']:.3g} s for the tool to settle within "
            f"{settle['within_m'] * 1e3:g} mm (first frequency {settle['first_hz']:.4g} Hz at "
            f"the goal, damping ratio {settle['damping_ratio']:g} assumed, stop at "
            f"{settle['stop_acceleration']:.3g} m/s²)"
        )
    if "export" in data:
        e = data["export"]
        typer.echo(
            f"exported {e['samples']} samples at {e['rate_hz']:g} Hz to {e['path']}: every "
            "sample within the joint, acceleration, torque, speed and current limits"
        )


def settle_data(a, traj, within: float) -> dict:
    """The wait before a picture at the goal (mera.arm.modes): the arm's first frequency there,
    the stop's largest tool acceleration, the damping ratio, and the settle time."""
    from ..arm.modes import arm_modes, damping_ratio, settle_after_stop, stop_acceleration

    goal = traj.joints[-1]
    first = float(arm_modes(a, goal, count=1).first_hz[0])
    zeta = damping_ratio(a)
    stop = stop_acceleration(a, traj)
    wait = settle_after_stop(first, zeta, stop, within)
    why = None
    if zeta is None:
        why = "neither layer's design gives [joints] damping_ratio"
    elif not np.isfinite(first):
        why = "the deformed arm has no equilibrium at the goal"
    return {
        "wait_s": wait,
        "within_m": within,
        "first_hz": first,
        "damping_ratio": zeta,
        "stop_acceleration": stop,
        "initial_amplitude_m": 2 * stop / (2 * math.pi * first) ** 2
        if np.isfinite(first)
        else None,
        "why": why,
    }


def arm_samples(a, traj, rate: float):
    """The planned motion sampled at ``rate`` for a controller, every sample checked against
    the joint limits, the motors' accelerations and each motor group's torque, speed and
    current (a breach is an error: nothing is written)."""
    from ..analysis.sampling import sample_times
    from ..arm.dynamics import ArmDynamics
    from ..arm.kinematics import JOINT_NAMES
    from ..arm.motors import arm_instant_exceedances
    from ..arm.trajectory import Trajectory
    from ..present.trajectory_file import JointSamples

    t = sample_times(traj.duration, rate)
    q, qd, qdd = traj.continuous.at(t)
    sampled = Trajectory(
        time=t,
        joints=q,
        rates=qd,
        segment_times=traj.segment_times,
        waypoint_times=traj.waypoint_times,
        speed_limit=traj.speed_limit,
        accel_limit=traj.accel_limit,
        accelerations=qdd,
    )
    breach = arm_instant_exceedances(a, sampled)
    if breach is not None:
        group, what = breach
        refuse_exceedance(
            f"the {traj.method} motion breaks a limit ({group}: {what})",
            rate,
            "try --timing optimal or --timing jerk",
        )
    torque = ArmDynamics.of(a).inverse_dynamics(q, qd, qdd)
    return JointSamples(JOINT_NAMES, t, q, qd, qdd, torque)


@commands.command("urdf")
def urdf_cmd(
    out: Annotated[Path, typer.Option("--out", help="URDF file to write ('-': standard output).")],
    arm: ArmOnlyOpt = None,
) -> None:
    """Export the arm as URDF: every scissor link its own link (box of the tube, inertial),
    placed by mimic joints of each layer's q1 and delta = q2 - q1."""
    from ..arm.design import resolve_arm
    from ..arm.urdf import write_urdf
    from ..present.output import STDOUT

    a = resolve_arm(arm or "mera")
    write_urdf(a, out)
    if str(out) != STDOUT:
        typer.echo(f"wrote {out}")


SettleOpt = Annotated[
    Optional[str],
    typer.Option(
        "--settle-within",
        help="The tool's vibration amplitude a picture waits for (m, or e.g. 0.1mm; default "
        "0.1 mm).",
    ),
]


def parse_settle(text: str | None) -> float:
    from ..arm.modes import SETTLE_WITHIN
    from ..design.units import parse_quantity

    if text is None:
        return SETTLE_WITHIN
    value = parse_quantity(text, "length", "--settle-within")
    if not (math.isfinite(value) and 1e-9 <= value <= 1.0):
        raise MeraError("--settle-within: an amplitude from 1 nm to 1 m")
    return value


@commands.command("modes")
def modes_cmd(
    joints: JointsOpt,
    arm: ArmOnlyOpt = None,
    payload: Annotated[
        Optional[float], typer.Option(help="Payload at the tool, kg (default: the arm's).")
    ] = None,
    count: Annotated[int, typer.Option("--count", help="Frequencies per layer (1 to 20).")] = 3,
    json_out: JsonOpt = False,
) -> None:
    """Natural frequencies of the arm about its deformed equilibrium (the whole arm as one
    structure, motors held): each layer's carrying the rest as a rigid body, and the arm's
    first frequency (Dunkerley's estimate, docs/dynamics.md)."""
    from ..arm.design import resolve_arm
    from ..arm.modes import arm_modes, damping_ratio
    from ..deformation.modes import settle_time

    a = resolve_arm(arm or "mera")
    q = parse_joints(joints, a)
    if payload is not None and not (math.isfinite(payload) and 0 <= payload <= 1e4):
        raise MeraError("--payload: must be a mass from 0 to 10000 kg")
    if not 1 <= count <= 20:
        raise MeraError("--count: 1 to 20 frequencies")
    m = arm_modes(a, q, payload, count)
    if not m.closed[0]:
        raise MeraError(
            "no equilibrium: a layer of the deformed arm has no stable equilibrium at these "
            "joints (it locks), so the arm has no modes"
        )
    zeta = damping_ratio(a)
    first = float(m.first_hz[0])
    data = {
        "arm": a.name,
        "joints": joints_dict(q),
        "payload_kg": a.payload.mass if payload is None else payload,
        "frequencies_hz": {
            "arm_first": first,
            "layer1": m.layer1_hz[0],
            "layer2": m.layer2_hz[0],
        },
        "damping_ratio": zeta,
        "decade_time_s": None if zeta is None else float(settle_time(first, zeta, 10.0, 1.0)),
    }
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(f"{a.name}: {joints_text(q)}, payload {data['payload_kg']:g} kg")
    rows = [[k + 1, float(m.layer1_hz[0, k]), float(m.layer2_hz[0, k])] for k in range(count)]
    typer.echo(table(rows, ["mode", "layer 1 (Hz)", "layer 2 (Hz)"]))
    typer.echo(f"the arm's first frequency (Dunkerley's estimate, a lower bound): {first:.4g} Hz")
    if zeta is not None:
        typer.echo(
            f"damping ratio {zeta:g} (the layers' [joints] damping_ratio, an assumption): a "
            f"vibration falls tenfold in {data['decade_time_s']:.4g} s"
        )


@commands.command("mjcf")
def mjcf_cmd(
    out: Annotated[Path, typer.Option("--out", help="MJCF file to write (.xml).")],
    arm: ArmOnlyOpt = None,
    payload: Annotated[
        Optional[float], typer.Option(help="Payload at the tool, kg (default: the arm's).")
    ] = None,
) -> None:
    """Export the whole arm as a MuJoCo MJCF model: both layers' closed chains with an
    equality constraint at every crossing pin, the two tip differentials as joint equalities,
    every mass and inertia of the arm's dynamics, the five motors (docs/dynamics.md)."""
    from ..arm.design import resolve_arm
    from ..arm.mjcf import arm_mjcf_text
    from .paths import check_output_path

    check_output_path(out, "--out", (".xml",))
    if payload is not None and not (math.isfinite(payload) and 0 <= payload <= 1e4):
        raise MeraError("--payload: must be a mass from 0 to 10000 kg")
    a = resolve_arm(arm or "mera")
    write_outputs([(out, arm_mjcf_text(a, payload))])
    typer.echo(f"wrote {out}")


@commands.command("show")
def show_cmd(
    out: Annotated[
        Optional[Path],
        typer.Option("--out", help="Figure file (.png, .svg, .pdf; .html with --3d)."),
    ] = None,
    joints: Annotated[
        Optional[str], typer.Option("--joints", help="Joints (default: stowed).")
    ] = None,
    arm: ArmOpt = None,
    scene: SceneOpt = None,
    vehicle: VehicleOpt = None,
    three_d: Annotated[
        bool,
        typer.Option(
            "--3d", help="The 3D view alone: an interactive page (.html, plotly) or a figure."
        ),
    ] = False,
    toml: Annotated[
        bool,
        typer.Option(
            "--toml",
            help="Print the arm (the preset, the file or the scene's) as a complete TOML file, "
            "which --arm FILE reads back, instead of a figure.",
        ),
    ] = False,
) -> None:
    """Figure of the arm in a posture: side view in the arm plane and 3D view (--3d: the 3D
    view of the scene and every scissor link, interactive as .html); --toml: the arm as TOML."""
    if toml:
        if out is not None or joints is not None or three_d:
            raise MeraError("--toml prints the arm's design: give no --out, --joints or --3d")
        a, _ = _context(arm, scene, vehicle)
        typer.echo(a.to_toml(), nl=False)
        return
    if out is None:
        raise MeraError("--out: give the figure file to write (or --toml for the arm's design)")
    # the options first: a bad suffix is refused before any import or work (issue 23: after
    # 9.7 s)
    kinds = (".png", ".svg", ".pdf") + ((".html",) if three_d else ())
    if out.suffix.lower() not in kinds:
        raise MeraError(
            f"--out: {out} must end in {', '.join(kinds)}"
            + ("" if three_d else " (.html needs --3d)")
        )
    from ..arm.kinematics import JOINT_NAMES
    from ..arm.plotting import arm_figure, arm_figure_3d
    from ..present.plotting import save_figure

    a, sc = _context(arm, scene, vehicle)
    q = parse_joints(joints, a) if joints else np.array([a.stowed_joints[k] for k in JOINT_NAMES])
    from ..present.output import check_file_target

    check_file_target(out)  # before the figure is drawn
    target = None if sc.target is None else sc.target.point
    if out.suffix.lower() == ".html":
        from ..arm.view3d import arm_view3d, write_view3d_html

        write_view3d_html(arm_view3d(a, q, sc, target), out)
    elif three_d:
        save_figure(arm_figure_3d(a, q, sc, target), out)
    else:
        save_figure(arm_figure(a, q, sc, target), out)
    typer.echo(f"wrote {out}")


def _plan_to_best(a, sc, t, app, start, time_limit, seed, lock_check):
    """(IK solutions, index, plan): a motion to the best-ranked IK solution that the planner
    reaches."""
    from ..arm.ik import solve_arm_ik
    from ..arm.planning import plan_motion

    sol = solve_arm_ik(a, t, app, sc, count=5, start=start)
    errors = []
    for i in range(len(sol.joints)):
        try:
            return (
                sol,
                i,
                plan_motion(
                    a,
                    sc,
                    start,
                    sol.joints[i],
                    time_limit=time_limit,
                    seed=seed,
                    lock_model=lock_check,
                ),
            )
        except MeraError as err:
            errors.append(str(err))
    raise MeraError(f"no motion to any of the {len(sol.joints)} IK solutions: {errors[-1]}")


@commands.command("park")
def park_cmd(
    scene: Annotated[Path, typer.Option("--scene", help="Scene TOML file.")],
    target: TargetOpt = None,
    approach: ApproachOpt = None,
    arm: ArmOpt = None,
    start: Annotated[
        Optional[tuple[float, float, float]],
        typer.Option(
            "--from", help="The vehicle's present pose X Y (m) HEADING (deg); default the scene's."
        ),
    ] = None,
    rank: Annotated[
        str, typer.Option(help="Rank poses by distance (from --from) or score.")
    ] = "distance",
    count: Annotated[int, typer.Option(min=1, max=100, help="Poses to print.")] = 5,
    distances: Annotated[
        int, typer.Option(min=1, max=200, help="Table-axis distances from the target tried.")
    ] = 8,
    bearings: Annotated[
        int, typer.Option(min=1, max=360, help="Directions around the target tried.")
    ] = 16,
    headings: Annotated[
        int, typer.Option(min=1, max=360, help="Vehicle headings tried at each place.")
    ] = 8,
    min_torque_margin: Annotated[
        float,
        typer.Option("--min-torque-margin", help="Least torque margin of every motor (0.05: 5 %)."),
    ] = 0.05,
    min_lock_margin: Annotated[
        float,
        typer.Option(
            "--min-lock-margin", help="Least deformed margin to the lock of each layer, deg."
        ),
    ] = 2.0,
    lock_check: Annotated[
        str, typer.Option("--lock-check", help="Lock model: nonlinear (default), paper or none.")
    ] = "nonlinear",
    plan: Annotated[
        bool, typer.Option("--plan/--no-plan", help="Plan the motion at the best pose.")
    ] = True,
    time_limit: Annotated[
        float, typer.Option("--time-limit", help="Planner time per attempt, s.")
    ] = 10.0,
    seed: Annotated[
        int,
        typer.Option(min=0, help="Random seed of the planner (the same seed, the same motion)."),
    ] = 1,
    quiet: QuietOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """Where to park: vehicle poses (x, y, heading) from which the target is reachable from
    the approach, collision-free, with torque and lock margins, ranked; for the best one the
    IK solution and the planned motion."""
    import time

    from ..compute.progress import Progress
    from ..arm.kinematics import JOINT_NAMES
    from ..arm.parking import RANKS, find_parking
    from ..arm.planning import LOCK_MODELS
    from ..arm.trajectory import time_parametrize
    from ..extras import require

    if plan:
        require("ompl", "plan", "mera arm park (--no-plan skips the motion)")
    if rank not in RANKS:
        raise MeraError(f"--rank: use {', '.join(RANKS)}")
    if lock_check not in LOCK_MODELS:
        raise MeraError(f"--lock-check: use {', '.join(LOCK_MODELS)}")
    if not (math.isfinite(min_torque_margin) and 0 <= min_torque_margin < 1):
        # a fraction of each motor's limit: a negative one would accept torques beyond it
        raise MeraError("--min-torque-margin must be a fraction in [0, 1)")
    if not (math.isfinite(min_lock_margin) and 0 <= min_lock_margin < 180):
        raise MeraError("--min-lock-margin must be in [0, 180) deg")
    if not (math.isfinite(time_limit) and time_limit > 0):
        raise MeraError("--time-limit must be positive")
    a, sc = _context(arm, scene, start)
    t, app = _target(target, sc, approach)
    work = Progress("arm park", not quiet, stages=2 if plan else 1)
    t0 = time.perf_counter()
    with work.stage(
        "parking poses", detail=f"{distances} distances x {bearings} bearings x {headings} headings"
    ):
        found = find_parking(
            a,
            sc,
            t,
            app,
            sc.pose,
            rank=rank,
            count=count,
            distances=distances,
            bearings=bearings,
            headings=headings,
            min_torque_margin=min_torque_margin,
            lock_model=lock_check,
            min_lock_margin=math.radians(min_lock_margin),
        )
    search_s = time.perf_counter() - t0

    def pose_dict(p) -> dict:
        return {"x": float(p[0]), "y": float(p[1]), "heading_deg": math.degrees(float(p[2]))}

    poses = [
        {
            **pose_dict(p),
            "drive_m": float(dr),
            "score": float(s),
            "clearance_m": float(c),
            "torque_margin": float(tm),
            "lock_margin_deg": math.degrees(float(lm)),
            "joints": joints_dict(q),
            "joints_text": joints_text(q),
        }
        for p, dr, s, c, tm, lm, q in zip(
            found.poses,
            found.drive,
            found.score,
            found.clearance,
            found.torque_margin,
            found.lock_margin,
            found.joints,
            strict=True,
        )
    ]
    data = {
        "arm": a.name,
        "scene": sc.name,
        "target": _v(t),
        "approach_spec": app if isinstance(app, str) else _v(app),
        "from": pose_dict(sc.pose),
        "rank": rank,
        "stages": found.stages,
        "poses": poses,
        "best": None,
    }
    if plan:
        stowed = np.array([a.stowed_joints[k] for k in JOINT_NAMES])
        errors = []
        with work.stage("the motion at the best pose", detail=f"RRT-Connect, seed {seed}"):
            for k, p in enumerate(found.poses):  # the best pose whose motion can be planned
                parked = sc.model_copy(
                    update={"vehicle": sc.vehicle.model_copy(update=pose_dict(p))}
                )
                try:
                    sol, i, mp = _plan_to_best(
                        a, parked, t, app, stowed, time_limit, seed, lock_check
                    )
                except MeraError as err:
                    errors.append(str(err))
                    continue
                traj = time_parametrize(a, mp.waypoints)
                data["best"] = {
                    "rank": k + 1,
                    "pose": pose_dict(p),
                    "goal": _solution_dict(sol, i),
                    "plan": {
                        "planner": mp.planner,
                        "duration_s": traj.duration,
                        "waypoints": [
                            {"joints": joints_dict(w), "time_s": float(tw)}
                            for w, tw in zip(mp.waypoints, traj.waypoint_times, strict=True)
                        ],
                        "checked_postures": int(len(mp.checked)),
                        "check_resolution_m": mp.check_resolution,
                    },
                }
                break
        if data["best"] is None:
            raise MeraError(
                f"no motion could be planned at any of the {len(found.poses)} "
                f"parking poses: {errors[-1]}"
            )
    if json_out:
        typer.echo(dumps(data))
        return
    typer.echo(
        f"{a.name} in {sc.name}: {len(poses)} parking poses for target "
        f"({', '.join(f'{v:.4g}' for v in t)}) m, approach {data['approach_spec']} "
        f"(found in {search_s:.2f} s; ranked by {rank} from "
        f"{sc.pose[0]:g} {sc.pose[1]:g} {math.degrees(sc.pose[2]):g}°)"
    )
    typer.echo(
        table(
            [
                [
                    k + 1,
                    p["x"],
                    p["y"],
                    p["heading_deg"],
                    p["drive_m"],
                    p["score"],
                    1e3 * p["clearance_m"],
                    100 * p["torque_margin"],
                    p["lock_margin_deg"],
                ]
                for k, p in enumerate(poses)
            ],
            [
                "#",
                "x (m)",
                "y (m)",
                "heading (deg)",
                "drive (m)",
                "score",
                "clearance (mm)",
                "torque margin (%)",
                "lock margin (deg)",
            ],
        )
    )
    best = data["best"]
    if best is not None:
        typer.echo(f"at pose #{best['rank']}: goal {best['goal']['joints_text']}")
        typer.echo(
            f"  motion duration {best['plan']['duration_s']:.2f} s, "
            f"{len(best['plan']['waypoints'])} waypoints ({best['plan']['planner']}), "
            f"goal clearance {1e3 * best['goal']['clearance_m']:.0f} mm"
        )
