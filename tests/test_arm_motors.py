"""The arm's motors along a trajectory: trapezoid accelerations, the checks per motor group,
the time-optimal timing of a path (re-checked by the arm's own dynamics), and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import assert_user_error, run_cli

from mera.arm.design import resolve_arm
from mera.arm.dynamics import ArmDynamics
from mera.arm.motors import arm_motor_runs, motor_groups, optimal_trajectory
from mera.arm.statics import arm_statics
from mera.arm.trajectory import time_parametrize
from mera.motors import torque_bounds
from mera.analysis.timing import toppra_available

needs_toppra = pytest.mark.skipif(not toppra_available(), reason="toppra not installed")

WAYPOINTS = np.radians([[0, 7.5, 172.5, 5, 175], [40, 22, 81, 7, 160], [10, 40, 110, 20, 120]])


@pytest.fixture(scope="module")
def arm():
    return resolve_arm("mera")


def test_trapezoid_accelerations_are_the_derivative_of_the_rates(arm):
    tr = time_parametrize(arm, WAYPOINTS, sample_dt=0.001)
    dt = np.diff(tr.time)
    numeric = np.diff(tr.rates, axis=0) / dt[:, None]
    mid = 0.5 * (tr.accelerations[1:] + tr.accelerations[:-1])
    smooth = np.all(np.abs(np.diff(tr.accelerations, axis=0)) < 1e-12, axis=1)  # no ramp change
    np.testing.assert_allclose(numeric[smooth], mid[smooth], atol=1e-8)
    assert np.all(np.abs(tr.accelerations) <= tr.accel_limit * (1 + 1e-9))
    assert np.any(np.isclose(np.abs(tr.accelerations).max(axis=0), tr.accel_limit, rtol=1e-9))


def test_motor_runs_use_the_dynamics_and_hold_gravity_at_rest(arm):
    tr = time_parametrize(arm, WAYPOINTS)
    runs = arm_motor_runs(arm, tr)
    holding = arm_statics(arm, tr.joints[0]).motor_torque
    np.testing.assert_allclose(runs["layer1"].torque[0], holding[1:3], rtol=1e-9)
    np.testing.assert_allclose(runs["layer2"].torque[0], holding[3:5], rtol=1e-9)
    tau = ArmDynamics.of(arm).inverse_dynamics(tr.joints, tr.rates, tr.accelerations)
    np.testing.assert_allclose(runs["table"].torque[:, 0], tau[:, 0], rtol=1e-12)
    assert np.abs(runs["table"].torque).max() > 0.01  # the yaw moves: the table works
    assert "no torque_constant: current not checked" in runs["table"].not_checked


@needs_toppra
def test_optimal_trajectory_keeps_every_limit_and_rides_one(arm):
    tr = optimal_trajectory(arm, WAYPOINTS)
    np.testing.assert_allclose(tr.joints[-1], WAYPOINTS[-1], atol=1e-9)
    assert np.all(np.abs(tr.rates) <= tr.speed_limit * (1 + 1e-9))
    assert np.all(np.abs(tr.accelerations) <= tr.accel_limit * (1 + 1e-6))
    tau = ArmDynamics.of(arm).inverse_dynamics(tr.joints, tr.rates, tr.accelerations)
    groups = motor_groups(arm)
    use = []
    for seg in range(len(WAYPOINTS) - 1):
        inside = (tr.time > tr.waypoint_times[seg]) & (tr.time <= tr.waypoint_times[seg + 1])
        step = WAYPOINTS[seg + 1] - WAYPOINTS[seg]
        for name, cols in (("layer1", [1, 2]), ("layer2", [3, 4])):
            lower, upper = torque_bounds(
                groups[name], np.broadcast_to(step[cols], (inside.sum(), 2))
            )
            ratio = np.maximum(tau[inside][:, cols] / upper, tau[inside][:, cols] / lower)
            assert ratio.max() <= 1.0 + 1e-3, name
            use.append(ratio.max())
    speed_use = (np.abs(tr.rates) / tr.speed_limit).max()
    accel_use = (np.abs(tr.accelerations) / tr.accel_limit).max()
    assert max(max(use), speed_use, accel_use) >= 0.99 * 0.999
    runs = arm_motor_runs(arm, tr)
    assert all(not set(r.exceeded) - {"continuous_torque"} for r in runs.values())


def _plan(capsys, *extra):
    code, out, err = run_cli(
        capsys, "arm", "plan", "--scene", "src/mera/examples/pipe_inspection.toml", "--json", *extra
    )
    assert code == 0, err
    return json.loads(out)


@needs_toppra
def test_plan_with_dynamics_and_optimal_timing(capsys):
    trapezoid = _plan(capsys, "--dynamics")
    optimal = _plan(capsys, "--dynamics", "--timing", "optimal")
    dyn = trapezoid["dynamics"]
    assert set(dyn["groups"]) == {"table", "layer1", "layer2"}
    # the trapezoids ignore inertia: layer 1 breaks its current limit early on
    assert "layer1.current_limit" in dyn["exceeded"]
    assert optimal["timing"] == "optimal"
    assert optimal["dynamics"]["verdict"] == "within every limit checked" or set(
        optimal["dynamics"]["exceeded"]
    ) <= {"layer1.continuous_torque", "layer2.continuous_torque"}
    assert optimal["waypoints"][-1]["time_s"] == pytest.approx(optimal["duration_s"])


def test_plan_rejects_an_unknown_timing(capsys):
    assert_user_error(
        *run_cli(
            capsys,
            "arm",
            "plan",
            "--scene",
            "src/mera/examples/pipe_inspection.toml",
            "--timing",
            "fast",
        )
    )
