"""A warm process that forks a child for each task: work whose set-up costs more than the
task itself, made ready once while the caller computes.

A report's figures are drawn by forked workers (:mod:`mera.present.drawing`), and every worker
forked from the report's own process imported matplotlib and loaded its fonts before its
first figure: a third of a second of a core each, three times a report, in the seconds when
both cores are busy. A :class:`ForkServer` is forked at the start instead, while the other
core is still idle; it makes itself ready once (``prepare``: the imports and caches every task
needs) and then runs each task it is sent in a child forked from itself, which inherits that
warm state. Unlike :class:`mera.compute.forked.Forked`, whose child inherits the caller's data
as it is, a task's function and arguments were computed after the server was forked: they
are pickled, into a private scratch directory (so that the caller never waits on a pipe for
the server to read), and the server is told the task's number through a pipe. The result or
the exception comes back the same way, and is raised in the caller, as
:class:`~mera.compute.forked.Forked` does.

The caller owns the interrupt: the server and its children ignore SIGINT and run in their own
process group, which :meth:`ForkServer.close` kills whole. A task whose child ends without a
result (killed, or crashed) is reported as a :class:`RuntimeError` naming its exit status. A
server whose caller disappears sees its task pipe close, lets its running tasks end, and
exits. Linux only, as every fork of mera (:func:`mera.compute.forked.forking_is_safe`).

Examples
--------
>>> from mera.compute.forkserver import ForkServer
>>> server = ForkServer(prepare=lambda: __import__("json"))
>>> tasks = [server.submit(pow, 2, k) for k in range(4)]
>>> sorted(value for _, ok, value in server.results())
[1, 2, 4, 8]
>>> server.close()
"""

from __future__ import annotations

import os
import pickle
import select
import shutil
import signal
import struct
import tempfile
import warnings
from typing import Any, Callable, Iterator

from .forked import outcome_message

#: A task's number (the caller to the server); a task's number and exit status (the server to
#: the caller). Both far below PIPE_BUF, so that each write is atomic.
_TASK = struct.Struct("<q")
_ENDED = struct.Struct("<qq")
#: How often the server looks for children that ended while it waits for tasks, s.
_POLL = 0.01


class ForkServer:
    """A process forked now that prepares itself once, then runs each submitted task in a
    child forked from itself (module notes).

    Parameters
    ----------
    prepare : callable, optional
        Run once in the server before its first task (imports, caches); its errors are
        ignored there (a task that needs what failed fails with its own error).
    """

    def __init__(self, prepare: Callable[[], Any] | None = None) -> None:
        self._scratch = tempfile.mkdtemp(prefix="mera-tasks-")
        try:
            task_read, task_write = os.pipe()
            ended_read, ended_write = os.pipe()
            with warnings.catch_warnings():
                # (as mera.compute.forked.Forked: the server runs only mera's code)
                warnings.filterwarnings("ignore", category=DeprecationWarning, message=".*fork")
                pid = os.fork()
        except OSError:  # (no process or descriptor left): nothing is left behind
            shutil.rmtree(self._scratch, ignore_errors=True)
            raise
        if pid == 0:
            os.close(task_write)
            os.close(ended_read)
            _serve(prepare, task_read, ended_write, self._scratch)  # never returns
        os.close(task_read)
        os.close(ended_write)
        try:
            os.setpgid(pid, pid)  # (the server does it too: whichever runs first)
        except OSError:
            pass
        self.pid: int | None = pid
        self._tasks: int | None = task_write
        self._ended = ended_read
        self._pending: set[int] = set()
        self._count = 0

    @property
    def open(self) -> bool:
        """Whether tasks may still be submitted (before :meth:`results` and :meth:`close`)."""
        return self._tasks is not None

    def submit(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> int:
        """Send ``fn(*args, **kwargs)`` to the server; returns the task's number.

        Raises whatever pickling ``fn`` and its arguments raises (a local function, an open
        file): nothing is sent then."""
        if self._tasks is None:
            raise RuntimeError("this server takes no more tasks")
        payload = pickle.dumps((fn, args, kwargs), protocol=pickle.HIGHEST_PROTOCOL)
        task = self._count
        path = os.path.join(self._scratch, f"{task}.in")
        with open(path + ".part", "wb") as fh:
            fh.write(payload)
        os.replace(path + ".part", path)  # the server's child never sees half a file
        os.write(self._tasks, _TASK.pack(task))
        self._count += 1
        self._pending.add(task)
        return task

    def results(self) -> Iterator[tuple[int, bool, Any]]:
        """``(task, ok, value)`` of every submitted task, as each ends: ``value`` is the
        return value, or the exception when not ``ok``. No task may be submitted after."""
        if self._tasks is not None:
            os.close(self._tasks)  # no more tasks: the server ends once these have
            self._tasks = None
        buffer = b""
        while self._pending:
            chunk = os.read(self._ended, 4096)
            if not chunk:
                raise RuntimeError(
                    f"the fork server ended with {len(self._pending)} task(s) unfinished"
                )
            records, buffer = _records(buffer + chunk, _ENDED)
            for task, status in records:
                self._pending.discard(task)
                yield (task, *self._outcome(task, status))

    def _outcome(self, task: int, status: int) -> tuple[bool, Any]:
        path = os.path.join(self._scratch, f"{task}.out")
        try:
            with open(path, "rb") as fh:
                ok, value = pickle.load(fh)
        except FileNotFoundError:
            return False, RuntimeError(f"a forked worker ended with status {status} and no result")
        os.unlink(path)
        return ok, value

    def close(self) -> None:
        """Stop the server and every task still running, reap the server, and remove the
        scratch directory (a no-op when closed already)."""
        if self._tasks is not None:
            os.close(self._tasks)
            self._tasks = None
        if self.pid is not None:
            for kill in (os.killpg, os.kill):  # the group; the server alone if it has none yet
                try:
                    kill(self.pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass
            os.waitpid(self.pid, 0)
            os.close(self._ended)
            self.pid = None
        shutil.rmtree(self._scratch, ignore_errors=True)

    def __enter__(self) -> "ForkServer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _records(data: bytes, record: struct.Struct) -> tuple[list[tuple], bytes]:
    """The whole records at the start of ``data`` (a pipe's bytes so far), and the rest."""
    whole = len(data) - len(data) % record.size
    return list(record.iter_unpack(data[:whole])), data[whole:]


def _serve(prepare, task_read: int, ended_write: int, scratch: str) -> None:
    """The server's whole life: prepare, then fork a child per task number read, report each
    child's end; exit once the task pipe is closed and every child has ended."""
    try:
        os.setpgid(0, 0)
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the caller owns the interrupt
        if prepare is not None:
            try:
                prepare()
            except Exception:
                pass
        children: dict[int, int] = {}  # pid -> task
        reading = True
        buffer = b""
        while reading or children:
            if reading:
                ready, _, _ = select.select([task_read], [], [], _POLL)
                if ready:
                    chunk = os.read(task_read, 4096)
                    reading = bool(chunk)
                    records, buffer = _records(buffer + chunk, _TASK)
                    for (task,) in records:
                        pid = os.fork()
                        if pid == 0:
                            os.close(task_read)
                            os.close(ended_write)  # the caller sees the server's end alone
                            _run(task, scratch)  # never returns
                        children[pid] = task
            while children:  # every child that ended (all of them, once no task can come)
                pid, status = os.waitpid(-1, 0 if not reading else os.WNOHANG)
                if pid == 0:
                    break
                task = children.pop(pid)
                os.write(ended_write, _ENDED.pack(task, os.waitstatus_to_exitcode(status)))
    finally:
        os._exit(0)


def _run(task: int, scratch: str) -> None:
    """A task's child: load the task, run it, write its outcome; never returns."""
    path = os.path.join(scratch, str(task))

    def load_and_call():
        with open(path + ".in", "rb") as fh:
            fn, args, kwargs = pickle.load(fh)
        os.unlink(path + ".in")
        return fn(*args, **kwargs)

    status = 1
    try:
        status, message = outcome_message(load_and_call, (), {})
        with open(path + ".out.part", "wb") as fh:
            fh.write(message)
        os.replace(path + ".out.part", path + ".out")
    finally:
        os._exit(status)
