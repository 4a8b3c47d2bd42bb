"""Figures drawn in forked workers (mera.present.drawing): the same files as drawn in series,
from the warm process or from the caller, a worker's error raised in the caller, and no worker
left behind when the caller fails."""

from __future__ import annotations

import os
import time

import pytest

from _processes import alive_in_group
from mera.compute.forked import forking_is_safe
from mera.present.drawing import FigureWorkers

pytestmark = pytest.mark.skipif(not forking_is_safe(), reason="figure workers fork (Linux)")


def _curve(k: int):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3, 2))
    ax = fig.add_subplot()
    ax.plot(range(10), [i**k for i in range(10)])
    ax.set_title(f"power {k}")
    return fig


def _draw(directory, parallel: bool) -> dict[str, bytes]:
    directory.mkdir()
    with FigureWorkers(directory, parallel=parallel) as drawing:
        drawing.add("a.png", _curve, 1)
        drawing.add("b.png", _curve, 2)
        drawing.start()  # one worker for the first two
        drawing.add("c.png", _curve, k=3)
        counted: list[int] = []
        drawing.wait(counted.append)  # the last one started by wait
    assert drawing.names == ["a.png", "b.png", "c.png"]
    assert sum(counted) == (3 if parallel else 0)  # workers report their figures when joined
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


def test_workers_write_what_the_caller_would(tmp_path):
    forked = _draw(tmp_path / "forked", parallel=True)
    series = _draw(tmp_path / "series", parallel=False)
    assert list(forked) == ["a.png", "b.png", "c.png"]
    assert forked == series  # byte for byte


def _broken():
    raise ValueError("no data for this figure")


def test_a_workers_error_is_raised_in_the_caller_after_every_worker_ended(tmp_path):
    with FigureWorkers(tmp_path) as drawing:
        drawing.add("bad.png", _broken)
        drawing.start()
        drawing.add("good.png", _curve, 1)
        drawing.start()
        with pytest.raises(ValueError, match="no data for this figure"):
            drawing.wait()
        assert drawing._workers == []  # the good worker was joined too
    assert [p.name for p in tmp_path.iterdir()] == ["good.png"]


def _slow():
    time.sleep(30)
    return _curve(1)


def test_a_failing_caller_leaves_no_worker_running(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with FigureWorkers(tmp_path) as drawing:
            drawing.add("slow.png", _slow)
            drawing.start()  # to the warm process, which forks a worker for it
            server = drawing._server.pid
            assert drawing._tasks and not drawing._workers
            deadline = time.monotonic() + 10
            while len(alive_in_group(server)) < 2 and time.monotonic() < deadline:
                time.sleep(0.01)  # the server and its worker
            assert len(alive_in_group(server)) == 2
            raise KeyboardInterrupt  # the caller interrupted while the worker draws
    with pytest.raises(ChildProcessError):  # the server killed and reaped
        os.waitpid(server, os.WNOHANG)
    deadline = time.monotonic() + 5
    while alive_in_group(server) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert alive_in_group(server) == []  # its worker killed with it
    assert list(tmp_path.iterdir()) == []


def test_a_batch_that_does_not_pickle_is_drawn_by_a_worker_forked_here(tmp_path):
    with FigureWorkers(tmp_path) as drawing:
        drawing.add("local.png", lambda: _curve(2))  # a lambda does not pickle
        drawing.start()
        assert len(drawing._workers) == 1 and not drawing._tasks
        pid = drawing._workers[0][0].pid
        drawing.wait()
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)
    series = tmp_path / "series"
    series.mkdir()
    with FigureWorkers(series, parallel=False) as drawing:
        drawing.add("local.png", lambda: _curve(2))
        drawing.wait()
    assert (tmp_path / "local.png").read_bytes() == (series / "local.png").read_bytes()


def test_outside_a_with_block_batches_go_to_workers_forked_here(tmp_path):
    drawing = FigureWorkers(tmp_path)
    drawing.add("a.png", _curve, 1)
    drawing.start()
    assert drawing._server is None and len(drawing._workers) == 1
    drawing.wait()
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]


def test_a_figure_name_is_added_once(tmp_path):
    drawing = FigureWorkers(tmp_path)
    drawing.add("a.png", _curve, 1)
    with pytest.raises(ValueError, match="added twice"):
        drawing.add("a.png", _curve, 2)


def test_without_a_warm_process_the_workers_are_forked_here(tmp_path, monkeypatch):
    import mera.present.drawing as drawing_module

    def refuse(**_):
        raise OSError(28, "No space left on device")  # no scratch directory for the tasks

    monkeypatch.setattr(drawing_module, "ForkServer", refuse)
    with FigureWorkers(tmp_path) as drawing:
        assert drawing._server is None
        drawing.add("a.png", _curve, 1)
        drawing.start()
        assert len(drawing._workers) == 1
        drawing.wait()
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]
