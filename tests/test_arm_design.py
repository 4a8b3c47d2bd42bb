"""The arm description: preset, TOML round trip, relative design files, validation errors."""

from __future__ import annotations

import math

import pytest

from mera.arm.design import arm_from_dict, load_arm, resolve_arm
from mera.arm.kinematics import JOINT_NAMES, within_limits
from mera.design import resolve_design
from mera.errors import DesignError


def test_preset_numbers():
    arm = resolve_arm("mera")
    # layer 1 is the prototype with a stopper at 165 deg
    prototype = resolve_design("iros2019")
    assert arm.layer1.scissor == prototype.with_changes(
        name="iros2019-stopper165", limits={"max_base_angle_deg": 165.0}
    )
    assert arm.layer1.torque_limit == 22.0
    l2 = arm.layer2.scissor
    assert l2.total_length == pytest.approx(2 * 5 * 0.07)
    # 12 x 12 mm tube, 1 mm wall, Al: 0.118 kg/m over 2 l1 + 2 sum(link lengths) of tube
    tube = 2690 * (0.012**2 - 0.010**2) * (2 * 0.07 + 2 * (4 * 0.14 + 0.07))
    assert l2.total_mass == pytest.approx(tube + 10 * 0.008)
    stowed = [arm.stowed_joints[k] for k in JOINT_NAMES]
    assert stowed[2] - stowed[1] == pytest.approx(math.radians(165))  # against the stopper
    assert stowed[4] - stowed[3] == pytest.approx(math.radians(170))
    assert within_limits(arm, stowed)


def test_toml_round_trip(tmp_path):
    arm = resolve_arm("mera")
    path = tmp_path / "arm.toml"
    path.write_text(arm.to_toml())
    assert load_arm(path) == arm


def test_layer_design_file_relative_to_the_arm_file(tmp_path):
    (tmp_path / "designs").mkdir()
    (tmp_path / "designs" / "small.toml").write_text(
        resolve_design("iros2019")
        .with_changes(name="small", scissor={"segments": 4, "half_link_length": 0.06})
        .to_toml()
    )
    data = resolve_arm("mera").to_dict()
    data["layer2"]["design"] = "designs/small.toml"
    import tomli_w

    (tmp_path / "arm.toml").write_text(tomli_w.dumps(data))
    arm = load_arm(tmp_path / "arm.toml")
    assert arm.layer2.scissor.name == "small" and arm.layer2.scissor.total_length == pytest.approx(
        0.48
    )


@pytest.mark.parametrize(
    "change, match",
    [
        (
            {"vehicle": {"length": 0.6, "width": 0.5, "height": 0.4, "colour": 1}},
            "vehicle.colour: unknown key",
        ),
        ({"mount": {"offset": -0.1, "mass": 0.4}}, "mount.offset"),
        ({"table": {"radius": 0.2, "thickness": 0.05, "shaft_height": 0.2}}, "shaft_height"),
        ({"layer2": {"design": "nosuch", "max_speed_rpm": 10}}, "unknown design"),
    ],
)
def test_errors_name_the_key(change, match):
    data = resolve_arm("mera").to_dict() | change
    with pytest.raises(DesignError, match=match):
        arm_from_dict(data)
