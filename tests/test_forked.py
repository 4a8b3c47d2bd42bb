"""Work on forked processes (mera.compute.forked): the same results as in this process, in
order, a child's error raised here, no child left behind; and the Monte Carlo's lock scales
identical on one process and on two."""

from __future__ import annotations

import os

import numpy as np
import pytest

from mera.compute.forked import Forked, default_processes, fork_map, forking_is_safe

pytestmark = pytest.mark.skipif(not forking_is_safe(), reason="forked workers (Linux)")


def test_a_map_on_three_processes_is_the_list_in_order():
    items = list(range(11))
    got = fork_map(lambda k: (k, os.getpid()), items, processes=3)
    assert [k for k, _ in got] == items
    assert len({pid for _, pid in got}) == 3  # this process and two children did the work
    assert got[0][1] == os.getpid()  # the first share is this process's own


def test_one_process_is_the_plain_comprehension():
    got = fork_map(lambda k: os.getpid(), range(4), processes=1)
    assert got == [os.getpid()] * 4
    assert default_processes() >= 1


def _fails_on(bad):
    def fn(k):
        if k == bad:
            raise ValueError(f"item {k} has no answer")
        return k

    return fn


def test_a_childs_error_is_raised_here_and_no_child_is_left():
    before = _children()
    with pytest.raises(ValueError, match="item 3 has no answer"):
        fork_map(_fails_on(3), range(6), processes=2)  # item 3 is the child's (odd items)
    with pytest.raises(ValueError, match="item 2 has no answer"):
        fork_map(_fails_on(2), range(6), processes=2)  # this process's own share
    assert _children() == before


def test_a_killed_child_is_reaped():
    child = Forked(__import__("time").sleep, 30)
    pid = child.pid
    child.kill()
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)
    with pytest.raises(RuntimeError, match="taken or it was killed"):
        child.result()


def _children() -> set[int]:
    """Live child processes of this one (from /proc)."""
    me = str(os.getpid())
    found = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[1] == me and fields[0] != "Z":
                found.add(int(entry))
    return found


def test_lock_scales_on_two_processes_equal_one(proto):
    import mera.analysis.montecarlo as mc

    gaps = mc.clearance_draws(proto, 0, 12, 15e-6, 25e-6)
    q1, q2 = proto.contracted_posture
    old = mc.SCALE_BLOCK
    try:
        mc.SCALE_BLOCK = 4  # three blocks: two processes share them unevenly
        one = mc.lock_scales(proto, gaps, q1, q2, (0.0, 0.0), processes=1)
        two = mc.lock_scales(proto, gaps, q1, q2, (0.0, 0.0), processes=2)
    finally:
        mc.SCALE_BLOCK = old
    assert np.array_equal(one[0], two[0]) and np.array_equal(one[1], two[1])
    assert np.isfinite(one[0]).all() and (one[0] < 1.5).any()  # 15-25 um: some draws lock
