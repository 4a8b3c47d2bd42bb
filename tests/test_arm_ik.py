"""Redundant IK: FK o IK round trips, named approaches, and the errors that name a constraint."""

from __future__ import annotations

import math

import numpy as np
import pytest

from _arm_reference import tool_and_approach
from mera.arm.design import resolve_arm
from mera.arm.ik import solve_arm_ik
from mera.arm.kinematics import arm_fk, within_limits
from mera.errors import ReachError

ARM = resolve_arm("mera")


def _random_valid(rng, count):
    """Random postures well inside the joint limits and free of self-collision."""
    from mera.arm.scene import EMPTY_SCENE, clearances
    from mera.arm.statics import arm_statics

    out = []
    while len(out) < count:
        q = np.empty(5)
        q[0] = rng.uniform(-2.5, 2.5)
        for k in range(2):
            delta = rng.uniform(math.radians(40), math.radians(150))
            tilt = rng.uniform(0.5 * delta + 0.1, math.pi - 0.5 * delta - 0.1)
            q[1 + 2 * k], q[2 + 2 * k] = tilt - 0.5 * delta, tilt + 0.5 * delta
        ok = within_limits(ARM, q) and arm_statics(ARM, q).within_torque
        if ok and clearances(ARM, EMPTY_SCENE, q).collision_free:
            out.append(q)
    return np.array(out)


def test_fk_matches_independent_geometry():
    rng = np.random.default_rng(0)
    q = _random_valid(rng, 10)
    pose = (0.7, -0.4, 0.9)
    st = arm_fk(ARM, q, pose)
    for i in range(len(q)):
        tool, approach = tool_and_approach(ARM, q[i], pose)
        np.testing.assert_allclose(st.tool[i], tool, atol=1e-12)
        np.testing.assert_allclose(st.approach[i], approach, atol=1e-12)


def test_round_trips_random_targets_and_approach_vectors():
    rng = np.random.default_rng(1)
    pose = (0.3, 0.2, -0.4)
    for q in _random_valid(rng, 15):
        target, approach = tool_and_approach(ARM, q, pose)
        sol = solve_arm_ik(ARM, target, approach, pose=pose, samples=120)
        assert len(sol.joints) >= 1
        for j in sol.joints:
            tool, app = tool_and_approach(ARM, j, pose)  # independent FK of the returned joints
            assert np.linalg.norm(tool - target) < 1e-6
            assert math.acos(min(1.0, float(app @ approach))) < 1e-6
            assert within_limits(ARM, j)


@pytest.mark.parametrize(
    "approach, vector", [("down", (0, 0, -1)), ("horizontal", None), ("any", None)]
)
def test_named_approaches(approach, vector):
    target = np.array([1.0, 0.5, 1.6])
    sol = solve_arm_ik(ARM, target, approach, samples=80)
    assert len(sol.joints) >= 1
    for j in sol.joints:
        tool, app = tool_and_approach(ARM, j)
        assert np.linalg.norm(tool - target) < 1e-6
        if vector is not None:
            assert math.acos(min(1.0, float(app @ np.array(vector)))) < 1e-6
        if approach == "horizontal":
            assert abs(app[2]) < 1e-9
    # ranked: the scores do not increase
    assert np.all(np.diff(sol.score) <= 1e-12)


def test_errors_name_the_constraint():
    with pytest.raises(ReachError, match="out of reach"):
        solve_arm_ik(ARM, [4.0, 0.0, 1.0], "down")
    with pytest.raises(ReachError, match="not in a vertical plane"):
        solve_arm_ik(ARM, [1.0, 0.0, 1.0], (0.0, 1.0, 0.0))
    with pytest.raises(ReachError, match="torque"):
        solve_arm_ik(
            ARM.model_copy(update={"payload": ARM.payload.model_copy(update={"mass": 30.0})}),
            [1.0, 0.0, 1.5],
            "down",
        )
