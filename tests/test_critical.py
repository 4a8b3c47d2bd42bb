"""Critical values located by continuation (mera.analysis.critical), against independent routes.

* the critical clearance against the displacement path's gap continuation (load stepping at
  Ga = 0, then 128 gap increments with the bilateral law, the unilateral polish and the
  inertia test: no continuation code), bisected in Ga;
* the limit payload at Ga = 0 against OpenSees' corotational frame under load control
  (bisected on convergence), and at 10 um against the displacement path;
* the three continuations against each other: the limit payload at the critical clearance of
  the same load is 1, and the torque at the critical angle is the motors' limit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mera.analysis.critical import critical_angle, critical_clearance, limit_payload
from mera.deformation.nonlinear import FrameSolver, deform_nonlinear

from conftest import assert_user_error, require_opensees, run_cli

R = math.radians
KG = (0.0, -9.8)


@pytest.fixture(scope="module")
def solver(proto):
    return FrameSolver(proto)


@pytest.fixture(scope="module")
def heavy_joints(proto):
    """21 g at every joint (outer hinges, crossing pins and the tip)."""
    return proto.with_changes(joints={"mass_center": 0.021, "mass_tip": 0.021})


def _displacement_path_stable(solver, q1, q2, load, gap):
    """An equilibrium by the displacement path alone (8 load steps, 128 gap steps)."""
    sol = solver._solve_once(np.array([q1]), np.array([q2]), np.array([load], float), gap, 8, 128)
    return bool(sol.converged[0])


@pytest.mark.parametrize("load", [(0.0, 0.0), KG])
def test_critical_clearance_matches_the_gap_continuation(proto, solver, load):
    c = critical_clearance(proto, R(5), R(175), load, solver=solver)[0]
    assert c.kind == "fold" and c.critical is not None
    ga = c.critical
    # the independent route: stable just below, none just above (1 % bracket, issue 11)
    assert _displacement_path_stable(solver, R(5), R(175), load, 0.995 * ga)
    assert not _displacement_path_stable(solver, R(5), R(175), load, 1.005 * ga)
    assert 1 <= c.mode_segment <= proto.n
    assert c.all_pins_bear


def test_limit_payload_matches_the_displacement_path(proto, solver):
    c = limit_payload(proto, R(5), R(175), KG, 10e-6, solver=solver)[0]
    assert c.kind == "fold"
    lam = c.critical
    assert c.critical_load == pytest.approx([0.0, -9.8 * lam])
    assert _displacement_path_stable(solver, R(5), R(175), (0.0, -9.8 * 0.99 * lam), 10e-6)
    assert not _displacement_path_stable(solver, R(5), R(175), (0.0, -9.8 * 1.01 * lam), 10e-6)


def test_payload_and_clearance_continuations_meet_on_the_fold(proto, solver):
    """Two different paths to one fold: at the critical clearance of 1 kg, 1 kg is the limit."""
    ga = critical_clearance(proto, R(5), R(175), KG, solver=solver)[0].critical
    lam = limit_payload(proto, R(5), R(175), KG, ga, solver=solver)[0].critical
    assert lam == pytest.approx(1.0, rel=2e-3)


def test_critical_clearance_falls_as_the_payload_rises(proto, solver):
    loads = [(0.0, -9.8 * kg) for kg in (0.0, 0.25, 0.5, 1.0)]
    values = [c.critical for c in critical_clearance(proto, R(5), R(175), loads, solver=solver)]
    assert all(v is not None for v in values)
    assert np.all(np.diff(values) < 0)


def test_critical_angle_is_where_the_torque_reaches_the_limit(proto, solver):
    c = critical_angle(proto, KG, 10e-6, solver=solver)[0]
    assert c.extra["limited_by"] == "torque"
    angle = c.critical
    assert c.extra["stability_limit"] > angle
    # independent: the nonlinear model (bearing pass + continuation fall-back) at the
    # contracted posture just below and above the located angle
    for delta, below in ((angle - 0.02, True), (angle + 0.02, False)):
        q1, q2 = R(90 - delta / 2), R(90 + delta / 2)
        torque = deform_nonlinear(proto, q1, q2, KG, 10e-6, solver=solver).motor_torque
        assert (np.abs(torque).max() < 22.0) == below
    # the stability limit: an equilibrium just below it, none just above
    stab = c.extra["stability_limit"]
    for delta, below in ((stab - 0.05, True), (stab + 0.05, False)):
        assert (
            _displacement_path_stable(solver, R(90 - delta / 2), R(90 + delta / 2), KG, 10e-6)
            == below
        )


def test_reserve_lowers_the_critical_angle(proto, solver):
    free = critical_angle(proto, KG, 10e-6, solver=solver)[0].critical
    kept = critical_angle(proto, KG, 10e-6, reserve=0.1, solver=solver)[0].critical
    assert kept < free


def test_heavy_joints_every_parameter(heavy_joints):
    solver = FrameSolver(heavy_joints)
    W = (0.0, -9.8)
    ga = critical_clearance(heavy_joints, R(5), R(175), W, solver=solver)[0]
    lam = limit_payload(heavy_joints, R(5), R(175), W, 0.0, solver=solver)[0]
    ang = critical_angle(heavy_joints, W, 10e-6, solver=solver)[0]
    # the observation: about 1 um of clearance loses the equilibrium under 9.8 N
    assert ga.kind == "fold" and 0.5e-6 < ga.critical < 1.5e-6
    assert _displacement_path_stable(solver, R(5), R(175), W, 0.99 * ga.critical)
    assert not _displacement_path_stable(solver, R(5), R(175), W, 1.01 * ga.critical)
    # stable at Ga = 0 with 9.8 N, so the limit multiplier there exceeds 1
    assert lam.critical > 1.0
    assert ang.critical is not None and ang.critical < 175.0


def test_unstable_without_clearance_gives_zero(proto, solver):
    c = critical_clearance(proto, R(5), R(175), (0.0, -9.8 * 1.5), solver=solver)[0]
    assert c.critical == 0.0 and "without clearance" in c.reason


def test_far_from_the_lock_reaches_the_bound(proto, solver):
    c = critical_clearance(proto, R(60), R(120), KG, solver=solver)[0]
    assert c.critical is None and c.kind == "bound" and "1 mm" in c.reason


def test_cli_critical_json(capsys):
    import json

    code, out, _ = run_cli(
        capsys,
        "critical",
        "-d",
        "iros2019",
        "--vary",
        "payload",
        "--q1",
        "5",
        "--q2",
        "175",
        "--load",
        "0",
        "-9.8",
        "--json",
    )
    assert code == 0
    data = json.loads(out)
    for key in (
        "vary",
        "critical",
        "unit",
        "critical_load",
        "reason",
        "mode_segment",
        "torque",
        "tip_displacement",
        "opening_angles_deg",
    ):
        assert key in data
    assert data["critical_load"][1] == pytest.approx(-9.8 * data["critical"])


@pytest.mark.parametrize(
    "argv",
    [
        ["--vary", "clearance", "--q1", "175", "--q2", "5"],
        ["--vary", "clearance", "--q1", "5"],  # half a posture (none: the contracted one)
        ["--vary", "payload", "--q1", "5", "--q2", "175", "--payload", "0"],
        ["--vary", "payload", "--q1", "5", "--q2", "175", "--load", "0", "nan"],
        [
            "--vary",
            "payload",
            "--q1",
            "5",
            "--q2",
            "175",
            "--load",
            "0",
            "-9.8",
            "--clearance",
            "-1um",
        ],
        ["--vary", "angle", "--q1", "5", "--q2", "175"],
        ["--vary", "angle", "--reserve", "1.5"],
        ["--vary", "speed"],
        ["--vary", "clearance", "--q1", "5", "--q2", "175", "--model", "paper"],
        ["--vary", "clearance", "--q1", "5", "--q2", "175", "--model", "fem"],
    ],
)
def test_cli_critical_user_errors(capsys, argv):
    assert_user_error(*run_cli(capsys, "critical", "-d", "iros2019", *argv))


@pytest.mark.fem
def test_limit_payload_at_zero_clearance_matches_opensees(proto, solver):
    """OpenSees' corotational frame (4 elements per half, no mera code), all loads ramped
    together in 40 load-control steps: an equilibrium on the same branch exists below the limit
    payload, none on it above (load control cannot pass a fold). Agreement within 1 %."""
    require_opensees()
    from _opensees_oracle import build_and_solve

    value = limit_payload(proto, R(5), R(175), KG, 0.0, solver=solver)[0]
    lam = value.critical

    def tip(factor):
        """OpenSees' tip displacement, m, or None where load control fails."""
        try:
            return build_and_solve(
                proto,
                R(5),
                R(175),
                (0.0, -9.8 * factor),
                corotational=True,
                steps=40,
                elements_per_half=4,
                self_weight="nodal",
                tolerance=1e-12,
            ).tip_displacement
        except RuntimeError:
            return None

    below = tip(0.99 * lam)
    ours = deform_nonlinear(proto, R(5), R(175), (0.0, -9.8 * 0.99 * lam), 0.0, solver=solver)
    assert below is not None
    assert below[1] == pytest.approx(ours.tip_displacement[1], rel=0.02)  # the same branch
    # past the fold, load control either fails or (as a round-off's difference in the load
    # decides) lands on a distinct equilibrium, far beyond the fold's own state: it never
    # continues the branch
    above = tip(1.01 * lam)
    fold_tip = np.linalg.norm(value.tip_displacement)
    assert above is None or np.linalg.norm(above) > 1.15 * fold_tip, (above, fold_tip)


@pytest.mark.fem
def test_a_stiffer_frame_folds_where_opensees_loses_its_seats():
    """150 x stiffer links (E = 1e13 Pa) at 20/160 deg under 9.8 N. Here the displacement path's
    gap stepping fails from about 200 um on, even with 1024 steps, and the corrector's residual
    stalls at round-off on the way (the path once ended as "stalled"). The independent route is
    OpenSees' corotational frame with every pin seated at Ga along its force (the fixed point
    of tests/_opensees_oracle.solve_with_clearance): it settles at 0.99 Ga* and its seat
    directions swing away (the snap) at 1.01 Ga*."""
    require_opensees()
    from conftest import make_design
    from _opensees_oracle import solve_with_clearance

    stiff = make_design([0.125] * 8, youngs=1e13, outer=0.021)
    c = critical_clearance(stiff, R(20), R(160), KG)[0]
    assert c.kind == "fold" and 300e-6 < c.critical < 1e-3

    def settles(gap):
        try:
            solve_with_clearance(
                stiff, R(20), R(160), KG, gap, direction_tolerance=1e-7, max_rounds=25
            )
        except RuntimeError:
            return False
        return True

    assert settles(0.99 * c.critical)
    assert not settles(1.01 * c.critical)
    # and the nonlinear model itself, now that failed postures are followed by continuation
    assert bool(deform_nonlinear(stiff, R(20), R(160), KG, 0.9 * c.critical).closed)


# ---- regressions found in review ------------------------------------------------------------
def test_a_batch_member_does_not_depend_on_the_rest_of_the_batch(proto, solver):
    """Each problem's bracket is its own (a corrector failing for another problem in the same
    step once handed this one a wrong arc length: -4.4 %)."""
    q1 = np.radians([6.0, 4.25, 5.0])
    q2 = np.radians([174.0, 175.75, 175.0])
    loads = [(0.0, -9.8), (0.0, 0.0), (4.0, -3.0)]
    batch = critical_clearance(proto, q1, q2, loads, solver=solver)
    for b in range(3):
        alone = critical_clearance(proto, q1[b], q2[b], loads[b], solver=solver)[0]
        assert batch[b].critical == pytest.approx(alone.critical, rel=1e-9)


def test_the_limit_load_does_not_depend_on_the_size_of_the_given_load(proto, solver):
    limits = []
    for size in (0.98, 9.8, 980.0, 9800.0):
        c = limit_payload(proto, R(5), R(175), (0.0, -size), 10e-6, solver=solver)[0]
        assert c.kind == "fold"
        limits.append(c.critical * size)
    assert np.ptp(limits) < 1e-3 * np.mean(limits)  # 0.1 % of the limit load


def test_a_pin_whose_force_passes_through_zero_is_crossed(proto, solver):
    """Under an upward tip load at the contracted posture the tip pin C8's force, horizontal
    by symmetry, passes exactly through zero (the rigid statics says where); the real pin
    clicks across its clearance. The payload path crosses it (it used to stop there,
    'contact') and goes on to its bound, and the frame solver on its own finds a stable
    equilibrium on either side, with C8 seated at +Ga and at -Ga."""
    from mera.statics import solve_statics

    W = np.array([0.0, 9.8])
    lam = np.linspace(0.0, 0.1, 101)
    force = solve_statics(proto, np.full(101, R(5)), np.full(101, R(175)), lam[:, None] * W)
    # C8's force on b_8, the payload shared by the two tip links (docs/conventions.md): the
    # statics' (all of it on a_8) less half of it; by symmetry it is horizontal
    shared = force.force_C[:, -1] - 0.5 * lam[:, None] * W
    fx = shared[:, 0]
    assert np.abs(shared[:, 1]).max() < 1e-9 * np.abs(fx).max()
    zero = lam[np.argmin(np.abs(fx))]
    assert fx[0] * fx[-1] < 0 and 0.03 < zero < 0.07
    c = limit_payload(proto, R(5), R(175), W, 10e-6, solver=solver)[0]
    assert c.kind == "bound" and c.critical is None
    sides = solver.solve(
        np.full(2, R(5)), np.full(2, R(175)), np.outer([0.8 * zero, 1.3 * zero], W), 10e-6
    )
    assert sides.converged.all()
    seat = sides.pin_displacement[:, solver.frame.pin_names.index("C8"), 0]
    assert seat[0] * seat[1] < 0 and np.allclose(np.abs(seat), 10e-6, rtol=1e-3)


def test_a_pin_that_swings_round_its_ring_does_not_stop_the_path(proto, solver):
    """Issue 20, item 7: under (-3, -9.8) N the rigid statics' force of pin D7 passes within
    0.07 N of zero near Delta = 31 deg and turns by about 180 deg: the pin's contact rolls round
    its ring. The angle path follows it (it used to stop there, 'contact') to the torque limit
    and the frame's stability limit, the mirrored load gives the same values, and the sampled
    verdict and the displacement path agree on either side."""
    from mera.analysis.verdict import assess
    from mera.analysis.solutions import largest_stopper
    from mera.statics import solve_statics

    W = (-3.0, -9.8)
    deltas = np.radians(np.linspace(28, 36, 161))
    force = solve_statics(proto, np.pi / 2 - deltas / 2, np.pi / 2 + deltas / 2, W).force_D[:, 7]
    size = np.linalg.norm(force, axis=-1)
    turn = np.degrees(np.ptp(np.unwrap(np.arctan2(force[:, 1], force[:, 0]))))
    assert size.min() < 0.1 and turn > 150  # the swing, from the statics alone
    left, right = critical_angle(proto, [W, (3.0, -9.8)], 10e-6, solver=solver)
    for c in (left, right):
        assert c.kind == "torque" and c.extra["limited_by"] == "torque"
        assert c.extra["stability_kind"] == "fold"
    assert left.critical == pytest.approx(right.critical, abs=0.01)
    assert left.extra["stability_limit"] == pytest.approx(right.extra["stability_limit"], abs=0.01)
    stab = left.extra["stability_limit"]
    for delta, below in ((stab - 0.05, True), (stab + 0.05, False)):
        assert (
            _displacement_path_stable(solver, R(90 - delta / 2), R(90 + delta / 2), W, 10e-6)
            == below
        )
    angle = largest_stopper(proto, W, 10e-6)
    assert angle == math.floor(left.critical * 100) / 100
    stopped = proto.with_changes(limits={"max_base_angle_deg": angle})
    assert assess(stopped, W, 10e-6).verdict == "extends"
    above = proto.with_changes(limits={"max_base_angle_deg": angle + 0.02})
    assert assess(above, W, 10e-6).verdict != "extends"


def test_nothing_extends_gives_no_angle(proto):
    c = critical_angle(proto, (0.0, -9.8), 1e-3)[0]
    assert c.critical is None and c.kind == "unstable_start" and c.reason


def test_a_stiff_three_segment_design_folds_where_the_displacement_path_does():
    """Ten times the prototype's E, 3 segments, self-weight: du/dp grows by orders of
    magnitude along the angle, which once ran the step count out ("stalled")."""
    from mera.design import resolve_design

    d3 = resolve_design("iros2019").with_changes(
        scissor={"segments": 3, "half_link_length": 0.125}, material={"youngs_modulus": 68.6e10}
    )
    s3 = FrameSolver(d3)
    c = critical_angle(d3, (0.0, 0.0), 10e-6, solver=s3)[0]
    assert c.kind == "fold" and c.extra["limited_by"] == "stability"
    for delta, below in ((c.critical - 0.05, True), (c.critical + 0.05, False)):
        assert (
            _displacement_path_stable(s3, R(90 - delta / 2), R(90 + delta / 2), (0.0, 0.0), 10e-6)
            == below
        )
