"""Kinematics (paper eqs. 1-4): closed forms and round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import designs, postures
from mera import kinematics as kin
from mera.errors import PostureError, ReachError
from mera.vectors import cross2


@settings(max_examples=150, deadline=None)
@given(design=designs(), posture=postures())
def test_fk_ik_round_trip(design, posture):
    q1, q2 = posture
    tip = kin.forward_kinematics(design.total_length, q1, q2)
    a, b, ok = kin.inverse_kinematics(design.total_length, tip[0], tip[1])
    assert ok
    assert a == pytest.approx(q1, abs=1e-9) and b == pytest.approx(q2, abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(design=designs(), posture=postures())
def test_tip_is_last_joint_and_links_have_their_lengths(design, posture):
    q1, q2 = posture
    pos = kin.joint_positions(design, q1, q2)
    np.testing.assert_allclose(
        pos.tip, kin.forward_kinematics(design.total_length, q1, q2), atol=1e-12
    )
    # every link a_k runs along u2 and b_k along u1 with lengths l_k + l_{k+1}
    n, lengths = design.n, design.link_lengths
    upper_a = np.vstack([pos.E[1:], pos.C[-1:]])
    upper_b = np.vstack([pos.D[1:], pos.C[-1:]])
    np.testing.assert_allclose(np.linalg.norm(upper_a - pos.D, axis=1), lengths, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(upper_b - pos.E, axis=1), lengths, rtol=1e-12)
    # C_k lies on both links of segment k
    for k in range(1, n + 1):
        for lower, upper in ((pos.D[k - 1], upper_a[k - 1]), (pos.E[k - 1], upper_b[k - 1])):
            assert abs(cross2(upper - lower, pos.C[k] - lower)) < 1e-12


@settings(max_examples=100, deadline=None)
@given(design=designs(), posture=postures())
def test_jacobian_matches_finite_differences_and_closed_form_det(design, posture):
    q1, q2 = posture
    L = design.total_length
    J = kin.tip_jacobian(L, q1, q2)
    h = 1e-20  # complex step: exact derivatives of eqs. (1)-(2)
    num = np.column_stack(
        [
            np.imag(kin.forward_kinematics(L, q1 + 1j * h, q2)) / h,
            np.imag(kin.forward_kinematics(L, q1, q2 + 1j * h)) / h,
        ]
    )
    np.testing.assert_allclose(J, num, rtol=1e-12, atol=1e-14)
    assert np.linalg.det(J) == pytest.approx((L / 2) ** 2 * math.sin(q2 - q1), rel=1e-9, abs=1e-14)


def test_batch_shapes(proto):
    q1 = np.linspace(0.1, 1.0, 7)[:, None]
    q2 = np.linspace(1.5, 3.0, 5)[None, :]
    pos = kin.joint_positions(proto, q1, q2)
    assert pos.D.shape == (7, 5, proto.n, 2) and pos.C.shape == (7, 5, proto.n + 1, 2)
    assert kin.tip_jacobian(proto.total_length, q1, q2).shape == (7, 5, 2, 2)


def test_uniform_node_formulas(proto):
    q1, q2 = math.radians(20), math.radians(130)
    u1, u2 = kin.unit(q1), kin.unit(q2)
    pos = kin.joint_positions(proto, q1, q2)
    half_length = 0.125
    for k in range(proto.n):
        np.testing.assert_allclose(
            pos.D[k], (k + 1) * half_length * u1 + k * half_length * u2, atol=1e-15
        )
        np.testing.assert_allclose(
            pos.E[k], k * half_length * u1 + (k + 1) * half_length * u2, atol=1e-15
        )
        np.testing.assert_allclose(pos.C[k], k * half_length * (u1 + u2), atol=1e-15)


def test_tilt_length_and_inverse(proto):
    tilt, rho = kin.tilt_and_length(proto.total_length, math.radians(5), math.radians(175))
    assert tilt == pytest.approx(math.pi / 2)
    assert rho == pytest.approx(2.0 * math.cos(math.radians(85)))
    q1, q2 = kin.angles_from_tilt_length(proto.total_length, tilt, rho)
    assert (q1, q2) == pytest.approx((math.radians(5), math.radians(175)))


def test_coupled_drive_statements_of_section_two(proto):
    """Section II: turning together doubles the rotation torque; turning apart doubles the
    relative speed."""
    L, delta = proto.total_length, math.radians(120)
    tau = 3.0
    moment, force = kin.coupled_drive_loads(tau, tau, delta, L)
    assert moment == pytest.approx(2 * tau) and force == pytest.approx(0.0)
    w = 0.7
    tilt_rate, delta_rate, _ = kin.coupled_drive_rates(-w, w, delta, L)
    assert delta_rate == pytest.approx(2 * w) and tilt_rate == pytest.approx(0.0)
    tilt_rate, delta_rate, ext = kin.coupled_drive_rates(w, w, delta, L)
    assert tilt_rate == pytest.approx(w) and delta_rate == 0 and ext == 0


@settings(max_examples=60, deadline=None)
@given(
    posture=postures(),
    rates=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    torques=st.tuples(st.floats(-20, 20), st.floats(-20, 20)),
)
def test_coupled_drive_is_power_consistent(proto, posture, rates, torques):
    """Motor power equals tilt-moment power plus extension-force power, and rates invert."""
    q1, q2 = posture
    L, delta = proto.total_length, q2 - q1
    tilt_rate, _, ext_rate = kin.coupled_drive_rates(*rates, delta, L)
    moment, force = kin.coupled_drive_loads(*torques, delta, L)
    # extension rate by differentiating rho = L cos(Delta/2) numerically
    _, rho_a = kin.tilt_and_length(L, q1 + 1e-7 * rates[0], q2 + 1e-7 * rates[1])
    _, rho_b = kin.tilt_and_length(L, q1 - 1e-7 * rates[0], q2 - 1e-7 * rates[1])
    assert ext_rate == pytest.approx((rho_a - rho_b) / 2e-7, rel=1e-5, abs=1e-7)
    power = torques[0] * rates[0] + torques[1] * rates[1]
    assert moment * tilt_rate + force * ext_rate == pytest.approx(power, rel=1e-9, abs=1e-9)
    back = kin.motor_rates_for(tilt_rate, ext_rate, delta, L)
    assert back == pytest.approx(rates, abs=1e-9)


def test_ik_errors_never_nan(proto):
    with pytest.raises(ReachError, match="outside the reachable set"):
        kin.solve_ik(proto, 0.0, 2.5)
    with pytest.raises(ReachError, match="outside the reachable set"):
        kin.solve_ik(proto, 0.0, 0.0)
    with pytest.raises(ReachError, match="max_base_angle"):  # too close: more contracted than 170
        kin.solve_ik(proto, 0.0, 0.1)
    with pytest.raises(ReachError, match="min_base_angle"):  # too far: more extended than 20
        kin.solve_ik(proto, 0.0, 1.99)
    with pytest.raises(ReachError):
        kin.solve_ik(proto, 0.5, -0.5)
    q1, q2 = kin.solve_ik(proto, 0.3, 1.2)
    assert np.isfinite(q1) and np.isfinite(q2)


def test_posture_checks_and_limit_flags(proto):
    with pytest.raises(PostureError):
        kin.check_postures(1.0, 1.0)
    with pytest.raises(PostureError):
        kin.check_postures(np.nan, 1.0)
    with pytest.raises(PostureError):
        kin.check_postures(-0.1, 1.0)
    flags = kin.limit_violations(proto, math.radians(2), math.radians(178))
    assert flags.tolist() == [True, False, False, False]
    assert kin.describe_limit_violations(proto, math.radians(5), math.radians(175)) == []
