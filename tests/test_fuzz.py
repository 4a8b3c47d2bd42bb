"""Fuzzing of the loaders and the CLI's option parsing (issue 12): about 10^4 hypothesis
examples in all, derandomised (the same examples on every run, as in CI).

Every input either loads, or raises mera's own error (:class:`~mera.errors.MeraError`) with a
message; nothing else is ever raised, and a loaded design's statics is never NaN. The CLI
answers every argument list with status 0, or status 2 and one ``error:`` line; never a
traceback.
"""

from __future__ import annotations

import copy
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import run_cli, without_progress
from mera.arm.design import MERA, arm_from_dict
from mera.arm.scene import scene_from_dict
from mera.design import design_from_dict, limits, load_design, resolve_design
from mera.errors import MeraError
from mera.examples import example_path
from mera.statics import solve_statics

FUZZ = settings(
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.function_scoped_fixture,
    ],
)

PROTO_DESIGN = resolve_design("iros2019")
PROTO = PROTO_DESIGN.to_dict()
SCENE = {
    "name": "fuzz",
    "arm": "mera",
    "margin": 0.02,
    "vehicle": {"x": 0.0, "y": 0.0, "heading_deg": 0.0},
    "target": {"point": [1.2, 0.0, 1.81], "approach": "down"},
    "planes": [{"name": "floor", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0]}],
    "cylinders": [
        {"name": "pipe", "point": [1.2, 0.0, 1.65], "axis": [0.0, 1.0, 0.0], "radius": 0.13}
    ],
    "boxes": [
        {"name": "crate", "center": [-1.0, 1.0, 0.3], "size": [0.4, 0.4, 0.6], "yaw_deg": 15.0}
    ],
}

#: Hostile scalars: the edges of every range, non-finite floats, huge ints, wrong types.
SCALARS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(
        [
            0.0,
            -0.0,
            1e-300,
            5e-324,
            1e308,
            -1e308,
            1e102,
            5.6e102,
            1e300,
            3e17,
            1e-9,
            180.0,
            179.0,
            1.0,
            64.0,
            65.0,
        ]
    ),
    st.integers(min_value=-(10**40), max_value=10**40),
    st.sampled_from([0, 1, 2, 64, 65, 10**6, 10**30]),
    st.booleans(),
    st.none(),
    st.text(max_size=12),
    st.sampled_from(["/etc/passwd", "/dev/zero", "iros2019", "nan", "1e308", ""]),
)
VALUES = st.one_of(
    SCALARS,
    st.lists(SCALARS, max_size=5),
    st.dictionaries(st.text(max_size=6), SCALARS, max_size=3),
)


def _paths(data, prefix=()):
    """Every (table path) of a nested dict/list: where a mutation can go."""
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, prefix + (i,))
    return out


@st.composite
def mutated(draw, base: dict, most: int = 3):
    """``base`` with 1..most places replaced, deleted, or given an unknown key."""
    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, most))):
        paths = [p for p in _paths(data) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = data
        for part in path[:-1]:
            parent = parent[part]
        action = draw(st.sampled_from(["replace", "replace", "replace", "delete", "extra"]))
        if action == "replace":
            parent[path[-1]] = draw(VALUES)
        elif action == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(SCALARS)
    return data


def _assert_mera_error(err: BaseException) -> None:
    assert isinstance(err, MeraError), f"{type(err).__name__}: {err}"
    assert str(err).strip(), "an error without a message"
    assert "\n" not in str(err), str(err)


def _assert_finite_statics(design) -> None:
    for q1, q2 in (design.contracted_posture, design.extended_posture):
        s = solve_statics(design, q1, q2, np.array([0.0, -9.8]))
        for array in (s.motor_torque, s.force_D, s.force_E, s.force_C, s.reaction_O):
            assert np.all(np.isfinite(array)), (design, q1, q2)


@settings(FUZZ, max_examples=5000)
@given(mutated(PROTO))
def test_design_loader_loads_or_names_the_problem(data):
    try:
        design = design_from_dict(data, source="fuzz")
    except Exception as err:  # noqa: BLE001  (the assertion is on its type)
        _assert_mera_error(err)
        return
    _assert_finite_statics(design)


@settings(FUZZ, max_examples=400)
@given(mutated(PROTO))
def test_design_files_load_or_name_the_problem(tmp_path_factory, data):
    import tomli_w

    path = tmp_path_factory.mktemp("fuzz") / "design.toml"
    try:
        path.write_text(tomli_w.dumps(data))
    except (TypeError, ValueError):  # not writable as TOML (None, a NaN key): a text file
        path.write_text(repr(data))
    try:
        design = load_design(path)
    except Exception as err:  # noqa: BLE001
        _assert_mera_error(err)
        return
    _assert_finite_statics(design)


@settings(FUZZ, max_examples=1500)
@given(mutated(MERA))
def test_arm_loader_loads_or_names_the_problem(data):
    try:
        arm = arm_from_dict(data, source="fuzz")
        for layer in arm.layers:  # the properties a loaded arm is used through
            _ = (layer.scissor, layer.torque_limit, layer.depth, layer.link_depth)
    except Exception as err:  # noqa: BLE001
        _assert_mera_error(err)
        return
    for layer in arm.layers:
        _assert_finite_statics(layer.scissor)


@settings(FUZZ, max_examples=1500)
@given(mutated(SCENE))
def test_scene_loader_loads_or_names_the_problem(data):
    try:
        scene = scene_from_dict(data, source="fuzz")
    except Exception as err:  # noqa: BLE001
        _assert_mera_error(err)
        return
    assert np.all(np.isfinite(scene.pose))
    for item in (*scene.planes, *scene.cylinders, *scene.boxes):
        for value in item.model_dump().values():
            if isinstance(value, (float, int)) and not isinstance(value, bool):
                assert math.isfinite(value)
            elif isinstance(value, tuple):
                assert all(math.isfinite(v) for v in value)
    if scene.target is not None:
        assert all(math.isfinite(v) for v in scene.target.point)


#: Values for the [motors] keys: the edges of every motors range (just inside and just
#: outside), and the hostile scalars.
_MOTOR_KEYS = [k.split(".", 1)[1] for k in limits.RANGES if k.startswith("motors.")]
MOTOR_VALUES = st.one_of(
    SCALARS,
    st.sampled_from(
        sorted(
            {
                v * f
                for k, (low, high, _) in limits.RANGES.items()
                if k.startswith("motors.")
                for v in (low, high)
                for f in (1.0, 0.999, 1.001)
            }
        )
    ),
    st.floats(min_value=1e-4, max_value=1e5),
)


@st.composite
def motor_tables(draw):
    """The prototype with 1..4 of its [motors] keys replaced or deleted."""
    data = copy.deepcopy(PROTO)
    for key in draw(st.lists(st.sampled_from(_MOTOR_KEYS), min_size=1, max_size=4, unique=True)):
        if draw(st.integers(0, 5)) == 0:
            data["motors"].pop(key, None)
        else:
            data["motors"][key] = draw(MOTOR_VALUES)
    return data


@settings(FUZZ, max_examples=600)
@given(motor_tables())
def test_motor_tables_load_or_name_the_problem_and_give_finite_checks(data):
    """Issue 25: every [motors] key has a range; a table that loads gives finite motor
    checks along a motion and a finite MJCF model (no inf s, nan J or 1e299 A)."""
    from mera.analysis.timing import fixed_duration, motion_endpoints, motor_run
    from mera.dynamics import ScissorDynamics
    from mera.present.mjcf import mjcf_text

    try:
        design = design_from_dict(data, source="fuzz")
    except Exception as err:  # noqa: BLE001
        _assert_mera_error(err)
        return
    for key in _MOTOR_KEYS:
        value = getattr(design.motors, key)
        if value is not None:
            low, high, _ = limits.RANGES[f"motors.{key}"]
            assert low <= value <= high, (key, value)
    dyn = ScissorDynamics.of(design, 1.0, (0.0, 0.0))
    run = motor_run(dyn, fixed_duration(*motion_endpoints(design, "extend"), 2.0, samples=41))
    summary = run.to_dict()
    for key in ("peak_torque", "rms_torque", "peak_speed", "peak_power"):
        assert np.all(np.isfinite(summary[key])), (key, summary[key])
    assert math.isfinite(run.energy) and math.isfinite(run.work)
    if run.peak_current is not None:
        assert np.all(np.isfinite(run.peak_current)) and np.all(run.peak_current < 1e9)
    xml = mjcf_text(design, payload=1.0)
    assert "inf" not in xml.lower() and "nan" not in xml.lower()


# ---- the measurement CSV of `mera calibrate` (issue 25) ---------------------------------------
_EXAMPLE_CSV = example_path("measurements_synthetic.csv").read_text()
_CSV_LINES = [line for line in _EXAMPLE_CSV.splitlines() if not line.startswith("#")][:8]
CELLS = st.one_of(
    st.sampled_from(
        [
            "nan",
            "-inf",
            "1e999",
            "1e300",
            "-1e300",
            "1e-300",
            "0",
            "-0",
            "180",
            "1500",
            "1_5",
            "0x10",
            "１２",  # fullwidth digits
            "١٢",  # Arabic-Indic digits
            "1.5e3",
            " 30 ",
            '"30"',
            '"3,0"',
            '"',
            "",
            "x" * 200,
            "D3_x",
            "sigma_m",
            "tip_x",
            "D99_y",
            "C0_x",
        ]
    ),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(max_size=10),
)


@st.composite
def measurement_files(draw):
    """The example's header and first rows with cells replaced, rows dropped or repeated."""
    rows = [line.split(",") for line in _CSV_LINES]
    for _ in range(draw(st.integers(1, 4))):
        action = draw(st.sampled_from(["cell", "cell", "cell", "drop", "repeat", "column"]))
        r = draw(st.integers(0, len(rows) - 1))
        if action == "cell":
            rows[r][draw(st.integers(0, len(rows[r]) - 1))] = draw(CELLS)
        elif action == "drop" and len(rows) > 1:
            del rows[r]
        elif action == "repeat":
            rows.insert(r, list(rows[r]))
        else:
            rows[r].append(draw(CELLS))
    return "\n".join(",".join(row) for row in rows) + "\n"


@settings(FUZZ, max_examples=1500)
@given(measurement_files())
def test_measurement_files_load_or_name_the_problem(text):
    """Every measurement file either loads with values a fit can use (finite, angles in
    0..180 with q1 < q2, loads within the CLI's bound, points within the arm's reach, a
    plausible noise), or raises mera's own one-line error."""
    from mera.calibration import parse_measurements

    try:
        data = parse_measurements(text, PROTO_DESIGN, source="fuzz.csv")
    except Exception as err:  # noqa: BLE001
        _assert_mera_error(err)
        assert len(str(err)) < 400, str(err)
        return
    for array in (data.q1, data.q2, data.load, data.measured):
        assert np.all(np.isfinite(array))
    assert np.all((data.q1 > 0) & (data.q1 < data.q2) & (data.q2 < math.pi))
    assert np.abs(data.load).max() <= limits.MAX_LOAD
    reach = limits.MAX_MEASURED_REACH * PROTO_DESIGN.total_length
    assert np.hypot(data.measured[..., 0], data.measured[..., 1]).max() <= reach
    if data.sigma is not None:
        low, high = limits.SIGMA_RANGE
        assert np.all((data.sigma >= low) & (data.sigma <= high))


# ---- the arm's joints and targets on the command line (issue 25) ----------------------------
JOINT_VALUES = st.one_of(
    st.sampled_from(["1e300", "-1e300", "nan", "inf", "360", "361", "-361", "1e-300", "0"]),
    st.floats(min_value=-400, max_value=400).map(lambda v: f"{v:.6g}"),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)
TARGET_VALUES = st.one_of(
    st.sampled_from(["5000", "-5000", "1000", "1001", "1e300", "nan", "0", "1.2", "1.81"]),
    st.floats(min_value=-2000, max_value=2000).map(lambda v: f"{v:.6g}"),
)


@st.composite
def arm_command_lines(draw):
    names = ("yaw", "l1q1", "l1q2", "l2q1", "l2q2")
    joints = " ".join(f"{n}={draw(JOINT_VALUES)}" for n in names)
    which = draw(st.sampled_from(["fk", "statics", "fk", "statics", "ik"]))  # ik is slower
    if which == "ik":
        target = [draw(TARGET_VALUES) for _ in range(3)]
        return ["arm", "ik", "--target", *target, "--samples", "4"]
    argv = ["arm", which, "--joints", joints, "--json"]
    if which == "statics" and draw(st.booleans()):
        argv += ["--payload", draw(st.sampled_from(["1e300", "-1", "nan", "1", "1e5", "1e6"]))]
    return argv


def _numbers(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from _numbers(v)
    elif isinstance(value, list):
        for v in value:
            yield from _numbers(v)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield float(value)


@settings(FUZZ, max_examples=200)
@given(arm_command_lines())
def test_arm_joints_and_targets_give_a_result_or_one_error_line(capsys, argv):
    """The arm's joints and targets: a finite answer with status 0, or status 2 and one
    ``error:`` line; never a result for 1e300 joints, a target beyond 1000 m or a payload
    beyond 1e5 kg (issue 25, item 10)."""
    code, out, err = run_cli(capsys, *argv)
    assert "Traceback" not in err and "Traceback" not in out, (argv, err)
    assert code in (0, 2), (argv, code, err)
    errors = [line for line in err.splitlines() if line.startswith("error: ")]
    assert len(errors) == (1 if code == 2 else 0), (argv, err)
    if code == 0 and argv[1] != "ik":
        import json

        numbers = list(_numbers(json.loads(out)))
        # finite, and bounded by what 1e5 kg at the arm's reach can make (no 8e300 N m)
        assert numbers and all(math.isfinite(v) and abs(v) < 1e9 for v in numbers), argv
    elif code == 0:
        assert "nan" not in out.lower() and "inf" not in out.lower(), (argv, out)


#: Option values a hostile user types.
TOKENS = st.one_of(
    st.sampled_from(
        [
            "nan",
            "inf",
            "-inf",
            "1e308",
            "-1e308",
            "1e-400",
            "0",
            "-0",
            "-1",
            "1",
            "5",
            "175",
            "180",
            "1e999",
            "10um",
            "1m",
            "1 mm",
            "5um,10um",
            "0:10:0",
            "1:0:1",
            "140:175:5",
            "",
            " ",
            "abc",
            "0x10",
            "--",
            "::::",
            "true",
            '{"yaw": true}',
            "{}",
            "[]",
            "yaw=nan",
            "l1q1=40 l1q2=100",
            "/dev/zero",
            "/etc/passwd",
            "iros2019",
            "mera",
        ]
    ),
    st.text(max_size=8),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)

#: Cheap commands and the options fuzzed for each (none of them runs for long when valid).
COMMANDS = {
    ("kinematics", "-d", "iros2019"): ["--q1", "--q2", "--ik"],
    ("statics", "-d", "iros2019"): ["--q1", "--q2", "--load"],
    ("deform", "-d", "iros2019", "--model", "paper"): ["--q1", "--q2", "--load", "--clearance"],
    ("torque-curve", "-d", "iros2019"): ["--points", "--load"],
    ("singularity", "-d", "iros2019", "--points", "3"): ["--load", "--clearance", "--reserve"],
    ("sweep", "-d", "iros2019", "--points", "3", "--payloads", "0"): ["--angles", "--clearances"],
    ("montecarlo", "-d", "iros2019", "--draws", "50", "--model", "paper"): [
        "--low",
        "--high",
        "--seed",
    ],
    ("arm", "fk"): ["--joints", "--vehicle"],
    ("design", "show"): [],
}
TWO = {"--load", "--ik"}
THREE = {"--vehicle"}


@st.composite
def command_lines(draw):
    base = draw(st.sampled_from(sorted(COMMANDS)))
    argv = list(base)
    if base == ("design", "show"):
        return argv + [draw(TOKENS)]
    for option in draw(st.lists(st.sampled_from(COMMANDS[base]), max_size=3, unique=True)):
        count = 2 if option in TWO else 3 if option in THREE else 1
        argv += [option, *(draw(TOKENS) for _ in range(count))]
    return argv


#: Command lines a run of the suite tries (each runs a command: ~50 ms); a longer hunt:
#: MERA_CLI_FUZZ_EXAMPLES=5000 python -m pytest tests/test_fuzz.py -k result_or_one
CLI_EXAMPLES = int(os.environ.get("MERA_CLI_FUZZ_EXAMPLES", "500"))


@settings(FUZZ, max_examples=CLI_EXAMPLES)
@given(command_lines())
def test_cli_options_give_a_result_or_one_error_line(capsys, argv):
    code, out, err = run_cli(capsys, *argv)
    assert "Traceback" not in err and "Traceback" not in out, (argv, err)
    assert code in (0, 2), (argv, code, err)
    lines = [line for line in without_progress(err).splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("error: ")]
    assert all(line.startswith(("error: ", "note: ", "warning: ")) for line in lines), (argv, err)
    assert len(errors) == (1 if code == 2 else 0), (argv, err)
    assert "nan" not in out.lower().replace("nan_", "") or argv[0] == "design", (argv, out)


# ---- the crashes and the silent nonsense of the issue, one regression each ------------------
@pytest.mark.parametrize(
    ("table", "key", "value", "words"),
    [
        ("section", "outer_height", 5.7e102, "section.outer_height"),  # OverflowError once
        ("scissor", "segments", 10**30, "more than the 64 segments"),  # numpy's dimension error
        ("scissor", "segments", 65, "more than the 64 segments"),
        ("joints", "clearance", 1.0, "plausible range [0, 0.001] m"),
        ("material", "density", 1e300, "material.density"),
        ("material", "youngs_modulus", 1e300, "material.youngs_modulus"),
        ("material", "youngs_modulus", 3e17, "plausible range"),  # the zero-torque frame
        ("joints", "mass_outer", 1e300, "joints.mass_outer"),
        ("scissor", "half_link_length", 1e300, "scissor.half_link_length"),
        ("limits", "min_base_angle_deg", 1e-9, "limits.min_base_angle_deg"),
        # issue 25, item 2: no [motors] key but continuous_torque had a range
        ("motors", "max_speed", 1e-300, "motors.max_speed"),  # a motion of inf s
        ("motors", "peak_torque", 1e300, "motors.peak_torque"),
        ("motors", "torque_constant", 1e-300, "motors.torque_constant"),  # 1.5e299 A
        ("motors", "torque_constant", 1e300, "motors.torque_constant"),
        ("motors", "rotor_inertia", 1e300, "motors.rotor_inertia"),
        ("motors", "current_limit", 1e-300, "motors.current_limit"),
        ("motors", "gear_ratio", 1e-300, "motors.gear_ratio"),
        ("motors", "efficiency", 1e-300, "motors.efficiency"),
    ],
)
def test_implausible_design_values_are_refused_naming_the_range(table, key, value, words):
    data = copy.deepcopy(PROTO)
    data[table][key] = value
    with pytest.raises(MeraError, match="plausible range|more than the 64") as info:
        design_from_dict(data, source="bad.toml")
    assert words in str(info.value) and str(info.value).startswith("bad.toml: ")


def test_a_plausible_design_beyond_the_models_warns(tmp_path, capsys):
    small = resolve_design("iros2019").with_changes(
        name="tiny",
        scissor={"half_link_length": 0.01},
        section={
            "outer_width": 0.003,
            "outer_height": 0.003,
            "inner_width": 0.002,
            "inner_height": 0.002,
        },
        joints={"clearance": 0.0005},
    )
    path = tmp_path / "tiny.toml"
    path.write_text(small.to_toml())
    code, out, err = run_cli(capsys, "design", "show", str(path))
    assert code == 0
    assert "warning: tiny: joints.clearance 0.0005 m is more than 1% of the shortest link" in err
    assert "no longer slender" in err


@pytest.mark.parametrize(
    "argv",
    [
        ["singularity", "-d", "iros2019", "--clearance", "1m"],
        ["sweep", "-d", "iros2019", "--clearances", "1m"],
        ["montecarlo", "-d", "iros2019", "--high", "1m"],
        ["montecarlo", "-d", "iros2019", "--draws", "50", "--low", "1um", "--high", "0"],
        ["statics", "-d", "iros2019", "--q1", "5", "--q2", "175", "--load", "0", "-1e308"],
        [
            "sweep",
            "-d",
            "iros2019",
            "--scheduler",
            "::::",
            "--angles",
            "170",
            "--clearances",
            "0",
            "--payloads",
            "0",
        ],
        [
            "arm",
            "fk",
            "--joints",
            '{"yaw": true, "l1q1": 40, "l1q2": 100, "l2q1": 20, "l2q2": 120}',
        ],
        ["arm", "fk", "--joints", "l1q1=-40 l1q2=100 l2q1=20 l2q2=120"],
        ["arm", "fk", "--joints", "l1q1=40 l1q2=100 l2q1=20 l2q2=360"],
        [
            "arm",
            "fk",
            "--vehicle",
            "0",
            "0",
            "inf",
            "--joints",
            "l1q1=40 l1q2=100 l2q1=20 l2q2=120",
        ],
        # the counts of the bombs, refused at once (docs/limits.md)
        ["torque-curve", "-d", "iros2019", "--points", "1000000"],
        ["singularity", "-d", "iros2019", "--points", "5000"],
        ["montecarlo", "-d", "iros2019", "--draws", "10000000"],
        ["arm", "ik", "--target", "1", "0", "1", "--samples", "100000"],
        ["sweep", "-d", "iros2019", "--angles", "20:170:1", "--clearances", "0,5um,10um,15um,20um"],
        ["search", "-d", "iros2019", "--reach", "2", "--payload", "1", "--segments", "1:200:1"],
        # issue 25, item 10: the arm's nonsense, answered with a result and exit 0 before
        ["arm", "statics", "--joints", "l1q1=40 l1q2=100 l2q1=20 l2q2=120", "--payload", "1e300"],
        ["arm", "fk", "--joints", "yaw=1e300 l1q1=40 l1q2=100 l2q1=20 l2q2=120"],
        [
            "arm",
            "fk",
            "--joints",
            '{"yaw": 1e300, "l1q1": 40, "l1q2": 100, "l2q1": 20, "l2q2": 120}',
        ],
        [
            "arm",
            "show",
            "--3d",
            "--out",
            "never.html",
            "--joints",
            "yaw=1e300 l1q1=40 l1q2=100 l2q1=20 l2q2=120",
        ],
        [
            "arm",
            "park",
            "--scene",
            str(example_path("pipe_inspection.toml")),
            "--target",
            "5000",
            "0",
            "1",
            "--no-plan",
        ],
        [
            "arm",
            "park",
            "--scene",
            str(example_path("pipe_inspection.toml")),
            "--min-torque-margin",
            "-1",
            "--no-plan",
        ],
        ["arm", "ik", "--target", "5000", "0", "1"],
        # issue 25, item 11: fullwidth digits are no number on the command line either
        ["sweep", "-d", "iros2019", "--angles", "１６０", "--clearances", "0", "--payloads", "0"],
        ["singularity", "-d", "iros2019", "--clearance", "１０um"],
    ],
)
def test_nonsense_options_get_one_error_line(capsys, argv):
    code, out, err = run_cli(capsys, *argv)
    err = without_progress(err)  # (an unreachable cluster is found once the work starts)
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1, (code, err)


def test_arm_fk_and_kinematics_refuse_the_same_angles(capsys):
    code, _, err = run_cli(capsys, "kinematics", "-d", "iros2019", "--q1", "-40", "--q2", "100")
    assert code == 2 and "0 < q1 < q2 < 180" in err
    code, _, err = run_cli(capsys, "arm", "fk", "--joints", "l1q1=-40 l1q2=100 l2q1=20 l2q2=120")
    assert code == 2 and "0 < q1 < q2 < 180" in err


@pytest.mark.parametrize(
    ("table", "key", "value"),
    [
        ("vehicle", "heading_deg", math.inf),
        ("vehicle", "x", math.nan),
        ("target", "point", [math.nan, 0.0, 1.0]),
        ("boxes", "yaw_deg", math.inf),
        ("cylinders", "point", [0.0, math.inf, 0.0]),
        ("planes", "point", [0.0, 0.0, math.nan]),
        ("boxes", "center", [1e300, 0.0, 0.0]),
    ],
)
def test_scenes_refuse_nan_and_inf(table, key, value):
    data = copy.deepcopy(SCENE)
    item = data[table][0] if isinstance(data[table], list) else data[table]
    item[key] = value
    with pytest.raises(MeraError, match=f"{table}"):
        scene_from_dict(data, source="scene.toml")


def test_extend_of_a_one_segment_design(tmp_path, capsys):
    one = resolve_design("iros2019").with_changes(name="one", scissor={"segments": 1})
    path = tmp_path / "one.toml"
    path.write_text(one.to_toml())
    code, out, err = run_cli(capsys, "extend", "-d", str(path), "--points", "3")
    assert code == 0, err
    assert out.count("yes") == 3  # every posture solved; no crossing segment to open


def test_design_files_that_are_not_files_are_refused(tmp_path, capsys):
    import os

    fifo = tmp_path / "d.toml"
    os.mkfifo(fifo)
    for path in ("/dev/zero", str(fifo), str(tmp_path)):
        code, _, err = run_cli(capsys, "design", "show", path)
        assert code == 2 and err.startswith("error: cannot read design file"), err
        # every reader goes through the one check: a measurement file too
        code, _, err = run_cli(
            capsys, "calibrate", "-d", "iros2019", "--data", path, "--fit", "clearance"
        )
        assert code == 2 and err.startswith("error: cannot read measurement file"), err


@pytest.mark.parametrize(
    ("table", "key", "value"),
    [
        ("vehicle", "length", 1e300),
        ("table", "continuous_torque", 1e300),
        ("mount", "offset", math.inf),
        ("end_effector", "offset_axial", 1e10),
        ("payload", "mass", 1e300),
    ],
)
def test_arm_values_beyond_their_bounds_are_refused(table, key, value):
    data = copy.deepcopy(MERA)
    data[table][key] = value
    with pytest.raises(MeraError, match=f"{table}.{key}"):
        arm_from_dict(data, source="arm.toml")
