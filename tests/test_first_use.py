"""What a new user tripped over (issue 23), one test (or more) per item, and `mera --version`.

The app's layout at 1280 px (item 2) is checked in a real browser: test_app_browser.py,
``test_nothing_is_cut_off_at_1280_px``. Park's reproducibility: test_arm_park.py. Progress:
test_progress.py. The sweep's cells against the verdict engine: test_sweep_continuation.py.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import mera
from conftest import assert_user_error, run_cli
from mera.analysis.sweeps import SweepSpec, run_sweep
from mera.analysis.verdict import assess, judge, simulate_extension

ROOT = Path(__file__).resolve().parents[1]
PIPE = ROOT / "src" / "mera" / "examples" / "pipe_inspection.toml"
G = 9.80665


@pytest.fixture(scope="module")
def proto():
    return mera.resolve_design("iros2019")


# ---- mera --version ----------------------------------------------------------------------------
def test_version_is_the_installed_packages(capsys):
    from importlib import metadata

    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    installed = metadata.version(pyproject["name"])
    assert installed == pyproject["version"] == mera.__version__
    code, out, err = run_cli(capsys, "--version")
    assert code == 0 and err == "" and out == f"mera {installed}\n"
    # it answers before the command line is imported (mera.cli stays light)
    r = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys; from mera.cli import main\ntry:\n main(['--version'])"
            "\nexcept SystemExit: pass\nprint('typer' in sys.modules, 'numpy' in sys.modules)",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.stdout.splitlines() == [f"mera {installed}", "False False"], r.stderr


# ---- 1. the margins figure of a design that locks -----------------------------------------------
def test_the_margins_figure_says_what_locks(proto):
    from mera.present.plotting import margins_figure

    locked = judge(simulate_extension(proto, (0.0, -G), 10e-6, points=5)).to_dict()
    locked["critical"] = {"clearance_under_load": {"critical": 1.925e-6, "mode_segment": 8}}
    fig = margins_figure(locked, proto)
    texts = " ".join(" ".join(t.get_text().split()) for t in fig.axes[0].texts)
    assert not fig.axes[0].patches  # no empty bars and axes
    assert "No margin to show" in texts and "locks before the arm moves" in texts
    assert "1.925 µm" in texts and "segment 8" in texts
    held = judge(simulate_extension(proto, (0.0, 0.0), 10e-6, points=5)).to_dict()
    fig = margins_figure(held, proto)
    assert len(fig.axes[0].patches) == 2 * proto.n and not fig.axes[0].texts


def test_the_apps_margins_figure_says_what_locks(proto):
    pytest.importorskip("plotly")
    from mera.app.designer.figures import margins_figure

    for load, locks in (((0.0, -G), True), ((0.0, 0.0), False)):
        ext = {"verdict": assess(proto, load, 10e-6, points=5)}
        notes = [a.text for a in margins_figure(proto, ext, load).layout.annotations]
        assert bool(notes and "No margin to show" in notes[0]) == locks


def test_app_titles_fit_their_cards():
    pytest.importorskip("plotly")
    from mera.app.designer.figures import NOTE_CHARACTERS, TITLE_CHARACTERS, figure_title

    long = "iros2019: mechanism at q1 = 5.0°, q2 = 175.0°"
    title = figure_title([long, "self-weight only"], ["x" * 150], "segment 3 is driven past 180°")
    lines = re.sub(r"</?(sup|b)>", "", title["text"]).split("<br>")
    assert all(len(line) <= max(TITLE_CHARACTERS, NOTE_CHARACTERS) for line in lines)
    assert "self-weight only" in title["text"] and title["top"] > 100


# ---- 3. the solutions table ----------------------------------------------------------------
def test_the_solutions_table_has_the_reports_columns(capsys):
    from mera.present.output import SOLUTION_HEADER

    code, out, err = run_cli(capsys, "solutions", "-d", "iros2019", "--quiet")
    assert code == 0, err
    header = out.splitlines()[0]
    for column in SOLUTION_HEADER:
        assert column in header
    assert "change" in header and "cost" in header
    stopper = next(line for line in out.splitlines() if line.startswith("stopper "))
    assert "a stopper at the largest angle that extends" in stopper
    assert re.search(r"stopper: at 167\.3\d°, the largest contracted angle", out)


def test_a_value_below_its_limit_never_reads_as_the_limit():
    from mera.present.output import beside_limit, format_cells

    for value, limit in ((21.99998, 22.0), (21.9996, 22.0), (22.00003, 22.0), (0.66667, 2 / 3)):
        shown = beside_limit(value, limit)
        text = format_cells([[shown]])[0][0]
        assert (float(text) < limit) == (value < limit) and float(text) != limit, text
    assert beside_limit(18.97, 22.0) == 18.97  # far from it: the table's rule alone
    assert format_cells([[beside_limit(21.99998, 22.0)]])[0][0] == "21.99998"


# ---- 4. the sweep maps -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def uneven_sweep(proto):
    # uneven clearances, and 150 deg whose boundary lies far beyond the map (247 um)
    spec = SweepSpec((150.0, 170.0, 175.0), (0.0, 2e-6, 10e-6), (0.0, 1.0), points=5, safety=1.5)
    return run_sweep(proto, spec)


def test_the_sweep_maps_read_as_they_should(uneven_sweep):
    from matplotlib.collections import QuadMesh

    from mera.present.plotting import CELL_WORDS, sweep_figure

    fig = sweep_figure(uneven_sweep, "verdict")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    axes = [ax for ax in fig.axes if ax.collections and isinstance(ax.collections[0], QuadMesh)]
    assert len(axes) == 2
    first = axes[0]
    # uneven clearances drawn unevenly: the cells' edges at the midpoints, in um
    mesh = first.collections[0]
    edges = np.unique(mesh.get_coordinates()[..., 0].round(9))
    np.testing.assert_allclose(edges, [-1.0, 1.0, 6.0, 14.0])

    # the boundary lies inside the map only where it is inside; beyond, a label says how far
    def boundary(ax):
        (line,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("lock boundary")]
        return np.asarray(line.get_xdata(), dtype=float)

    x0, x1 = boundary(first), boundary(axes[1])  # self-weight, 1 kg
    # 150 deg: 247 um and 222 um, beyond the map; 170 deg: 19.5 um beyond it, 1.93 um inside
    assert np.isnan(x0[:2]).all() and x0[2] == pytest.approx(0.0, abs=1e-9)
    assert np.isnan(x1[0]) and 1.9 < x1[1] < 2.0
    labels = {t.get_text() for t in first.texts if t.get_text().startswith("→")}
    assert labels == {"→ 246.9", "→ 19.5"}
    xmax = max(edges)
    for t in first.texts:  # no label pinned to the map's right edge
        if t.get_text().startswith("→"):
            assert t.get_position()[0] > xmax
    # every cell word inside its cell
    for t in first.texts:
        if t.get_text() in CELL_WORDS.values():
            box = t.get_window_extent(renderer)
            c, a = t.get_position()
            cells = edges[np.searchsorted(edges, c) - 1 : np.searchsorted(edges, c) + 1]
            left, right = (first.transData.transform((v, a))[0] for v in cells)
            assert left <= box.x0 and box.x1 <= right, t.get_text()
    # the legend under the maps, over no row
    legend = fig.legends[0].get_window_extent(renderer)
    assert legend.y1 < min(ax.get_window_extent(renderer).y0 for ax in axes)
    # the words of the map explained under it: 175 deg reads singular under 1 kg
    notes = " ".join(t.get_text() for t in fig.texts)
    assert "180° = singular" in notes and "snapped through" in notes
    assert "locks = no_equilibrium" in notes


def test_the_torque_map_marks_the_motors_limit(uneven_sweep):
    from mera.present.plotting import sweep_figure

    fig = sweep_figure(uneven_sweep, "peak_torque")
    colourbar = fig.axes[-1]
    assert any(list(ln.get_ydata()) == [22.0, 22.0] for ln in colourbar.get_lines())
    assert "22 N·m: over_torque" in " ".join(t.get_text() for t in fig.texts)


# ---- 5. short reprs ------------------------------------------------------------------------------
def test_results_print_in_a_line_or_two(proto):
    v = mera.judge(mera.simulate_extension(proto, (0.0, 0.0), 10e-6, points=5), safety=1.5)
    for obj in (v, v.run, v.run.result, mera.solve_statics(proto, 0.1, 3.0, (0.0, -G))):
        text = repr(obj)
        assert len(text) < 400 and "array(" not in text, text
    text = repr(v)
    assert "verdict='overstressed'" in text and "peak_torque=10.55" in text
    assert "limiting='C1 bearing rating'" in text and "clearance='10 µm'" in text


# ---- 6. noise is not a value ---------------------------------------------------------------------
def test_round_off_of_a_symmetric_tip_reads_zero(capsys):
    from mera.present.output import vector_text

    assert vector_text((-1.937e-08, -20.11)) == "(0, -20.11)"
    assert vector_text((-0.0009696, -31.2)) == "(0, -31.2)"
    assert vector_text((0.02, -31.2)) == "(0.02, -31.2)"  # a real one stays
    for model in ("paper", "nonlinear"):
        code, out, err = run_cli(
            capsys,
            "deform",
            "-d",
            "iros2019",
            "--q1",
            "5",
            "--q2",
            "175",
            "--payload",
            "0",
            "--model",
            model,
        )
        assert code == 0, err
        tip = next(line for line in out.splitlines() if line.startswith("tip displacement"))
        assert re.fullmatch(r"tip displacement = \(0, -\d+\.\d+\) mm", tip), tip


# ---- 7. options that did nothing, or failed late -------------------------------------------------
def test_a_clearance_the_rigid_model_would_ignore_is_refused(capsys):
    for command in (["deform", "--q1", "5", "--q2", "175"], ["singularity"], ["extend"]):
        line = assert_user_error(
            *run_cli(capsys, *command, "-d", "iros2019", "--model", "rigid", "--clearance", "10um")
        )
        assert "--clearance" in line and "rigid" in line
    code, _, err = run_cli(
        capsys, "singularity", "-d", "iros2019", "--model", "rigid", "--clearance", "0"
    )
    assert code == 0, err


def test_arm_show_checks_its_options_before_anything_else(capsys, tmp_path):
    # the scene is not even read: the option's mistake comes first
    line = assert_user_error(
        *run_cli(
            capsys,
            "arm",
            "show",
            "--out",
            str(tmp_path / "x.html"),
            "--scene",
            str(tmp_path / "missing.toml"),
        )
    )
    assert "--out" in line and ".html needs --3d" in line
    assert not (tmp_path / "x.html").exists()


def test_arm_commands_without_a_scene_do_not_offer_its_arm(capsys):
    for command in ("urdf", "mjcf", "statics", "modes"):
        code, out, _ = run_cli(capsys, "arm", command, "--help")
        assert code == 0
        assert "scene" not in out.lower(), command
    code, out, _ = run_cli(capsys, "arm", "plan", "--help")
    assert "scene's arm" in out  # where there is a scene, its arm is the default


# ---- 8. the docs, and the arm preset as TOML -----------------------------------------------------
def test_the_arm_page_says_each_thing_once_and_as_it_is():
    page = (ROOT / "docs" / "arm.md").read_text()
    headings = re.findall(r"^##+ .*$", page, re.MULTILINE)
    assert len(headings) == len(set(headings))
    assert "(`serial`)" not in page and "(`urdf_joints`)" in page
    model = (ROOT / "docs" / "model.md").read_text()
    assert "above 85°" not in model and "above 85.5°" in model


def test_the_toml_tables_are_documented():
    from mera.arm import design, scene

    for cls in (
        design.Vehicle,
        design.Table,
        design.Mount,
        design.EndEffector,
        design.Payload,
        design.Stowed,
        scene.PlaneObstacle,
        scene.CylinderObstacle,
        scene.BoxObstacle,
        scene.VehiclePose,
        scene.Target,
    ):
        doc = cls.__doc__ or ""
        assert "Attributes" in doc and doc.strip().startswith(
            ("The", "A", "An", "How", "What", "Where")
        ), cls
        for name in cls.model_fields:
            assert name in doc, (cls.__name__, name)
    api = (ROOT / "docs" / "api" / "arm.md").read_text()
    assert "::: mera.arm.design" in api and "::: mera.arm.scene" in api


def test_the_arm_preset_prints_as_toml_that_reads_back(capsys, tmp_path):
    from mera.arm.design import load_arm, resolve_arm

    code, out, err = run_cli(capsys, "arm", "show", "--toml")
    assert code == 0 and err == ""
    path = tmp_path / "arm.toml"
    path.write_text(out)
    assert load_arm(path) == resolve_arm("mera")
    code, out, _ = run_cli(capsys, "arm", "show", "--toml", "--scene", str(PIPE))
    assert code == 0 and tomllib.loads(out)["name"] == "mera"
    assert_user_error(*run_cli(capsys, "arm", "show", "--toml", "--3d"))


# ---- 9. units and axes ---------------------------------------------------------------------------
def test_lock_errors_say_micrometres():
    from mera.arm.design import resolve_arm
    from mera.arm.planning import describe_lock

    text = describe_lock(resolve_arm("mera"), np.array([0.0, 0.1]), "nonlinear")
    assert "10 µm clearance" in text and " um" not in text


def test_the_side_view_gives_height_above_the_floor():
    from mera.arm.plotting import arm_figure
    from mera.arm.scene import load_scene
    from mera.arm.kinematics import JOINT_NAMES

    scene, arm = load_scene(PIPE)
    q = np.array([arm.stowed_joints[k] for k in JOINT_NAMES])
    fig = arm_figure(arm, q, scene, scene.target.point)
    side = fig.axes[0]
    labels = [child.get_ylabel() for child in side.child_axes]
    assert labels == ["height above the floor Z (m)"] and not side.yaxis.get_visible()
    # the ceiling (Z = 2.08 m in the scene file) is drawn at 2.08 on that axis
    (ceiling,) = [ln for ln in side.get_lines() if ln.get_label() == "ceiling"]
    shaft = arm.table.shaft_height
    assert np.allclose(np.asarray(ceiling.get_ydata()) + shaft, 2.08)


# ---- 10. the suite itself ------------------------------------------------------------------------
def test_a_run_of_the_fem_tests_ends_quietly():
    """No figure warning and no "Process 0 Terminating" after the summary."""
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            str(ROOT / "tests" / "test_fem_oracle.py"),
            "-k",
            "linear",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert r.returncode in (0, 5), r.stdout + r.stderr  # 5: the FEM engine is missing
    assert "Process 0 Terminating" not in r.stdout + r.stderr
    summary = r.stdout.strip().splitlines()[-1]
    assert re.search(r"passed|skipped|deselected", summary), r.stdout


def test_figures_do_not_pile_up(proto, tmp_path):
    """Twenty-five figures saved in one test: pyplot warns past 20 open; save_figure closes
    each (and a fixture closes whatever a test leaves open)."""
    import warnings

    import matplotlib.pyplot as plt

    from mera.present.plotting import margins_figure, save_figure

    data = judge(simulate_extension(proto, (0.0, 0.0), 10e-6, points=3)).to_dict()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        for i in range(25):
            save_figure(margins_figure(data, proto), tmp_path / f"m{i}.png")
    assert plt.get_fignums() == []


def test_json_of_park_has_no_stopwatch(capsys):
    code, out, err = run_cli(
        capsys, "arm", "park", "--scene", str(PIPE), "--no-plan", "--json", "--quiet"
    )
    assert code == 0, err
    assert "search_time_s" not in json.loads(out)
