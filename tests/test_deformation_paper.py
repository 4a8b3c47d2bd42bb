"""The paper's deformation model (eqs. 16-23) against the unit-load theorem and hand cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from _beam_reference import cantilever_tip_compliance, overhang_tip_compliance
from conftest import (
    assert_paper_clearance_obeys_unit_load,
    make_design,
    require_opensees,
    rigid_linked,
    weightless,
)
from mera.deformation import deform_paper
from mera.deformation.paper import (
    cantilever_deflection,
    clearance_shift,
    normal_load,
    overhang_deflection,
)
from mera.kinematics import unit
from mera.statics import solve_statics


POSTURES = [(5.0, 175.0), (30.0, 150.0), (20.0, 100.0), (60.0, 120.0)]


@pytest.mark.parametrize("q1d,q2d", POSTURES)
@pytest.mark.parametrize("lengths", [[0.125] * 8, [0.1, 0.15, 0.12, 0.2], [0.2]])
def test_clearance_field_obeys_unit_load_theorem(q1d, q2d, lengths):
    """Rigid links, small clearance: e . d_tip = -sum_j F_unit_j . g_j over every pin
    (g_j: forward link relative to back link; shaft reactions at O), the linear regime in which
    each loaded pin takes up Ga along its force."""
    assert_paper_clearance_obeys_unit_load(rigid_linked(lengths), q1d, q2d, 1e-9)


@pytest.mark.parametrize("q1d,q2d", POSTURES)
@pytest.mark.parametrize("lengths", [[0.125] * 8, [0.1, 0.15, 0.12, 0.2]])
def test_bending_field_obeys_maxwell_betti(q1d, q2d, lengths):
    """No clearance, stiff links: e . d_tip = sum_k c_k P_unit_k P_real_k, with c_k the
    compliance of each overhang (eq. 17) or base cantilever (eq. 18) and P the load normal to
    the link at its bent end, from the unit-load and the real statics."""
    design = make_design(lengths, youngs=68.6e9 * 1e6)
    q1, q2 = math.radians(q1d), math.radians(q2d)
    W = np.array([-2.0, -9.8])
    real = solve_statics(design, q1, q2, W)
    moved = deform_paper(design, q1, q2, W, clearance=0.0)
    half_lengths, ei = design.half_lengths, design.bending_stiffness
    # the base links as cantilevers, link k's overhang l_(k+1) beyond its span l_k, each
    # solved as a beam (not eqs. 17-18's closed forms)
    compliance = np.array(
        [cantilever_tip_compliance(half_lengths[0], ei)]
        + [
            overhang_tip_compliance(half_lengths[k], half_lengths[k + 1], ei)
            for k in range(design.n - 1)
        ]
    )
    n1, n2 = unit(q1 + np.pi / 2), unit(q2 + np.pi / 2)
    for e in (np.array([1.0, 0.0]), np.array([0.0, 1.0])):
        probe = solve_statics(weightless(design), q1, q2, e)
        total = 0.0
        for back_unit, back_real, normal in (
            (probe.back_link_force_D(weightless(design)), real.back_link_force_D(design), n1),
            (probe.back_link_force_E(weightless(design)), real.back_link_force_E(design), n2),
        ):
            total += np.sum(compliance * (back_unit @ normal) * (back_real @ normal))
        assert moved.tip_displacement @ e == pytest.approx(total, rel=1e-4, abs=1e-16)


@pytest.mark.parametrize("span, overhang", [(0.2, 0.1), (0.125, 0.125), (0.1, 0.15), (0.15, 0.02)])
def test_bending_formulas_equal_a_beam_solution(span, overhang):
    """Eq. (17) (overhanging beam, load at the free end) and eq. (18) (cantilever) against an
    Euler-Bernoulli beam solved by finite elements (tests/_beam_reference.py)."""
    for load, ei in ((10.0, 500.0), (-3.0, 2.0)):
        assert overhang_deflection(load, span, overhang, ei) == pytest.approx(
            load * overhang_tip_compliance(span, overhang, ei), rel=1e-10
        )
        assert cantilever_deflection(load, overhang, ei) == pytest.approx(
            load * cantilever_tip_compliance(overhang, ei), rel=1e-10
        )
    # with no overhang the end is on the support and does not move (tip links)
    assert overhang_deflection(10.0, span, 0.0, 500.0) == 0.0


def test_beam_reference_against_textbook():
    """The reference beam itself: the textbook cantilever P L^3 / (3 E I), and the overhang
    whose span shrinks to nothing (the close supports clamp it: a cantilever of the overhang)."""
    assert cantilever_tip_compliance(0.5, 2.0) == pytest.approx(0.5**3 / (3 * 2.0), rel=1e-12)
    assert overhang_tip_compliance(1e-5, 0.3, 2.0) == pytest.approx(0.3**3 / (3 * 2.0), rel=1e-3)


@pytest.mark.fem
def test_beam_reference_against_opensees():
    """The reference's overhanging beam against OpenSees' elastic beam elements."""
    require_opensees()
    import openseespy.opensees as ops

    span, overhang, ei = 0.125, 0.1, 68.6e9 * 2.5e-9
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    xs = np.concatenate([np.linspace(0, span, 5), span + np.linspace(0, overhang, 5)[1:]])
    for i, x in enumerate(xs):
        ops.node(i + 1, float(x), 0.0)
    ops.fix(1, 1, 1, 0)
    ops.fix(5, 0, 1, 0)  # the second support: a roller
    ops.geomTransf("Linear", 1)
    for i in range(len(xs) - 1):
        ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, 1.0, 68.6e9, 2.5e-9, 1)
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(len(xs), 0.0, 1.0, 0.0)
    for step in (
        ("system", "BandGeneral"),
        ("numberer", "Plain"),
        ("constraints", "Plain"),
        ("integrator", "LoadControl", 1.0),
        ("algorithm", "Linear"),
        ("analysis", "Static"),
    ):
        getattr(ops, step[0])(*step[1:])
    assert ops.analyze(1) == 0
    fem = ops.nodeDisp(len(xs), 2)
    ops.wipe()
    assert overhang_tip_compliance(span, overhang, ei) == pytest.approx(fem, rel=1e-9)


def test_equation_functions_closed_forms():
    # eq. (16): a force along the link has no normal part; a normal one is taken whole
    u = unit(0.3)
    assert normal_load(5 * u, u) == pytest.approx(0.0, abs=1e-14)
    assert normal_load(5 * unit(0.3 + np.pi / 2), u) == pytest.approx(5.0)
    # eqs. (20)-(21): Ga along the force direction, none without force
    np.testing.assert_allclose(clearance_shift(np.array([3.0, 4.0]), 1e-5), [6e-6, 8e-6])
    np.testing.assert_allclose(clearance_shift(np.zeros(2), 1e-5), [0, 0])


def test_single_segment_lost_motion_by_hand():
    """n = 1, weightless rigid links, vertical posture, payload only. The tip links are
    two-force members, so every pin force direction is known by hand; the closure is then
    solved here by a generic root finder instead of the model's two-circle formula."""
    from scipy.optimize import fsolve

    half_length, ga = 0.2, 1e-4
    design = make_design([half_length], youngs=1e30, outer=0.0, density=1e-30)
    delta = math.radians(120)
    q1, q2 = math.pi / 2 - delta / 2, math.pi / 2 + delta / 2
    u1, u2 = unit(q1), unit(q2)
    r = deform_paper(design, q1, q2, (0.0, -10.0), clearance=ga)
    # The tip link D0-C1 (along u2) is in compression: it pushes base link 1 along -u2, so
    # base link 1 slides by Ga along -u2 on the shaft and the tip link's hole another Ga.
    lower_a = half_length * u1 - 2 * ga * u2
    lower_b = half_length * u2 - 2 * ga * u1
    # b_1 (along u1) is a two-force member in compression: a_1 pushes it at C1 along -u1,
    # so b_1's hole sits Ga along +u1 from a_1's pin.
    gap = ga * u1
    c_guess = half_length * (u1 + u2)
    c_a = fsolve(
        lambda c: [
            np.linalg.norm(c - lower_a) - half_length,
            np.linalg.norm(c + gap - lower_b) - half_length,
        ],
        c_guess,
        xtol=1e-14,
    )
    # the tip is the tip pin's centre, midway between a_1's pin and b_1's hole
    np.testing.assert_allclose(r.positions.C[-1], c_a + gap / 2, atol=1e-12)
    assert r.tip_displacement[1] < -2 * ga  # the lost motion is amplified by the geometry


def test_no_load_no_clearance_no_motion(proto):
    design = weightless(proto)
    r = deform_paper(design, math.radians(20), math.radians(150), (0.0, 0.0), clearance=0.0)
    np.testing.assert_allclose(r.tip_displacement, 0.0, atol=1e-15)
    assert np.allclose(np.degrees(r.opening_angle), 130.0)


def test_large_clearance_drives_a_segment_past_180(proto):
    """A gap far beyond the bearing data opens the top segments to 180 deg: the frame does not
    close, and the result says where."""
    r = deform_paper(proto, math.radians(5), math.radians(175), (0.0, -9.8), clearance=2e-4)
    assert not r.closed
    assert 1 <= r.failed_segment <= proto.n
    assert np.isnan(r.positions.tip).all()


def test_opening_angles_grow_towards_the_tip(proto):
    """The paper's observation: the upper segments are the ones that approach 180 deg."""
    r = deform_paper(proto, math.radians(5), math.radians(175), (0.0, 0.0), clearance=10e-6)
    assert np.all(np.diff(r.opening_angle) > 0)
    assert np.all(r.opening_angle > math.radians(170))
