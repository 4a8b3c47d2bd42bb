"""Statics (paper eqs. 5-15) against virtual work, link equilibrium and the paper's numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings

from conftest import designs, loads, make_design, postures
from mera.design import GRAVITY
from mera.kinematics import JointPositions, joint_positions, unit
from mera.statics import StaticsResult, segment_lower_forces, solve_statics
from mera.vectors import cross2


def potential_energy(design, q1, q2):
    """Gravity potential of every mass, built here from the geometry alone (complex-safe).

    Each link is a uniform bar between its end joints; joint parts are point masses.
    """
    u1, u2 = unit(q1), unit(q2)
    half_lengths = design.half_lengths
    c = np.concatenate([[0.0], np.cumsum(half_lengths)])

    def y(a, b):  # height of a u1 + b u2
        return a * u1[..., 1] + b * u2[..., 1]

    mu, j = design.mass_per_length, design.joints
    pe = (
        mu * half_lengths[0] * (y(half_lengths[0] / 2, 0) + y(0, half_lengths[0] / 2))
    )  # base links, centroids at mid-length
    n = design.n
    for k in range(1, n + 1):
        upper = half_lengths[k] if k < n else 0.0
        length = half_lengths[k - 1] + upper
        # a_k from D_{k-1} = c_{k-1} u1 + ... : D_{k-1} = (c_{k-1}+l_k) u1 + c_{k-1} u2
        d_lo = (c[k - 1] + half_lengths[k - 1], c[k - 1])
        e_hi = (c[k], c[k] + upper)
        e_lo = (c[k - 1], c[k - 1] + half_lengths[k - 1])
        d_hi = (c[k] + upper, c[k])
        pe += mu * length * 0.5 * (y(*d_lo) + y(*e_hi) + y(*e_lo) + y(*d_hi))
    for k in range(n):
        pe += j.mass_outer * (y(c[k] + half_lengths[k], c[k]) + y(c[k], c[k] + half_lengths[k]))
    for k in range(1, n):
        pe += j.mass_center * y(c[k], c[k])
    pe += j.mass_tip * y(c[n], c[n])
    return GRAVITY * pe


def tip(design, q1, q2):
    return 0.5 * design.total_length * (unit(q1) + unit(q2))


def virtual_work_torques(design, q1, q2, load):
    """tau = dPE/dq - W^T dp_tip/dq (complex-step derivatives) for one posture, N m."""
    h = 1e-30
    W = np.asarray(load)
    expected = []
    for dq in ((1j * h, 0), (0, 1j * h)):
        a, b = q1 + dq[0], q2 + dq[1]
        dpe = np.imag(potential_energy(design, a, b)) / h
        dtip = np.imag(tip(design, a, b)) / h
        expected.append(dpe - W @ dtip)
    return np.array(expected)


@settings(max_examples=150, deadline=None)
@given(design=designs(), posture=postures(min_gap=0.1), load=loads)
def test_torques_equal_virtual_work(design, posture, load):
    """tau = dPE/dq - W^T dp_tip/dq (complex-step derivatives), 1e-9 relative."""
    q1, q2 = posture
    W = np.asarray(load)
    expected = virtual_work_torques(design, q1, q2, W)
    tau = solve_statics(design, q1, q2, W).motor_torque
    scale = max(1.0, float(np.max(np.abs(expected))))
    np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9 * scale)


def link_equilibrium_residuals(design, st, load):
    """Force and moment residual of every rigid link from the reported joint forces."""
    pos, n = st.positions, design.n
    w_outer = np.array([0, -design.joints.mass_outer * GRAVITY])
    mu_g = design.mass_per_length * GRAVITY
    residuals = []

    def check(forces):  # forces: list of (point, force)
        total = sum(f for _, f in forces)
        moment = sum(cross2(p, f) for p, f in forces)
        residuals.append(np.abs(np.append(total, moment)).max())

    origin = pos.C[0]
    for i, (hinge, F) in enumerate(((pos.D[0], st.force_D[0]), (pos.E[0], st.force_E[0]))):
        weight = np.array([0, -mu_g * design.half_lengths[0]])
        centroid = 0.5 * (origin + hinge)
        forces = [(origin, st.reaction_O[i]), (hinge, w_outer - F), (centroid, weight)]
        total = sum(f for _, f in forces)
        moment = sum(cross2(p, f) for p, f in forces) + st.motor_torque[i]
        residuals.append(np.abs(np.append(total, moment)).max())
    for k in range(1, n + 1):
        tip_pin = k == n
        up_a = pos.C[n] if tip_pin else pos.E[k]
        up_b = pos.C[n] if tip_pin else pos.D[k]
        for lower, F_low, upper, F_up, sign in (
            (pos.D[k - 1], st.force_D[k - 1], up_a, None if tip_pin else st.force_E[k], -1),
            (pos.E[k - 1], st.force_E[k - 1], up_b, None if tip_pin else st.force_D[k], +1),
        ):
            weight = np.array([0, -mu_g * np.linalg.norm(upper - lower)])
            forces = [
                (lower, F_low),
                (0.5 * (lower + upper), weight),
                (pos.C[k], sign * st.force_C[k - 1]),
            ]
            if F_up is not None:
                forces.append((upper, w_outer - F_up))
            if sign < 0:  # a_k carries its crossing pin (and at C_n the payload)
                pin = design.joints.mass_tip if tip_pin else design.joints.mass_center
                forces.append((pos.C[k], np.array([0, -pin * GRAVITY])))
                if tip_pin:
                    forces.append((pos.C[k], np.asarray(load, dtype=float)))
            check(forces)
    return np.array(residuals)


@settings(max_examples=80, deadline=None)
@given(design=designs(), posture=postures(min_gap=0.1), load=loads)
def test_every_link_in_equilibrium(design, posture, load):
    st = solve_statics(design, *posture, load)
    scale = max(1.0, np.abs(st.force_C).max(), np.abs(st.force_D).max())
    assert link_equilibrium_residuals(design, st, load).max() < 1e-10 * scale


def test_paper_published_torques(proto):
    """Section V: 9.2 N m (self-weight) and 19 N m (9.8 N payload) at q1 = 5, q2 = 175 deg."""
    q1, q2 = math.radians(5), math.radians(175)
    tau = solve_statics(proto, q1, q2, [[0.0, 0.0], [0.0, -9.8]]).motor_torque
    assert tau[0, 0] == pytest.approx(9.2, rel=0.01) and tau[0, 1] == pytest.approx(-9.2, rel=0.01)
    assert tau[1, 0] == pytest.approx(19.0, rel=0.01) and tau[1, 1] == pytest.approx(
        -19.0, rel=0.01
    )


def test_batch_equals_single_postures(proto):
    rng = np.random.default_rng(1)
    q1 = rng.uniform(0.05, 1.4, 64)
    q2 = q1 + rng.uniform(0.1, 1.6, 64)
    W = rng.normal(0, 5, (64, 2))
    batch = solve_statics(proto, q1, q2, W)
    for i in (0, 17, 63):
        one = solve_statics(proto, q1[i], q2[i], W[i])
        np.testing.assert_allclose(batch.motor_torque[i], one.motor_torque, rtol=1e-13)
        np.testing.assert_allclose(batch.force_C[i], one.force_C, rtol=1e-13, atol=1e-12)


def test_singular_amplification_near_180(proto):
    """Vertical symmetric posture: every joint load is vertical, so the horizontal thrust that
    the links transmit is the vertical load times tan(Delta/2): it diverges at 180 deg while
    the torques (virtual work on a finite potential) stay finite."""
    deltas = np.radians([150.0, 170.0, 178.0, 179.5])
    st = solve_statics(proto, np.pi / 2 - deltas / 2, np.pi / 2 + deltas / 2)
    peak = np.abs(st.force_C).max(axis=(-1, -2))
    np.testing.assert_allclose(
        peak / np.tan(deltas / 2), peak[0] / np.tan(deltas[0] / 2), rtol=1e-9
    )
    assert np.all(np.abs(st.motor_torque) < 10)


def test_symmetric_posture_gives_opposite_torques(proto):
    st = solve_statics(make_design([0.1, 0.2, 0.15]), math.radians(30), math.radians(150))
    assert st.motor_torque[0] == pytest.approx(-st.motor_torque[1], rel=1e-12)


FIELDS = ("motor_torque", "force_D", "force_E", "force_C", "reaction_O")


def _arrays(st):
    return [getattr(st, f) for f in FIELDS] + [st.positions.D, st.positions.E, st.positions.C]


def test_chunks_give_the_single_chunk_answer(monkeypatch):
    """52 postures in chunks of 7 (seven full chunks and a remainder of 3, on the worker
    threads) give the bits of one chunk, and each posture, read across the chunk
    boundaries, is the one that virtual work and every link's equilibrium give."""
    design = make_design([0.1, 0.2, 0.15, 0.12], outer=0.03, center=0.02, tip=0.05)
    rng = np.random.default_rng(14)
    q1 = rng.uniform(0.05, 1.4, 52)
    q2 = q1 + rng.uniform(0.2, 1.6, 52)
    W = rng.normal(0, 5, (52, 2))
    monkeypatch.setattr("mera.statics._CHUNK", 1000)
    whole = solve_statics(design, q1, q2, W)
    monkeypatch.setattr("mera.statics._CHUNK", 7)
    chunked = solve_statics(design, q1, q2, W)
    for a, b in zip(_arrays(whole), _arrays(chunked), strict=True):
        assert a.shape == b.shape
        np.testing.assert_array_equal(a, b)
    ideal = joint_positions(design, q1, q2)  # the positions are those of the kinematics
    for f in "DEC":
        np.testing.assert_array_equal(getattr(chunked.positions, f), getattr(ideal, f))
    for i in (6, 7, 48, 49, 51):  # either side of a boundary, and the remainder
        one = solve_statics(design, q1[i], q2[i], W[i])
        expected = virtual_work_torques(design, q1[i], q2[i], W[i])
        np.testing.assert_allclose(chunked.motor_torque[i], expected, rtol=1e-9, atol=1e-9)
        st_i = StaticsResult(
            positions=JointPositions(*(getattr(chunked.positions, f)[i] for f in "DEC")),
            **{f: getattr(chunked, f)[i] for f in FIELDS},
        )
        scale = max(1.0, np.abs(one.force_C).max(), np.abs(one.force_D).max())
        assert link_equilibrium_residuals(design, st_i, W[i]).max() < 1e-10 * scale


def test_broadcast_inputs_across_chunks(monkeypatch):
    """Angles and loads that broadcast (a column of q1, a row of q2 and of loads, one shared
    load, a scalar angle) give, chunk by chunk, the answer of the explicit batch."""
    design = make_design([0.1, 0.2, 0.15], outer=0.03, center=0.02, tip=0.05)
    q1 = np.radians([10.0, 25.0, 40.0])[:, None]  # (3, 1)
    q2 = np.radians([100.0, 120.0, 150.0, 170.0])  # (4,)
    W = np.array([[0.0, -9.8], [3.0, -1.0], [-2.0, 4.0], [0.0, 0.0]])  # (4, 2)
    monkeypatch.setattr("mera.statics._CHUNK", 5)  # 12 postures: chunks of 5, 5, 2
    cases = [
        ((q1, q2, W), (3, 4)),
        ((q1, q2, (1.0, -9.8)), (3, 4)),
        ((0.3, q2, W), (4,)),
        ((q1[:, 0], 2.9, (0.0, -9.8)), (3,)),
    ]
    for (a, b, w), batch in cases:
        st = solve_statics(design, a, b, w)
        assert st.motor_torque.shape == batch + (2,)
        assert st.force_C.shape == batch + (3, 2) and st.positions.C.shape == batch + (4, 2)
        assert st.reaction_O.shape == batch + (2, 2)
        full = [
            np.ascontiguousarray(np.broadcast_to(v, batch + tail)).reshape((-1,) + tail)
            for v, tail in (
                (np.asarray(a, float), ()),
                (np.asarray(b, float), ()),
                (np.asarray(w, float), (2,)),
            )
        ]
        monkeypatch.setattr("mera.statics._CHUNK", 1000)
        explicit = solve_statics(design, *full)
        monkeypatch.setattr("mera.statics._CHUNK", 5)
        for x, y in zip(_arrays(st), _arrays(explicit), strict=True):
            np.testing.assert_array_equal(x.reshape(y.shape), y)
        torque = st.motor_torque.reshape(-1, 2)
        for i in (0, len(torque) - 1):
            expected = virtual_work_torques(design, full[0][i], full[1][i], full[2][i])
            np.testing.assert_allclose(torque[i], expected, rtol=1e-9, atol=1e-9)


def test_segment_lower_forces_solve_their_equations():
    """eqs. (7)-(8): u x F = M / l for each link; eqs. (5)-(6): F_a + F_b = -S."""
    rng = np.random.default_rng(7)
    angle_a, angle_b = rng.uniform(0.2, 1.2, 20), rng.uniform(1.8, 2.9, 20)
    u_a, u_b = unit(angle_a), unit(angle_b)
    m_a, m_b, S = rng.normal(0, 3, 20), rng.normal(0, 3, 20), rng.normal(0, 10, (20, 2))
    F_a, F_b = segment_lower_forces(u_a, u_b, 0.125, m_a, m_b, S)
    assert F_a.shape == F_b.shape == (20, 2)
    np.testing.assert_allclose(cross2(u_a, F_a), m_a / 0.125, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(cross2(u_b, F_b), m_b / 0.125, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(F_a + F_b, -S, rtol=1e-12, atol=1e-11)
