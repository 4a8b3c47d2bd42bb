"""Joint friction (:mod:`mera.friction`) against virtual power with independently computed
relative rotation rates, and against a hand case."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from conftest import designs, loads, make_design, postures
from mera.design import resolve_design
from mera.friction import CONTRACTING, EXTENDING, friction_torques
from mera.kinematics import joint_positions
from mera.analysis.verdict import judge, simulate_extension
from mera.statics import solve_statics


def _link_angles(design, q1, q2):
    """Absolute angle of every link from the joint positions: base links O-D0, O-E0, then
    a_k (D_{k-1} to C_k) and b_k (E_{k-1} to C_k), k = 1..n."""
    p = joint_positions(design, q1, q2)
    D, E, C = p.D, p.E, p.C
    ang = lambda v: math.atan2(v[1], v[0])  # noqa: E731
    base = [ang(D[0] - C[0]), ang(E[0] - C[0])]
    a = [ang(C[k] - D[k - 1]) for k in range(1, design.n + 1)]
    b = [ang(C[k] - E[k - 1]) for k in range(1, design.n + 1)]
    return base, a, b


def _dissipation(design, q1, q2, load, w):
    """Power dissipated by the joints, W, at motor rates w: each joint's |F| from the statics
    times its relative rotation rate from finite differences of the link angles (a step of
    1e-6 rad for the faster motor, whatever the rates' size, so round-off stays at 1e-9)."""
    h = 1e-6 / max(float(np.abs(w).max()), 1e-300)
    st_ = solve_statics(design, q1, q2, load)
    (b0, b1), a, b = _link_angles(design, q1, q2)
    (B0, B1), A, Bb = _link_angles(design, q1 + h * w[0], q2 + h * w[1])
    rate = lambda new, old: (new - old) / h  # noqa: E731
    n = design.n
    back_D = [rate(B0, b0)] + [rate(Bb[k], b[k]) for k in range(n - 1)]  # D_k: back b_k
    fwd_D = [rate(A[k], a[k]) for k in range(n)]  # forward a_{k+1}
    back_E = [rate(B1, b1)] + [rate(A[k], a[k]) for k in range(n - 1)]  # E_k: back a_k
    fwd_E = [rate(Bb[k], b[k]) for k in range(n)]  # forward b_{k+1}
    mu_r = design.joints.friction_coefficient * design.joints.pin_radius
    power = 0.0
    for k in range(n):
        power += mu_r * np.linalg.norm(st_.force_D[k]) * abs(fwd_D[k] - back_D[k])
        power += mu_r * np.linalg.norm(st_.force_E[k]) * abs(fwd_E[k] - back_E[k])
        power += mu_r * np.linalg.norm(st_.force_C[k]) * abs(rate(A[k], a[k]) - rate(Bb[k], b[k]))
    for i, (new, old) in enumerate(((B0, b0), (B1, b1))):  # base links on the fixed shaft
        power += mu_r * np.linalg.norm(st_.reaction_O[i]) * abs(rate(new, old))
    return power


@settings(max_examples=40, deadline=None)
@given(
    designs(),
    postures(),
    loads,
    st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    st.floats(0.001, 0.3),
)
@example(
    make_design([0.25] * 4, density=500.0, outer=0.0), (3.0, 3.0625), (0.0, 0.0), (0.0, 1e-5), 0.25
)  # tiny rates: the finite differences must not lose them
def test_friction_torques_do_the_work_the_joints_dissipate(design, posture, load, w, mu):
    """Virtual power: the motors' friction torques times their rates equal the sum over all
    joints of mu r |F| |relative rate|, the rates taken from the joint positions."""
    design = design.with_changes(joints={"friction_coefficient": mu, "pin_radius": 0.005})
    q1, q2 = posture
    w = np.array(w)
    tau = friction_torques(design, q1, q2, load, w)
    expected = _dissipation(design, q1, q2, load, w)
    assert float(tau @ w) == pytest.approx(expected, rel=1e-5, abs=1e-9)
    assert float(tau @ w) >= 0  # friction never does work on the arm


def test_hand_case_one_segment_and_no_friction():
    """One weightless segment, symmetric at 10/170 deg, load W at the tip pin C1. The tip links
    are two-force members: each pushes C1 with P = W / (2 sin 10 deg) along itself, so the pins
    D0, E0, C1 and the two base bearings each carry P. Extending at w = (1, -1) the pins turn
    at 2 rad/s and each bearing at 1 rad/s: the friction power is mu r (3 P 2 + 2 P) = 8 mu r P,
    and by symmetry each motor supplies half. Without a friction coefficient nothing changes."""
    mu, r = 0.1, 0.004
    design = make_design([0.1], density=1e-9, outer=0.0).with_changes(
        idealised=True, joints={"friction_coefficient": mu, "pin_radius": r}
    )
    q1, q2, W = math.radians(10.0), math.radians(170.0), 10.0
    P = W / (2 * math.sin(math.radians(10.0)))
    tau = friction_torques(design, q1, q2, (0.0, -W), EXTENDING)
    assert tau == pytest.approx([4 * mu * r * P, -4 * mu * r * P], rel=1e-6)
    # contracting costs the same friction with the opposite signs
    assert friction_torques(design, q1, q2, (0.0, -W), CONTRACTING) == pytest.approx(-tau)
    none = design.with_changes(idealised=True, joints={"friction_coefficient": 0.0})
    assert np.all(friction_torques(none, q1, q2, (0.0, -W)) == 0.0)


def test_the_verdict_counts_friction_while_extending():
    """The prototype with 1 kg and no clearance holds the contracted posture just over its
    motor (23.17 N m of 22, over_torque). With ball bearings (mu 0.0015) friction adds under 1%;
    with plain bushings (mu 0.15) it adds the pins' mu r sum |F| to the motor torque, and the
    verdict's peak torque equals the holding torque plus that friction."""
    proto = resolve_design("iros2019")
    run = simulate_extension(proto, (0.0, -9.8), 0.0, 9)
    base = judge(run).peak_torque
    from mera.deformation.nonlinear import deform_nonlinear

    q1, q2 = proto.contracted_posture
    for mu, at_most in ((0.0015, 0.01), (0.15, 1.0)):
        d = proto.with_changes(joints={"friction_coefficient": mu})
        v = judge(simulate_extension(d, (0.0, -9.8), 0.0, 9))
        assert v.verdict == "over_torque" and v.failure_index == 0  # decided where it starts
        # the contracted posture solved on its own, and its friction (checked above by the
        # power the joints dissipate): not the verdict's own arrays
        held = deform_nonlinear(d, q1, q2, (0.0, -9.8), 0.0).motor_torque
        expected = np.abs(held + friction_torques(d, q1, q2, (0.0, -9.8))).max()
        assert v.peak_torque == pytest.approx(expected, rel=1e-9)
        assert 0 < v.peak_torque / base - 1 < at_most


def test_extend_and_statics_report_the_friction(capsys, tmp_path):
    """`mera extend --json` adds, at each posture, the friction that `mera statics --json`
    reports for extending at that posture; without friction the two torques are equal."""
    import json

    from conftest import run_cli

    path = tmp_path / "bushings.toml"
    path.write_text(
        resolve_design("iros2019")
        .with_changes(name="bushings", joints={"friction_coefficient": 0.15})
        .to_toml()
    )
    code, out, _ = run_cli(
        capsys,
        "extend",
        "--design",
        str(path),
        "--load",
        "0",
        "-9.8",
        "--clearance",
        "0",
        "--points",
        "3",
        "--json",
    )
    assert code == 0
    steps = json.loads(out)["steps"]
    for st_ in steps:
        code, out, _ = run_cli(
            capsys,
            "statics",
            "--design",
            str(path),
            "--q1",
            repr(st_["q1_deg"]),
            "--q2",
            repr(st_["q2_deg"]),
            "--load",
            "0",
            "-9.8",
            "--json",
        )
        fric = json.loads(out)["friction_torque_extending"]
        assert np.allclose(
            np.subtract(st_["extending_torque"], st_["motor_torque"]), fric, rtol=1e-9, atol=1e-12
        )
        assert np.abs(fric).max() > 0.1
    code, out, _ = run_cli(capsys, "extend", "--design", "iros2019", "--points", "3", "--json")
    for st_ in json.loads(out)["steps"]:
        assert st_["extending_torque"] == st_["motor_torque"]
