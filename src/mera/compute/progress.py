"""Progress of long work on standard error: a bar on a terminal, one line per stage otherwise.

Work that can run longer than about 2 s (a sweep, the solutions, a search, the report, a Monte
Carlo run, parking and planning the arm, a bootstrap, the critical values) tells the user what
it is doing. On a terminal each stage is a tqdm bar that disappears when the stage ends; when
standard error is a file or a pipe (a log, CI) each stage is one line, written when it starts,
so that a log shows what ran and in which order without the bars' carriage returns. The
library is silent by default (``enabled=False``); the commands turn it on unless ``--quiet``.

Examples
--------
Not on a terminal, each stage is one line, in brackets the task and the stage's number (so
that a log tells the progress lines from a result or an ``error:`` line):

>>> import io
>>> from mera.compute.progress import Progress
>>> log = io.StringIO()
>>> work = Progress("sweep", enabled=True, stream=log, stages=2)
>>> with work.stage("lock boundary", detail="24 critical clearances"):
...     pass
>>> with work.stage("cells", total=3, unit="cell") as bar:
...     for _ in range(3):
...         bar.update()
>>> print(log.getvalue(), end="")
[sweep 1/2] lock boundary (24 critical clearances)
[sweep 2/2] cells (3 cells)
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from typing import IO, Iterable, Iterator, TypeVar

T = TypeVar("T")


class _Silent:
    """A bar that shows nothing (progress off, or a stage written as one line)."""

    def update(self, n: int = 1) -> None:
        """Count ``n`` more items done."""

    def set_postfix_str(self, text: str) -> None:
        """A note after the bar (nothing here)."""


class Progress:
    """The progress of one piece of work, stage by stage (module notes).

    Parameters
    ----------
    task : str
        What runs, as the user called it ("sweep", "report", "arm park").
    enabled : bool, default False
        Show anything at all.
    stream : file, optional
        Where to write (default standard error at the time of each stage).
    stages : int, optional
        How many stages the work has, when known in advance: each line then says
        ``[i/stages]``.
    """

    def __init__(
        self,
        task: str,
        enabled: bool = False,
        stream: IO[str] | None = None,
        stages: int | None = None,
    ) -> None:
        self.task = task
        self.enabled = enabled
        self._stream = stream
        self.stages = stages
        self._count = 0

    @property
    def stream(self) -> IO[str]:
        return sys.stderr if self._stream is None else self._stream

    def _terminal(self) -> bool:
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())

    @contextmanager
    def stage(
        self, name: str, total: int | None = None, unit: str = "step", detail: str = ""
    ) -> Iterator:
        """One stage: yields an object with ``update(n=1)`` for its items.

        Parameters
        ----------
        name : str
            What the stage does.
        total : int, optional
            Items of the stage (a bar with a count; without: the stage's name alone).
        unit : str, default "step"
            What an item is (plural with an "s" in the line).
        detail : str, optional
            Said after the name, in brackets, instead of the count.
        """
        self._count += 1
        if not self.enabled:
            yield _Silent()
            return
        label = "[" + self.task + (f" {self._count}/{self.stages}" if self.stages else "") + "]"
        label += f" {name}" if name else ""
        if not self._terminal():
            note = detail or ("" if total is None else f"{total} {unit}{'' if total == 1 else 's'}")
            print(label + (f" ({note})" if note else ""), file=self.stream, flush=True)
            yield _Silent()
            return
        from tqdm import tqdm

        with tqdm(
            total=total,
            desc=label + (f" ({detail})" if detail else ""),
            unit=unit,
            leave=False,
            file=self.stream,
            ncols=_size(self.stream)[0],
            nrows=_size(self.stream)[1],
        ) as bar:
            bar.refresh()  # shown at once, not at the first item
            yield bar

    def iterate(
        self, items: Iterable[T], name: str, total: int | None = None, unit: str = "step"
    ) -> Iterator[T]:
        """``items`` as one stage, counting each as it is taken."""
        if total is None and hasattr(items, "__len__"):
            total = len(items)  # type: ignore[arg-type]
        with self.stage(name, total, unit) as bar:
            for item in items:
                yield item
                bar.update()


def _size(stream) -> tuple[int, int]:
    """The terminal's columns and rows; 80 x 24 where it reports none, as a fresh
    pseudo-terminal does (tqdm then draws nothing at all)."""
    import os

    try:
        size = os.get_terminal_size(stream.fileno())
        columns, rows = size.columns, size.lines
    except (AttributeError, OSError, ValueError):
        columns, rows = 0, 0
    return (columns if columns > 0 else 80), (rows if rows > 0 else 24)


def silent(task: str = "") -> Progress:
    """A :class:`Progress` that shows nothing (the library's default)."""
    return Progress(task, enabled=False)
