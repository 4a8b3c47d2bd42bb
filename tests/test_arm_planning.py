"""Planned motions: every checked posture collision-free at a resolution finer than the links,
the trajectory within the motor limits; the shipped pipe-inspection scenario."""

from __future__ import annotations


import numpy as np
import pytest

from _arm_reference import planar, tool_and_approach
from mera.arm.ik import solve_arm_ik
from mera.arm.kinematics import JOINT_NAMES, within_limits
from mera.arm.planning import plan_motion, validity
from mera.arm.scene import arm_bodies, clearances, load_scene, scene_from_dict
from mera.arm.statics import arm_statics
from mera.arm.trajectory import time_parametrize
from mera.examples import example_path

EXAMPLE = example_path("pipe_inspection.toml")


@pytest.fixture(scope="module")
def pipe():
    scene, arm = load_scene(EXAMPLE)
    start = np.array([arm.stowed_joints[k] for k in JOINT_NAMES])
    sol = solve_arm_ik(arm, scene.target.point, scene.target.approach, scene)
    return arm, scene, start, sol


def _check_plan(arm, scene, plan):
    q = plan.checked
    # resolution: between two checked postures no envelope vertex moves by a link width
    link = min(arm.layer1.scissor.section.outer_width, arm.layer2.scissor.section.outer_width)
    verts = np.concatenate(
        [
            arm_bodies(arm, q, scene.pose).bodies[k].vertices
            for k in ("layer1", "layer2", "bracket")
        ],
        axis=1,
    )
    step = np.linalg.norm(np.diff(verts, axis=0), axis=-1).max()
    assert step < link
    # every checked posture: inside the limits, within the torques, collision-free
    assert within_limits(arm, q).all()
    assert arm_statics(arm, q).within_torque.all()
    c = clearances(arm, scene, q)
    assert c.collision_free.all()
    # an independent look at the pipes: no joint of either layer inside a pipe
    for cyl in scene.cylinders:
        axis = np.asarray(cyl.axis) / np.linalg.norm(cyl.axis)
        for qi in q[:: max(1, len(q) // 200)]:
            p1, p2, *_ = planar(arm, qi)
            from _arm_reference import world

            pts = np.array([world(arm, qi, p, scene.vehicle.array) for p in sum(p1 + p2, [])])
            d = pts - np.asarray(cyl.point)
            dist = np.linalg.norm(d - (d @ axis)[:, None] * axis, axis=1)
            assert dist.min() > cyl.radius
    return q


def test_pipe_scenario_reaches_the_target_from_above(pipe):
    arm, scene, start, sol = pipe
    target = np.asarray(scene.target.point)
    plan = plan_motion(arm, scene, start, sol.joints[0], time_limit=5.0)
    assert plan.collision_free
    _check_plan(arm, scene, plan)
    tool, approach = tool_and_approach(arm, plan.waypoints[-1], scene.vehicle.array)
    assert np.linalg.norm(tool - target) < 1e-6
    assert approach @ np.array([0, 0, -1.0]) > 1 - 1e-12  # from above


def test_blocked_straight_motion_is_planned_around(pipe):
    arm, scene, start, sol = pipe
    goal = sol.joints[0]
    # put a box where the straight joint-space motion passes its tool mid-way
    mid = 0.5 * (start + goal)
    tool_mid, _ = tool_and_approach(arm, mid, scene.vehicle.array)
    boxes = [{"name": "blocker", "center": list(tool_mid), "size": [0.12, 0.12, 0.12]}]
    blocked = scene_from_dict(scene.model_dump() | {"boxes": boxes})
    line = start + np.linspace(0, 1, 200)[:, None] * (goal - start)
    assert not validity(arm, blocked, line).all()  # the straight motion is blocked
    plan = plan_motion(arm, blocked, start, goal, time_limit=10.0)
    assert len(plan.waypoints) > 2
    _check_plan(arm, blocked, plan)


def test_trajectory_respects_motor_limits(pipe):
    arm, scene, start, sol = pipe
    waypoints = np.array([start, 0.5 * (start + sol.joints[0]) + [0.3, 0, 0, 0, 0], sol.joints[0]])
    tr = time_parametrize(arm, waypoints, sample_dt=0.005)
    speeds, accels = tr.speed_limit, tr.accel_limit
    # finite differences of the sampled joints (independent of the profile's own rates)
    dt = np.diff(tr.time)
    v = np.diff(tr.joints, axis=0) / dt[:, None]
    assert np.all(np.abs(v) <= speeds * (1 + 1e-9))
    a = np.diff(tr.rates, axis=0) / dt[:, None]
    assert np.all(np.abs(a) <= accels * (1 + 1e-6))
    # passes through the waypoints at rest, ends at the goal
    for w, t in zip(waypoints, tr.waypoint_times, strict=True):
        i = int(np.argmin(np.abs(tr.time - t)))
        np.testing.assert_allclose(tr.joints[i], w, atol=1e-12)
        assert np.abs(tr.rates[i]).max() < 1e-9
    # time-optimal for a synchronised stop-go: the pipe's moves are short (triangles); a long
    # swing of the table alone also cruises at the table's speed limit (a trapezoid)
    _assert_time_optimal(tr, waypoints)
    swing = np.array([start, start + [3.0, 0, 0, 0, 0]])
    _assert_time_optimal(time_parametrize(arm, swing, sample_dt=0.005), swing, cruises=True)


def _assert_time_optimal(tr, waypoints, cruises=False):
    """Each segment lasts the least time of the phase-plane limit curve, and the motor that
    limits reaches its acceleration limit (and its speed limit when the profile cruises)."""
    speeds, accels = tr.speed_limit, tr.accel_limit
    dt = np.diff(tr.time)
    v = np.diff(tr.joints, axis=0) / dt[:, None]
    a = np.diff(tr.rates, axis=0) / dt[:, None]
    for k in range(len(waypoints) - 1):
        d = np.abs(waypoints[k + 1] - waypoints[k])
        T = tr.waypoint_times[k + 1] - tr.waypoint_times[k]
        assert T == pytest.approx(_least_stop_go_time(d, speeds, accels), rel=1e-6)
        sel = (tr.time > tr.waypoint_times[k]) & (tr.time <= tr.waypoint_times[k + 1])
        inside = sel[1:] & sel[:-1]  # finite differences between two samples of the segment
        assert (np.abs(a[inside]) / accels).max() == pytest.approx(1.0, rel=1e-6)
        assert (np.abs(v[inside]) / speeds).max() <= 1 + 1e-9
        if cruises:
            assert (np.abs(v[inside]) / speeds).max() == pytest.approx(1.0, rel=1e-6)


def _least_stop_go_time(d, speeds, accels) -> float:
    """Least time to run s = 0..1 at rest at both ends along q = p + s (q - p), |q - p| = d,
    with every joint within |ds/dt d| <= speed and |d2s/dt2 d| <= accel: the integral of
    ds / (ds/dt) under the phase-plane limit curve min(V, sqrt(2 A s), sqrt(2 A (1 - s)))
    (Bobrow's construction), by quadrature, not the trapezoid's closed form."""
    from scipy.integrate import quad

    moving = d > 0
    V, A = (speeds[moving] / d[moving]).min(), (accels[moving] / d[moving]).min()

    def slowness(s):  # dt/ds on the limit curve
        return 1.0 / min(V, np.sqrt(2 * A * s), np.sqrt(2 * A * (1 - s)))

    half, _ = quad(
        slowness, 0.0, 0.5, points=[min(V * V / (2 * A), 0.5)], epsabs=0.0, epsrel=1e-10, limit=200
    )
    return 2 * half  # the limit curve is symmetric about s = 1/2


# ---- the lock check ---------------------------------------------------------------------------


def _carried_by_layer1(arm) -> float:
    """Weight on layer 1's tip, N, from the masses: layer 2, the bracket, the tool, the payload."""
    from mera.design import GRAVITY

    return GRAVITY * (
        arm.layer2.scissor.total_mass + arm.mount.mass + arm.end_effector.mass + arm.payload.mass
    )


def test_the_prototype_as_layer_1_locks_when_stowed(pipe):
    """With the bare prototype as layer 1 (no stopper), the stowed posture, contracted to 170 deg
    under what layer 1 carries, has no equilibrium at 10 um: the planner refuses to start, and
    the nonlinear model applied to layer 1 alone under the weight it carries agrees."""
    from mera.arm.design import arm_from_dict
    from mera.deformation.nonlinear import deform_nonlinear
    from mera.errors import MeraError

    arm, scene, _, sol = pipe
    data = arm.to_dict()
    data["layer1"]["design"] = "iros2019"
    bare = arm_from_dict(data)
    start = np.array([bare.stowed_joints[k] for k in JOINT_NAMES])
    assert np.degrees(start[2] - start[1]) == pytest.approx(170)
    alone = deform_nonlinear(
        bare.layer1.scissor, start[1], start[2], (0.0, -_carried_by_layer1(bare))
    )
    assert not bool(alone.closed)
    with pytest.raises(MeraError, match="start posture locks: layer 1"):
        plan_motion(bare, scene, start, sol.joints[0], time_limit=5.0)
    # without the check the same request plans (the rigid model sees no problem)
    plan = plan_motion(bare, scene, start, sol.joints[0], time_limit=5.0, lock_model="none")
    assert plan.lock_margin is None and plan.collision_free


def test_planned_path_keeps_every_layer_out_of_the_lock(pipe):
    """The shipped arm (layer 1 stopped at 165 deg): the planned path's smallest deformed margin
    per layer is what the nonlinear model gives on those postures, and it is positive; layer 1
    alone under the weight it carries closes at the stowed posture, and the whole arm's frame
    (with the moment the bracket passes through the differential) gives the start's margin,
    which the path's smallest cannot exceed."""
    from mera.arm.planning import lock_margins
    from mera.deformation.nonlinear import deform_nonlinear

    arm, scene, start, sol = pipe
    plan = plan_motion(arm, scene, start, sol.joints[0], time_limit=5.0)
    assert plan.lock_model == "nonlinear"
    assert (plan.lock_margin > np.radians(5)).all()
    stowed = deform_nonlinear(
        arm.layer1.scissor, start[1], start[2], (0.0, -_carried_by_layer1(arm))
    )
    assert bool(stowed.closed)
    forces_only = np.pi - np.nanmax(stowed.opening_angle)
    at_start = lock_margins(arm, np.asarray(start)[None])[0]
    assert at_start[0] == pytest.approx(forces_only, abs=1e-4)  # the moment's share is small
    assert plan.lock_margin[0] <= at_start[0] + 1e-9  # the stowed start is on the path


def test_staged_validity_is_every_test_at_once(pipe):
    """The planner runs its tests in stages, each on the postures the cheaper ones passed
    (planes first, then the torques, the obstacles, the vehicle and the arm itself): the
    verdicts must be those of every test on every posture, with a box in the scene too."""
    arm, scene, start, sol = pipe
    from mera.arm.kinematics import joint_bounds
    from mera.arm.planning import all_valid

    low, high = joint_bounds(arm)
    rng = np.random.default_rng(7)
    random = low + rng.random((3000, 5)) * (high - low)
    goal = sol.joints[0]
    line = start + np.linspace(0, 1, 400)[:, None] * (goal - start)
    q = np.concatenate([random, line])
    tool_mid, _ = tool_and_approach(arm, 0.5 * (start + goal), scene.vehicle.array)
    boxes = [{"name": "blocker", "center": list(tool_mid), "size": [0.12, 0.12, 0.12]}]
    for sc in (scene, scene_from_dict(scene.model_dump() | {"boxes": boxes})):
        expected = (
            within_limits(arm, q)
            & arm_statics(arm, q).within_torque
            & clearances(arm, sc, q, include_static=False).collision_free
        )
        assert 0 < expected.sum() < len(q)  # both kinds
        assert np.array_equal(validity(arm, sc, q), expected)
        for chunk in np.array_split(np.arange(len(q)), 40):
            assert all_valid(arm, sc, q[chunk]) == bool(expected[chunk].all())
