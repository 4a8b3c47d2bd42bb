"""Outputs never clobber (issue 12): the atomic writer refuses links, devices, FIFOs and
directories in the way; ``--out -`` writes text to standard output; report, analyze and sweep
refuse a non-empty directory holding no earlier mera output; SIGINT and SIGTERM remove the
scratch and print one ``error:`` line. Every target here lives in ``tmp_path`` (the device
cases use a mocked stat or a node made in ``tmp_path``; nothing writes to a real device)."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from conftest import assert_user_error, run_cli, without_progress
from mera.present import output
from mera.present.output import (
    MARKER,
    atomic_path,
    check_directory_target,
    check_file_target,
    staged_directory,
    write_text_atomic,
)


# ---- the atomic writer -------------------------------------------------------------------------
def test_a_symlink_target_is_refused_and_left_alone(tmp_path, capsys):
    pointed = tmp_path / "real.urdf"
    pointed.write_text("keep")
    link = tmp_path / "link.urdf"
    link.symlink_to(pointed)
    line = assert_user_error(*run_cli(capsys, "arm", "urdf", "--out", str(link)))
    assert "symbolic link" in line and str(link) in line
    assert link.is_symlink() and pointed.read_text() == "keep"
    dangling = tmp_path / "dangling.urdf"
    dangling.symlink_to(tmp_path / "nowhere")
    with pytest.raises(OSError, match="symbolic link"):
        write_text_atomic(dangling, "x")
    assert dangling.is_symlink() and not (tmp_path / "nowhere").exists()
    # a link to standard output (the /proc/self/fd/1 case of the issue)
    fd_link = tmp_path / "stdout.urdf"
    fd_link.symlink_to("/proc/self/fd/1")
    line = assert_user_error(*run_cli(capsys, "arm", "urdf", "--out", str(fd_link)))
    assert "symbolic link" in line and fd_link.is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "dangling.urdf",
        "link.urdf",
        "real.urdf",
        "stdout.urdf",
    ]


def test_a_fifo_target_is_refused_without_opening_it(tmp_path, capsys):
    fifo = tmp_path / "pipe.urdf"
    os.mkfifo(fifo)

    # a FIFO without a reader blocks whoever opens it for writing: the alarm turns a block
    # into a failure instead of a hung suite (a guard, not a timing claim)
    def blocked(signum, frame):
        raise AssertionError("mera opened the FIFO and blocked")

    previous = signal.signal(signal.SIGALRM, blocked)
    signal.alarm(60)
    try:
        line = assert_user_error(*run_cli(capsys, "arm", "urdf", "--out", str(fifo)))
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert "not a regular file" in line
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert [p.name for p in tmp_path.iterdir()] == ["pipe.urdf"]  # no temporary file left


def test_a_device_target_is_refused_mocked_stat(tmp_path, monkeypatch, capsys):
    """``--out /dev/full`` as root once became a regular file: a character device (here a
    mocked stat of a path in tmp_path) is refused before anything is written."""
    dev = tmp_path / "full"
    real_lstat = os.lstat

    def lstat(path, *a, **k):
        if Path(path) == dev:
            return os.stat_result((stat.S_IFCHR | 0o666, 0, 0, 1, 0, 0, 0, 0, 0, 0))
        return real_lstat(path, *a, **k)

    monkeypatch.setattr(output.os, "lstat", lstat)
    line = assert_user_error(*run_cli(capsys, "arm", "urdf", "--out", str(dev)))
    assert "not a regular file" in line and str(dev) in line
    assert not dev.exists() and list(tmp_path.iterdir()) == []


def test_a_real_device_node_in_tmp_path_is_refused(tmp_path, capsys):
    node = tmp_path / "null"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # the /dev/null device
    except (PermissionError, OSError) as err:
        pytest.skip(f"cannot make a device node here: {err}")
    line = assert_user_error(*run_cli(capsys, "arm", "urdf", "--out", str(node)))
    assert "not a regular file" in line and "'-' for standard output" in line
    assert stat.S_ISCHR(os.lstat(node).st_mode)


def test_a_directory_in_the_way_of_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "x.urdf").mkdir()
    line = assert_user_error(*run_cli(capsys, "arm", "urdf", "--out", str(tmp_path / "x.urdf")))
    assert "is a directory" in line


def test_a_target_appearing_during_the_write_is_not_replaced(tmp_path):
    target = tmp_path / "late.txt"
    with pytest.raises(OSError, match="symbolic link"):
        with atomic_path(target) as tmp:
            tmp.write_text("new")
            target.symlink_to(tmp_path / "elsewhere")
    assert target.is_symlink() and [p.name for p in tmp_path.iterdir()] == ["late.txt"]


def test_a_regular_file_is_still_replaced_atomically(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    write_text_atomic(target, "new")
    assert target.read_text() == "new" and [p.name for p in tmp_path.iterdir()] == ["out.txt"]
    check_file_target(target)  # no complaint


def test_out_dash_writes_the_urdf_to_stdout(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(capsys, "arm", "urdf", "--out", "-")
    assert code == 0 and err == ""
    assert ET.fromstring(out).tag == "robot"
    assert list(tmp_path.iterdir()) == []  # no file named "-"
    with pytest.raises(OSError, match="only for text"):
        with atomic_path("-"):
            pass


def test_csv_dash_replaces_the_sweep_table(capsys):
    code, out, err = run_cli(
        capsys,
        "sweep",
        "-d",
        "iros2019",
        "--angles",
        "170",
        "--clearances",
        "0",
        "--payloads",
        "0",
        "--points",
        "5",
        "--csv",
        "-",
    )
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0].startswith("max_base_angle_deg,") and len(lines) == 2
    assert_user_error(*run_cli(capsys, "sweep", "-d", "iros2019", "--csv", "-", "--json"))


# ---- output directories --------------------------------------------------------------------------
def test_report_and_analyze_refuse_a_foreign_non_empty_directory(tmp_path, capsys, monkeypatch):
    import mera.analysis.summary
    import mera.present.report
    import mera.analysis.sweeps

    def the_work(*args, **kwargs):
        raise AssertionError("the work started before the directory was checked")

    # refused before the work, not after it: the work itself would fail the test
    monkeypatch.setattr(mera.analysis.summary, "summarize", the_work)
    monkeypatch.setattr(mera.present.report, "build_report", the_work)
    monkeypatch.setattr(mera.analysis.sweeps, "run_sweep", the_work)
    foreign = tmp_path / "home"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("mine")
    for argv in (
        ["analyze", "--out", str(foreign)],
        ["report", "--quick", "--out", str(foreign)],
        ["sweep", "-d", "iros2019", "--plot-dir", str(foreign)],
    ):
        line = assert_user_error(*run_cli(capsys, *argv))
        assert "no earlier mera output" in line and str(foreign) in line
    assert [p.name for p in foreign.iterdir()] == ["thesis.tex"]
    line = assert_user_error(*run_cli(capsys, "analyze", "--out", "/"))
    assert "no earlier mera output" in line


def test_analyze_writes_into_a_new_or_empty_directory_and_again_over_its_output(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    code, _, err = run_cli(capsys, "analyze", "--out", str(empty))
    assert code == 0, err
    names = sorted(p.name for p in empty.iterdir())
    assert MARKER in names and "summary.json" in names
    code, _, err = run_cli(capsys, "analyze", "--out", str(empty))  # a second run
    assert code == 0, err
    assert sorted(p.name for p in empty.iterdir()) == names
    assert [p.name for p in tmp_path.iterdir()] == ["empty"]  # no scratch left beside it


def test_staged_directory_refuses_links_and_odd_files_in_the_way(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    with pytest.raises(OSError, match="symbolic link"):
        check_directory_target(link)
    earlier = tmp_path / "earlier"
    with staged_directory(earlier) as scratch:
        (scratch / "a.txt").write_text("1")
    victim = tmp_path / "victim"
    victim.write_text("keep")
    (earlier / "a.txt").unlink()
    (earlier / "a.txt").symlink_to(victim)  # a link planted where the next run writes
    with pytest.raises(OSError, match="symbolic link"):
        with staged_directory(earlier) as scratch:
            (scratch / "a.txt").write_text("2")
    assert victim.read_text() == "keep" and (earlier / "a.txt").is_symlink()
    fifo = earlier / "b.txt"
    (earlier / "a.txt").unlink()
    os.mkfifo(fifo)
    with pytest.raises(OSError, match="not a regular file"):
        with staged_directory(earlier) as scratch:
            (scratch / "b.txt").write_text("2")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["earlier", "link", "real", "victim"]


# ---- signals --------------------------------------------------------------------------------
#: Runs ``mera analyze --out OUT`` with the figure writer slowed down inside the staged
#: directory, so that a signal arrives while the scratch directory exists.
SLOW_ANALYZE = textwrap.dedent("""
    import sys, time
    import mera.present.plotting
    real = mera.present.plotting.save_figure
    def slow(fig, path):
        real(fig, path)
        print("scratch written", flush=True)
        time.sleep(60)
    mera.present.plotting.save_figure = slow
    from mera.cli import main
    main(["analyze", "--out", sys.argv[1]])
""")


@pytest.mark.parametrize(
    ("sig", "code", "words"),
    [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")],
)
def test_a_signal_removes_the_scratch_and_prints_one_error_line(tmp_path, sig, code, words):
    out = tmp_path / "out1"
    env = dict(
        os.environ,
        MPLBACKEND="Agg",
        PYTHONPATH=os.pathsep.join(
            [str(Path(output.__file__).parents[2]), os.environ.get("PYTHONPATH", "")]
        ),
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", SLOW_ANALYZE, str(out)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout.readline().strip() == "scratch written"
        scratch = [p for p in tmp_path.iterdir() if p.name.startswith(".out1-")]
        assert len(scratch) == 1 and scratch[0].is_dir()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    assert proc.returncode == code, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines == [f"error: {words}" + (" (SIGTERM)" if sig == signal.SIGTERM else "")], err
    assert list(tmp_path.iterdir()) == []  # no scratch, no half-written out1


def test_animate_to_an_unwritable_path_prints_only_the_error_line(tmp_path):
    """The issue: `arm plan --animate` to an unwritable path exited 2 but also printed two
    lines of a matplotlib UserWarning (an animation never saved, collected at exit)."""
    import mera
    from mera.examples import example_path

    scene = example_path("pipe_inspection.toml")
    env = dict(
        os.environ,
        MPLBACKEND="Agg",
        PYTHONPATH=os.pathsep.join(
            [str(Path(mera.__file__).parents[1]), os.environ.get("PYTHONPATH", "")]
        ),
    )
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "mera",
            "arm",
            "plan",
            "--scene",
            str(scene),
            "--animate",
            "/proc/mera-cannot-write-here.gif",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert r.returncode == 2, r.stderr
    err = without_progress(r.stderr)  # (the file is written at the end, after the work's stages)
    assert err.startswith("error: /proc/mera-cannot-write-here.gif: ")
    assert err.count("\n") == 1 and "Warning" not in r.stderr, r.stderr


# ---- issue 25: the marker vouches for what mera wrote (item 3) ------------------------------
def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tree(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*")}


def test_a_foreign_folder_with_a_report_json_is_not_taken_for_mera_output(
    tmp_path, capsys, monkeypatch
):
    """The issue: a folder holding the user's own report.json, report.html and extension.png
    passed for earlier mera output, and `mera report --out` replaced all three. Without
    mera's marker it is refused, before the work, and left as it was."""
    import mera.present.report

    def the_work(*args, **kwargs):
        raise AssertionError("the work started before the directory was checked")

    monkeypatch.setattr(mera.present.report, "build_report", the_work)
    mine = tmp_path / "mine"
    mine.mkdir()
    for name in ("report.json", "report.html", "extension.png"):
        (mine / name).write_text(f"the user's own {name}")
    before = _tree(mine)
    for argv in (
        ["report", "--quick", "--out", str(mine)],
        ["analyze", "--out", str(mine)],
        ["sweep", "-d", "iros2019", "--plot-dir", str(mine)],
    ):
        line = assert_user_error(*run_cli(capsys, *argv))
        assert "no earlier mera output" in line and str(mine) in line
    assert _tree(mine) == before


def test_the_marker_lists_each_file_with_its_sha256(tmp_path):
    out = tmp_path / "out"
    with staged_directory(out) as scratch:
        (scratch / "a.txt").write_text("one")
        (scratch / "sub").mkdir()
        (scratch / "sub" / "b.bin").write_bytes(bytes(range(256)))
    marker = __import__("json").loads((out / MARKER).read_text())
    assert marker["written_by"] == "mera"
    assert marker["files"] == {
        "a.txt": _sha256(out / "a.txt"),
        "sub/b.bin": _sha256(out / "sub" / "b.bin"),
    }
    # a second run replaces its own files and keeps vouching for the ones it left
    with staged_directory(out) as scratch:
        (scratch / "a.txt").write_text("two")
    marker = __import__("json").loads((out / MARKER).read_text())
    assert (out / "a.txt").read_text() == "two"
    assert marker["files"] == {
        "a.txt": _sha256(out / "a.txt"),
        "sub/b.bin": _sha256(out / "sub" / "b.bin"),
    }


def test_a_file_the_marker_does_not_vouch_for_is_never_replaced(tmp_path, capsys, monkeypatch):
    """In a folder mera wrote, a file the user changed since, or added, is not mera's: a run
    that would replace it is refused and moves nothing (the marker is left as it was)."""
    out = tmp_path / "out"
    with staged_directory(out) as scratch:
        (scratch / "report.html").write_text("mera's page")
        (scratch / "report.json").write_text("{}")
    (out / "report.html").write_text("edited by hand")
    before = _tree(out)
    with pytest.raises(OSError, match="was not written by mera"):
        check_directory_target(out, ["report.html"])
    # the command checks the names it always writes before the work
    import mera.present.report

    def the_work(*args, **kwargs):
        raise AssertionError("the work started before the directory was checked")

    monkeypatch.setattr(mera.present.report, "build_report", the_work)
    line = assert_user_error(*run_cli(capsys, "report", "--quick", "--out", str(out)))
    assert "report.html" in line and "was not written by mera" in line
    # a file added by the user under a name that a run writes: refused when the run ends
    (out / "report.html").unlink()
    (out / "extension.png").write_text("the user's figure")
    before = _tree(out)
    with pytest.raises(OSError, match="extension.png.*|was not written by mera"):
        with staged_directory(out) as scratch:
            (scratch / "report.html").write_text("new page")
            (scratch / "extension.png").write_text("new figure")
    assert _tree(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no scratch left


@pytest.mark.parametrize("text", ["mine\n", '{"written_by": "me", "format": 1, "files": {}}'])
def test_a_marker_mera_did_not_write_is_refused(tmp_path, text):
    out = tmp_path / "out"
    out.mkdir()
    (out / MARKER).write_text(text)
    (out / "report.html").write_text("the user's")
    with pytest.raises(OSError, match="not a marker that mera writes"):
        with staged_directory(out) as scratch:
            (scratch / "report.html").write_text("new")
    assert (out / "report.html").read_text() == "the user's"


def test_a_marker_of_an_older_mera_vouches_for_no_file(tmp_path):
    """Before issue 25 the marker was one line of text: its folder is still mera's, but
    none of its files can be told from a user's, so none is replaced."""
    out = tmp_path / "out"
    out.mkdir()
    (out / MARKER).write_text("written by mera (a later run may replace these files)\n")
    (out / "report.html").write_text("old")
    with pytest.raises(OSError, match="was not written by mera"):
        with staged_directory(out) as scratch:
            (scratch / "report.html").write_text("new")
    with staged_directory(out) as scratch:  # a new name is written
        (scratch / "other.txt").write_text("new")
    assert (out / "report.html").read_text() == "old" and (out / "other.txt").exists()


# ---- issue 25: the outputs of one command appear together (item 12) -------------------------
SWEEP = ["sweep", "-d", "iros2019", "--points", "3", "--angles", "170", "--clearances", "0"]


def test_an_interrupted_sweep_leaves_neither_its_csv_nor_its_heat_maps(
    tmp_path, capsys, monkeypatch
):
    """The issue: an interrupted `sweep --csv F --plot-dir D` left a complete new CSV and no
    (or the earlier) heat maps. Interrupted while the second heat map is drawn, it now
    leaves neither, nor any temporary file."""
    import mera.present.plotting
    from mera.errors import Interrupted

    real = mera.present.plotting.save_figure
    drawn = []

    def interrupted(fig, path):
        drawn.append(path)
        if len(drawn) == 2:
            import matplotlib.pyplot as plt

            plt.close(fig)  # as save_figure would
            raise Interrupted(signal.SIGINT)
        return real(fig, path)

    monkeypatch.setattr(mera.present.plotting, "save_figure", interrupted)
    csv, plots = tmp_path / "cells.csv", tmp_path / "maps"
    code, out, err = run_cli(
        capsys, *SWEEP, "--payloads", "0", "--csv", str(csv), "--plot-dir", str(plots)
    )
    assert code == 130 and without_progress(err).strip() == "error: interrupted", (code, err)
    assert len(drawn) == 2
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setattr(mera.present.plotting, "save_figure", real)
    code, out, err = run_cli(
        capsys, *SWEEP, "--payloads", "0", "--csv", str(csv), "--plot-dir", str(plots)
    )
    assert code == 0, err
    assert csv.read_text().startswith("max_base_angle_deg,")
    assert sorted(p.name for p in plots.iterdir()) == [
        MARKER,
        "sweep_min_margin_deg.png",
        "sweep_peak_torque.png",
        "sweep_verdict.png",
    ]
    # with the CSV on standard output the heat maps are written too
    plots2 = tmp_path / "maps2"
    code, out, err = run_cli(
        capsys, *SWEEP, "--payloads", "0", "--csv", "-", "--plot-dir", str(plots2)
    )
    assert code == 0 and out.startswith("max_base_angle_deg,") and (plots2 / MARKER).exists()


def test_two_outputs_of_one_write_appear_together_or_not_at_all(tmp_path):
    from mera.cli.paths import write_outputs

    a, b = tmp_path / "a.toml", tmp_path / "b.png"
    b.mkdir()  # the second target is refused: the first is not written either
    with pytest.raises(OSError, match="is a directory"):
        write_outputs([(a, "x"), (b, b"y")])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.png"]
    b.rmdir()
    write_outputs([(a, "x"), (b, b"y")])
    assert a.read_text() == "x" and b.read_bytes() == b"y"


def test_signals_are_held_while_the_outputs_are_renamed():
    """The renames of a commit run with SIGINT held back: the handler runs after the last
    one, so an interrupt cannot split the outputs."""
    seen = []
    previous = signal.signal(signal.SIGINT, lambda *a: seen.append("handled"))
    try:
        with output._signals_held():
            os.kill(os.getpid(), signal.SIGINT)
            seen.append("renamed")
        seen.append("after")
    finally:
        signal.signal(signal.SIGINT, previous)
    assert seen == ["renamed", "handled", "after"]


# ---- issue 25: output targets checked before the work (item 14) -----------------------------
def test_calibrate_and_deform_refuse_a_link_before_the_work(tmp_path, capsys, monkeypatch):
    import mera.calibration
    import mera.cli.scissor
    from mera.examples import example_path

    def the_work(*args, **kwargs):
        raise AssertionError("the work started before the output was checked")

    monkeypatch.setattr(mera.calibration, "calibrate", the_work)
    monkeypatch.setattr(mera.cli.scissor, "_deform", the_work)
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    data = str(example_path("measurements_synthetic.csv"))
    calibrate = ["calibrate", "-d", "iros2019", "--data", data, "--fit", "clearance"]
    for name, argv in (
        ("fit.toml", [*calibrate, "--out"]),
        ("fit.png", [*calibrate, "--plot"]),
        ("shape.png", ["deform", "-d", "iros2019", "--q1", "5", "--q2", "175", "--plot"]),
    ):
        link = tmp_path / name
        link.symlink_to(victim)
        line = assert_user_error(*run_cli(capsys, *argv, str(link)))
        assert "symbolic link" in line and name in line
        assert link.is_symlink() and victim.read_text() == "keep"


# ---- issue 25: an interrupt while the modules import (item 13) ------------------------------
#: Put on PYTHONPATH as sitecustomize.py: numpy's import (the first heavy one of the command
#: line) says so and then takes 60 s, so that a signal lands in the import window.
SLOW_IMPORT = textwrap.dedent("""
    import sys, time

    class SlowNumpy:
        def find_spec(self, name, path=None, target=None):
            if name == "numpy":
                sys.meta_path.remove(self)
                print("importing numpy", flush=True)
                time.sleep(60)
            return None

    sys.meta_path.insert(0, SlowNumpy())
""")


def _entry_points() -> list[list[str]]:
    """`python -m mera` and the installed console script (`mera = "mera.cli:main"`)."""
    import shutil

    runs = [[sys.executable, "-m", "mera"]]
    script = shutil.which("mera", path=str(Path(sys.executable).parent))
    if script:
        runs.append([script])
    return runs


@pytest.mark.parametrize("entry", range(2))
@pytest.mark.parametrize(
    ("sig", "code", "words"),
    [(signal.SIGINT, 130, "error: interrupted"), (signal.SIGTERM, 143, "error: terminated")],
)
def test_a_signal_while_the_modules_import_is_one_error_line(tmp_path, entry, sig, code, words):
    """The issue: SIGINT in the first seconds, while the modules still import, printed a
    KeyboardInterrupt traceback, and SIGTERM killed the process without a word. The handlers
    come first now (mera.cli is light; main() imports the command line under them)."""
    runs = _entry_points()
    if entry >= len(runs):
        pytest.skip("no console script installed beside this Python")
    (tmp_path / "sitecustomize.py").write_text(SLOW_IMPORT)
    src = str(Path(output.__file__).parents[2])
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=os.pathsep.join([str(tmp_path), src]))
    proc = subprocess.Popen(
        [*runs[entry], "design", "list"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout.readline().strip() == "importing numpy"
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    assert proc.returncode == code, (proc.returncode, err)
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(words), err
    assert "Traceback" not in err and out == ""
