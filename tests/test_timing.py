"""Timing of the scissor's motions: the minimum-jerk profile, and toppra's time-optimal timing
checked by mera's own dynamics (limits kept, one of them active, no faster timing feasible)."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from mera.dynamics import ScissorDynamics
from mera.errors import MeraError
from mera.motors import torque_bounds
from mera.analysis.timing import (
    LIMIT_SHARE,
    fastest_timing,
    fixed_duration,
    motion_endpoints,
    motor_run,
    toppra_available,
)

needs_toppra = pytest.mark.skipif(
    not toppra_available(), reason="toppra not installed (pip install 'mera-arm[dynamics]')"
)


def test_minimum_jerk_profile_starts_and_ends_at_rest(proto):
    start, end = motion_endpoints(proto, "extend")
    m = fixed_duration(start, end, 2.0, 2001)
    np.testing.assert_allclose(m.joints[[0, -1]], [start, end], atol=1e-15)
    np.testing.assert_allclose(m.rates[[0, -1]], 0.0, atol=1e-15)
    # rates and accelerations are the derivatives of the positions (central differences)
    dt = m.time[1] - m.time[0]
    np.testing.assert_allclose(np.gradient(m.joints, dt, axis=0)[1:-1], m.rates[1:-1], atol=1e-5)
    np.testing.assert_allclose(
        np.gradient(m.rates, dt, axis=0)[1:-1], m.accelerations[1:-1], atol=1e-4
    )
    assert np.abs(m.rates).max(axis=0) == pytest.approx(1.875 * np.abs(end - start) / 2.0, rel=1e-6)


@pytest.mark.parametrize("motion", ["extend", "contract", "tilt"])
def test_motions_stay_inside_the_design_limits(proto, motion):
    from mera.kinematics import limit_violations

    start, end = motion_endpoints(proto, motion)
    m = fixed_duration(start, end, 1.0)
    assert not limit_violations(proto, m.joints[:, 0], m.joints[:, 1]).any()


@pytest.mark.parametrize(
    "limits, tilt", [({"max_tilt_deg": 80.0}, 80.0), ({"min_tilt_deg": 100.0}, 100.0)]
)
@pytest.mark.parametrize("motion", ["extend", "contract", "tilt"])
def test_motions_keep_a_tilt_range_that_excludes_upright(proto, limits, tilt, motion):
    """[limits] that forbid the upright posture: extend/contract run at the allowed tilt
    nearest upright, tilt starts there; every sample stays inside, checked by the tilt
    (q1 + q2) / 2 and the base angle q2 - q1 worked out here."""
    design = proto.with_changes(limits=limits)
    if motion == "tilt" and tilt > 90:  # no room to swing down from the lowest allowed tilt
        with pytest.raises(MeraError, match="min_tilt_deg = 100"):
            motion_endpoints(design, motion)
        return
    start, end = motion_endpoints(design, motion)
    q = fixed_duration(start, end, 1.0).joints
    tilts, bases = np.degrees(q.sum(axis=1) / 2), np.degrees(q[:, 1] - q[:, 0])
    lim = design.limits
    assert tilts.min() >= lim.min_tilt_deg - 1e-9 and tilts.max() <= lim.max_tilt_deg + 1e-9
    assert bases.min() >= lim.min_base_angle_deg - 1e-9
    assert bases.max() <= lim.max_base_angle_deg + 1e-9
    assert tilts[0] == pytest.approx(tilt, abs=1e-9)
    if motion == "tilt":
        assert tilts[-1] == pytest.approx(45.0, abs=1e-9)
    else:
        assert tilts[-1] == pytest.approx(tilt, abs=1e-9)
        assert sorted([bases[0], bases[-1]]) == pytest.approx([20.0, 170.0])


def test_a_tilt_motion_the_limits_leave_no_room_for_is_refused(proto):
    design = proto.with_changes(limits={"min_tilt_deg": 95.0})
    with pytest.raises(MeraError, match="min_tilt_deg = 95"):
        motion_endpoints(design, "tilt")


def _ratios(dyn, motion, start, end):
    """Each sample's use of the torque/current bounds and of the speed limit (1 = at it)."""
    run = motor_run(dyn, motion)
    lower, upper = torque_bounds(dyn.design.motors, np.broadcast_to(end - start, run.torque.shape))
    torque = np.maximum(run.torque / upper, run.torque / lower)
    speed = np.abs(run.speed) / dyn.design.motors.max_speed
    return torque, speed, run


@needs_toppra
@pytest.mark.parametrize("payload", [0.0, 1.0])
def test_fastest_extension_keeps_every_limit_and_rides_one(proto, payload):
    dyn = ScissorDynamics.of(proto, payload)
    start, end = motion_endpoints(proto, "extend")
    # toppra's own constant-acceleration trajectory, resampled finely, torques by mera
    fine = fastest_timing(dyn, start, end, samples=4001)
    torque, speed, run = _ratios(dyn, fine, start, end)
    assert torque.max() <= 1.0 + 1e-3 and speed.max() <= 1.0 + 1e-9
    assert max(torque.max(), speed.max()) >= 0.99 * LIMIT_SHARE  # a limit is active
    # most of the motion runs at one limit or another (bang-bang, or cruising at max speed)
    active = np.maximum(torque.max(axis=1), speed.max(axis=1)) >= 0.98
    assert active.mean() > 0.9
    assert run.verdict == "within every limit checked" or run.exceeded == ["continuous_torque"]
    np.testing.assert_allclose(run.joints[[0, -1]], [start, end], atol=1e-9)


def _phase_plane_duration(dyn, start, end, points=20001):
    """The time-optimal rest-to-rest duration along the straight joint path by the classic
    phase-plane route (Bobrow; Shin & McKay), written here from scratch: x = sd^2 on a fine
    grid of s, the maximum-velocity curve by bisection, a forward pass at the largest path
    acceleration and a backward pass at the smallest, each clamped to that curve, and
    T = sum of 2 ds / (sd_k + sd_k+1). Shares no code with mera.analysis.timing: the path dynamics
    tau = a(s) sdd + b(s) sd^2 + c(s) come from mera's inverse dynamics alone, and the motor
    bounds are worked out here from the design's motor data."""
    m = dyn.design.motors
    assert dyn.design.joints.friction_coefficient == 0  # else c would depend on the way
    s = np.linspace(0.0, 1.0, points)
    ds = s[1] - s[0]
    qs = np.broadcast_to(end - start, (points, 2))
    q = start + s[:, None] * (end - start)
    zero = np.zeros_like(qs)
    c = dyn.inverse_dynamics(q, zero, zero)
    a = dyn.inverse_dynamics(q, zero, qs) - c  # M(q) q'   (q'' = 0 on a straight line)
    b = dyn.inverse_dynamics(q, qs, zero) - c  # the velocity terms, quadratic in q' sd
    # output torque bounds: the current limit through the gear, efficiency against the motor
    # when it drives (torque along its motion), for it when it brakes; then the peak torque
    at_output = m.current_limit * m.torque_constant * m.gear_ratio
    drive, brake = (
        min(at_output * m.efficiency, m.peak_torque),
        min(at_output / m.efficiency, m.peak_torque),
    )
    way = np.sign(end - start)
    upper = np.where(way > 0, drive, brake)
    lower = np.where(way > 0, -brake, -drive)
    x_speed = (m.max_speed / np.abs(end - start)).min() ** 2

    def accel_range(k, x):
        """(smallest, largest) sdd at gridpoints k with sd^2 = x (each batch)."""
        lo_t = (lower - b[k] * x[:, None] - c[k]) / a[k]
        hi_t = (upper - b[k] * x[:, None] - c[k]) / a[k]
        return (np.maximum(lo_t, hi_t).min(axis=1), np.minimum(lo_t, hi_t).max(axis=1))[::-1]

    every = np.arange(points)
    low_x, high_x = np.zeros(points), np.full(points, x_speed)
    ok = accel_range(every, high_x)
    done = ok[0] <= ok[1]  # the speed limit bounds x there
    for _ in range(80):  # bisection of the maximum-velocity curve where the torques bound it
        mid = 0.5 * (low_x + high_x)
        u_min, u_max = accel_range(every, mid)
        feasible = u_min <= u_max
        low_x = np.where(feasible, mid, low_x)
        high_x = np.where(feasible, high_x, mid)
    mvc = np.where(done, x_speed, low_x)
    forward = np.zeros(points)
    for k in range(points - 1):
        u = accel_range(np.array([k]), forward[k : k + 1])[1][0]
        forward[k + 1] = min(max(forward[k] + 2 * ds * u, 0.0), mvc[k + 1])
    backward = np.zeros(points)
    for k in range(points - 1, 0, -1):
        u = accel_range(np.array([k]), backward[k : k + 1])[0][0]
        backward[k - 1] = min(max(backward[k] - 2 * ds * u, 0.0), mvc[k - 1])
    sd = np.sqrt(np.minimum(forward, backward))
    return float(np.sum(2 * ds / (sd[:-1] + sd[1:])))


@needs_toppra
@pytest.mark.parametrize("payload", [0.0, 1.0])
def test_the_fastest_extension_agrees_with_a_phase_plane_integration(proto, payload):
    """toppra's duration against an independent time-optimal solution of the same problem
    (same path, torque/current and speed bounds): within 1 %. mera keeps LIMIT_SHARE = 99.9 %
    of each limit and a 300-step grid, so it may be slower by a few tenths of a percent, never
    faster. Measured: 0.7322 vs 0.7312 s (0 kg), 1.3857 vs 1.3793 s (1 kg)."""
    dyn = ScissorDynamics.of(proto, payload)
    start, end = motion_endpoints(proto, "extend")
    best = fastest_timing(dyn, start, end).duration
    reference = _phase_plane_duration(dyn, start, end)
    print(f"payload {payload:g} kg: toppra {best:.4f} s, phase plane {reference:.4f} s")
    assert best == pytest.approx(reference, rel=0.01)
    assert best >= reference * (1 - 1e-3)


@needs_toppra
@pytest.mark.parametrize("motion", ["extend", "contract"])
def test_energy_and_rms_of_the_fastest_motion_are_integrated_finely(proto, motion):
    """toppra's 300 gridpoints are unevenly spaced in time: the integrals come from its
    trajectory at 20001 equal time steps. Checked against 100001 samples of that trajectory,
    torques by mera's inverse dynamics, integrated here (the contraction with 1 kg took
    0.705 J at the gridpoints, 0.860 J finely: the braking motion drives in short bursts)."""
    dyn = ScissorDynamics.of(proto, 1.0)
    start, end = motion_endpoints(proto, motion)
    run = motor_run(dyn, fastest_timing(dyn, start, end))
    ref = fastest_timing(dyn, start, end, samples=100001)
    tau = dyn.inverse_dynamics(ref.joints, ref.rates, ref.accelerations)
    power = tau * ref.rates
    dt = ref.time[1] - ref.time[0]

    def trapezoid(v):
        return dt * (v[1:] + v[:-1]).sum(axis=0) / 2

    energy = trapezoid(np.maximum(power, 0)).sum() / proto.motors.efficiency
    rms = np.sqrt(trapezoid(tau**2) / ref.duration)
    assert run.energy == pytest.approx(energy, rel=2e-3)
    assert run.rms_torque == pytest.approx(rms, rel=1e-3)
    assert run.work == pytest.approx(trapezoid(power).sum(), rel=1e-3)
    # the peaks stay those of the gridpoints, the states toppra constrained
    assert len(run.time) == 301


@needs_toppra
def test_payload_slows_the_fastest_extension(proto):
    start, end = motion_endpoints(proto, "extend")
    light = fastest_timing(ScissorDynamics.of(proto, 0.0), start, end).duration
    heavy = fastest_timing(ScissorDynamics.of(proto, 1.0), start, end).duration
    # the speed limit alone would allow |dq| / max_speed at best
    floor = np.abs(end - start).max() / proto.motors.max_speed
    assert floor < light < heavy


@needs_toppra
def test_speed_limit_alone_gives_the_bang_free_floor(proto):
    """Only max_speed, no inertia bound: the optimum cruises at max speed all the way (toppra
    allows any acceleration), so the time is |dq| / max_speed."""
    only_speed = proto.with_changes(
        motors={"peak_torque": None, "torque_constant": None, "current_limit": None}
    )
    start, end = motion_endpoints(only_speed, "extend")
    t = fastest_timing(ScissorDynamics.of(only_speed), start, end, gridpoints=400).duration
    floor = np.abs(end - start).max() / (only_speed.motors.max_speed * LIMIT_SHARE)
    assert t == pytest.approx(floor, rel=1e-2)


@needs_toppra
def test_motors_too_weak_to_hold_have_no_timing(proto):
    weak = proto.with_changes(motors={"current_limit": 1.0})
    with pytest.raises(MeraError, match="no feasible timing"):
        fastest_timing(ScissorDynamics.of(weak, 1.0), *motion_endpoints(weak, "extend"))


def test_no_limit_at_all_is_an_error(proto):
    bare = proto.with_changes(
        motors={
            "peak_torque": None,
            "torque_constant": None,
            "current_limit": None,
            "max_speed": None,
        }
    )
    if not toppra_available():
        pytest.skip("toppra not installed")
    with pytest.raises(MeraError, match="nothing bounds the fastest motion"):
        fastest_timing(ScissorDynamics.of(bare), *motion_endpoints(bare, "extend"))


def test_without_toppra_the_optimal_timing_says_what_to_install(proto, monkeypatch):
    monkeypatch.setitem(sys.modules, "toppra", None)  # import toppra now raises ImportError
    with pytest.raises(
        MeraError, match=r"optional 'dynamics' .*pip install 'mera-arm\[dynamics\]'"
    ):
        fastest_timing(ScissorDynamics.of(proto), *motion_endpoints(proto, "extend"))
