"""Human output (issue 14, section 6): one table rule (four significant digits, 0 for round-off
of zero, "—" for a missing value and one line saying why), N·m everywhere, "no equilibrium"
instead of NaN lines, figure titles that name what they plot, Δ for q2 − q1 only, and the help
and README agreeing with the commands."""

from __future__ import annotations

import json
import math
import re
import shlex
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from conftest import run_cli

from mera.present.output import MISSING, table

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "src" / "mera" / "examples"
PROTO = ["--design", "iros2019"]
JOINTS = "yaw=0 l1q1=40 l1q2=100 l2q1=20 l2q2=120"


# ---- the table rule ---------------------------------------------------------------------------
def _cells(text: str) -> list[list[str]]:
    return [line.split() for line in text.splitlines()]


def test_four_significant_digits_and_large_numbers_without_exponent():
    rows = [[18.972453398220107], [0.1243451], [2868.09], [12345.6], [-170.0]]
    assert [r[0] for r in _cells(table(rows))] == ["18.97", "0.1243", "2868", "12350", "-170"]
    assert table([[7.872e-9]]) == "7.872e-09"


def test_round_off_of_zero_is_zero_relative_to_the_column():
    # 4.9e-14 beside 2868 is round-off; 4.9e-14 alone in its column is a value
    out = table([[(-2868.09, 4.90719e-14), 4.9e-14], [(-58.7, -4.9), 2e-14]])
    assert _cells(out)[0] == ["(-2868,", "0)", "4.9e-14"]
    # an exact -0.0 never shows its sign
    assert _cells(table([[-0.0, 3.0]]))[0] == ["0", "3"]
    # name-value tables judge each row alone: a tiny second moment beside 540 stays
    kv = table([["EI", 540.019], ["I", 7.872e-9]], quantity_per_row=True)
    assert _cells(kv)[1] == ["I", "7.872e-09"]


def test_missing_values_show_a_dash_and_the_reason_once():
    out = table(
        [[1.0, None], [math.nan, 2.0], [3.0, np.float64("nan")]],
        ["a", "b"],
        missing="no stable equilibrium at this posture",
    )
    lines = out.splitlines()
    assert out.count(MISSING) == 3 + 1  # three cells and the legend
    assert lines[-1] == f"{MISSING}: no stable equilibrium at this posture"
    assert "nan" not in out and "None" not in out
    # no missing cell: no legend line
    assert MISSING not in table([[1.0]], ["a"], missing="never shown")


# ---- every command's table --------------------------------------------------------------------
COMMANDS = {
    "design show": ["design", "show", "iros2019"],
    "placements": ["design", "placements"],
    "kinematics": ["kinematics", *PROTO, "--q1", "5", "--q2", "175"],
    "statics": ["statics", *PROTO, "--q1", "5", "--q2", "175", "--load", "0", "-9.8"],
    "deform paper": ["deform", *PROTO, "--q1", "5", "--q2", "175", "--load", "0", "-9.8"],
    "deform past 180": ["deform", *PROTO, "--q1", "1", "--q2", "179", "--load", "0", "-50"],
    "deform locked": [
        "deform",
        *PROTO,
        "--q1",
        "5",
        "--q2",
        "175",
        "--load",
        "0",
        "-9.8",
        "--clearance",
        "10um",
        "--model",
        "nonlinear",
    ],
    "torque-curve": ["torque-curve", *PROTO, "--points", "7"],
    "extend locked": ["extend", *PROTO, "--points", "6", "--load", "0", "-9.8"],
    "singularity": ["singularity", *PROTO],
    "singularity locked": ["singularity", *PROTO, "--load", "0", "-9.8", "--points", "10"],
    "critical": [
        "critical",
        *PROTO,
        "--vary",
        "clearance",
        "--q1",
        "5",
        "--q2",
        "175",
        "--load",
        "0",
        "-9.8",
    ],
    "sweep": ["sweep", *PROTO, "--angles", "170", "--clearances", "0,10um", "--payloads", "0,1"],
    "solutions": ["solutions", *PROTO, "--points", "10"],
    "search": [
        "search",
        *PROTO,
        "--reach",
        "1.5",
        "--payload",
        "0.5",
        "--segments",
        "8",
        "--lengths",
        "100mm",
        "--angles",
        "160",
    ],
    "montecarlo": ["montecarlo", *PROTO, "--draws", "40", "--payload", "0"],
    "dynamics": ["dynamics", *PROTO, "--motion", "extend"],
    "calibrate": [
        "calibrate",
        *PROTO,
        "--data",
        str(EXAMPLES / "measurements_synthetic.csv"),
        "--fit",
        "clearance,youngs_modulus",
    ],
    "analyze": ["analyze"],
    "arm fk": ["arm", "fk", "--joints", JOINTS],
    "arm statics": ["arm", "statics", "--joints", JOINTS],
}
_SCENE = str(EXAMPLES / "pipe_inspection.toml")
ARM_PLANNING = {
    "arm ik": ["arm", "ik", "--scene", _SCENE],
    "arm plan": ["arm", "plan", "--scene", _SCENE],
    "arm park": ["arm", "park", "--scene", _SCENE, "--from", "-3", "0", "0", "--count", "3"],
}

NUMBER = re.compile(r"(?<![\w.°])-?\d+(?:\.\d+)?(?:e[-+]\d+)?(?![\w.])")
ROUND_OFF = re.compile(r"\de-(?:1\d|[2-9]\d|\d{3})\b")  # 1e-10 and smaller: round-off
NEG_ZERO = re.compile(r"(?<![\w.])-0(?:\.0+)?(?![\w.])")


def _significant(token: str) -> int:
    mantissa = token.lstrip("-").split("e")[0]
    digits = mantissa.replace(".", "").lstrip("0")
    if "." not in mantissa:
        digits = digits.rstrip("0")  # 12350: four significant digits
    return len(digits)


def _table_bodies(text: str) -> list[str]:
    """The rows under each header separator (``----  ---``), up to the first non-row line."""
    lines, rows = text.splitlines(), []
    for i, line in enumerate(lines):
        if re.fullmatch(r"-+(?: +-+)*", line):
            width = len(line)
            for row in lines[i + 1 :]:
                if (
                    not row.strip()
                    or row.startswith(MISSING + ":")
                    or len(row) > width + 40
                    or ": " in row
                ):
                    break
                rows.append(row)
    return rows


def _check_human(text: str) -> None:
    assert not re.search(r"\bnan\b", text, re.IGNORECASE), text
    assert "None" not in text, text
    assert not NEG_ZERO.search(text), text
    vectors = re.findall(r"\((-?[\d.]+(?:e[-+]\d+)?(?:, -?[\d.]+(?:e[-+]\d+)?)+)\)", text)
    for chunk in _table_bodies(text) + vectors:  # a p-value of 1e-43 in a sentence is no round-off
        assert not ROUND_OFF.search(chunk), chunk
    assert not re.search(r"\bN m\b|\bNm\b", text), text
    for row in _table_bodies(text):
        for token in NUMBER.findall(row):
            assert _significant(token) <= 4, (token, row)
    if MISSING in text:  # a missing value is explained, once
        assert text.count(f"{MISSING}:") == 1, text


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_table_is_human(capsys, name):
    code, out, err = run_cli(capsys, *COMMANDS[name])
    assert code == 0, err
    _check_human(out)


@pytest.mark.parametrize("name", list(ARM_PLANNING))
def test_the_arm_planning_tables_are_human(capsys, name):
    pytest.importorskip("ompl")
    code, out, err = run_cli(capsys, *ARM_PLANNING[name])
    assert code == 0, err
    _check_human(out)


def test_statics_table_shows_the_symmetric_zero_as_zero(capsys):
    """At the symmetric posture (q1 + q2 = 180°) with a vertical load the crossing pins carry
    no vertical force (mirror symmetry about the y axis): the solver's 4.9e-14 shows as 0."""
    code, out, _ = run_cli(
        capsys, "statics", *PROTO, "--q1", "5", "--q2", "175", "--load", "0", "-9.8"
    )
    assert code == 0
    for k in range(1, 8):
        row = next(line for line in out.splitlines() if line.startswith(f"C{k} "))
        force = re.findall(r"\(([^)]*)\)", row)[1]
        assert force.split(", ")[1] == "0", row


def test_table_numbers_are_the_json_numbers_to_four_digits(capsys):
    code, out, _ = run_cli(capsys, "torque-curve", *PROTO, "--points", "5")
    code_j, text, _ = run_cli(capsys, "torque-curve", *PROTO, "--points", "5", "--json")
    assert code == code_j == 0
    data = json.loads(text)
    first = out.splitlines()[2].split()  # the contracted posture
    tau = data["curves"][1]["tau1"][0]
    # the paper's rigid torque with the 9.8 N payload at the contracted posture: 19 N·m
    assert tau == pytest.approx(19.0, abs=0.05)
    assert float(first[4]) == pytest.approx(tau, rel=5e-4)
    assert len(first[4].replace(".", "")) == 4


# ---- deform at a posture that locks ------------------------------------------------------------
def test_deform_where_the_frame_locks_says_no_equilibrium(capsys):
    code, out, err = run_cli(capsys, *COMMANDS["deform locked"])
    assert code == 0, err
    assert "no equilibrium" in out
    assert "mera critical" in out
    assert "tip displacement" not in out and "τ1" not in out
    # the same posture, load and clearance past the critical clearance (1.936 µm in README,
    # located by continuation): the JSON keeps its nulls
    code, text, _ = run_cli(capsys, *COMMANDS["deform locked"], "--json")
    data = json.loads(text)
    assert data["status"] == "no_equilibrium"
    assert data["tip_displacement"] == [None, None]
    assert data["motor_torque"] == [None, None]


# ---- figures ----------------------------------------------------------------------------------
def _texts(fig) -> list[str]:
    out = [fig._suptitle.get_text()] if fig._suptitle else []
    for ax in fig.axes:
        out += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()]
        legend = ax.get_legend()
        if legend is not None:
            out += [t.get_text() for t in legend.get_texts()]
    return out


def test_torque_curve_figure_names_each_plotted_load(proto):
    from mera.analysis.extension import torque_curve
    from mera.present.plotting import torque_curve_figure

    curve = torque_curve(proto, [(0.0, 0.0), (0.0, -9.8)], 9)
    fig = torque_curve_figure(proto, curve)
    ax = fig.axes[0]
    title = ax.get_title()
    assert "2 loads" in title and "9 postures" in title
    assert "self-weight only" in title and "self-weight + payload" in title
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "τ1, self-weight only" in legend
    assert any(t.startswith("τ1, self-weight + payload") and "9.8 N" in t for t in legend)
    # each legend entry is the line it names: the loaded τ1 curve is the larger one
    lines = {line.get_label(): line.get_ydata() for line in ax.get_lines()}
    loaded = next(k for k in lines if k.startswith("τ1, self-weight +"))
    assert np.all(lines[loaded] > lines["τ1, self-weight only"])
    plt.close(fig)


def test_delta_means_the_base_angle_only(proto):
    from mera.analysis.verdict import simulate_extension
    from mera.deformation.nonlinear import deform_nonlinear
    from mera.present.plotting import extension_figure, mechanism_figure

    from mera.analysis.verdict import judge

    run = simulate_extension(proto, (0.0, -9.8), proto.joints.clearance, 6)
    q1, q2 = proto.contracted_posture
    figs = [
        extension_figure(run, judge(run).to_dict()),
        mechanism_figure(proto, deform_nonlinear(proto, q1, q2, (0.0, -2.0)), (0.0, -2.0)),
        mechanism_figure(proto, deform_nonlinear(proto, q1, q2, (0.0, -9.8)), (0.0, -9.8)),
    ]
    texts = [t for fig in figs for t in _texts(fig)]
    for fig in figs:
        plt.close(fig)
    for text in texts:
        if "Δ" in text:
            assert "Δ = q2 − q1" in text, text
        assert "nan" not in text, text
    assert any("opening beyond the ideal" in t for t in texts)
    assert any("tip displacement (" in t for t in texts)


# ---- help and README --------------------------------------------------------------------------
def test_analyze_gives_the_verdict_of_singularity(capsys):
    code, out, err = run_cli(capsys, "analyze", "--json")
    assert code == 0, err
    cases = json.loads(out)["cases"]
    for case in cases:
        w = [str(v) for v in case["load"]]
        code, text, _ = run_cli(capsys, "singularity", *PROTO, "--load", *w, "--json")
        expected = json.loads(text)
        got = case["verdict"]
        for key in ("verdict", "peak_torque", "min_margin_deg", "clearance", "points"):
            assert got[key] == expected[key], key
        assert got["strength"] == expected["strength"]
    # on its own weight the prototype's frame extends but its first crossing pin overloads the
    # assumed bearing (mera.strength); with the paper's 9.8 N it locks (README)
    assert [c["verdict"]["verdict"] for c in cases] == ["overstressed", "no_equilibrium"]
    assert cases[0]["verdict"]["strength"]["limiting"] == "C1 bearing rating"
    code, out, _ = run_cli(capsys, "analyze")
    assert "LOCKS" in out and "OVERSTRESSED" in out


def test_the_main_job_is_report_in_every_help(capsys):
    _, root, _ = run_cli(capsys, "--help")
    assert "main job: `mera report`" in " ".join(root.split())
    _, analyze, _ = run_cli(capsys, "analyze", "--help")
    assert "main job" not in analyze.lower()


def test_torque_curve_help_lists_load(capsys):
    code, out, _ = run_cli(capsys, "torque-curve", "--help")
    assert code == 0
    options = out[out.index("Options:") :]
    assert re.search(r"^\s+--load WX WY\s", options, re.MULTILINE), out


def _readme_command_lines() -> list[tuple[str, bool]]:
    """Every ``mera ...`` span of README, with whether it is a command line of the table of
    commands (its first column: a full usage, required options included) or a mention."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    spans = []
    for line in text.splitlines():
        usage = line.split(" | ")[0] if line.startswith("| `mera ") else ""
        spans += [(span, True) for span in re.findall(r"`(mera [^`]+)`", usage)]
        spans += [(span, False) for span in re.findall(r"`(mera [^`]+)`", line[len(usage) :])]
    spans += [(part.strip(), True) for part in re.findall(r"&& (mera [^\n`]+)", text)]
    return spans


def _command_path(words: list[str], groups: dict[str, set[str]]) -> list[str]:
    path = []
    for word in words:
        names = groups.get(" ".join(path), set())
        if word in names:
            path.append(word)
        else:
            break
    return path


def _help_options(capsys, path: list[str]) -> tuple[set[str], list[set[str]]]:
    """(every option name, the names of each required option) from ``mera PATH --help``."""
    code, out, _ = run_cli(capsys, *path, "--help")
    assert code == 0, path
    options = out[out.index("Options:") :]
    names, required, current = set(), [], set()
    for line in options.splitlines():
        m = re.match(r"^  (-\S.*?)(?:\s{2,}|$)", line)
        if m:
            current = set(re.findall(r"(?<![\w-])(--?[\w-]+)", m.group(1).split(" <")[0]))
            names |= current
        if "[required]" in line:
            required.append(current)
    return names, required


def _groups(capsys) -> dict[str, set[str]]:
    def commands(path):
        _, out, _ = run_cli(capsys, *path, "--help")
        if "Commands:" not in out:
            return set()
        block = out[out.index("Commands:") :].splitlines()[1:]
        return {m.group(1) for line in block if (m := re.match(r"^  ([\w-]+)", line))}

    groups = {"": commands([])}
    for sub in ("design", "arm"):
        groups[sub] = commands([sub])
    return groups


def test_readme_command_lines_agree_with_the_help(capsys):
    """Each README command line names a real command and each option it names is in that
    command's --help; the command table's usages name every option the help marks
    [required] (a `a / b / c` line expands to one command line per name)."""
    groups = _groups(capsys)
    checked = []
    for span, usage in _readme_command_lines():
        words = shlex.split(span.replace("\\|", "|"))[1:]
        path = _command_path(words, groups)
        if not path and words and all(w.startswith("-") for w in words):
            root, _ = _help_options(capsys, [])  # `mera --version`: an option of mera itself
            assert set(words) <= root, f"README: {span!r} names no option of mera"
            continue
        assert path, f"README: {span!r} names no command"
        rest = words[len(path) :]
        variants = [path]
        if rest[:1] == ["/"]:  # `mera arm fk / statics / ik`
            names = [w for w in rest if w != "/"]
            assert all(n in groups[" ".join(path[:-1])] for n in names), span
            variants += [path[:-1] + [n] for n in names]
            rest = []
        for variant in variants:
            known, required = _help_options(capsys, variant)
            named = set(re.findall(r"(?<![\w-])(--?[a-z][\w-]*)", " ".join(rest)))
            unknown = named - known
            assert not unknown, (
                f"README: {span!r}: {sorted(unknown)} not in `mera {' '.join(variant)} --help`"
            )
            missing = [sorted(r) for r in required if not r & named]  # -d or --design
            assert not (usage and missing), f"README: {span!r} omits required {sorted(missing)}"
            if usage:
                checked.append(" ".join(variant))
    # the table names every command group's commands
    assert {"report", "arm urdf", "arm show", "torque-curve", "analyze"} <= set(checked)


def test_the_report_tables_read_like_the_cli_tables():
    """A number reads the same in the HTML report as in a CLI table: four significant digits,
    round-off of zero as 0, a missing value as the same dash."""
    from mera.present.output import MISSING, table
    from mera.present.report import _table

    rows = [[2868.123, 4.9e-14, None], [-0.0, 1583.25, float("nan")]]
    html_cells = re.findall(r"<td>(.*?)</td>", _table(["a", "b", "c"], rows))
    assert html_cells == ["2868", "0", MISSING, "0", "1583", MISSING]
    text_cells = table(rows).split()
    assert text_cells == html_cells


@pytest.mark.parametrize("load", [(0.0, 0.0), (0.0, -9.8)])
def test_the_extension_figure_shows_the_verdicts_margin(capsys, tmp_path, load):
    """The figure's margin is `mera singularity`'s (the stable branch from the contracted
    posture): with 9.8 N at 10 µm the prototype locks there, and the figure says so instead of
    a margin taken over postures the arm never reaches."""
    from mera.present.plotting import extension_figure
    from mera.analysis.verdict import judge, simulate_extension

    code, out, _ = run_cli(
        capsys, "singularity", "--design", "iros2019", "--load", *map(str, load), "--json"
    )
    assert code == 0
    cli = json.loads(out)
    proto = __import__("mera").resolve_design("iros2019")
    run = simulate_extension(proto, load)
    fig = extension_figure(run, judge(run).to_dict())
    title = fig.axes[0].get_title()
    plt.close(fig)
    if cli["peak_torque"] is None:
        assert "no stable branch" in title and "margin" not in title
    else:
        assert f"{cli['min_margin_deg']:.4g}°" in title
