"""Redundant inverse kinematics of the arm: a target point and an approach direction.

The four planar joints place the tool point (2 coordinates) and orient layer 2's axis (the
approach direction, 1 angle) in the arm plane: one redundant DOF for a given approach, two for
``any``. The table yaw puts the target in the arm plane (two planes: the target in front of
the table, r > 0, or behind it, r < 0, reached with layer 1 leaning back).

Closed form per sample of the free parameters (layer 2's length rho2, and for ``any`` the
approach angle alpha), all samples as one batch:

1. tool point p and alpha give layer 2's base shaft O2 = p - (rho2 + e_a) u(alpha) - e_n
   u(alpha + 90 deg) (e_a, e_n: the end-effector offsets);
2. O2 lies on layer 1's axis at rho1 + mount offset: phi1 = atan2(O2), rho1 = |O2| - offset;
3. each layer's base-link angles from its tilt and length (mera.kinematics.angles_from_tilt_length,
   the paper's eqs. 3-4): layer 1 (phi1, rho1); layer 2 (phi2 = alpha - phi1 - mid + 90 deg
   in its bracket frame, rho2).

A target inside an obstacle (or the vehicle, or the table), or nearer an obstacle than the
scene's margin, is refused first: the tool's body ends at the tool point (mera.arm.scene).
The samples are filtered (reach, each layer's limits, the table's yaw range, the motor torques,
collisions, the tool's body among them) and ranked by a score that adds, each clipped to [0, 1]:
clearance / 0.1 m, torque margin (1 - |tau|/limit of the worst motor), singularity margin / 30 deg
(the smaller layer's 180 deg - opening angle), minus the joint travel from the stowed (or given)
posture / 180 deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import MeraError, ReachError
from ..kinematics import angles_from_tilt_length
from .design import ArmDesign
from .kinematics import JOINT_NAMES, LIMIT_NAMES, arm_fk, as_pose, limit_violations, table_axis
from .scene import EMPTY_SCENE, Scene, clearances, point_clearances
from .statics import MOTOR_NAMES, arm_statics

APPROACHES = ("down", "up", "horizontal", "any")


def parse_approach(spec) -> str | np.ndarray:
    """``down``, ``up``, ``horizontal``, ``any``, a vector "x,y,z" or a sequence -> name or unit
    vector."""
    if isinstance(spec, str):
        text = spec.strip().lower()
        if text in APPROACHES:
            return text
        parts = text.replace(" ", ",").strip("[]()").split(",")
        try:
            vec = np.array([float(p) for p in parts if p], dtype=float)
        except ValueError:
            raise MeraError(
                f"approach {spec!r}: use down, up, horizontal, any, or a vector x,y,z"
            ) from None
    else:
        vec = np.asarray(spec, dtype=float)
    if vec.shape != (3,) or not np.all(np.isfinite(vec)) or np.linalg.norm(vec) < 1e-12:
        raise MeraError(f"approach {spec!r}: a vector needs 3 finite values, not all zero")
    return vec / np.linalg.norm(vec)


@dataclass(frozen=True)
class IKSolutions:
    """Ranked IK solutions (K of them), SI units; ``joints`` K x 5, rad."""

    joints: np.ndarray
    tool: np.ndarray  # K x 3
    approach: np.ndarray  # K x 3
    clearance: np.ndarray  # K, m (least over the checked pairs)
    collision_free: np.ndarray  # K bool
    torque_margin: np.ndarray  # K, worst motor's 1 - |tau|/limit
    motor_torque: np.ndarray  # K x 5, N m
    singularity_margin: np.ndarray  # K x 2, rad
    travel: np.ndarray  # K, rad (sum of |joint change|)
    score: np.ndarray  # K
    candidates: int = 0
    stages: dict = field(default_factory=dict)  # candidates left after each filter


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _planes(arm: ArmDesign, target, approach, pose) -> list[tuple[float, float]]:
    """Candidate arm planes: (world azimuth psi, signed radial coordinate r of the target)."""
    axis = table_axis(arm, pose)
    h = np.asarray(target[:2], dtype=float) - axis
    d = float(np.hypot(*h))
    if d > 1e-9:
        psi = math.atan2(h[1], h[0])
        return [(psi, d), (psi + math.pi, -d)]
    if isinstance(approach, np.ndarray) and np.hypot(*approach[:2]) > 1e-9:
        psi = math.atan2(approach[1], approach[0])
    else:
        psi = float(pose[2])
    return [(psi, 0.0), (psi + math.pi, 0.0)]


def _alphas(approach, psi: float, n_any: int) -> np.ndarray:
    """In-plane approach angles (from r towards up) compatible with the approach spec."""
    if isinstance(approach, np.ndarray):
        er = np.array([math.cos(psi), math.sin(psi)])
        horiz = approach[:2]
        off_plane = abs(er[0] * horiz[1] - er[1] * horiz[0])
        if off_plane > 1e-9:
            return np.empty(0)
        return np.array([math.atan2(approach[2], float(er @ horiz))])
    if approach == "down":
        return np.array([-math.pi / 2])
    if approach == "up":
        return np.array([math.pi / 2])
    if approach == "horizontal":
        return np.array([0.0, math.pi])
    return np.linspace(-math.pi, math.pi, n_any, endpoint=False)


def ik_candidates(
    arm: ArmDesign,
    target,
    approach,
    pose=None,
    samples: int = 200,
    any_samples: int = 48,
    yaw_limits: bool = True,
):
    """Every sampled solution of the closed form (before filtering): joints C x 5 (rad),
    plus a mask of those whose layer-1 length is in reach. ``yaw_limits=False`` keeps every
    yaw (wrapped to [-pi, pi), one turn) whatever the table's range."""
    pose = as_pose(pose)
    target = np.asarray(target, dtype=float)
    l2 = arm.layer2.scissor
    L2, lim2 = l2.total_length, l2.limits
    n_rho = (
        samples if not (isinstance(approach, str) and approach == "any") else max(samples // 4, 20)
    )
    delta2 = np.linspace(
        math.radians(lim2.min_base_angle_deg), math.radians(lim2.max_base_angle_deg), n_rho
    )
    rho2_all = L2 * np.cos(0.5 * delta2)
    ee = arm.end_effector
    h = target[2] - arm.table.shaft_height
    rows = []
    for psi, r in _planes(arm, target, approach, pose):
        alpha = _alphas(approach, psi, any_samples)
        if alpha.size == 0:
            continue
        A, R2 = np.meshgrid(alpha, rho2_all, indexing="ij")
        A, R2 = A.ravel(), R2.ravel()
        ox = r - (R2 + ee.offset_axial) * np.cos(A) + ee.offset_normal * np.sin(A)
        oy = h - (R2 + ee.offset_axial) * np.sin(A) - ee.offset_normal * np.cos(A)
        phi1 = np.arctan2(oy, ox)
        rho1 = np.hypot(ox, oy) - arm.mount.offset
        yaw = _wrap(psi - pose[2])
        rows.append((np.full(A.shape, yaw), phi1, rho1, A, R2))
    if not rows:
        return np.empty((0, 5)), np.empty(0, bool)
    yaw, phi1, rho1, alpha, rho2 = (np.concatenate(c) for c in zip(*rows, strict=True))
    if not yaw_limits:
        return _closed_form(arm, yaw, phi1, rho1, alpha, rho2)
    # a yaw range wider than 360 deg allows a second turn: try yaw - 2 pi and yaw + 2 pi too
    tmin, tmax = math.radians(arm.table.yaw_min_deg), math.radians(arm.table.yaw_max_deg)
    yaws = [yaw + s for s in (-2 * math.pi, 0.0, 2 * math.pi)]
    keep = [(y >= tmin - 1e-12) & (y <= tmax + 1e-12) for y in yaws]
    yaw = np.concatenate([y[k] for y, k in zip(yaws, keep, strict=True)])

    def sel(v):  # v's candidates for each yaw kept, in the order of ``yaw``
        return np.concatenate([v[k] for k in keep])

    return _closed_form(arm, yaw, sel(phi1), sel(rho1), sel(alpha), sel(rho2))


def _closed_form(arm: ArmDesign, yaw, phi1, rho1, alpha, rho2):
    """Joints (C x 5) from the yaw, layer 1's tilt and length, the approach angle and layer 2's
    length (module notes, step 3), and the mask of those whose layer 1 is in reach."""
    L1, L2 = arm.layer1.scissor.total_length, arm.layer2.scissor.total_length
    reach = (rho1 > 0) & (rho1 < L1)
    with np.errstate(invalid="ignore"):
        a1, b1 = angles_from_tilt_length(L1, phi1, np.where(reach, rho1, 0.5 * L1))
        phi2 = _wrap(alpha - phi1 - arm.mid_direction + math.pi / 2)
        a2, b2 = angles_from_tilt_length(L2, phi2, rho2)
    joints = np.stack([yaw, a1, b1, a2, b2], axis=-1)
    return joints, reach


def check_target(arm: ArmDesign, scene: Scene, target, pose, where: str = "target") -> None:
    """Refuse a target inside an obstacle, the vehicle or the table (those two only when
    ``pose`` is given), or closer to an obstacle than the scene's margin (the tool body ends at
    the tool point, so its clearance there is at most the target's own): raise ReachError
    naming the body."""
    values = point_clearances(arm, scene, target, pose)
    if pose is None:
        values = values[: len(scene.obstacle_names)]
    if not values:
        return
    worst = min(values, key=lambda nv: nv[1])
    name, value = worst
    if value < 0:
        raise ReachError(f"{where}: the target is inside {name!r} ({-value * 1e3:.1f} mm deep)")
    if name not in ("vehicle", "table") and value < scene.margin:
        raise ReachError(
            f"{where}: the target is {value * 1e3:.1f} mm from {name!r}, less than "
            f"the scene's margin ({scene.margin * 1e3:g} mm): the tool cannot "
            "reach it without touching"
        )


def solve_arm_ik(
    arm: ArmDesign,
    target,
    approach="any",
    scene: Scene | None = None,
    pose=None,
    samples: int = 200,
    any_samples: int = 48,
    count: int = 5,
    deformation: str = "rigid",
    start=None,
    include_colliding: bool = False,
) -> IKSolutions:
    """Ranked solutions of the redundant IK (module notes); raise ReachError naming the
    constraint that excluded the target when none is left."""
    scene = EMPTY_SCENE if scene is None else scene
    pose = scene.pose if pose is None else as_pose(pose)
    target = np.asarray(target, dtype=float)
    if target.shape != (3,) or not np.all(np.isfinite(target)):
        raise MeraError("target needs 3 finite coordinates X Y Z (m)")
    approach = parse_approach(approach) if not isinstance(approach, np.ndarray) else approach
    where = f"target ({target[0]:.4g}, {target[1]:.4g}, {target[2]:.4g}) m, approach " + (
        approach
        if isinstance(approach, str)
        else "(" + ", ".join(f"{v:.3g}" for v in approach) + ")"
    )
    check_target(arm, scene, target, pose, f"no IK solution for {where}")
    joints, reach = ik_candidates(arm, target, approach, pose, samples, any_samples)
    stages = {"sampled": int(len(joints))}
    if len(joints) == 0:
        if isinstance(approach, np.ndarray):
            raise ReachError(
                f"no IK solution for {where}: the approach direction is not in a "
                "vertical plane through the table axis and the target"
            )
        raise ReachError(f"no IK solution for {where}: outside the table's yaw limits")
    stages["reach"] = int(reach.sum())
    if not reach.any():
        L1 = arm.layer1.scissor.total_length
        raise ReachError(
            f"no IK solution for {where}: out of reach (layer 1 would need a "
            f"length outside 0..{L1:.3g} m for every layer-2 length)"
        )
    joints = joints[reach]
    flags = limit_violations(arm, joints)
    ok = ~flags.any(-1)
    stages["limits"] = int(ok.sum())
    if not ok.any():
        # the constraint that excludes the fewest candidates on its own is the one to name
        alone = flags.sum(0)
        names = [LIMIT_NAMES[i] for i in np.argsort(alone)[::-1] if alone[i]]
        only = [
            LIMIT_NAMES[i]
            for i in range(len(LIMIT_NAMES))
            if flags[:, i].any() and not (flags[~flags[:, i]].any(-1)).all()
        ]
        detail = "; ".join(only or names[:2])
        raise ReachError(
            f"no IK solution for {where}: every posture that reaches it is "
            f"outside the joint limits ({detail})"
        )
    joints = joints[ok]
    st = arm_statics(arm, joints, deformation="rigid")
    ok = st.within_torque
    stages["torque"] = int(ok.sum())
    if not ok.any():
        i = int(np.argmax(st.min_torque_margin))
        m = int(np.argmin(st.torque_margin[i]))
        raise ReachError(
            f"no IK solution for {where}: every posture that reaches it exceeds "
            f"a motor's continuous torque (best: {MOTOR_NAMES[m]} needs "
            f"{abs(st.motor_torque[i, m]):.3g} N·m > {st.torque_limit[m]:.3g})"
        )
    joints = joints[ok]
    cl = clearances(arm, scene, joints, pose, include_static=False)
    free = cl.collision_free
    stages["collision"] = int(free.sum())
    if not free.any() and not include_colliding:
        i = int(np.argmax((cl.values - cl.required).min(-1)))
        raise ReachError(
            f"no IK solution for {where}: every posture that reaches it collides "
            f"(least bad one: {', '.join(cl.colliding(i)) or 'margin'})"
        )
    if not include_colliding:
        joints, cl_vals, free = joints[free], cl.values[free], free[free]
    else:
        cl_vals = cl.values
    stf = arm_statics(arm, joints, deformation=deformation)
    clearance = cl_vals[:, cl.ranked].min(-1)  # layer 1 / vehicle is not ranked (mera.arm.scene)
    ref = (
        np.array([arm.stowed_joints[k] for k in JOINT_NAMES])
        if start is None
        else np.asarray(start)
    )
    travel = np.abs(_wrap(joints - ref)).sum(-1)
    sing = stf.singularity_margin.min(-1)
    score = (
        np.clip(clearance / 0.1, 0, 1)
        + np.clip(stf.min_torque_margin, 0, 1)
        + np.clip(sing / math.radians(30), 0, 1)
        - travel / math.pi
        + 2.0 * free
    )
    order = np.argsort(-score, kind="stable")
    picked: list[int] = []
    for i in order:
        if all(np.abs(_wrap(joints[i] - joints[j])).max() > math.radians(5) for j in picked):
            picked.append(int(i))
        if len(picked) >= count:
            break
    idx = np.array(picked, dtype=int)
    fk = arm_fk(arm, joints[idx], pose)
    return IKSolutions(
        joints=joints[idx],
        tool=fk.tool,
        approach=fk.approach,
        clearance=clearance[idx],
        collision_free=free[idx],
        torque_margin=stf.min_torque_margin[idx],
        motor_torque=stf.motor_torque[idx],
        singularity_margin=stf.singularity_margin[idx],
        travel=travel[idx],
        score=score[idx],
        candidates=int(stages["sampled"]),
        stages=stages,
    )
