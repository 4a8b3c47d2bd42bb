"""The warm process that forks a child per task (mera.compute.forkserver): results as the
caller would compute them, the server's prepared state inherited by every task, a task's error
raised and a crashed task named, and nothing left running once it is closed."""

from __future__ import annotations

import os
import pickle
import time

import pytest

from _processes import alive_in_group
from mera.compute.forked import forking_is_safe
from mera.compute.forkserver import ForkServer

pytestmark = pytest.mark.skipif(not forking_is_safe(), reason="forked workers (Linux)")

_PREPARED: dict[str, int] = {}


def _prepare() -> None:
    _PREPARED["pid"] = os.getpid()  # set in the server only


def _task(k: int) -> tuple[int, int | None, int]:
    return k * k, _PREPARED.get("pid"), os.getpid()


def test_every_task_runs_in_its_own_child_of_the_prepared_server():
    with ForkServer(prepare=_prepare) as server:
        numbers = [server.submit(_task, k) for k in range(5)]
        got = {task: value for task, ok, value in server.results() if ok}
        assert sorted(got) == numbers
        assert [got[t][0] for t in numbers] == [0, 1, 4, 9, 16]
        assert {got[t][1] for t in numbers} == {server.pid}  # what prepare() left there
        pids = {got[t][2] for t in numbers}
        assert len(pids) == 5 and server.pid not in pids and os.getpid() not in pids
        assert "pid" not in _PREPARED  # never in this process
        assert not server.open
        with pytest.raises(RuntimeError, match="no more tasks"):
            server.submit(_task, 1)


def _fails():
    raise ValueError("no answer for this task")


def _crashes():
    os._exit(3)


def test_an_error_comes_back_as_the_exception_and_a_crash_by_its_status():
    with ForkServer() as server:
        bad = server.submit(_fails)
        crash = server.submit(_crashes)
        good = server.submit(_task, 3)
        outcome = {task: (ok, value) for task, ok, value in server.results()}
    assert isinstance(outcome[bad][1], ValueError) and not outcome[bad][0]
    assert "no answer for this task" in str(outcome[bad][1])
    assert not outcome[crash][0]
    assert "status 3 and no result" in str(outcome[crash][1])
    assert outcome[good][0] and outcome[good][1][0] == 9


def test_what_does_not_pickle_is_refused_before_anything_is_sent():
    with ForkServer() as server:
        with pytest.raises((pickle.PicklingError, AttributeError)):
            server.submit(lambda: 1)
        assert server.submit(_task, 2) == 0  # the refused one took no number
        assert [value[0] for _, _, value in server.results()] == [4]


def test_close_stops_the_server_and_its_running_tasks():
    server = ForkServer()
    server.submit(time.sleep, 30)
    pid = server.pid
    deadline = time.monotonic() + 10
    while len(alive_in_group(pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert len(alive_in_group(pid)) == 2  # the server and the sleeping task
    scratch = server._scratch
    server.close()
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)
    deadline = time.monotonic() + 5
    while alive_in_group(pid) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert alive_in_group(pid) == []
    assert not os.path.exists(scratch)
    server.close()  # twice is harmless
