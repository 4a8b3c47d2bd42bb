"""Natural frequencies of the scissor about its deformed equilibrium (issue 24, item 3):
against OpenSees' eigen analysis of the same frame at Ga = 0 (corotational: the dead load's
geometric stiffness), the rigid-body content of the mass matrix, the fall towards zero at the
lock, the damped decay, and `mera modes`."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import assert_user_error, make_design, require_opensees, run_cli

from mera.analysis.critical import critical_clearance
from mera.design import GRAVITY
from mera.deformation.modes import (
    assembled_mass,
    natural_frequencies,
    node_masses,
    settle_time,
)
from mera.deformation.nonlinear import FrameSolver

POSTURES = [(5.0, 175.0, 0.0), (40.0, 140.0, 1.0), (80.0, 100.0, 1.0), (30.0, 110.0, 0.5)]


@pytest.mark.fem
@pytest.mark.parametrize("q1, q2, payload", POSTURES)
def test_frequencies_agree_with_opensees_eigen(proto, q1, q2, payload):
    """The same frame (4 elements per portion, pins 1e3 E A / h, self-weight at the element
    ends, the motors holding the base links) in OpenSees: static analysis on corotational
    beams, then its eigen analysis with consistent element masses and the joint parts and
    payload as nodal masses. The four lowest frequencies agree within 1 % (in fact 1e-4)."""
    require_opensees()  # (importorskip misses its RuntimeError without libblas3/liblapack3)
    oracle = pytest.importorskip("_opensees_oracle")
    a, b = math.radians(q1), math.radians(q2)
    fem = oracle.build_and_solve(
        proto, a, b, (0.0, -payload * GRAVITY), corotational=True, steps=4,
        pin_stiffness_factor=1e3, self_weight="nodal", modes=4, tip_mass=payload,
        tolerance=1e-10,
    )  # fmt: skip
    ours = natural_frequencies(
        proto, a, b, clearance=0.0, payload=payload, count=4, solver=FrameSolver(proto, 4)
    )
    np.testing.assert_allclose(ours.frequencies_hz[0], fem.frequencies_hz, rtol=1e-3)
    # the tip's motion in each mode, up to sign and scale
    shapes = ours.shapes[0].reshape(4, -1, 3)
    ours_tip = 0.5 * sum(shapes[:, node, :2] for node in ours.frame.tip_nodes)  # the pin centre
    for k, theirs in enumerate(np.array(fem.tip_modes)):
        if np.linalg.norm(theirs) < 1e-6 * np.abs(np.array(fem.tip_modes)).max():
            continue
        cosine = abs(ours_tip[k] @ theirs) / np.linalg.norm(ours_tip[k]) / np.linalg.norm(theirs)
        assert cosine == pytest.approx(1.0, abs=1e-3)


def test_one_element_per_portion_is_within_half_a_percent(proto):
    """The default (one cubic element per link portion, as in the statics) against four:
    within 0.5 % (0.44 % at the contracted posture with 1 kg, the worst, near its lock)."""
    q1, q2 = np.radians([5.0, 40.0, 80.0]), np.radians([175.0, 140.0, 100.0])
    coarse = natural_frequencies(proto, q1, q2, clearance=0.0, payload=1.0, count=3)
    fine = natural_frequencies(
        proto, q1, q2, clearance=0.0, payload=1.0, count=3, solver=FrameSolver(proto, 4)
    )
    np.testing.assert_allclose(coarse.frequencies_hz, fine.frequencies_hz, rtol=5e-3)


def test_mass_matrix_moves_the_whole_mass_in_a_rigid_translation(proto):
    """Any rigid translation of the free frame carries the design's total mass plus the
    payload (the base links' nodes at O are free in translation on their stiff pins)."""
    solver = FrameSolver(proto)
    X = solver.frame.positions(np.radians([30.0]), np.radians([130.0]))
    M = assembled_mass(solver, X, np.zeros((1, solver.frame.n_dof)), tip_mass=0.7)
    free = solver.free
    for axis in (0, 1):
        shift = np.zeros(solver.frame.n_dof)
        shift[axis::3] = 1.0
        v = shift[free]
        assert v @ M[0] @ v == pytest.approx(proto.total_mass + 0.7, rel=1e-12)
    assert node_masses(solver.frame, proto).sum() == pytest.approx(16 * 0.021, rel=1e-12)
    eig = np.linalg.eigvalsh(M[0])
    assert eig.min() > 0


def test_a_single_light_segment_with_a_tip_mass():
    """Closed form: one segment of (nearly) massless links, 10 kg/m^3 (0.3 g a link), with
    0.5 kg at the tip, the base links held by the motors: a mass on the 2 x 2 stiffness of
    its tip, computed by hand below (two clamped cantilevers and two pinned bars)."""
    length, E, mass = 0.2, 70e9, 0.5
    design = make_design([length], youngs=E, density=10.0, outer=0.0, clearance=0.0)
    A = design.section.cross_section_area
    Iz = design.section.in_plane_second_moment
    q1, q2 = math.radians(45.0), math.radians(135.0)
    m = natural_frequencies(design, q1, q2, clearance=0.0, payload=mass, count=2)
    # a one-segment scissor is the two base links and the two tip links, a closed four-bar
    # O-D0-C1-E0 clamped at O (the motors) and pinned at D0, E0 and C1
    k = _four_bar_tip_stiffness(length, E, A, Iz, q1, q2)
    omega = np.sqrt(np.linalg.eigvalsh(k / mass))
    np.testing.assert_allclose(m.frequencies_hz[0], omega / (2 * math.pi), rtol=2e-3)


def _four_bar_tip_stiffness(length, E, A, Iz, q1, q2):
    """The tip C1's 2x2 stiffness of the one-segment frame by hand: base links O-D0 (along
    u1) and O-E0 (along u2), clamped at O; tip links D0-C1 (along u2) and E0-C1 (along u1),
    pinned at both ends (two-force members: axial stiffness E A / length only). A base link's
    free end, a cantilever, has the compliance l / (E A) along it and l^3 / (3 E I) across it
    (l its length)."""
    u1 = np.array([math.cos(q1), math.sin(q1)])
    u2 = np.array([math.cos(q2), math.sin(q2)])

    def cantilever(u):
        n = np.array([-u[1], u[0]])
        compliance = length / (E * A) * np.outer(u, u) + length**3 / (3 * E * Iz) * np.outer(n, n)
        return np.linalg.inv(compliance)

    def bar(u):
        return E * A / length * np.outer(u, u)

    # DOFs: D0 (2), E0 (2), C1 (2); condense D0 and E0
    K = np.zeros((6, 6))
    K[0:2, 0:2] += cantilever(u1)
    K[2:4, 2:4] += cantilever(u2)
    for a, u in ((slice(0, 2), u2), (slice(2, 4), u1)):  # D0-C1 along u2, E0-C1 along u1
        k = bar(u)
        K[a, a] += k
        K[4:6, 4:6] += k
        K[a, 4:6] -= k
        K[4:6, a] -= k
    Kii, Kib, Kbb = K[:4, :4], K[:4, 4:], K[4:, 4:]
    return Kbb - Kib.T @ np.linalg.solve(Kii, Kib)


def test_the_first_frequency_falls_towards_zero_at_the_lock(proto):
    """With 1 kg at the contracted posture the stable branch ends at the critical clearance
    (a fold); the first frequency falls towards zero as the clearance approaches it, as the
    square root of the distance does (a fold's lowest eigenvalue is linear in it)."""
    q1, q2 = proto.contracted_posture
    load = (0.0, -GRAVITY)
    ga_star = critical_clearance(proto, q1, q2, load)[0].critical
    fractions = np.array([0.0, 0.5, 0.9, 0.99])
    f1 = np.array(
        [
            natural_frequencies(proto, q1, q2, clearance=ga, payload=1.0, count=1).frequencies_hz[
                0, 0
            ]
            for ga in fractions * ga_star
        ]
    )
    assert np.all(np.isfinite(f1)) and np.all(np.diff(f1) < 0)
    assert f1[-1] < 0.35 * f1[0]
    beyond = natural_frequencies(proto, q1, q2, clearance=1.05 * ga_star, payload=1.0)
    assert not beyond.converged[0] and np.isnan(beyond.frequencies_hz).all()


def test_batch_equals_one_at_a_time(proto):
    q1, q2 = np.radians([[20.0, 60.0]]), np.radians([[160.0, 110.0]])
    batch = natural_frequencies(proto, q1, q2, payload=0.3, count=3)
    for i in range(2):
        one = natural_frequencies(proto, q1[0, i], q2[0, i], payload=0.3, count=3)
        np.testing.assert_allclose(batch.frequencies_hz[i], one.frequencies_hz[0], rtol=1e-9)


def test_settle_time_is_the_damped_envelope():
    """x(t) = A0 exp(-zeta w t) cos(w_d t): the envelope reaches A at the settle time."""
    f, zeta, a0, a = 3.0, 0.05, 2e-3, 1e-4
    t = float(settle_time(f, zeta, a0, a))
    w = 2 * math.pi * f
    assert a0 * math.exp(-zeta * w * t) == pytest.approx(a, rel=1e-12)
    assert float(settle_time(f, zeta, a, a0)) == 0.0


def test_modes_command(capsys, tmp_path, proto):
    plot = tmp_path / "modes.png"
    code, out, err = run_cli(
        capsys, "modes", "-d", "iros2019", "--q1", "40", "--q2", "140", "--payload", "1",
        "--count", "4", "--json", "--plot", str(plot),
    )  # fmt: skip
    assert code == 0, err
    data = json.loads(out)
    ours = natural_frequencies(proto, math.radians(40), math.radians(140), payload=1.0, count=4)
    np.testing.assert_allclose(data["frequencies_hz"], ours.frequencies_hz[0], rtol=1e-12)
    assert len(data["modes"]) == 4 and data["modes"][0]["frequency_hz"] == data["frequencies_hz"][0]
    shape = data["modes"][0]["shape"]
    assert max(np.hypot(*v) for v in shape.values()) == pytest.approx(1.0)
    zeta = proto.joints.damping_ratio
    assert data["decade_time_s"] == pytest.approx(
        math.log(10) / (zeta * 2 * math.pi * data["frequencies_hz"][0])
    )
    assert plot.stat().st_size > 0
    code, out, _ = run_cli(capsys, "modes", "-d", "iros2019", "--q1", "40", "--q2", "140")
    assert code == 0 and "falls tenfold" in out
    # the lock: no modes, one error line
    line = assert_user_error(
        *run_cli(capsys, "modes", "-d", "iros2019", "--q1", "5", "--q2", "175", "--payload", "1")
    )
    assert "no equilibrium" in line
    for args, word in (
        (["--payload", "-1"], "--payload"),
        (["--count", "0"], "--count"),
        (["--clearance", "1m"], "--clearance"),
        (["--plot", str(tmp_path / "x.txt")], "--plot"),
    ):
        line = assert_user_error(
            *run_cli(capsys, "modes", "-d", "iros2019", "--q1", "40", "--q2", "140", *args)
        )
        assert word in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["modes.png"]
