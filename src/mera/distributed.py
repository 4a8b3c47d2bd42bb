"""Running sweeps on Dask: a local cluster by default, or a running cluster by address.

The cells of a sweep are pure functions of plain data (:func:`mera.sweeps.sweep_cell`), so
they give identical numbers wherever they run. ``dask_mapper`` returns a mapper for
:func:`mera.sweeps.run_sweep` that submits every cell, shows a progress bar on a terminal, and
yields the results in cell order.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from typing import Callable, Iterable, Iterator

from .errors import MeraError


@contextmanager
def client_for(scheduler: str) -> Iterator:
    """A ``distributed.Client``: ``'local'`` starts a two-process local cluster for the block,
    anything else is a scheduler address to connect to."""
    from .extras import require

    distributed = require("dask.distributed", "dask", "--scheduler")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    if scheduler == "local":
        # threads would share the GIL-bound Python parts of the solver: use processes
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            yield client
        return
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError, TypeError) as err:  # ValueError: a bad address
        raise MeraError(f"--scheduler: cannot reach a Dask scheduler at {scheduler}: {err}") from None
    with client:
        yield client


def dask_mapper(scheduler: str) -> Callable[[Callable, Iterable[tuple]], Iterable]:
    """A mapper that runs each call on the Dask cluster ``scheduler`` ('local' or an address)."""

    def mapper(fn, args):
        args = list(args)
        with client_for(scheduler) as client:
            futures = [client.submit(fn, *a, pure=False) for a in args]
            if sys.stderr.isatty():
                from dask.distributed import progress

                progress(futures)
            for future in futures:
                yield future.result()

    return mapper
