"""Rigid-body dynamics of the scissor against independent routes: the statics (gravity), the
kinetic energy sampled from the kinematics' joint positions (M), Lagrange's equations by finite
differences of that energy (velocity terms), the energy balance of a simulated motion, and the
closed form of a one-segment scissor."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from mera.design import GRAVITY
from mera.dynamics import ScissorDynamics
from mera.kinematics import joint_positions, link_polylines
from mera.statics import motor_torques

from conftest import designs, loads, make_design, postures

GAUSS_S, GAUSS_W = np.polynomial.legendre.leggauss(3)  # exact for |v|^2 along a rigid segment


def _sampled_bodies(design, q, payload):
    """Every mass of the scissor from the kinematics alone: (mass, position (2,), link angle
    or None, rotary inertia about the link's own axis) for Gauss points along every link
    piece between consecutive joints, and the joint parts at their joints."""
    pos = joint_positions(design, q[0], q[1])
    mu = design.mass_per_length
    spin = design.material.density * design.section.in_plane_second_moment
    out = []
    for line in link_polylines(pos):
        for p0, p1 in zip(line[:-1], line[1:], strict=True):
            length = float(np.hypot(*(p1 - p0)))
            if length == 0.0:
                continue
            angle = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
            for s, w in zip(GAUSS_S, GAUSS_W, strict=True):
                point = p0 + 0.5 * (1 + s) * (p1 - p0)
                out.append((mu * length * 0.5 * w, point, angle, spin * length * 0.5 * w))
    j = design.joints
    n = design.n
    for k in range(n):
        out.append((j.mass_outer, pos.D[k], None, 0.0))
        out.append((j.mass_outer, pos.E[k], None, 0.0))
    for k in range(1, n):
        out.append((j.mass_center, pos.C[k], None, 0.0))
    out.append((j.mass_tip + payload, pos.C[n], None, 0.0))
    return out


def sampled_mass_matrix(design, q, payload=0.0, h=1e-6):
    """M from T = 1/2 sum m |J qd|^2 + 1/2 I theta_dot^2, with every point's and link's
    Jacobian by central differences of the kinematics."""
    q = np.asarray(q, dtype=float)
    plus = [_sampled_bodies(design, q + h * e, payload) for e in np.eye(2)]
    minus = [_sampled_bodies(design, q - h * e, payload) for e in np.eye(2)]
    M = np.zeros((2, 2))
    for idx, (m, _, angle, inertia) in enumerate(_sampled_bodies(design, q, payload)):
        J = np.stack([(plus[i][idx][1] - minus[i][idx][1]) / (2 * h) for i in range(2)], -1)
        M += m * J.T @ J
        if angle is not None:
            dtheta = np.array([(plus[i][idx][2] - minus[i][idx][2]) / (2 * h) for i in range(2)])
            M += inertia * np.outer(dtheta, dtheta)
    return M + np.eye(2) * (design.motors.rotor_inertia or 0.0)


def sampled_potential(design, q, payload=0.0):
    return GRAVITY * sum(m * p[1] for m, p, _, _ in _sampled_bodies(design, q, payload))


def _with_rotor(design, rotor):
    return design.with_changes(motors={"rotor_inertia": rotor})


@settings(max_examples=40, deadline=None)
@given(design=designs(), posture=postures(), load=loads, payload=st.floats(0.0, 3.0))
def test_gravity_equals_the_statics_holding_torques(design, posture, load, payload):
    dyn = ScissorDynamics.of(design, payload, load)
    q = np.array(posture)
    expected = motor_torques(design, q[0], q[1], np.add(load, (0.0, -payload * GRAVITY)))
    scale = 1.0 + float(np.abs(expected).max())
    np.testing.assert_allclose(dyn.holding_torques(q), expected, rtol=1e-9, atol=1e-10 * scale)
    # and at rest the inverse dynamics is the holding torque
    np.testing.assert_allclose(
        dyn.inverse_dynamics(q, np.zeros(2), np.zeros(2)), expected, rtol=1e-9, atol=1e-10 * scale
    )


def test_gravity_batch_equals_the_statics(proto):
    q1 = np.radians(np.linspace(5, 80, 7))[:, None] * np.ones((1, 3))
    q2 = np.radians(175) - q1 + np.radians([[-20, 0, 20]])
    dyn = ScissorDynamics.of(proto, 1.0)
    q = np.stack([q1, q2], -1)
    np.testing.assert_allclose(
        dyn.holding_torques(q), motor_torques(proto, q1, q2, (0.0, -GRAVITY)), rtol=1e-10
    )


@settings(max_examples=25, deadline=None)
@given(
    design=designs(max_segments=6),
    posture=postures(),
    payload=st.floats(0.0, 2.0),
    rotor=st.floats(0.0, 0.1),
)
def test_mass_matrix_equals_the_sampled_kinetic_energy(design, posture, payload, rotor):
    design = _with_rotor(design, rotor)
    q = np.array(posture)
    M = ScissorDynamics.of(design, payload).mass_matrix(q)
    expected = sampled_mass_matrix(design, q, payload)
    np.testing.assert_allclose(M, expected, rtol=1e-6, atol=1e-9 * np.abs(expected).max())
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_mass_matrix_batch_shape(proto):
    q = np.random.default_rng(1).uniform([0.1, 1.7], [1.4, 3.0], size=(4, 3, 2))
    M = ScissorDynamics.of(proto).mass_matrix(q)
    assert M.shape == (4, 3, 2, 2)
    np.testing.assert_allclose(M[2, 1], sampled_mass_matrix(proto, q[2, 1]), rtol=1e-6)


@pytest.mark.parametrize("payload", [0.0, 1.0])
def test_equation_of_motion_is_lagrange_by_finite_differences(proto, payload):
    """tau = d/dt dT/dqd - dT/dq + dV/dq with T and V from the sampled masses alone."""
    rng = np.random.default_rng(7)
    dyn = ScissorDynamics.of(proto, payload)
    h = 1e-4  # outer step: the inner Jacobians' round-off (1e-10) over h stays below 1e-6
    for _ in range(4):
        q = np.array([rng.uniform(0.1, 1.2), rng.uniform(1.9, 3.0)])
        qd, qdd = rng.normal(size=2) * 2, rng.normal(size=2) * 5
        M = sampled_mass_matrix(proto, q, payload)
        dM = [
            (
                sampled_mass_matrix(proto, q + h * e, payload)
                - sampled_mass_matrix(proto, q - h * e, payload)
            )
            / (2 * h)
            for e in np.eye(2)
        ]
        dV = np.array(
            [
                (
                    sampled_potential(proto, q + h * e, payload)
                    - sampled_potential(proto, q - h * e, payload)
                )
                / (2 * h)
                for e in np.eye(2)
            ]
        )
        ddt_momentum = M @ qdd + sum(dM[k] * qd[k] for k in range(2)) @ qd
        dT_dq = np.array([0.5 * qd @ dM[k] @ qd for k in range(2)])
        expected = ddt_momentum - dT_dq + dV
        np.testing.assert_allclose(
            dyn.inverse_dynamics(q, qd, qdd),
            expected,
            rtol=1e-5,
            atol=1e-6 * np.abs(expected).max(),
        )


def test_energy_balance_along_a_simulated_motion(proto):
    """Forward dynamics under a varying motor torque: T + V gains exactly the motors' work."""
    dyn = ScissorDynamics.of(_with_rotor(proto, 0.02), payload=0.5, load=(2.0, -1.0))
    q0 = np.array(proto.contracted_posture)

    def torque(t, q):
        return dyn.holding_torques(q) + np.array([3.0 * math.sin(3 * t), -2.0 - math.cos(5 * t)])

    def rhs(t, y):
        q, qd = y[:2], y[2:4]
        tau = torque(t, q)
        return np.concatenate([qd, dyn.forward_dynamics(q, qd, tau), [tau @ qd]])

    sol = solve_ivp(
        rhs,
        (0.0, 0.6),
        np.concatenate([q0, [0.0, 0.0, 0.0]]),
        rtol=1e-10,
        atol=1e-12,
        dense_output=True,
    )
    assert sol.success
    q, qd, work = sol.y[:2].T, sol.y[2:4].T, sol.y[4]
    energy = dyn.kinetic_energy(q, qd) + dyn.potential_energy(q)
    assert np.ptp(q[:, 1] - q[:, 0]) > 0.3  # the arm really moved
    np.testing.assert_allclose(energy - energy[0], work, atol=1e-7 * np.abs(work).max())
    # (the forward dynamics is also checked by MuJoCo's simulation of the closed chain,
    # tests/test_mujoco.py; its inverse from the same code would check nothing more)


def test_one_segment_point_mass_closed_form():
    """n = 1 with weightless links and a tip mass m at C_1 = l (u1 + u2):
    T = 1/2 m l^2 (qd1^2 + qd2^2 + 2 cos(q2 - q1) qd1 qd2), V = m g l (sin q1 + sin q2)."""
    m, half_length, rotor = 0.7, 0.3, 0.01
    design = make_design([half_length], density=1e-9, outer=0.0, center=0.0, tip=m).with_changes(
        motors={"rotor_inertia": rotor}
    )
    dyn = ScissorDynamics.of(design)
    q, qd, qdd = np.array([0.4, 2.1]), np.array([1.3, -0.7]), np.array([-2.0, 4.0])
    c, s = math.cos(q[1] - q[0]), math.sin(q[1] - q[0])
    M = m * half_length**2 * np.array([[1.0, c], [c, 1.0]]) + rotor * np.eye(2)
    h = m * half_length**2 * s * np.array([-(qd[1] ** 2), qd[0] ** 2])
    G = m * GRAVITY * half_length * np.cos(q)
    np.testing.assert_allclose(dyn.mass_matrix(q), M, rtol=1e-8)
    np.testing.assert_allclose(dyn.inverse_dynamics(q, qd, qdd), M @ qdd + h + G, rtol=1e-8)


def test_base_link_alone_is_a_bar_about_its_end():
    """One segment without joint parts: base link 1 is a uniform bar turning about O
    (m l^2 / 3 plus its section's rotary inertia); the rest of the frame adds to it."""
    design = make_design([0.2], outer=0.0)
    mu, half_length = design.mass_per_length, 0.2
    bar = (
        mu * half_length * half_length**2 / 3
        + design.material.density * design.section.in_plane_second_moment * half_length
    )
    # base link 1, and tip link b_1 (E_0 -> C_1, parallel to u1: alpha from 0 to l, beta = l),
    # and tip link a_1 (D_0 -> C_1, parallel to u2: alpha = l)
    tip_b = (
        mu * half_length * half_length**2 / 3
        + design.material.density * design.section.in_plane_second_moment * half_length
    )
    tip_a = mu * half_length * half_length**2
    M = ScissorDynamics.of(design).mass_matrix(np.array([0.5, 2.0]))
    rotor = design.motors.rotor_inertia  # the prototype's, reflected
    assert M[0, 0] == pytest.approx(bar + tip_b + tip_a + rotor, rel=1e-12)


def test_friction_adds_the_joint_friction_at_the_motor_rates(proto):
    rough = proto.with_changes(joints={"friction_coefficient": 0.1})
    dyn, smooth = ScissorDynamics.of(rough, 1.0), ScissorDynamics.of(proto, 1.0)
    q, qd, qdd = np.array([0.3, 2.6]), np.array([0.5, -0.5]), np.array([1.0, -1.0])
    from mera.friction import friction_torques

    expected = friction_torques(rough, q[0], q[1], (0.0, -GRAVITY), rates=qd)
    assert np.abs(expected).max() > 0.05
    np.testing.assert_allclose(
        dyn.inverse_dynamics(q, qd, qdd) - smooth.inverse_dynamics(q, qd, qdd), expected, rtol=1e-10
    )
    np.testing.assert_allclose(
        dyn.inverse_dynamics(q, qd, qdd, friction=False),
        smooth.inverse_dynamics(q, qd, qdd),
        rtol=1e-12,
    )
