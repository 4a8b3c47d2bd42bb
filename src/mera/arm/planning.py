"""Collision-free motion in joint space with OMPL (RRT-Connect), checked in batches.

The configuration space is the box of the five joints (mera.arm.kinematics.joint_bounds). A
posture is valid when it is within every joint limit, every motor holds it within its
continuous torque (quasi-static, mera.arm.statics) and it is collision-free (mera.arm.scene).
The tests run in stages, cheapest and most often failing first (:func:`_checks`: the limits,
the bracket and then every body against the planes, the torques, the obstacles, the vehicle,
the table and the arm itself), each on the postures the ones before passed; a motion stops
at the first stage one of its postures fails (:func:`all_valid`). The verdicts are those of
every test on every posture; in arm park most postures RRT-Connect tries hit the ceiling.

OMPL plans with its RRT-Connect planner and a motion validator written here: a straight joint
motion is split so that no point of the arm moves more than ``plan_resolution`` between two
checked postures, and all those postures are checked as one numpy batch. The bound on how far
the arm moves uses lever arms: ``|dx| <= R0 (|d yaw| + |d l1q1| + |d l1q2|) + R2 (|d l2q1| +
|d l2q2|)`` with R0 the arm's largest reach from the table axis and R2 layer 2's (plus the
tool offset): a base-link rotation moves every joint of its layer by at most L times the angle.

A straight joint motion from the start to the goal is checked first (as one batch at
``check_resolution``) and taken when it is free. RRT-Connect's step is 5 % of the joint box's
extent (OMPL's default is 20 %: too long to grow out of a goal near an obstacle, such as the
tool just over a pipe). The path is then shortcut greedily (:func:`shortcut`: from each kept
waypoint, the farthest later one a straight motion reaches), the same every time: OMPL's own
simplification ran for a time budget, so its waypoints depended on the machine's speed.

Reproducibility: OMPL seeds its random numbers once per process (``seed``, before its first
random number generator), so a command run again with the same inputs and seed plans the same
motion; later plans in the same process continue OMPL's random stream.

The simplified path is then checked again at ``check_resolution`` (default half the smallest
link width, finer than the links), and planned again with a finer plan resolution if that
check fails.

Lock check (``lock_model``, default ``nonlinear``): the start, the goal and every checked
posture of the path must leave each layer's *deformed* frame an equilibrium short of the
singular posture, under the load that layer carries and with its design's clearance
(:func:`lock_margins`; the paper's failure mode: near the contracted posture the upper
segments lock). The rigid torque and collision checks stay inside the planner, since they cost
microseconds a posture. The lock check runs on the path as one batch, at ``lock_resolution``
(default 0.05 m of arm motion: no base angle turns more than about 1 deg between two checked
postures, against deformed margins of several degrees), and a path that passes a locking
posture is planned again.
"""

from __future__ import annotations

import gc
import math
import weakref
from dataclasses import dataclass

import numpy as np

from ..errors import MeraError
from .design import ArmDesign
from .kinematics import joint_bounds, within_limits
from .scene import ArmBodies, Scene, arm_bodies, clear_of_planes, clearances
from .statics import arm_statics


def reach_radii(arm: ArmDesign) -> tuple[float, float]:
    """Lever arms (m/rad) of the motion bound (module notes): (R0, R2)."""
    ee = math.hypot(arm.end_effector.offset_axial, arm.end_effector.offset_normal)
    ee += arm.tool.body_radius * math.sqrt(2)  # the tool body's farthest point from its axis end
    depth = 0.5 * max(arm.layer1.depth, arm.layer2.depth) + max(
        arm.layer1.link_depth, arm.layer2.link_depth
    )
    r2 = arm.layer2.scissor.total_length + ee + depth
    r0 = (
        arm.layer1.scissor.total_length
        + arm.mount.offset
        + r2
        + math.hypot(arm.table.offset_x, arm.table.offset_y)
    )
    return r0, r2


def motion_bound(arm: ArmDesign, dq) -> np.ndarray:
    """Upper bound (m) of how far any point of the arm moves for a joint change dq (..., 5)."""
    r0, r2 = reach_radii(arm)
    a = np.abs(np.asarray(dq, dtype=float))
    return r0 * a[..., :3].sum(-1) + r2 * a[..., 3:].sum(-1)


def default_check_resolution(arm: ArmDesign) -> float:
    """Half the smallest link width or depth of the two layers, m."""
    sizes = []
    for layer in arm.layers:
        s = layer.scissor.section
        sizes += [v for v in (s.outer_width, s.outer_height) if v is not None]
    return 0.5 * min(sizes)


def densify(arm: ArmDesign, waypoints, resolution: float) -> np.ndarray:
    """Joint postures along the straight segments between waypoints, spaced so that no point
    of the arm moves more than ``resolution`` (m) between two of them. (M, 5)."""
    W = np.asarray(waypoints, dtype=float)
    pieces = [W[:1]]
    for a, b in zip(W[:-1], W[1:], strict=True):
        n = max(1, int(math.ceil(float(motion_bound(arm, b - a)) / resolution)))
        t = np.arange(1, n + 1)[:, None] / n
        pieces.append(a + t * (b - a))
    return np.concatenate(pieces)


class _Batch:
    """A flat batch of joints (B, 5) and the arm's bodies for it at the scene's pose, built
    on first use: the stages of :func:`all_valid` see the same batch, and share them."""

    def __init__(self, arm: ArmDesign, scene: Scene, q: np.ndarray):
        self.arm, self.scene, self.q = arm, scene, q
        self._bodies: ArmBodies | None = None

    @property
    def bodies(self) -> ArmBodies:
        """The arm's bodies for the batch (:func:`~mera.arm.scene.arm_bodies`)."""
        if self._bodies is None:
            self._bodies = arm_bodies(self.arm, self.q, self.scene.pose)
        return self._bodies


def _checks(arm: ArmDesign, scene: Scene):
    """The tests of a valid posture, each a function of a :class:`_Batch` to a batch of
    bool, cheapest and most often failing first: the joint limits, the planes (most of the
    postures a planner tries under a low ceiling hit it; :func:`clear_of_planes`: the bracket
    first, the arm's highest part when it reaches up, from the kinematics alone), the motor
    torques, the moving bodies against every obstacle (the planes' pairs again, the same
    values), then against the vehicle, the table and each other: together every pair of
    :func:`clearances` without the static ones."""

    def free(b: _Batch, obstacles: bool) -> np.ndarray:
        return clearances(
            arm,
            scene,
            b.q,
            include_static=False,
            with_vehicle=not obstacles,
            decide_only=True,
            with_obstacles=obstacles,
            with_self=not obstacles,
            bodies=b.bodies,
        ).collision_free

    return (
        lambda b: within_limits(arm, b.q),
        lambda b: clear_of_planes(arm, scene, b.q, labels=("bracket",)),
        lambda b: clear_of_planes(arm, scene, b.q, bodies=b.bodies),
        lambda b: arm_statics(arm, b.q).within_torque,
        lambda b: free(b, obstacles=True),
        lambda b: free(b, obstacles=False),
    )


def validity(arm: ArmDesign, scene: Scene, joints) -> np.ndarray:
    """Valid postures (joint limits, motor torques, collisions), batch of bool.

    Each test runs only on the postures that passed the ones before (:func:`_checks`): the
    same verdicts as running them all, for the cost of the cheap ones on most rejects."""
    q = np.atleast_2d(np.asarray(joints, dtype=float))
    ok = np.ones(len(q), dtype=bool)
    for check in _checks(arm, scene):
        idx = np.flatnonzero(ok)
        if len(idx) == 0:
            break
        ok[idx] = check(_Batch(arm, scene, q[idx]))
    return ok


def all_valid(arm: ArmDesign, scene: Scene, joints) -> bool:
    """Whether every posture of the batch is valid: ``validity(...).all()``, stopping at the
    first test that one of them fails (a planner's motion is rejected by any posture); the
    tests share the batch's bodies."""
    batch = _Batch(arm, scene, np.atleast_2d(np.asarray(joints, dtype=float)))
    return all(bool(np.all(check(batch))) for check in _checks(arm, scene))


def explain_invalid(arm: ArmDesign, scene: Scene, q) -> str:
    """Why one posture is invalid, for error messages."""
    from .kinematics import describe_violations

    q = np.asarray(q, dtype=float)
    bad = describe_violations(arm, q)
    if bad:
        return "; ".join(bad)
    st = arm_statics(arm, q)
    if not bool(st.within_torque):
        return "a motor is over its continuous torque"
    cl = clearances(arm, scene, q, include_static=False)
    return "collides: " + ", ".join(cl.colliding())


LOCK_MODELS = ("nonlinear", "paper", "none")


#: The postures whose lock margins were already found, per arm and model: a posture checked
#: as the start of one plan (or of the command) is not solved again for the next.
_CHECKED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
#: Postures remembered per arm and model at most.
CHECKED_CAPACITY = 20_000


def lock_margins(arm: ArmDesign, joints, model: str = "nonlinear") -> np.ndarray:
    """Each layer's deformed singularity margin, B + (2,), rad: 180 deg minus the largest
    opening angle of its deformed frame (``model`` ``nonlinear`` or ``paper``, with the
    design's clearance, under the force the layer carries at its tip); 0 where the frame has
    no equilibrium (it locks). A posture already checked for this arm is answered from
    memory (the frame of each posture is solved on its own, so the answer is the same)."""
    if model not in ("nonlinear", "paper"):
        raise MeraError(f"unknown lock model {model!r}: use nonlinear or paper")
    q = np.asarray(joints, dtype=float)
    flat = q.reshape(-1, q.shape[-1])
    memo = _CHECKED.setdefault(arm, {}).setdefault(model, {})
    keys = [row.tobytes() for row in flat]
    missing = [i for i, key in enumerate(keys) if key not in memo]
    if missing:
        if len(memo) + len(missing) > CHECKED_CAPACITY:
            memo.clear()
        found = np.asarray(arm_statics(arm, flat[missing], model).singularity_margin)
        for i, value in zip(missing, found.reshape(len(missing), -1), strict=True):
            memo[keys[i]] = value
    return np.stack([memo[key] for key in keys]).reshape(q.shape[:-1] + (-1,))


def describe_lock(arm: ArmDesign, margins: np.ndarray, model: str) -> str:
    """Which layers of one posture lock, from its :func:`lock_margins` (2,)."""
    from ..deformation.clearance import describe, design_clearance

    layers = [
        f"layer {k + 1} ({describe(design_clearance(layer.scissor))} clearance)"
        for k, layer in enumerate(arm.layers)
        if not margins[k] > 0
    ]
    return (
        " and ".join(layers) + f" has no equilibrium short of the singular posture under "
        f"its load ({model} model): the scissor locks"
    )


@dataclass(frozen=True)
class Plan:
    """A collision-free joint path: ``waypoints`` (K, 5) rad, the planner's simplified path;
    ``checked`` (M, 5) the postures checked at ``check_resolution`` (m) along it;
    ``lock_margin`` (2,) rad, the smallest deformed margin of each layer over the postures of
    the lock check (None without one)."""

    waypoints: np.ndarray
    checked: np.ndarray
    check_resolution: float
    plan_resolution: float
    collision_free: bool
    planner: str
    attempts: int
    lock_model: str = "none"
    lock_margin: np.ndarray | None = None

    def __repr__(self) -> str:
        from ..reprs import short_repr

        return short_repr(
            "Plan",
            planner=self.planner,
            waypoints=len(self.waypoints),
            checked=len(self.checked),
            collision_free=self.collision_free,
            lock_margin_deg=None if self.lock_margin is None else np.degrees(self.lock_margin),
        )


_SEEDED = False

#: RRT-Connect's step as a fraction of the joint box's extent (OMPL's default: 0.2).
RANGE_FRACTION = 0.05


def _seed(seed: int) -> None:
    global _SEEDED
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    if not _SEEDED:  # OMPL takes its seed once, before its first random number generator
        ou.RNG.setSeed(int(seed))
        _SEEDED = True


def _ompl_plan(arm, scene, start, goal, resolution, time_limit, seed):
    from ..extras import require

    require("ompl", "plan", "motion planning (RRT-Connect)")
    from ompl import base as ob
    from ompl import geometric as og

    _seed(seed)
    low, high = joint_bounds(arm)
    space = ob.RealVectorStateSpace(5)
    bounds = ob.RealVectorBounds(5)
    for i in range(5):
        bounds.setLow(i, float(low[i]))
        bounds.setHigh(i, float(high[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    si = setup.getSpaceInformation()

    def to_array(state) -> np.ndarray:
        return np.array([state[i] for i in range(5)])

    def is_valid(state) -> bool:
        return all_valid(arm, scene, to_array(state)[None])

    class BatchMotionValidator(ob.MotionValidator):
        def checkMotion(self, s1, s2):  # noqa: N802 (OMPL's name)
            q = densify(arm, np.stack([to_array(s1), to_array(s2)]), resolution)
            return all_valid(arm, scene, q[1:])

    setup.setStateValidityChecker(is_valid)
    validator = BatchMotionValidator(si)
    si.setMotionValidator(validator)
    a, b = space.allocState(), space.allocState()
    for i in range(5):
        a[i], b[i] = float(start[i]), float(goal[i])
    setup.setStartAndGoalStates(a, b)
    planner = og.RRTConnect(si)
    # short steps: a goal close to an obstacle (the tool over a pipe) sits in a narrow part
    # of the space, which the default step (a fifth of the space's extent) keeps missing
    planner.setRange(RANGE_FRACTION * space.getMaximumExtent())
    setup.setPlanner(planner)
    solved = setup.solve(float(time_limit))
    if not (solved and setup.haveExactSolutionPath()):
        return None
    path = setup.getSolutionPath()
    raw = np.array([to_array(s) for s in path.getStates()])
    # OMPL's own simplification runs for a time budget: its result depended on the machine's
    # speed (3 or 4 waypoints in four runs). The greedy shortcut below is the same every time.
    return shortcut(arm, scene, raw, resolution)


def shortcut(arm: ArmDesign, scene: Scene, waypoints, resolution: float) -> np.ndarray:
    """A joint path with every waypoint it can skip skipped: from each kept waypoint, the
    farthest later one that a straight joint motion reaches collision-free (checked at
    ``resolution``, m, as the planner's motions), in one batch of candidates per waypoint.
    Deterministic: the same path gives the same waypoints.

    Parameters
    ----------
    arm : ArmDesign
        The arm.
    scene : Scene
        The scene.
    waypoints : array_like, shape (K, 5)
        A valid joint path, rad.
    resolution : float
        Largest motion of any point of the arm between two checked postures, m.

    Returns
    -------
    numpy.ndarray, shape (M, 5)
        The kept waypoints (the first and the last among them), M <= K.
    """
    W = np.asarray(waypoints, dtype=float)
    keep, i = [0], 0
    while i < len(W) - 1:
        later = np.arange(len(W) - 1, i + 1, -1)  # the farthest first
        motions = [densify(arm, np.stack([W[i], W[j]]), resolution)[1:] for j in later]
        ok = validity(arm, scene, np.concatenate(motions)) if motions else np.ones(0, bool)
        ends = np.cumsum([len(m) for m in motions])
        reach = [bool(ok[e - len(m) : e].all()) for m, e in zip(motions, ends, strict=True)]
        i = int(later[reach.index(True)]) if any(reach) else i + 1
        keep.append(i)
    return W[keep]


def check_endpoint(
    arm: ArmDesign, scene: Scene, q, label: str, lock_model: str = "nonlinear"
) -> None:
    """Raise MeraError naming the problem if the posture ``q`` (the ``label`` of a motion:
    start or goal) is invalid, or locks under ``lock_model`` (nonlinear, paper or none)."""
    if lock_model not in LOCK_MODELS:
        raise MeraError(f"unknown lock model {lock_model!r}: use {', '.join(LOCK_MODELS)}")
    q = np.asarray(q, dtype=float)
    if not validity(arm, scene, q[None])[0]:
        raise MeraError(f"the {label} posture is not valid: {explain_invalid(arm, scene, q)}")
    if lock_model != "none":
        margins = lock_margins(arm, q, lock_model)
        if not (margins > 0).all():
            raise MeraError(f"the {label} posture locks: {describe_lock(arm, margins, lock_model)}")


def plan_motion(
    arm: ArmDesign,
    scene: Scene,
    start,
    goal,
    *,
    time_limit: float = 10.0,
    seed: int = 1,
    plan_resolution: float = 0.03,
    check_resolution: float | None = None,
    attempts: int = 3,
    lock_model: str = "nonlinear",
    lock_resolution: float = 0.05,
) -> Plan:
    """A collision-free path from ``start`` to ``goal`` (joints, rad) that no layer locks on
    (``lock_model``: nonlinear, paper or none); raise MeraError if the start or the goal is
    invalid or locks (:func:`check_endpoint`), or no path is found within ``time_limit`` (s)
    per attempt."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    fine = default_check_resolution(arm) if check_resolution is None else float(check_resolution)
    check_endpoint(arm, scene, start, "start", "none")
    check_endpoint(arm, scene, goal, "goal", "none")
    if lock_model != "none":  # both ends' frames in one batch
        ends = lock_margins(arm, np.stack([start, goal]), lock_model)
        for label, margins in zip(("start", "goal"), ends, strict=True):
            if not (margins > 0).all():
                raise MeraError(
                    f"the {label} posture locks: {describe_lock(arm, margins, lock_model)}"
                )
    res = max(plan_resolution, fine)
    locked = None
    for attempt in range(1, attempts + 1):
        straight = np.stack([start, goal])
        planner = "ompl.RRTConnect"
        if attempt == 1 and all_valid(arm, scene, densify(arm, straight, fine)):
            waypoints, planner = straight, "straight"  # the straight motion is free
        else:
            waypoints = _ompl_plan(arm, scene, start, goal, res, time_limit, seed)
            gc.collect()  # release OMPL's objects now, not at interpreter exit
        if waypoints is not None:
            waypoints[0], waypoints[-1] = start, goal
            dense = densify(arm, waypoints, fine)
            if all_valid(arm, scene, dense):
                margin = None
                if lock_model != "none":
                    coarse = densify(arm, waypoints, max(lock_resolution, fine))
                    margins = lock_margins(arm, coarse, lock_model)
                    bad = ~(margins > 0).all(axis=-1)
                    if bad.any():
                        locked = (coarse[bad.argmax()], margins[bad.argmax()])
                        seed += 1  # another tree, not the same path again
                        res = max(0.5 * res, fine)
                        continue
                    margin = margins.min(axis=0)
                return Plan(
                    waypoints=waypoints,
                    checked=dense,
                    check_resolution=fine,
                    plan_resolution=res,
                    collision_free=True,
                    planner=planner,
                    attempts=attempt,
                    lock_model=lock_model,
                    lock_margin=margin,
                )
        res = max(0.5 * res, fine)
    if locked is not None:
        q, margins = locked
        raise MeraError(
            f"every motion found in {attempts} attempts passes a posture that locks ("
            + ", ".join(f"{np.degrees(v):.1f}" for v in q)
            + " deg): "
            + describe_lock(arm, margins, lock_model)
        )
    raise MeraError(
        f"no collision-free motion found in {attempts} attempts of {time_limit:g} s "
        "(RRT-Connect); try a longer --time-limit or another IK solution"
    )
