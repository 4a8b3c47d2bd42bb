"""Design files: TOML round trips, presets, and the rejection of every kind of bad design."""

from __future__ import annotations

import copy
import json
import math

import pydantic
import pytest
import tomli_w

from mera.design import design_from_dict, load_design, resolve_design
from mera.errors import DesignError
from mera.design.presets import IROS2019
from conftest import run_cli


run = run_cli  # (exit status, stdout, stderr) of an in-process mera run


def preset_dict() -> dict:
    return copy.deepcopy(IROS2019)


# ---- round trips ----------------------------------------------------------------------------
def test_design_show_toml_reads_back_as_the_preset(tmp_path, capsys):
    code, out, err = run(capsys, "design", "show", "iros2019", "--toml")
    assert code == 0 and err == ""
    path = tmp_path / "proto.toml"
    path.write_text(out, encoding="utf-8")
    loaded = load_design(path)
    preset = resolve_design("iros2019")
    assert loaded == preset
    assert loaded.to_dict() == preset.to_dict()
    assert resolve_design(str(path)) == preset

    code, out_file, _ = run(
        capsys, "statics", "--design", str(path), "--q1", "5", "--q2", "175", "--json"
    )
    assert code == 0
    code, out_preset, _ = run(
        capsys, "statics", "--design", "iros2019", "--q1", "5", "--q2", "175", "--json"
    )
    assert code == 0
    assert json.loads(out_file)["motor_torque"] == pytest.approx(
        json.loads(out_preset)["motor_torque"], rel=1e-12
    )


def test_designs_compare_after_their_derived_arrays_are_used():
    a, b = resolve_design("iros2019"), resolve_design("iros2019")
    a.half_lengths, b.half_lengths  # noqa: B018 - used to be cached into __dict__
    assert a == b
    assert a != a.with_changes(joints={"clearance": 5e-6})


def test_non_uniform_design_round_trips(tmp_path):
    lengths = [0.15, 0.13, 0.12, 0.11, 0.1]
    d = resolve_design("iros2019").with_changes(
        name="tapered", scissor={"segments": 5, "half_link_length": lengths}
    )
    path = tmp_path / "tapered.toml"
    path.write_text(d.to_toml(), encoding="utf-8")
    back = load_design(path)
    assert back == d
    assert back.half_lengths.tolist() == lengths
    assert back.total_length == pytest.approx(2 * sum(lengths))


def test_explicit_section_round_trips(tmp_path):
    data = preset_dict()
    data["name"] = "explicit"
    data["section"] = {
        "area": 1.2e-4,
        "second_moment": 7.5e-9,
        "outer_width": 0.02,
        "outer_height": 0.02,
    }
    d = design_from_dict(data)
    path = tmp_path / "explicit.toml"
    path.write_text(d.to_toml(), encoding="utf-8")
    back = load_design(path)
    assert back == d
    assert back.section.cross_section_area == 1.2e-4
    assert back.section.in_plane_second_moment == 7.5e-9
    assert back.bending_stiffness == pytest.approx(68.6e9 * 7.5e-9)


def test_motors_and_limits_are_optional(tmp_path):
    data = preset_dict()
    del data["motors"], data["limits"]
    path = tmp_path / "minimal.toml"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    d = load_design(path)
    assert d.motors.continuous_torque is None
    assert (
        d.limits.max_base_angle_deg,
        d.limits.min_base_angle_deg,
        d.limits.min_tilt_deg,
        d.limits.max_tilt_deg,
    ) == (170.0, 20.0, 0.0, 180.0)
    assert "motors" not in d.to_dict()
    assert load_design(_write(tmp_path / "again.toml", d.to_toml())) == d


def test_design_list_names_the_preset(capsys):
    code, out, err = run(capsys, "design", "list")
    assert code == 0 and err == ""
    assert out.split()[0] == "iros2019"


# ---- invalid designs ------------------------------------------------------------------------
def _set(table, key, value):
    def change(data):
        (data[table] if table else data)[key] = value

    return change


def _drop(table, key=None):
    def change(data):
        if key is None:
            del data[table]
        else:
            del data[table][key]

    return change


_N = IROS2019["scissor"]["segments"]

INVALID = {
    "zero length": (
        _set("scissor", "half_link_length", 0.0),
        ["scissor.half_link_length", "greater than 0"],
    ),
    "negative length": (
        _set("scissor", "half_link_length", -0.125),
        ["scissor.half_link_length", "greater than 0"],
    ),
    "zero list element": (
        _set("scissor", "half_link_length", [0.125, 0.0] + [0.125] * (_N - 2)),
        ["half_link_length[1]", "greater than 0"],
    ),
    "negative list element": (
        _set("scissor", "half_link_length", [0.125, 0.125, -0.1] + [0.125] * (_N - 3)),
        ["half_link_length[2]", "greater than 0"],
    ),
    "list length": (
        _set("scissor", "half_link_length", [0.125] * (_N - 1)),
        ["scissor", "half_link_length", f"{_N - 1} values", f"segments = {_N}"],
    ),
    "string in list": (
        _set("scissor", "half_link_length", [0.125, "long"] + [0.125] * (_N - 2)),
        ["half_link_length[1]", "valid number"],
    ),
    "bore wider": (
        _set("section", "inner_width", 0.020),
        ["section", "inner_width", "bore larger"],
    ),
    "bore taller": (
        _set("section", "inner_height", 0.025),
        ["section", "inner_height", "bore larger"],
    ),
    "segments 0": (_set("scissor", "segments", 0), ["scissor.segments", "greater than or equal"]),
    "segments 1.5": (_set("scissor", "segments", 1.5), ["scissor.segments", "integer"]),
    "segments string": (_set("scissor", "segments", "8"), ["scissor.segments", "integer"]),
    "nan": (_set("material", "density", math.nan), ["material.density", "finite"]),
    "inf": (_set("material", "youngs_modulus", math.inf), ["material.youngs_modulus", "finite"]),
    "-inf clearance": (_set("joints", "clearance", -math.inf), ["joints.clearance", "finite"]),
    "nan in list": (
        _set("scissor", "half_link_length", [0.125] * (_N - 1) + [math.nan]),
        [f"half_link_length[{_N - 1}]", "finite"],
    ),
    "string for number": (
        _set("material", "density", "heavy"),
        ["material.density", "valid number"],
    ),
    "string for length": (
        _set("scissor", "half_link_length", "long"),
        ["scissor.half_link_length", "valid number"],
    ),
    "unknown top-level key": (_set(None, "colour", "red"), ["colour", "unknown key"]),
    "unknown key in table": (_set("joints", "friction", 0.1), ["joints.friction", "unknown key"]),
    "missing key": (_drop("joints", "clearance"), ["joints.clearance", "required key is missing"]),
    "missing table": (_drop("material"), ["material", "required key is missing"]),
    "table not a table": (_set(None, "scissor", 8), ["scissor", "must be a table"]),
    "negative mass": (
        _set("joints", "mass_outer", -0.021),
        ["joints.mass_outer", "greater than or equal to 0"],
    ),
    "zero motor torque": (
        _set("motors", "continuous_torque", 0.0),
        ["motors.continuous_torque", "greater than 0"],
    ),
    "min base angle = max": (
        _set("limits", "min_base_angle_deg", 170.0),
        ["limits", "min_base_angle_deg", "below max_base_angle_deg"],
    ),
    "min base angle > max": (
        _set("limits", "min_base_angle_deg", 175.0),
        ["limits", "min_base_angle_deg", "below max_base_angle_deg"],
    ),
    "max base angle 180": (
        _set("limits", "max_base_angle_deg", 180.0),
        ["limits.max_base_angle_deg", "less than 180"],
    ),
    "tilt limits": (_set("limits", "min_tilt_deg", 180.0), ["limits", "min_tilt_deg"]),
    "area without second moment": (
        _set("section", "area", 1e-4),
        ["section", "area and second_moment"],
    ),
    "empty name": (_set(None, "name", ""), ["name", "at least 1 character"]),
}


@pytest.mark.parametrize("change, expected", INVALID.values(), ids=INVALID.keys())
def test_invalid_design_dict_is_rejected(change, expected):
    data = preset_dict()
    change(data)
    with pytest.raises(DesignError) as info:
        design_from_dict(data, source="my.toml")
    message = str(info.value)
    assert message.startswith("my.toml: ")
    assert "\n" not in message
    for part in expected:
        assert part in message, (part, message)


@pytest.mark.parametrize("change, expected", INVALID.values(), ids=INVALID.keys())
def test_invalid_design_file_is_rejected(tmp_path, change, expected):
    data = preset_dict()
    change(data)
    # tomli_w writes nan/inf as TOML's own `nan`/`inf`, so these go through the TOML parser too.
    path = _write(tmp_path / "bad.toml", tomli_w.dumps(data))
    with pytest.raises(DesignError) as info:
        load_design(path)
    assert str(info.value).startswith(str(path))
    for part in expected:
        assert part in str(info.value)


@pytest.mark.parametrize("literal", ["nan", "inf", "-inf", "+nan"])
def test_toml_special_floats_are_rejected(tmp_path, literal):
    text = resolve_design("iros2019").to_toml().replace("density = 2690.0", f"density = {literal}")
    assert f"density = {literal}" in text
    with pytest.raises(DesignError, match=r"material\.density: .*finite"):
        load_design(_write(tmp_path / "special.toml", text))


def test_several_problems_are_counted():
    data = preset_dict()
    data["material"]["density"] = "heavy"
    data["joints"]["clearance"] = -1.0
    with pytest.raises(DesignError, match=r"more key"):
        design_from_dict(data)


def test_integer_values_are_accepted_as_floats():
    data = preset_dict()
    data["material"]["density"] = 2690
    data["joints"]["mass_center"] = 0
    d = design_from_dict(data)
    assert d.mass_per_length == pytest.approx(2690 * (0.02**2 - 0.016**2))


def test_unreadable_paths(tmp_path):
    with pytest.raises(DesignError, match="cannot read design file .*[Dd]irectory"):
        load_design(tmp_path)
    with pytest.raises(DesignError, match="cannot read design file .*No such file"):
        load_design(tmp_path / "missing.toml")
    with pytest.raises(DesignError, match="cannot read design file"):
        resolve_design(str(tmp_path / "missing.toml"))
    with pytest.raises(DesignError, match="unknown design 'nope'.*iros2019"):
        resolve_design("nope")


def test_invalid_toml_syntax(tmp_path):
    path = _write(tmp_path / "broken.toml", 'name = "x"\n[scissor\nsegments = 8\n')
    with pytest.raises(DesignError, match=r"broken\.toml: not valid TOML: .*line 2"):
        load_design(path)


def test_non_utf8_bytes(tmp_path):
    text = resolve_design("iros2019").to_toml().encode()
    path = tmp_path / "latin1.toml"
    path.write_bytes(text.replace(b'"iros2019"', b'"caf\xe9"'))
    with pytest.raises(DesignError, match="cannot read design file .*utf-8"):
        load_design(path)


def test_empty_file_names_a_missing_key(tmp_path):
    with pytest.raises(DesignError, match="required key is missing"):
        load_design(_write(tmp_path / "empty.toml", ""))


def test_design_objects_are_immutable():
    d = resolve_design("iros2019")
    with pytest.raises(pydantic.ValidationError, match=r"(?s)name.*Instance is frozen"):
        d.name = "other"  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):  # numpy's refusal of a frozen array
        d.half_lengths[0] = 1.0
    # both refusals left the preset as its dict says, and a design resolves to itself
    assert d.name == "iros2019"
    assert d.half_lengths.tolist() == [IROS2019["scissor"]["half_link_length"]] * 8
    assert resolve_design(d) is d


def _write(path, text: str):
    path.write_text(text, encoding="utf-8")
    return path
