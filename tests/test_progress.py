"""Progress of long work (issue 23): a bar on a terminal, one line per stage when standard
error is not one, nothing with --quiet."""

from __future__ import annotations

import io
import os
import pty
import select
import subprocess
import sys

import pytest

from mera.compute.progress import Progress

SWEEP = [
    "sweep",
    "-d",
    "iros2019",
    "--angles",
    "160,170",
    "--clearances",
    "0,10um",
    "--payloads",
    "0,1",
    "--points",
    "5",
]
STAGES = [
    "[sweep 1/4] lock boundary (4 critical clearances by continuation)",
    "[sweep 2/4] contracted postures (8 cells)",
    "[sweep 3/4] one extension path per angle and payload",
    "[sweep 4/4] whole paths",
]


def _environment() -> dict:
    return {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "100"}


def test_on_a_terminal_the_stages_are_bars():
    """stderr a pseudo-terminal: tqdm bars, redrawn in place (carriage returns), each stage
    named; the table still goes to stdout."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, "-m", "mera", *SWEEP],
        stdout=subprocess.PIPE,
        stderr=slave,
        env=_environment(),
    )
    os.close(slave)
    seen = b""
    while True:
        ready, _, _ = select.select([master], [], [], 120)
        if not ready:
            break
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        seen += chunk
    out, _ = proc.communicate(timeout=120)
    os.close(master)
    assert proc.returncode == 0
    text = seen.decode("utf-8", "replace")
    assert "\r" in text  # a bar redrawn in place, not lines
    for stage in ("[sweep 1/4] lock boundary", "[sweep 2/4] contracted postures"):
        assert stage in text
    assert "cell" in text and "/8" in text  # the cells' bar counts to 8
    assert b"verdict" in out and b"[sweep" not in out


def test_not_on_a_terminal_one_line_a_stage():
    r = subprocess.run(
        [sys.executable, "-m", "mera", *SWEEP],
        capture_output=True,
        text=True,
        env=_environment(),
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 4 and "\r" not in r.stderr
    for line, stage in zip(lines, STAGES, strict=True):
        assert line.startswith(stage), line
    assert "[sweep" not in r.stdout


def test_quiet_says_nothing(capsys):
    from conftest import run_cli

    code, out, err = run_cli(capsys, *SWEEP, "--quiet")
    assert code == 0 and err == "" and "verdict" in out


def test_the_library_is_silent_unless_asked(capsys):
    from mera import resolve_design
    from mera.analysis.sweeps import SweepSpec, run_sweep

    run_sweep(resolve_design("iros2019"), SweepSpec((160.0,), (0.0,), (0.0,), points=3))
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("terminal", [False, True])
def test_a_stage_reports_its_items(terminal):
    class Stream(io.StringIO):
        def isatty(self):
            return terminal

    stream = Stream()
    work = Progress("search", enabled=True, stream=stream)
    assert list(work.iterate(range(3), "candidates", unit="design")) == [0, 1, 2]
    text = stream.getvalue()
    if terminal:
        assert "[search] candidates" in text and "/3" in text and "\r" in text
    else:
        assert text == "[search] candidates (3 designs)\n"
