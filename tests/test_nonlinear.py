"""The large-deflection model (:mod:`mera.deformation.nonlinear`) against independent routes.

Every expected value comes from somewhere else than the solver under test: the OpenSeesPy FEM engine
(linear and corotational, and with its pins seated in their clearance), the paper model's
closed-form bending (eqs. 17-18), the unit-load theorem on rigid-body statics, a hand closure of a
one-segment frame, or the solver's own single-posture runs (batch independence).

The FEM tests are marked ``fem`` and skipped when openseespy cannot be imported, unless
``MERA_REQUIRE_FEM=1`` (then the module fails to import). The other tests always run.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from conftest import make_design, requires_fem_mark, unit_load_clearance_displacement, weightless
from mera.deformation import deform_paper
from mera.deformation.nonlinear import deform_nonlinear
from mera.design import design_from_dict, resolve_design
from mera.analysis.extension import extension_path
from mera.kinematics import unit
from mera.analysis.verdict import judge, simulate_extension
from mera.statics import motor_torques, solve_statics

requires_fem = requires_fem_mark()  # (conftest: skip, or fail under MERA_REQUIRE_FEM=1)

PROTO = resolve_design("iros2019")


def build_and_solve(*args, **kwargs):
    from _opensees_oracle import build_and_solve as solve

    return solve(*args, **kwargs)


def rel(actual, expected) -> float:
    """Vector-norm relative error |actual - expected| / |expected| (last axis)."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    return float(np.linalg.norm(actual - expected) / np.linalg.norm(expected))


def unit_load_lost_motion(design, q1, q2, load, ga) -> np.ndarray:
    """The unit-load theorem's clearance displacement; every pin must carry load."""
    return unit_load_clearance_displacement(
        design, q1, q2, load, ga, require_loaded=True, shared_pins=True
    )


def lost_motion(design, q1, q2, load, ga) -> np.ndarray:
    """Nonlinear tip displacement with clearance minus the same without (the elastic part)."""
    with_gap = deform_nonlinear(design, q1, q2, load, ga)
    no_gap = deform_nonlinear(design, q1, q2, load, 0.0)
    assert np.all(with_gap.closed) and np.all(no_gap.closed)
    return with_gap.tip_displacement - no_gap.tip_displacement


# ---- 1. Ga = 0 against OpenSees corotational --------------------------------------------------

POSTURES_DEG = [
    (5.0, 175.0),
    (10.0, 170.0),
    (20.0, 160.0),
    (45.0, 135.0),
    (75.0, 105.0),
    (20.0, 100.0),
]
POSTURE_IDS = ["contracted", "base160", "base140", "base90", "base30", "tilted"]
LOADS = {"none": (0.0, 0.0), "payload": (0.0, -9.8), "oblique": (3.0, -5.0)}


@functools.lru_cache(maxsize=None)
def nonlinear_batch(load: tuple[float, float]):
    """The six postures as one batch (Ga = 0)."""
    q1, q2 = np.radians(np.array(POSTURES_DEG)).T
    return deform_nonlinear(PROTO, q1, q2, load, 0.0)


@pytest.mark.fem
@requires_fem
@pytest.mark.parametrize("load", LOADS.values(), ids=LOADS.keys())
@pytest.mark.parametrize("index", range(len(POSTURES_DEG)), ids=POSTURE_IDS)
def test_no_clearance_matches_corotational_fem(index, load):
    q1, q2 = np.radians(POSTURES_DEG[index])
    ref = build_and_solve(
        PROTO, q1, q2, load, corotational=True, steps=20, self_weight="nodal", elements_per_half=4
    )
    r = nonlinear_batch(load)
    assert r.closed[index]
    assert rel(r.tip_displacement[index], ref.tip_displacement) < 0.01
    assert rel(r.motor_torque[index], ref.motor_torque) < 0.01


CLEARANCE_CASES = [
    ((5.0, 175.0), (0.0, 0.0), 10e-6),
    ((20.0, 160.0), (0.0, -9.8), 10e-6),
    ((45.0, 135.0), (0.0, -9.8), 10e-6),
    ((60.0, 120.0), (0.0, -9.8), 20e-6),
    ((20.0, 100.0), (3.0, -5.0), 10e-6),
]


@pytest.mark.fem
@requires_fem
@pytest.mark.parametrize(
    "posture,load,ga",
    CLEARANCE_CASES,
    ids=[f"{a:g}-{b:g}_{w[0]:g},{w[1]:g}N_{g * 1e6:g}um" for (a, b), w, g in CLEARANCE_CASES],
)
def test_clearance_matches_corotational_fem_with_seated_pins(posture, load, ga):
    """With clearance in every pin and base bearing, against OpenSees' corotational frame
    whose pins are seated at Ga along their own force directions, found by a fixed point from
    the rigid statics (``_opensees_oracle.solve_with_clearance``, nothing of mera's
    solver). The lost motion (the tip with Ga minus without, each model against itself) and
    the holding torques agree to 0.1%; the contracted posture included, where the clearance
    moves the tip by 21 mm."""
    from _opensees_oracle import solve_with_clearance

    q1, q2 = np.radians(posture)
    fem, _ = solve_with_clearance(
        PROTO, q1, q2, load, ga, self_weight="nodal", pin_stiffness_factor=1e3
    )
    fem0 = build_and_solve(
        PROTO,
        q1,
        q2,
        load,
        corotational=True,
        steps=20,
        self_weight="nodal",
        pin_stiffness_factor=1e3,
        shared_pins=True,
    )
    ours = deform_nonlinear(PROTO, q1, q2, load, ga)
    ours0 = deform_nonlinear(PROTO, q1, q2, load, 0.0)
    assert bool(ours.closed)
    lost_fem = fem.tip_displacement - fem0.tip_displacement
    lost_ours = ours.tip_displacement - ours0.tip_displacement
    assert np.linalg.norm(lost_fem) > 0.5e-3  # the clearance matters here
    assert rel(lost_ours, lost_fem) < 1e-3
    assert rel(ours.motor_torque, fem.motor_torque) < 1e-3


# ---- 2. small loads: the linear limit ---------------------------------------------------------


@pytest.mark.fem
@requires_fem
def test_small_loads_approach_linear_fem():
    """Weight 1e-6 of the prototype's, no joint parts, 1 mN payload: displacements of a few
    micrometres, so the corotational frame must give the linear FEM's tip displacement and
    torques (to 1e-3: the nonlinear model's softer pins are ~4e-4 of it at 170 deg)."""
    tiny = PROTO.with_changes(
        idealised=True,
        material={"density": PROTO.material.density * 1e-6},
        joints={"mass_outer": 0.0, "mass_center": 0.0, "mass_tip": 0.0},
    )
    postures = [(10.0, 170.0), (20.0, 160.0), (45.0, 135.0), (20.0, 100.0)]
    load = (0.0, -1e-3)
    q1, q2 = np.radians(np.array(postures)).T
    r = deform_nonlinear(tiny, q1, q2, load, 0.0)
    assert r.closed.all(), f"no equilibrium found under a 1 mN load: closed = {r.closed}"
    for i in range(len(postures)):
        ref = build_and_solve(tiny, q1[i], q2[i], load, self_weight="nodal")
        assert rel(r.tip_displacement[i], ref.tip_displacement) < 1e-3, postures[i]
        assert rel(r.motor_torque[i], ref.motor_torque) < 1e-3, postures[i]


# ---- 3. the paper model's bending where its assumptions hold ----------------------------------


def axially_rigid(factor: float):
    """The prototype's bending stiffness, ``factor`` times its axial stiffness, no weight."""
    data = PROTO.to_dict()
    data["section"] = {
        "area": PROTO.section.cross_section_area * factor,
        "second_moment": PROTO.section.in_plane_second_moment,
        "outer_width": PROTO.section.outer_width,
        "outer_height": PROTO.section.outer_height,
    }
    data["material"]["density"] = PROTO.material.density / factor * 1e-6
    data["joints"].update(mass_outer=0.0, mass_center=0.0, mass_tip=0.0)
    return design_from_dict(data, source="axially rigid", idealised=True)


@pytest.mark.parametrize("factor", [10.0, 1e4], ids=["EAx10", "EAx1e4"])
def test_matches_paper_bending_when_axially_rigid(factor):
    """No weight, axial compliance negligible, small rotations: the paper's eqs. (17)-(18)
    (overhanging beams, base cantilevers) are then the exact linear bending field. (With the
    prototype's own EA the axial part is ~3 % of the tip deflection, at 10x ~0.3 %.)"""
    design = axially_rigid(factor)
    postures = [(30.0, 150.0), (45.0, 135.0), (60.0, 120.0), (20.0, 100.0)]
    q1, q2 = np.radians(np.array(postures)).T
    load = (3.0, -10.0)
    r = deform_nonlinear(design, q1, q2, load, 0.0)
    paper = deform_paper(design, q1, q2, load, 0.0)
    assert r.closed.all(), f"no equilibrium found: closed = {r.closed}"
    for i in range(len(postures)):
        assert rel(r.tip_displacement[i], paper.tip_displacement[i]) < 0.02, postures[i]


# ---- 4. clearance: unit-load theorem and hand cases -------------------------------------------

# Ten times the aluminium's modulus: elastic rotations small enough that the clearance field is
# the linear one to ~1e-4, the links still soft enough for the solver (see test_stiff_links).
STIFF = 68.6e10


@pytest.mark.parametrize("posture", [(30.0, 150.0), (20.0, 100.0)], ids=["open", "tilted"])
@pytest.mark.parametrize("lengths", [[0.2], [0.15, 0.1, 0.2]], ids=["n1", "n3-nonuniform"])
def test_lost_motion_obeys_unit_load_theorem(lengths, posture):
    design = make_design(lengths, youngs=STIFF, outer=0.02, center=0.01, tip=0.05)
    q1, q2 = np.radians(posture)
    load, ga = np.array([1.5, -9.8]), 1e-7
    expected = unit_load_lost_motion(design, q1, q2, load, ga)
    assert rel(lost_motion(design, q1, q2, load, ga), expected) < 1e-3


def test_single_segment_lost_motion_by_hand():
    """n = 1, weightless, vertical posture, payload only. The tip links are two-force members
    in compression, so every contact is known by hand: the shaft pushes base link 1 along +u2
    (it slides -Ga u2), a_1's hole sits another -Ga u2 from D0 (E0 likewise along u1). At C1
    each link takes half the payload (docs/conventions.md): b_1, compressed by N = |W| / (2
    cos(Delta/2)) along u1, gets W/2 directly, so the pin pushes it with -N u1 - W/2, which is
    horizontal (-x) at this symmetric posture: b_1's hole sits +Ga x from a_1's pin, and the
    tip pin's centre halfway. The rigid closure of the two tip links is then solved by a
    generic root finder."""
    half_length = 0.2
    design = make_design([half_length], youngs=STIFF, outer=0.0, density=1e-30)
    delta = math.radians(120)
    q1, q2 = math.pi / 2 - delta / 2, math.pi / 2 + delta / 2
    u1, u2 = unit(q1), unit(q2)
    load = (0.0, -10.0)

    def by_hand(ga):
        pin = -(-load[1] / (2 * math.cos(delta / 2))) * u1 - 0.5 * np.asarray(load)
        lower_a, lower_b, gap = (
            half_length * u1 - 2 * ga * u2,
            half_length * u2 - 2 * ga * u1,
            -ga * pin / np.linalg.norm(pin),
        )
        tip = fsolve(
            lambda c: [
                np.linalg.norm(c - lower_a) - half_length,
                np.linalg.norm(c + gap - lower_b) - half_length,
            ],
            half_length * (u1 + u2),
            xtol=1e-15,
        )
        return tip + gap / 2 - half_length * (u1 + u2)

    ga = 1e-6
    one, two = lost_motion(design, q1, q2, load, ga), lost_motion(design, q1, q2, load, 2 * ga)
    assert rel(one, by_hand(ga)) < 1e-3
    assert rel(two, by_hand(2 * ga)) < 1e-3
    assert rel(two, 2 * one) < 1e-3  # linear in Ga
    assert one[1] < -2 * ga  # the geometry amplifies it


@pytest.mark.parametrize("posture", [(20.0, 100.0), (60.0, 160.0)], ids=["left", "right"])
def test_lost_motion_reverses_with_the_load(posture):
    """Weightless prototype, 100x stiffer, W = (+-20, 0): every pin force reverses with W, so
    the lost motion is odd in W; each equals the unit-load value for its own load."""
    design = weightless(PROTO).with_changes(idealised=True, material={"youngs_modulus": 68.6e11})
    q1, q2 = np.radians(posture)
    ga = 1e-6
    loads = np.array([[20.0, 0.0], [-20.0, 0.0]])
    with_gap = deform_nonlinear(design, q1, q2, loads, ga)
    no_gap = deform_nonlinear(design, q1, q2, loads, 0.0)
    assert with_gap.closed.all() and no_gap.closed.all()
    plus, minus = with_gap.tip_displacement - no_gap.tip_displacement
    expected_plus = unit_load_lost_motion(design, q1, q2, loads[0], ga)
    expected_minus = unit_load_lost_motion(design, q1, q2, loads[1], ga)
    assert rel(plus, expected_plus) < 1e-3
    assert rel(minus, expected_minus) < 1e-3
    assert rel(-minus, plus) < 1e-3
    # the two tip positions with clearance differ by the elastic difference + 2 x lost motion
    spread = with_gap.tip_displacement[0] - with_gap.tip_displacement[1]
    elastic = no_gap.tip_displacement[0] - no_gap.tip_displacement[1]
    assert rel(spread - elastic, 2 * expected_plus) < 1e-3


def test_stiff_links_converge():
    """Near-rigid links (E = 1e16 Pa): the deflection vanishes and the holding torques are
    the rigid-body ones. A solver whose residual test cannot reach the round-off of E A
    reports "no equilibrium" here."""
    design = make_design([0.2], youngs=1e16, outer=0.02)
    q1, q2 = math.radians(30), math.radians(150)
    r = deform_nonlinear(design, q1, q2, (0.0, -10.0), 0.0)
    assert r.closed, f"no equilibrium for a near-rigid frame (failed_segment {r.failed_segment})"
    np.testing.assert_allclose(
        r.motor_torque, motor_torques(design, q1, q2, (0.0, -10.0)), rtol=1e-6
    )
    assert np.linalg.norm(r.tip_displacement) < 1e-9


# ---- 5. failures and the verdict --------------------------------------------------------------


def test_failed_solve_is_a_result_not_an_exception():
    q1, q2 = PROTO.contracted_posture
    r = deform_nonlinear(PROTO, [q1, math.radians(45)], [q2, math.radians(135)], (0.0, -9.8), 10e-6)
    assert r.closed.tolist() == [False, True]
    assert r.failed_segment.tolist() == [0, -1]  # 0: no stable equilibrium
    assert np.isnan(r.motor_torque[0]).all() and np.isnan(r.tip_displacement[0]).all()
    assert np.isfinite(r.motor_torque[1]).all()
    np.testing.assert_allclose(
        r.rigid_motor_torque,
        motor_torques(PROTO, [q1, math.radians(45)], [q2, math.radians(135)], (0.0, -9.8)),
    )


def test_verdict_no_equilibrium_at_the_contracted_posture():
    v = judge(simulate_extension(PROTO, (0.0, -9.8), 10e-6, points=7))
    assert v.verdict == "no_equilibrium"
    assert v.failure_index == 0
    fp = v.to_dict()["failure_posture"]
    assert fp["q1_deg"] == pytest.approx(5.0) and fp["q2_deg"] == pytest.approx(175.0)


def dense_rigid_peak(design, load, samples: int = 4001) -> tuple[float, float]:
    """Largest |motor torque| of rigid statics (solve_statics itself) over ``samples``
    postures of the vertical extension, and the base angle (deg) where it is."""
    delta = np.radians(
        np.linspace(design.limits.max_base_angle_deg, design.limits.min_base_angle_deg, samples)
    )
    q1, q2 = np.pi / 2 - delta / 2, np.pi / 2 + delta / 2
    load = np.broadcast_to(np.asarray(load, dtype=float), (samples, 2))
    torque = np.abs(solve_statics(design, q1, q2, load).motor_torque).max(axis=-1)
    i = int(np.argmax(torque))
    return float(torque[i]), float(np.degrees(delta[i]))


def test_verdict_extends_summarises_its_simulation():
    v = judge(simulate_extension(PROTO, (0.0, 0.0), 0.0, points=7))
    assert v.verdict == "extends" and v.failure_index is None
    # the self-weight's torque is largest contracted, where the 7-point path starts
    peak, at = dense_rigid_peak(PROTO, (0.0, 0.0))
    assert at == pytest.approx(170.0)
    assert v.peak_rigid_torque == pytest.approx(peak, rel=1e-12)
    # the deformed frame holds more (its sag moves the masses out), still within the motors
    assert peak < v.peak_torque < PROTO.motors.continuous_torque


@pytest.mark.parametrize("model", ["paper", "nonlinear"])
@pytest.mark.parametrize("load", [(6.0, -1.0), (10.0, 0.0)])
def test_verdict_peak_inside_the_path_is_the_dense_maximum(model, load):
    """A side load puts the torque peak inside the path, between the 7 postures: the verdict's
    peak is the maximum of rigid statics sampled at 4001 postures (a frame 1000 times stiffer
    than aluminium, so that the deformation does not move it), not the best of the 7."""
    design = make_design([0.125] * 8, youngs=68.6e9 * 1e3)
    peak, at = dense_rigid_peak(design, load)
    assert 30.0 < at < 160.0  # inside the path
    v = judge(simulate_extension(design, load, 0.0, points=7, model=model))
    assert v.verdict == "extends"
    assert v.peak_torque == pytest.approx(peak, rel=2e-6)
    assert np.abs(v.run.extending_torque).max() < peak * (1 - 1e-3)  # the 7 alone fall short


@pytest.mark.fem
@requires_fem
def test_fem_agrees_with_the_verdicts_peak_on_the_deformed_frame():
    """The deformed prototype's peak (self-weight, Ga = 0) is its contracted holding torque,
    which the corotational FEM gives within 1 %."""
    v = judge(simulate_extension(PROTO, (0.0, 0.0), 0.0, points=7))
    ref = build_and_solve(
        PROTO,
        *PROTO.contracted_posture,
        (0.0, 0.0),
        corotational=True,
        steps=20,
        self_weight="nodal",
    )
    assert v.peak_torque == pytest.approx(np.abs(ref.motor_torque).max(), rel=0.01)


def test_verdict_over_torque_with_payload_and_no_clearance():
    v = judge(simulate_extension(PROTO, (0.0, -9.8), 0.0, points=7))
    assert v.verdict == "over_torque" and v.failure_index == 0


@pytest.mark.fem
@requires_fem
def test_fem_agrees_the_contracted_payload_is_over_torque():
    """1 kg, Ga = 0, contracted: the corotational FEM's holding torque exceeds the 22 N m
    motors too (the rigid statics says 19 N m: the over-torque comes from the deformation)."""
    q1, q2 = PROTO.contracted_posture
    ref = build_and_solve(
        PROTO, q1, q2, (0.0, -9.8), corotational=True, steps=20, self_weight="nodal"
    )
    assert np.abs(ref.motor_torque).max() > PROTO.motors.continuous_torque
    assert np.abs(motor_torques(PROTO, q1, q2, (0.0, -9.8))).max() < 22.0
    r = deform_nonlinear(PROTO, q1, q2, (0.0, -9.8), 0.0)
    assert rel(r.motor_torque, ref.motor_torque) < 0.01


# ---- 6. batch independence --------------------------------------------------------------------


def test_batch_equals_single_postures():
    """Five postures with their own loads, one that has no equilibrium: the batch gives each
    posture exactly what it gets alone (the failing one does not disturb the others)."""
    postures = np.radians(
        [(5.0, 175.0), (10.0, 170.0), (20.0, 160.0), (20.0, 100.0), (60.0, 120.0)]
    )
    loads = np.array([(0.0, -9.8), (0.0, -2.0), (3.0, -5.0), (-20.0, 0.0), (0.0, 0.0)])
    ga = 10e-6
    batch = deform_nonlinear(PROTO, postures[:, 0], postures[:, 1], loads, ga)
    assert batch.closed.tolist() == [False, True, True, True, True]
    for i in range(len(postures)):
        alone = deform_nonlinear(PROTO, postures[i, 0], postures[i, 1], loads[i], ga)
        assert bool(alone.closed) == bool(batch.closed[i])
        if not alone.closed:
            assert np.isnan(batch.tip_displacement[i]).all()
            continue
        assert rel(batch.tip_displacement[i], alone.tip_displacement) < 1e-9
        assert rel(batch.motor_torque[i], alone.motor_torque) < 1e-9


# ---- 7. the bearing pass against the gap continuation ------------------------------------------


def _continuation(design, q1, q2, load, ga, load_steps, gap_steps):
    """The displacement path alone (load ramp at Ga = 0, then the gap opened step by step):
    ``(closed, holding torque, u)``, closed meaning an equilibrium with every segment short of
    180 deg, as :func:`deform_nonlinear` reports it."""
    from mera.deformation.nonlinear import FrameSolver, opening_angles

    q1, q2 = np.atleast_1d(q1), np.atleast_1d(q2)
    loads = np.broadcast_to(np.asarray(load, dtype=float), (len(q1), 2)).copy()
    solver = FrameSolver(design)
    sol = solver._solve_once(q1, q2, loads, ga, load_steps, gap_steps)
    nodes = sol.X + np.nan_to_num(sol.u).reshape(len(q1), -1, 3)[..., :2]
    closed = sol.converged & (opening_angles(solver.frame, nodes) < np.pi).all(axis=1)
    return closed, sol.holding_torque, sol.u


@pytest.mark.parametrize(
    "load,ga", [((0.0, 0.0), 10e-6), ((0.0, -9.8), 5e-6), ((0.0, -19.6), 10e-6)]
)
def test_bearing_pass_finds_the_continuations_equilibria(load, ga):
    """On the prototype's extension path the fast path (pin forces as unknowns, the whole gap
    at once) closes exactly where following the gap open in 32 steps does, with the same
    holding torques; the loaded paths include postures that fold."""
    q1, q2 = extension_path(PROTO, 40, cluster=True)
    fast = deform_nonlinear(PROTO, q1, q2, load, ga)
    closed, torque, _ = _continuation(PROTO, q1, q2, load, ga, 8, 32)
    assert fast.closed.tolist() == closed.tolist()
    if load[1] != 0:
        assert not closed.all()  # the lock is part of the comparison
    assert np.abs(fast.motor_torque[closed] - torque[closed]).max() < 1e-5


def test_bearing_pass_solves_a_posture_that_needs_a_fine_continuation():
    """A near-fold posture (six 0.27 m segments tilted 40 deg, 2.2 kg off-axis, Ga = 20 um)
    where an 8-step gap continuation stalls: the bearing pass finds the stable equilibrium
    that a 64-load-step, 128-gap-step continuation reaches."""
    design = make_design([0.2716] * 6, density=2903.0, outer=0.0987, center=0.0195, tip=0.0249)
    q1, q2 = extension_path(design, 30, tilt=np.radians(39.78), cluster=True)
    q1, q2, load, ga = q1[5], q2[5], (12.86, -18.21), 20e-6
    fast = deform_nonlinear(design, q1, q2, load, ga)
    closed, torque, _ = _continuation(design, q1, q2, load, ga, 64, 128)
    assert bool(fast.closed) and bool(closed[0])
    assert rel(fast.motor_torque, torque[0]) < 1e-7


# ---- 8. one solver shared by threads -----------------------------------------------------------


def _shared_solver_jobs():
    """Eight different solves (batch sizes 3 to 10, loads, clearances 0 to 50 um), among them
    contracted loaded postures that go down the retry and the continuation rescue (a solve
    nested in the solve)."""
    jobs = []
    for k, (load, ga) in enumerate(
        [
            ((0.0, 0.0), 0.0),
            ((0.0, -9.8), 10e-6),
            ((3.0, -19.6), 50e-6),
            ((0.0, -40.0), 20e-6),
            ((-5.0, 0.0), 5e-6),
            ((0.0, -9.8), 0.0),
            ((0.0, -30.0), 50e-6),
            ((2.0, -2.0), 1e-6),
        ]
    ):
        q1, q2 = extension_path(PROTO, 3 + k, tilt=np.radians(70.0 + 5 * k), cluster=True)
        jobs.append((q1, q2, np.tile(load, (len(q1), 1)), ga))
    return jobs


def _same_solution(a, b) -> bool:
    return a.iterations == b.iterations and all(
        np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True)
        for name in ("X", "u", "holding_torque", "pin_displacement", "converged", "load_factor")
    )


def test_shared_solver_is_reentrant_across_threads():
    """One FrameSolver solving eight different batches from four threads at once gives every
    batch bit for bit what a solver of its own gives it alone: no call sees another's state.
    (The switch interval is cut to 1 us so that the threads interleave inside the Newton
    iterations.) The solver refuses new attributes, so no method can keep scratch state."""
    import sys
    from concurrent.futures import ThreadPoolExecutor

    from mera.deformation.nonlinear import FrameSolver

    jobs = _shared_solver_jobs()
    alone = [FrameSolver(PROTO).solve(*job) for job in jobs]
    # the jobs cover every path of solve(): a lock the rescue cannot lift, and the retries
    assert any(not s.converged.all() for s in alone) and any(s.converged.all() for s in alone)
    shared = FrameSolver(PROTO)
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        with ThreadPoolExecutor(max_workers=4) as pool:
            together = list(pool.map(lambda job: shared.solve(*job), jobs * 2))
    finally:
        sys.setswitchinterval(interval)
    for k, solution in enumerate(together):
        assert _same_solution(solution, alone[k % len(jobs)]), f"job {k % len(jobs)}"
    with pytest.raises(AttributeError):
        shared.scratch = 0.0


def test_shared_solver_critical_values_across_threads():
    """The continuation (mera.analysis.critical) on one shared FrameSolver, four threads at once,
    gives the critical clearance and the limit payload of every posture exactly as one call at a
    time does: a path and its continuation keep their states in their own run."""
    import sys
    from concurrent.futures import ThreadPoolExecutor

    from mera.analysis.critical import critical_clearance, limit_payload
    from mera.deformation.nonlinear import FrameSolver

    q1, q2 = np.radians([60.0, 45.0, 80.0]), np.radians([120.0, 140.0, 100.0])
    tasks = [
        (critical_clearance, (q1, q2, (0.0, -9.8)), {}),
        (limit_payload, (q1, q2, (0.0, -9.8)), {"clearance": 10e-6}),
    ]

    def run(task, solver):
        values = task[0](PROTO, *task[1], solver=solver, **task[2])
        none_nan = [np.nan if v.critical is None else v.critical for v in values]
        torques = [[np.nan, np.nan] if v.torque is None else v.torque for v in values]
        return [v.kind for v in values], np.array(none_nan), np.array(torques)

    alone = [run(task, FrameSolver(PROTO)) for task in tasks]
    kinds = {kind for values in alone for kind in values[0]}
    assert "fold" in kinds and len(kinds) > 1  # located limits and other outcomes
    shared = FrameSolver(PROTO)
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        with ThreadPoolExecutor(max_workers=4) as pool:
            together = list(pool.map(lambda task: run(task, shared), tasks * 2))
    finally:
        sys.setswitchinterval(interval)
    for k, (kind, critical, torque) in enumerate(together):
        expected = alone[k % len(tasks)]
        assert kind == expected[0], f"task {k % len(tasks)}"
        assert np.array_equal(critical, expected[1], equal_nan=True), f"task {k % len(tasks)}"
        assert np.array_equal(torque, expected[2], equal_nan=True), f"task {k % len(tasks)}"


def test_frame_scatter_sums_as_the_sparse_product():
    """frame.Scatter replaces the 0/1 sparse matrices of the assembly: it must give the
    sparse product's sums bit for bit (the same order of additions), NaN and -0.0 included."""
    from scipy import sparse

    from mera.arm.design import resolve_arm
    from mera.deformation.nonlinear import FrameSolver

    rng = np.random.default_rng(3)
    arm = resolve_arm("mera")
    for design in (resolve_design("iros2019"), arm.layer2.scissor):
        for per_half in (1, 2):
            solver = FrameSolver(design, per_half)
            frame = solver.frame
            for scatter in (frame.assemble_force, frame.assemble_tangent, solver._assemble_free):
                A = sparse.csr_matrix(
                    (np.ones(len(scatter.source)), (scatter.source, scatter.target)),
                    shape=(scatter.n_sources, scatter.n_targets),
                )
                for batch in (1, 17):
                    X = rng.standard_normal((batch, scatter.n_sources))
                    X *= 10.0 ** rng.integers(-8, 8, X.shape)
                    X[X > 1e6] = -0.0
                    X[0, :2] = np.nan
                    ref, new = (A.T @ X.T).T, scatter.add(X)
                    assert np.array_equal(ref, new, equal_nan=True)
                    assert np.array_equal(np.signbit(ref), np.signbit(new))
