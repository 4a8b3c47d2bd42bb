"""Arm motor torques against virtual work on the whole arm's potential energy."""

from __future__ import annotations

import numpy as np
import pytest

from _arm_reference import potential_energy
from mera.arm.design import MERA, arm_from_dict, resolve_arm
from mera.arm.statics import arm_statics


def _arms():
    a = resolve_arm("mera")
    other = dict(
        MERA,
        mount=dict(MERA["mount"], offset=0.13, mid_direction_deg=-100.0, mass=0.7),
        end_effector={"offset_axial": 0.08, "offset_normal": -0.03, "mass": 0.25},
        payload={"mass": 0.9},
    )
    return [a, arm_from_dict(other)]


def _postures(rng, count):
    q = np.empty((count, 5))
    q[:, 0] = rng.uniform(-3, 3, count)
    for k in range(2):
        delta = rng.uniform(0.4, 2.9, count)
        tilt = rng.uniform(0.5 * delta + 0.02, np.pi - 0.5 * delta - 0.02)
        q[:, 1 + 2 * k], q[:, 2 + 2 * k] = tilt - 0.5 * delta, tilt + 0.5 * delta
    return q


@pytest.mark.parametrize("arm", _arms(), ids=["mera", "variant"])
def test_torques_equal_gradient_of_potential_energy(arm):
    rng = np.random.default_rng(5)
    q = _postures(rng, 12)
    tau = arm_statics(arm, q).motor_torque  # one batch
    h = 1e-6
    for i in range(len(q)):
        grad = np.zeros(5)
        for j in range(5):
            dq = np.zeros(5)
            dq[j] = h
            grad[j] = (potential_energy(arm, q[i] + dq) - potential_energy(arm, q[i] - dq)) / (
                2 * h
            )
        # tau = dPE/dq (all loads are weights); the table's vertical axis carries none
        np.testing.assert_allclose(tau[i], grad, atol=2e-6 * max(1.0, np.abs(grad).max()))


def test_payload_changes_torques_by_its_virtual_work():
    arm = resolve_arm("mera")
    q = _postures(np.random.default_rng(2), 4)
    extra = 0.5
    dtau = (
        arm_statics(arm, q, payload=arm.payload.mass + extra).motor_torque
        - arm_statics(arm, q).motor_torque
    )
    h = 1e-6

    def added_energy(qi):  # the extra payload's potential at the joints qi
        return potential_energy(arm, qi, arm.payload.mass + extra) - potential_energy(arm, qi)

    for i in range(len(q)):
        for j in range(1, 5):
            dq = np.zeros(5)
            dq[j] = h
            slope = (added_energy(q[i] + dq) - added_energy(q[i] - dq)) / (2 * h)
            assert dtau[i, j] == pytest.approx(slope, abs=1e-6)


def test_margins_and_singularity():
    arm = resolve_arm("mera")
    q = _postures(np.random.default_rng(9), 3)
    st = arm_statics(arm, q)
    np.testing.assert_allclose(st.torque_margin, 1 - np.abs(st.motor_torque) / st.torque_limit)
    np.testing.assert_allclose(st.singularity_margin[:, 0], np.pi - (q[:, 2] - q[:, 1]))
    paper = arm_statics(arm, q, deformation="paper")
    np.testing.assert_allclose(paper.motor_torque, st.motor_torque)
    # the deformed frames stay close to the rigid opening angles at these open postures
    assert np.all(np.isfinite(paper.singularity_margin))
    np.testing.assert_allclose(paper.singularity_margin, st.singularity_margin, atol=0.05)


def test_nonlinear_margins_accept_a_hanging_layer_two():
    """Layer 2 hangs below its mount (absolute base-link angles below 0): both deformation
    models evaluate it, and with its light load both stay close to the rigid margin
    180 deg - Delta of each layer."""
    import math

    from mera.arm.design import resolve_arm
    from mera.arm.statics import arm_statics

    arm = resolve_arm("mera")
    joints = np.radians([30.0, 40.0, 100.0, 20.0, 120.0])
    rigid = np.radians([180.0 - 60.0, 180.0 - 100.0])
    for model in ("paper", "nonlinear"):
        margin = np.asarray(arm_statics(arm, joints, deformation=model).singularity_margin)
        assert np.all(np.isfinite(margin))
        np.testing.assert_allclose(margin, rigid, atol=math.radians(1.0))


def test_a_one_segment_layer_that_locks_has_no_margin():
    """A layer of one segment has no crossing opening angle: its deformed margin is the base
    angle's, but 0 where its frame has no equilibrium (the planner's lock check relies on it)."""
    from mera.arm.statics import _deformed_margin
    from mera.deformation.nonlinear import deform_nonlinear
    from mera.design import resolve_design

    one = resolve_design("iros2019").with_changes(scissor={"segments": 1})
    q1 = np.radians(np.array([1.0, 30.0]))
    q2 = np.radians(np.array([179.0, 150.0]))
    load = np.array([[0.0, -9.8], [0.0, -9.8]])
    closed = deform_nonlinear(one, q1, q2, load).closed
    margin = _deformed_margin(one, q1, q2, load, "nonlinear")
    assert not closed[0] and closed[1]
    assert margin[0] == 0.0
    assert margin[1] == pytest.approx(np.pi - (q2[1] - q1[1]))
