"""Work on the other cores by ``os.fork``: a call in a child process, and a map over blocks.

The continuation and the figures are Python-bound (numpy on small arrays, matplotlib's
drawing): threads share one interpreter lock and gain little, while a forked child is a copy
of this process as it is, with the design, the solver and the data already built, so nothing
is pickled on the way in. Only the result comes back, pickled through a pipe. A child's
error (its exception, pickled) is raised in the parent when the result is asked for, so that
work in a child fails exactly as it would here.

The parent owns the interrupt: children ignore SIGINT, and a parent that fails or is
interrupted kills and reaps every child it started (:meth:`Forked.kill`). Forking is used only
where it is safe for this (:func:`forking_is_safe`: Linux); elsewhere every call runs here.

Examples
--------
>>> from mera.compute.forked import fork_map
>>> fork_map(lambda k: k * k, range(6), processes=2)
[0, 1, 4, 9, 16, 25]
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import warnings
from typing import Any, Callable, Iterable, TypeVar

T = TypeVar("T")


def forking_is_safe() -> bool:
    """Whether work may go to forked children here (Linux: fork copies the process as it
    is; macOS's system frameworks and Windows do not allow it safely)."""
    return hasattr(os, "fork") and sys.platform.startswith("linux")


def default_processes() -> int:
    """Processes for a map by default: one per core this process may use (where forking is
    safe; else 1)."""
    if not forking_is_safe():
        return 1
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


class Forked:
    """``fn(*args, **kwargs)`` running in a forked child; :meth:`result` waits for it.

    Parameters
    ----------
    fn : callable
        The work; its return value must pickle.
    *args, **kwargs
        Its arguments (inherited by the child as they are: not pickled).
    """

    def __init__(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> None:
        read, write = os.pipe()
        with warnings.catch_warnings():
            # Python 3.12+ warns when a process with other threads forks (a lock held by
            # one of them stays held in the child). The child here runs only mera's numpy
            # and matplotlib code on the main thread's data and takes none of those locks
            # (the callers are the CLI's report and Monte Carlo; the app never forks).
            warnings.filterwarnings("ignore", category=DeprecationWarning, message=".*fork")
            pid = os.fork()
        if pid == 0:  # the child: compute, report, and leave without the parent's exit code
            os.close(read)
            _child(fn, args, kwargs, write)
        os.close(write)
        self.pid: int | None = pid
        self._read = read

    def result(self) -> Any:
        """The child's return value, or its exception raised here."""
        if self.pid is None:
            raise RuntimeError("this child's result was taken or it was killed")
        message = _read_all(self._read)
        _, status = os.waitpid(self.pid, 0)
        self.pid = None
        if not message:
            raise RuntimeError(f"a forked worker ended with status {status} and no result")
        ok, value = pickle.loads(message)
        if not ok:
            raise value
        return value

    def kill(self) -> None:
        """Stop the child if it still runs, and reap it."""
        if self.pid is None:
            return
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        os.close(self._read)
        os.waitpid(self.pid, 0)
        self.pid = None


def fork_map(fn: Callable[[Any], T], items: Iterable[Any], processes: int | None = None) -> list[T]:
    """``[fn(item) for item in items]`` on up to ``processes`` processes, this one included.

    The items are dealt round-robin, so that blocks of similar cost spread evenly; results
    come back in the items' order. With one process (or where forking is unsafe) it is the
    plain list comprehension.

    Parameters
    ----------
    fn : callable
        The work on one item; its results must pickle.
    items : iterable
        The items.
    processes : int, optional
        Processes in all (default :func:`default_processes`).

    Returns
    -------
    list
        ``fn(item)`` of each item, in order.
    """
    items = list(items)
    processes = default_processes() if processes is None else max(1, int(processes))
    processes = min(processes, len(items)) if forking_is_safe() else 1
    if processes <= 1:
        return [fn(item) for item in items]
    shares = [items[k::processes] for k in range(processes)]
    children: list[Forked] = []
    try:
        for share in shares[1:]:
            children.append(Forked(_each, fn, share))
        done = [_each(fn, shares[0])]  # this process's share, while the children work
        done += [child.result() for child in children]
    finally:
        for child in children:
            child.kill()  # (a no-op for a child whose result was taken)
    out: list[Any] = [None] * len(items)
    for k, results in enumerate(done):
        out[k::processes] = results
    return out


def _each(fn: Callable[[Any], T], share: list) -> list[T]:
    return [fn(item) for item in share]


def outcome_message(fn: Callable[..., Any], args: tuple, kwargs: dict) -> tuple[int, bytes]:
    """Run ``fn(*args, **kwargs)`` in a child: ``(exit status, pickled (ok, value))``, the
    value being the return value, or the exception (raised again by the caller; its words
    as a RuntimeError when it does not pickle). Also the tasks of
    :class:`mera.compute.forkserver.ForkServer`."""
    try:
        return 0, pickle.dumps((True, fn(*args, **kwargs)))
    except BaseException as err:  # raised again in the caller
        try:
            return 1, pickle.dumps((False, err))
        except Exception:  # an exception that does not pickle: its words
            return 1, pickle.dumps((False, RuntimeError(f"{type(err).__name__}: {err}")))


def _child(fn, args, kwargs, write: int) -> None:
    """The forked child's whole life: never returns."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent owns the interrupt
    status, message = 1, b""
    try:
        status, message = outcome_message(fn, args, kwargs)
        view = memoryview(message)
        while view:
            view = view[os.write(write, view) :]
        os.close(write)
    finally:
        os._exit(status)


def _read_all(read: int) -> bytes:
    """Everything a child wrote, until it closed its end."""
    chunks = []
    try:
        while chunk := os.read(read, 1 << 16):
            chunks.append(chunk)
    finally:
        os.close(read)
    return b"".join(chunks)
