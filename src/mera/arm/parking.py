"""Where to park: vehicle poses (x, y, heading) from which the arm reaches a target.

MERA is mobile; the arm's IK (:mod:`mera.arm.ik`) takes the vehicle's pose as given. This
module searches the pose, batch first, in four stages:

1. **The arm plane, once per distance.** The closed-form IK depends on the pose only through
   the horizontal distance d from the table axis to the target and the arm plane's azimuth.
   For each of ``distances`` values of d, the candidates of :func:`~mera.arm.ik.ik_candidates`
   (the target in front of the table or behind it) are filtered by reach, each layer's limits,
   the motors' torque margin (``min_torque_margin``) and each layer's deformed margin to the
   lock (``lock_model``, with the designs' clearance; at least ``min_lock_margin``): none of
   these depends on where the vehicle stands. The best ``per_distance`` of them are kept (by
   torque margin + singularity margin / 30 deg + lock margin / 30 deg, each clipped to [0, 1],
   at least 5 deg apart).
2. **Poses.** The table axis is put at distance d from the target in ``bearings`` directions
   (only along the approach's horizontal direction when the approach is a vector that has
   one), the vehicle's heading at ``headings`` angles to that direction; the table yaw follows
   (a pose needs a yaw within the table's range).
3. **The floor.** A pose is dropped when its vehicle or table cuts an obstacle or when its
   footprint overlaps a forbidden floor area of the scene (``[[forbidden]]``).
4. **Collisions.** Every kept candidate at every kept pose, as one batch
   (:func:`~mera.arm.scene.clearances` with the poses broadcast): a pose is admissible when
   one of them keeps the scene's margin. Its score is that candidate's IK score (clearance /
   0.1 m + torque margin + singularity margin / 30 deg, each clipped to [0, 1]).

Poses are ranked by ``rank``: ``distance`` (default), the drive from the present pose (the
distance between the table axes' old and new positions plus half the vehicle's length times
the heading change, the path of the vehicle's front turning in place), ties broken by score;
or ``score``, the best IK score first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import MeraError, ReachError
from . import geometry as geo
from .design import ArmDesign
from .ik import _wrap, check_target, ik_candidates, parse_approach
from .kinematics import limit_violations, planar_fk, table_axis
from .planning import lock_margins
from .scene import Scene, _obstacle_clearance, clearances, table_body, vehicle_body
from .statics import arm_statics

RANKS = ("distance", "score")


@dataclass(frozen=True)
class Parking:
    """Admissible vehicle poses, ranked: ``poses`` (K, 3) (x m, y m, heading rad); ``joints``
    (K, 5) rad, each pose's best IK candidate; ``score``, ``clearance`` (m), ``torque_margin``,
    ``lock_margin`` (rad, the smaller layer's), ``drive`` (m, module notes), each (K,);
    ``stages``: how many poses or candidates each stage left."""

    poses: np.ndarray
    joints: np.ndarray
    score: np.ndarray
    clearance: np.ndarray
    torque_margin: np.ndarray
    lock_margin: np.ndarray
    drive: np.ndarray
    rank: str
    stages: dict = field(default_factory=dict)


def vehicle_footprint(arm: ArmDesign, pose) -> np.ndarray:
    """The vehicle's footprint on the floor, counter-clockwise, B + (4, 2), m."""
    v = vehicle_body(arm, pose).vertices  # box corners, z-sign fastest: 0, 2, 4, 6 on the floor
    return v[..., [0, 4, 6, 2], :2]


def pose_for_axis(arm: ArmDesign, axis_xy, heading) -> np.ndarray:
    """The vehicle pose whose table axis is at ``axis_xy`` (B + (2,)) with ``heading`` (B), rad."""
    axis_xy = np.asarray(axis_xy, dtype=float)
    h = np.asarray(heading, dtype=float)
    c, s = np.cos(h), np.sin(h)
    ox, oy = arm.table.offset_x, arm.table.offset_y
    x = axis_xy[..., 0] - (c * ox - s * oy)
    y = axis_xy[..., 1] - (s * ox + c * oy)
    return np.stack(np.broadcast_arrays(x, y, h), axis=-1)


def floor_admissible(arm: ArmDesign, scene: Scene, poses) -> tuple[np.ndarray, list[str]]:
    """Poses whose vehicle and table cut no obstacle and whose footprint is out of every
    forbidden area (bool, B), and the name of what excludes each pose ('' if none)."""
    poses = np.asarray(poses, dtype=float)
    batch = poses.shape[:-1]
    why = np.full(batch, "", dtype=object)
    for label, body in (("vehicle", vehicle_body(arm, poses)), ("table", table_body(arm, poses))):
        for name, v in zip(scene.obstacle_names, _obstacle_clearance(body, scene), strict=True):
            why[(np.broadcast_to(v, batch) < -1e-9) & (why == "")] = f"the {label} cuts {name!r}"
    foot = vehicle_footprint(arm, poses)
    for area in scene.forbidden:
        gap = geo.polygon_clearance(foot, np.asarray(area.polygon, dtype=float))
        why[(gap < 0) & (why == "")] = f"forbidden area {area.name!r}"
    return why == "", list(why)


def _bearings(approach, count: int) -> np.ndarray:
    """Directions (rad) from the table axis to the target that the approach allows."""
    if isinstance(approach, np.ndarray) and math.hypot(*approach[:2]) > 1e-9:
        b = math.atan2(approach[1], approach[0])
        return np.array([b, b + math.pi])  # the approach's vertical plane, either side
    return 2 * math.pi * np.arange(count) / count


def _distinct(joints: np.ndarray, order: np.ndarray, count: int, apart: float) -> np.ndarray:
    picked: list[int] = []
    for i in order:
        if all(np.abs(_wrap(joints[i] - joints[j])).max() > apart for j in picked):
            picked.append(int(i))
        if len(picked) >= count:
            break
    return np.array(picked, dtype=int)


def _plane_candidates(
    arm, target, approach, bearing, d, samples, any_samples, min_torque_margin, per_distance, stages
):
    """Stage 1 at one distance: pose-independent candidates (module notes) with the table axis
    at ``d`` from the target along ``bearing``, the vehicle heading along the bearing (so a
    candidate's yaw is its arm plane's angle to that direction). Returns (joints (C, 5), their
    pose-independent score (C,))."""
    axis = np.asarray(target[:2], float) - d * np.array([math.cos(bearing), math.sin(bearing)])
    pose = pose_for_axis(arm, axis, bearing)
    q, reach = ik_candidates(arm, target, approach, pose, samples, any_samples, yaw_limits=False)
    q = q[reach]
    stages["reach"] += len(q)
    q = q[~limit_violations(arm, q)[:, 2:].any(-1)]  # the layers' limits (the yaw comes later)
    stages["limits"] += len(q)
    if not len(q):
        return q, np.empty(0)
    st = arm_statics(arm, q)
    keep = st.min_torque_margin >= min_torque_margin
    q, st_tm, sing = q[keep], st.min_torque_margin[keep], st.singularity_margin[keep].min(-1)
    stages["torque"] += len(q)
    if not len(q):
        return q, np.empty(0)
    rough = np.clip(st_tm, 0, 1) + np.clip(sing / math.radians(30), 0, 1)
    # the best of each approach angle (one for a named approach): the obstacles near the
    # target decide which angles are free, and that depends on the pose
    alpha = np.round(planar_fk(arm, q).phi2 / math.radians(1.0))
    best = np.concatenate(
        [
            (idx := np.flatnonzero(alpha == a))[
                _distinct(
                    q[idx], np.argsort(-rough[idx], kind="stable"), per_distance, math.radians(5)
                )
            ]
            for a in np.unique(alpha)
        ]
    )
    return q[best], rough[best]


def find_parking(
    arm: ArmDesign,
    scene: Scene,
    target,
    approach="any",
    start_pose=None,
    *,
    rank: str = "distance",
    count: int = 5,
    distances: int = 8,
    bearings: int = 16,
    headings: int = 8,
    per_distance: int = 16,
    per_heading: int = 4,
    samples: int = 100,
    any_samples: int = 36,
    min_torque_margin: float = 0.05,
    lock_model: str = "nonlinear",
    min_lock_margin: float = math.radians(2.0),
) -> Parking:
    """Admissible vehicle poses for a target and an approach, ranked (module notes).

    ``start_pose``: the vehicle's present pose (x, y, heading rad; default the scene's);
    ``min_torque_margin``: least 1 - |tau|/limit of every motor; ``min_lock_margin``: least
    deformed margin to the lock of each layer, rad (``lock_model`` nonlinear, paper or none).
    Raise ReachError naming why when no pose is admissible.
    """
    if rank not in RANKS:
        raise MeraError(f"unknown rank {rank!r}: use {', '.join(RANKS)}")
    if lock_model not in ("nonlinear", "paper", "none"):
        raise MeraError(f"unknown lock model {lock_model!r}: use nonlinear, paper or none")
    target = np.asarray(target, dtype=float)
    if target.shape != (3,) or not np.all(np.isfinite(target)):
        raise MeraError("target needs 3 finite coordinates X Y Z (m)")
    start_pose = scene.pose if start_pose is None else np.asarray(start_pose, dtype=float)
    approach = parse_approach(approach) if not isinstance(approach, np.ndarray) else approach
    check_target(
        arm,
        scene,
        target,
        None,
        "no parking pose for target (" + ", ".join(f"{v:.4g}" for v in target) + ") m",
    )
    if isinstance(approach, str) and approach == "any":
        per_distance = max(2, per_distance // 4)  # per approach angle
    l1, l2 = arm.layer1.scissor, arm.layer2.scissor
    reach = (
        l1.total_length
        + arm.mount.offset
        + l2.total_length
        + math.hypot(arm.end_effector.offset_axial, arm.end_effector.offset_normal)
    )
    stages = {"distances": 0, "reach": 0, "limits": 0, "torque": 0}
    sets = []  # (bearing of the canonical plane, d, joints, score, lock)
    canon = _bearings(
        approach, 1
    )  # named approaches: the plane's geometry is the same at any bearing
    for bearing in canon:
        for d in np.linspace(0.02, reach, distances + 2)[1:-1]:
            stages["distances"] += 1
            q, sc = _plane_candidates(
                arm,
                target,
                approach,
                bearing,
                d,
                samples,
                any_samples,
                min_torque_margin,
                per_distance,
                stages,
            )
            if len(q):
                sets.append((bearing, d, q, sc))
    if not sets:
        last = max(
            (k for k in ("reach", "limits", "torque") if stages[k]),
            key=list(stages).index,
            default=None,
        )
        why = {
            None: "out of reach from every distance (layer 1 too short)",
            "reach": "every posture that reaches it is outside the joint limits",
            "limits": f"every posture that reaches it leaves a motor less than "
            f"{min_torque_margin:.0%} of torque margin",
            "torque": "no posture left",
        }[last]
        raise ReachError(
            f"no parking pose for target ({', '.join(f'{v:.4g}' for v in target)}) m: {why}"
        )

    # stage 2: the arm placed around the target. Where the table axis stands and the arm
    # plane's azimuth fix every arm body in the world: the vehicle's heading moves only the
    # vehicle (and the table's disc) under it, so the arm is checked against the obstacles
    # once per placement, and the heading afterwards.
    placements, cands, pre = [], [], []
    for bearing0, d, q, sc in sets:
        turns = _bearings(approach, bearings) if len(canon) == 1 else np.array([bearing0])
        for b in turns:
            axis = target[:2] - d * np.array([math.cos(b), math.sin(b)])
            placements.append(pose_for_axis(arm, axis, _wrap(b)))
            cands.append(q)
            pre.append(sc)
    owner = np.concatenate([np.full(len(q), i) for i, q in enumerate(cands)])
    joints = np.concatenate(cands)
    cl = clearances(
        arm, scene, joints, np.array(placements)[owner], include_static=False, with_vehicle=False
    )
    own = np.ones(len(cl.pairs), dtype=bool)
    free = cl.ok.all(-1)
    stages["placements"] = len(placements)
    stages["arm free"] = int(len(np.unique(owner[free])))
    if not free.any():
        i = int(np.argmax((cl.values - cl.required)[:, own].min(-1)))
        bad = [p for p, ok in zip(np.array(cl.pairs)[own], cl.ok[i, own], strict=True) if not ok]
        raise ReachError(
            "no parking pose: from every place within reach the arm collides "
            f"(least bad: {', '.join(bad)})"
        )
    arm_score = np.clip(cl.values[:, own & cl.ranked].min(-1) / 0.1, 0, 1) + np.concatenate(pre)

    # stage 3: headings (and the yaw that follows) for the best free candidates of each place
    tmin, tmax = math.radians(arm.table.yaw_min_deg), math.radians(arm.table.yaw_max_deg)
    deltas = 2 * math.pi * np.arange(headings) / headings
    pose_rows, pick = [], []
    for i, place in enumerate(placements):
        mine = np.flatnonzero((owner == i) & free)
        mine = mine[np.argsort(-arm_score[mine], kind="stable")][:per_heading]
        for delta in deltas:
            yaw = _wrap(joints[mine, 0] - delta)
            yaw = np.where(yaw < tmin - 1e-12, yaw + 2 * math.pi, yaw)
            yaw = np.where(yaw > tmax + 1e-12, yaw - 2 * math.pi, yaw)
            ok = (yaw >= tmin - 1e-12) & (yaw <= tmax + 1e-12)
            if ok.any():
                pose_rows.append(
                    pose_for_axis(arm, table_axis(arm, place), _wrap(place[2] + delta))
                )
                pick.append((mine[ok], yaw[ok]))
    stages["poses"] = len(pose_rows)
    if not pose_rows:
        raise ReachError(
            "no parking pose: the table's yaw range admits no arm plane through the target"
        )
    poses = np.array(pose_rows)
    floor_ok, why = floor_admissible(arm, scene, poses)
    stages["floor"] = int(floor_ok.sum())
    if not floor_ok.any():
        common = max(set(why), key=why.count)
        raise ReachError(
            f"no parking pose: every pose within reach of the target is excluded "
            f"({common}, and so on)"
        )

    # stage 4: the vehicle against the arm, every kept candidate at every admissible pose
    rows = [
        (k, idx, yaw) for k, ((idx, yaw), ok) in enumerate(zip(pick, floor_ok, strict=True)) if ok
    ]
    pose_of = np.concatenate([np.full(len(idx), k) for k, idx, _ in rows])
    cidx = np.concatenate([idx for _, idx, _ in rows])
    q = joints[cidx].copy()
    q[:, 0] = np.concatenate([yaw for _, _, yaw in rows])
    cl = clearances(arm, scene, q, poses[pose_of], include_static=False)
    free = cl.collision_free
    stages["collision"] = int(len(np.unique(pose_of[free])))
    if not free.any():
        i = int(np.argmax((cl.values - cl.required).min(-1)))
        raise ReachError(
            "no parking pose: at every pose within reach the arm collides "
            f"(least bad: {', '.join(cl.colliding(i))})"
        )
    q, pose_of, cidx = q[free], pose_of[free], cidx[free]
    clearance = cl.min_clearance[free]
    # stage 5: the lock (milliseconds a posture in the nonlinear model) on the distinct
    # candidates left, which the pose does not change
    lock = np.full(len(joints), np.pi)
    if lock_model != "none":
        used = np.unique(cidx)
        lock[used] = lock_margins(arm, joints[used], lock_model).min(-1)
    keep = lock[cidx] >= min_lock_margin
    stages["lock"] = int(len(np.unique(pose_of[keep])))
    if not keep.any():
        raise ReachError(
            f"no parking pose: every collision-free posture leaves a layer less "
            f"than {math.degrees(min_lock_margin):g}° from the lock ({lock_model} "
            "model with the designs' clearance)"
        )
    q, pose_of, cidx, clearance = q[keep], pose_of[keep], cidx[keep], clearance[keep]
    score = (
        np.clip(clearance / 0.1, 0, 1)
        + np.concatenate(pre)[cidx]
        + np.clip(lock[cidx] / math.radians(30), 0, 1)
    )
    st = arm_statics(arm, q)
    # each admissible pose's best candidate
    order = np.lexsort((-score, pose_of))
    first = order[np.r_[True, pose_of[order][1:] != pose_of[order][:-1]]]
    P = poses[pose_of[first]]
    dxy = table_axis(arm, P) - table_axis(arm, start_pose)
    drive = np.hypot(dxy[:, 0], dxy[:, 1]) + 0.5 * arm.vehicle.length * np.abs(
        _wrap(P[:, 2] - start_pose[2])
    )
    s_best = score[first]
    ranking = np.lexsort((-s_best, drive)) if rank == "distance" else np.lexsort((drive, -s_best))
    top = first[ranking][:count]
    sel = ranking[:count]
    return Parking(
        poses=P[sel],
        joints=q[top],
        score=s_best[sel],
        clearance=clearance[top],
        torque_margin=st.min_torque_margin[top],
        lock_margin=lock[cidx[top]],
        drive=drive[sel],
        rank=rank,
        stages=stages,
    )
