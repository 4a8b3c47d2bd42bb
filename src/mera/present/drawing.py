"""Figures drawn and saved beside the computation, in forked worker processes.

A report's figures cost about as much as its physics (matplotlib draws and encodes a dozen
PNGs in 3-4 s on one core), and most of them are known long before the last number is. So
each batch of figures, as soon as its data exist, is handed to a worker process, which makes
each figure, saves it into the caller's scratch directory
(:func:`mera.present.plotting.save_figure`, atomically) and exits, while this process computes
on with the other core. :meth:`FigureWorkers.wait` joins the workers and raises here whatever
one of them raised (a bug, or an interrupt while a figure was written), so that a failed
figure fails the report exactly as it would in series.

Inside ``with FigureWorkers(...)``, the workers are forked from one warm process
(:class:`mera.compute.forkserver.ForkServer`), forked when the block is entered: it imports
matplotlib and draws one small figure (its fonts and caches loaded) while this process
computes, so that no worker spends its first third of a second on that; each batch is pickled
to it. A batch that does not pickle (a local function), or one started outside a ``with``
block, goes to a worker forked from this process instead, which inherits its data as they are
(:class:`mera.compute.forked.Forked`). Workers are used only where forking is safe (Linux);
elsewhere, or with ``parallel=False``, each batch is drawn in this process when it is
started. Either way the files are the same.

Examples
--------
>>> import tempfile, pathlib
>>> from mera.present.drawing import FigureWorkers
>>> from matplotlib.figure import Figure
>>> def square():
...     fig = Figure()
...     fig.add_subplot().plot([0, 1], [0, 1])
...     return fig
>>> with tempfile.TemporaryDirectory() as tmp:
...     with FigureWorkers(pathlib.Path(tmp)) as drawing:
...         drawing.add("line.png", square)
...         drawing.start()
...         drawing.wait()
...     sorted(p.name for p in pathlib.Path(tmp).iterdir())
['line.png']
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any, Callable

from ..compute.forked import Forked, forking_is_safe
from ..compute.forkserver import ForkServer


class FigureWorkers:
    """Batches of figures made and saved in worker processes (module notes).

    Parameters
    ----------
    directory : pathlib.Path
        Where the figures are saved (the caller's scratch directory).
    parallel : bool, optional
        Fork workers; default: where :func:`forking_is_safe`.
    """

    def __init__(self, directory: Path, parallel: bool | None = None) -> None:
        self.directory = Path(directory)
        self.parallel = forking_is_safe() if parallel is None else parallel
        #: Every figure's file name, in the order added (the page and its JSON list them).
        self.names: list[str] = []
        self._queued: list[tuple[str, Callable[..., Any] | str, tuple, dict]] = []
        self._workers: list[tuple[Forked, int]] = []  # (the worker, its number of figures)
        self._server: ForkServer | None = None  # the warm process, inside a with block
        self._tasks: dict[int, int] = {}  # the server's task -> its number of figures

    def add(self, name: str, make: Callable[..., Any] | str, *args: Any, **kwargs: Any) -> None:
        """Queue the figure ``make(*args, **kwargs)``, to be saved as ``name``.

        ``make`` is a function, or the name of a figure function of
        :mod:`mera.present.plotting`: looked up in the worker, so that a caller that draws
        nothing itself never imports matplotlib (a third of a second)."""
        if name in self.names:
            raise ValueError(f"figure {name!r} added twice")
        self.names.append(name)
        self._queued.append((name, make, args, kwargs))

    def start(self) -> None:
        """Draw the queued figures: in a new worker, or here when not parallel."""
        jobs, self._queued = self._queued, []
        if not jobs:
            return
        if not self.parallel:
            _draw(jobs, self.directory)
            return
        if self._server is not None and self._server.open:
            try:
                self._tasks[self._server.submit(_draw, jobs, self.directory)] = len(jobs)
                return
            except (pickle.PicklingError, TypeError, AttributeError, OSError):
                # a local function or an unpicklable value (or a warm process gone): a worker
                # forked from here
                pass
        self._workers.append((Forked(_draw, jobs, self.directory), len(jobs)))

    def wait(self, done: Callable[[int], None] | None = None) -> None:
        """Join every worker (``done(n)`` after each, with its number of figures); raise
        the first error a worker reported, after all have ended."""
        self.start()  # anything still queued
        error: BaseException | None = None
        while self._workers:
            worker, count = self._workers.pop(0)
            try:
                worker.result()
            except BaseException as err:  # (an interrupt in a worker is the report's too)
                error = error or err
            if done is not None:
                done(count)
        if self._server is not None and self._tasks:
            for task, ok, value in self._server.results():
                count = self._tasks.pop(task)
                if not ok:
                    error = error or value
                if done is not None:
                    done(count)
        if error is not None:
            raise error

    def close(self) -> None:
        """Stop workers still running (the report failed or was interrupted) and reap them."""
        while self._workers:
            self._workers.pop()[0].kill()
        if self._server is not None:
            self._server.close()
            self._server = None
            self._tasks.clear()

    def __enter__(self) -> "FigureWorkers":
        if self.parallel and self._server is None:
            try:
                self._server = ForkServer(prepare=_warm_up)
            except OSError:  # no scratch directory or no fork here: workers forked from here
                self._server = None
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _draw(jobs, directory: Path) -> None:
    """Make and save each figure (save_figure closes it); names are looked up in
    :mod:`mera.present.plotting` at call time, so that a replaced function is the one used."""
    from . import plotting

    for name, make, args, kwargs in jobs:
        make = getattr(plotting, make) if isinstance(make, str) else make
        plotting.save_figure(make(*args, **kwargs), directory / name)


def _warm_up() -> None:
    """What every figure needs first, done once in the warm process: matplotlib imported with
    mera's figures, and one small figure drawn and encoded as a report's are (its fonts, text
    layout, log axis and PNG encoder loaded)."""
    import io

    from . import plotting

    fig = plotting.plt.figure(figsize=(2, 1.5))
    ax = fig.add_subplot()
    ax.semilogy([1, 2], [1, 10], label="µm, N·m, °")
    ax.set_title("warm-up")
    ax.legend()
    fig.savefig(io.BytesIO(), **plotting.savefig_options(fig, "png"))
    plotting.plt.close(fig)
