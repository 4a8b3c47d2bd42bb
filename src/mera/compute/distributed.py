"""Running work on Dask: a local cluster, a running cluster by address, or a client the caller
owns (the optional ``dask`` extra).

Sweep cells (:func:`mera.analysis.sweeps.sweep_cell`) and batch chunks
(:func:`mera.compute.batch.evaluate_chunk`) are pure functions of plain data, so they give
identical numbers wherever they run. One mapper, :func:`map_ordered`, runs them: a bounded number
of calls in flight (the memory of the results does not grow with the number of calls), results
released as soon as they are yielded, and yielded in call order.
"""

from __future__ import annotations

from collections import deque
from contextlib import contextmanager
from typing import Any, Callable, Iterable, Iterator

from ..errors import MeraError


@contextmanager
def client_for(scheduler: Any) -> Iterator:
    """A ``distributed.Client`` for ``scheduler``: a client the caller owns (used as it is),
    ``'local'`` (a two-process local cluster for the block) or a scheduler address."""
    if hasattr(scheduler, "submit") and hasattr(scheduler, "scheduler_info"):
        yield scheduler
        return
    scheduler = str(scheduler)
    from ..extras import require

    distributed = require("dask.distributed", "dask", "--scheduler")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    if scheduler == "local":
        # threads would share the GIL-bound Python parts of the solver: use processes
        with (
            LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            yield client
        return
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError, TypeError) as err:  # ValueError: a bad address
        raise MeraError(
            f"--scheduler: cannot reach a Dask scheduler at {scheduler}: {err}"
        ) from None
    with client:
        yield client


def map_ordered(client, fn: Callable, calls: Iterable[tuple]) -> Iterator:
    """``fn(*args)`` for every ``args`` of ``calls`` on ``client``'s cluster, yielded in order.

    At most ``2 workers + 1`` calls are in flight: enough to keep every worker busy, and the
    memory of pending results stays bounded however many calls there are."""
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    window = 2 * workers + 1
    todo = iter(calls)
    pending: deque = deque()
    for args in todo:
        pending.append(client.submit(fn, *args, pure=False))
        if len(pending) >= window:
            break
    while pending:
        future = pending.popleft()
        result = future.result()
        future.release()
        args = next(todo, None)
        if args is not None:
            pending.append(client.submit(fn, *args, pure=False))
        yield result


def dask_mapper(scheduler: Any) -> Callable[[Callable, Iterable[tuple]], Iterator]:
    """A mapper ``mapper(fn, calls)`` for :func:`mera.analysis.sweeps.run_sweep`: each call
    on the Dask cluster ``scheduler`` (see :func:`client_for`), results in call order."""

    if not (hasattr(scheduler, "submit") and hasattr(scheduler, "scheduler_info")):
        from ..extras import require

        require("dask.distributed", "dask", "--scheduler")  # said before any work starts

    def mapper(fn, calls):
        with client_for(scheduler) as client:
            yield from map_ordered(client, fn, calls)

    return mapper
