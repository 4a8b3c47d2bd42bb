"""The [motors] table (validation, TOML round trip) and the motor checks along a motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mera.arm.statics import scissor_mass_points
from mera.design import GRAVITY, load_design
from mera.dynamics import ScissorDynamics
from mera.errors import DesignError
from mera.motors import check_motors, motor_current, torque_bounds
from mera.analysis.timing import fixed_duration, motion_endpoints, motor_run

FULL = {
    "continuous_torque": 10.0,
    "peak_torque": 25.0,
    "torque_constant": 0.05,
    "gear_ratio": 50,
    "efficiency": 0.8,
    "rotor_inertia": 0.01,
    "max_speed": 3.0,
    "current_limit": 6.0,
}


def test_every_motor_key_round_trips_through_toml(proto, tmp_path):
    design = proto.with_changes(motors=FULL)
    path = tmp_path / "d.toml"
    path.write_text(design.to_toml())
    again = load_design(path)
    assert again == design
    assert again.motors.gear_ratio == 50.0 and again.motors.current_limit == 6.0


def test_the_prototype_preset_has_every_motor_value(proto):
    from mera.motors import missing_checks

    m = proto.motors
    assert m.continuous_torque == 22.0  # the paper's value
    assert missing_checks(m) == []  # every motor check has its data
    # the assumed gearmotor is consistent with itself: the drive's current limit is the
    # current of the continuous torque when motoring (through 100:1 at 75 %), 20 rpm at the
    # output, a 5e-6 kg m^2 rotor reflected through the gear as J N^2
    _, upper = torque_bounds(m, 1.0)
    assert upper == pytest.approx(22.0, rel=1e-3)
    assert m.max_speed == pytest.approx(20 * 2 * math.pi / 60, rel=1e-5)
    assert m.rotor_inertia == pytest.approx(5e-6 * 100.0**2)
    assert m.peak_torque == 2 * m.continuous_torque


@pytest.mark.parametrize(
    "key, value",
    [
        ("efficiency", 1.5),
        ("efficiency", 0.0),
        ("torque_constant", -0.1),
        ("gear_ratio", 0.0),
        ("rotor_inertia", -1.0),
        ("current_limit", math.inf),
        ("max_speed", "fast"),
    ],
)
def test_bad_motor_values_name_the_key(proto, key, value):
    with pytest.raises(DesignError, match=f"motors.{key}"):
        proto.with_changes(motors={key: value})


def test_peak_below_continuous_is_refused(proto):
    with pytest.raises(DesignError, match="peak_torque must not be below continuous_torque"):
        proto.with_changes(motors={"continuous_torque": 22.0, "peak_torque": 10.0})


def test_current_driving_and_braking_by_hand(proto):
    m = proto.with_changes(motors=FULL).motors
    # driving: tau / (k_t N eta); braking: tau eta / (k_t N)
    i = motor_current(m, np.array([10.0, -10.0, 10.0, 0.0]), np.array([1.0, 1.0, -1.0, 1.0]))
    np.testing.assert_allclose(
        i, [10 / (0.05 * 50 * 0.8), -10 * 0.8 / (0.05 * 50), 10 * 0.8 / (0.05 * 50), 0.0]
    )
    lower, upper = torque_bounds(m, np.array([1.0, -1.0, 0.0]))
    # current limit 6 A: driving 6 * 0.05 * 50 * 0.8 = 12 N m, braking 6 * 2.5 / 0.8 = 18.75,
    # both under the 25 N m peak
    np.testing.assert_allclose(upper, [12.0, 18.75, 12.0])
    np.testing.assert_allclose(lower, [-18.75, -12.0, -12.0])
    m = proto.with_changes(motors={**FULL, "current_limit": 20.0}).motors
    lower, upper = torque_bounds(m, np.array([1.0]))
    assert upper[0] == 25.0 and lower[0] == -25.0  # the peak torque rating binds


def test_missing_motor_data_names_the_checks_it_skips(proto):
    bare = proto.with_changes(
        motors={
            "continuous_torque": 22.0,
            "peak_torque": None,
            "torque_constant": None,
            "gear_ratio": None,
            "efficiency": None,
            "rotor_inertia": None,
            "max_speed": None,
            "current_limit": None,
        }
    )
    dyn = ScissorDynamics.of(bare, 1.0)
    run = motor_run(dyn, fixed_duration(*motion_endpoints(bare, "extend"), 2.0))
    assert run.current is None and run.peak_current is None
    assert "no torque_constant: current not checked" in run.not_checked
    assert "no max_speed: speed not checked" in run.not_checked
    assert "no peak_torque: instantaneous torque not checked" in run.not_checked
    assert run.to_dict()["peak_current"] is None


def test_first_limit_in_time_and_every_limit_crossed(proto):
    m = proto.with_changes(motors=FULL).motors
    t = np.linspace(0.0, 1.0, 11)
    speed = np.zeros((11, 2))
    speed[2:, 1] = 3.5  # over max_speed from t = 0.2 on, motor 2
    torque = np.zeros((11, 2))
    torque[5:, 0] = 13.0  # driving at 1 rad/s needs 13 / 2 = 6.5 A > 6 A from t = 0.5
    speed[:, 0] = 1.0
    run = check_motors(t, np.zeros((11, 2)), torque, speed, m)
    assert run.exceedances[0].limit == "max_speed"
    assert run.exceedances[0].motor == 2 and run.exceedances[0].time == pytest.approx(0.2)
    assert run.exceeded == ["max_speed", "current_limit"]
    assert run.verdict.startswith("max_speed exceeded: motor 2")
    assert run.peak_current[0] == pytest.approx(6.5)


def test_rms_of_a_sine_and_of_a_constant(proto):
    m = proto.with_changes(motors=FULL).motors
    t = np.linspace(0.0, 2.0, 20001)  # two full periods
    torque = np.stack([12.0 * np.sin(2 * np.pi * t), np.full_like(t, -7.0)], -1)
    run = check_motors(t, np.zeros((len(t), 2)), torque, np.ones((len(t), 2)), m)
    np.testing.assert_allclose(run.rms_torque, [12.0 / math.sqrt(2), 7.0], rtol=1e-6)
    assert run.exceeded == []  # 8.49 and 7 N m RMS within 10; 12 N m driving is 6 A, the limit
    hot = check_motors(t, np.zeros((len(t), 2)), 1.5 * torque, np.ones((len(t), 2)), m)
    assert "continuous_torque" in hot.exceeded  # 12.7 and 10.5 N m RMS: the worst is named
    worst = next(e for e in hot.exceedances if e.limit == "continuous_torque")
    assert worst.motor == 1 and worst.value == pytest.approx(18 / math.sqrt(2), rel=1e-6)


@pytest.mark.parametrize("payload", [0.0, 1.0])
def test_net_work_of_an_extension_is_the_rise_of_the_centre_of_mass(proto, payload):
    """Rest to rest, no friction: the motors' net work is the potential energy gained, from
    the point masses of the links and joint parts (mera.arm.statics) and the payload."""
    start, end = motion_endpoints(proto, "extend")
    run = motor_run(ScissorDynamics.of(proto, payload), fixed_duration(start, end, 1.5, 4001))
    heights = []
    for q in (start, end):
        mass, pos = scissor_mass_points(proto, q[0], q[1])
        tip = proto.total_length * math.sin(q[0]) / 2 + proto.total_length * math.sin(q[1]) / 2
        heights.append(GRAVITY * (float(mass @ pos[:, 1]) + payload * tip))
    rise = heights[1] - heights[0]
    assert run.work == pytest.approx(rise, rel=1e-5)
    # in 1.5 s both motors drive all the way (power >= 0: they lift faster than the links
    # could fall), so what goes into the gearboxes is the rise over the efficiency; back down
    # they brake all the way, and with no regeneration nothing goes in
    assert run.power.min() >= -1e-12
    assert run.energy == pytest.approx(rise / proto.motors.efficiency, rel=1e-5)
    back = motor_run(ScissorDynamics.of(proto, payload), fixed_duration(end, start, 1.5, 4001))
    assert back.power.max() <= 1e-12 and back.energy == 0.0
    assert back.work == pytest.approx(-rise, rel=1e-5)


def test_with_no_motor_data_the_verdict_says_nothing_was_checked(proto):
    bare = proto.with_changes(motors={key: None for key in FULL})
    run = motor_run(
        ScissorDynamics.of(bare, 1.0), fixed_duration(*motion_endpoints(bare, "extend"), 0.2)
    )
    assert run.exceedances == ()
    assert run.verdict.startswith("nothing checked")
    # one limit is enough for "within every limit checked"
    some = proto.with_changes(motors={key: None for key in FULL} | {"max_speed": 100.0})
    run = motor_run(
        ScissorDynamics.of(some, 1.0), fixed_duration(*motion_endpoints(some, "extend"), 2.0)
    )
    assert run.verdict == "within every limit checked"
