"""How many threads a chunked evaluation uses (numpy releases the GIL inside its loops, so
threads overlap the chunks of one batch)."""

from __future__ import annotations

import os

from ..errors import MeraError


def worker_threads(threads: int | None) -> int:
    """Threads for chunked evaluation.

    Parameters
    ----------
    threads : int or None
        The number wanted (at least 1), or None for one per core available to this process,
        at most 4.

    Returns
    -------
    int
        The number of threads.

    Raises
    ------
    mera.errors.MeraError
        For ``threads < 1``.

    Examples
    --------
    >>> from mera.compute.threads import worker_threads
    >>> worker_threads(2), 1 <= worker_threads(None) <= 4
    (2, True)
    """
    if threads is not None:
        if int(threads) < 1:
            raise MeraError("threads must be at least 1")
        return int(threads)
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        cores = os.cpu_count() or 1
    return max(1, min(4, cores))
