"""Chunked evaluation of very many postures: bounded memory, a progress bar, optional Dask.

:func:`evaluate` runs a model (rigid statics or the paper's deformation model) over any number
of postures, ``chunk`` postures at a time, and keeps only compact per-posture results
(:data:`QUANTITIES`): the working memory depends on ``chunk``, never on the number of
postures. The chunks run here (threads inside each chunk) or, with ``scheduler``, on a Dask
cluster: ``"local"`` starts a local cluster of two worker processes, any other string is the
address of a running scheduler, and a ``distributed.Client`` is used as it is. A chunk is a
pure function of plain data, and every model is elementwise per posture, so the numbers are
identical whatever the chunk size and wherever the chunks run (on the same software stack).

    >>> import numpy as np
    >>> from mera import resolve_design
    >>> from mera.compute.batch import evaluate
    >>> d = resolve_design("iros2019")
    >>> r = evaluate(d, np.radians([5.0, 30.0]), np.radians([175.0, 150.0]), model="paper")
    >>> r["torque"].shape, r["tip_displacement"].shape, r["min_margin"].shape
    ((2, 2), (2, 2), (2,))

:func:`save_npz` writes results atomically (a temporary file beside the target, renamed over
it only once complete), so no reader ever sees a partial file.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Iterator, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .threads import worker_threads
from ..design import ScissorDesign, design_from_dict
from ..errors import MeraError

#: Per-posture results that :func:`evaluate` can keep: name -> (trailing shape, dtype, unit).
QUANTITIES: dict[str, tuple[tuple[int, ...], type, str]] = {
    "torque": ((2,), float, "N·m"),  # motor torques (tau_1, tau_2), rigid-body statics
    "tip": ((2,), float, "m"),  # ideal tip position C_n
    "tip_displacement": ((2,), float, "m"),  # deformed minus ideal tip (0 for 'statics')
    "min_margin": ((), float, "rad"),  # smallest pi - opening angle over the segments
    "closed": ((), bool, ""),  # the deformed frame closes (always True for 'statics')
    "max_pin_force": ((), float, "N"),  # largest |pin force| over every joint (statics)
}
MODELS = ("statics", "paper")
DEFAULT_WHAT = {
    "statics": ("torque", "min_margin", "max_pin_force"),
    "paper": ("torque", "tip_displacement", "min_margin", "closed"),
}

#: Postures per block inside a chunk: cache-sized (see :mod:`mera.deformation.paper`).
_BLOCK = 8192


@dataclass(frozen=True)
class BatchResult:
    """Compact results of :func:`evaluate`: ``arrays[name]`` has shape batch + trailing shape."""

    model: str
    batch_shape: tuple[int, ...]
    arrays: dict[str, np.ndarray] = field(repr=False)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def save(self, path: str | Path) -> Path:
        """Write every array (and the model name) to ``path`` as ``.npz``, atomically."""
        return save_npz(path, model=np.array(self.model), **self.arrays)


# ---- one chunk (runs anywhere: plain data in, plain data out) --------------------------------
def evaluate_chunk(
    design_data: dict[str, Any],
    model: str,
    what: tuple[str, ...],
    q1,
    q2,
    load,
    clearance=None,
    threads: int | None = 1,
) -> dict[str, np.ndarray]:
    """Results of one flat chunk (q1, q2 (B,), load (B, 2), clearance scalar or a per-joint
    mapping of (B, size) arrays): ``{name: (B,) + trailing shape}``. Picklable in and out."""
    design = design_from_dict(design_data)
    total = len(q1)
    out = {
        name: np.empty((total,) + QUANTITIES[name][0], dtype=QUANTITIES[name][1]) for name in what
    }

    def run(start: int) -> None:
        part = slice(start, min(start + _BLOCK, total))
        gap = (
            clearance
            if not isinstance(clearance, Mapping)
            else {k: v[part] for k, v in clearance.items()}
        )
        for name, value in _quantities(
            design, model, what, q1[part], q2[part], load[part], gap
        ).items():
            out[name][part] = value

    run_blocks(run, range(0, total, _BLOCK), threads)
    return out


def _quantities(design: ScissorDesign, model: str, what, q1, q2, load, clearance):
    from ..deformation import deform_paper
    from ..statics import solve_statics

    values: dict[str, np.ndarray] = {}
    if model == "paper":
        r = deform_paper(design, q1, q2, load, clearance, threads=1)
        ideal, torque = r.ideal, r.motor_torque
        tip_displacement = r.tip_displacement
        margin = _min_margin(np.pi - r.opening_angle, q1, q2)
        closed = r.closed
        st = solve_statics(design, q1, q2, load) if "max_pin_force" in what else None
    else:
        st = solve_statics(design, q1, q2, load)
        ideal, torque = st.positions, st.motor_torque
        tip_displacement = np.zeros_like(ideal.tip)
        margin = np.pi - (q2 - q1)  # rigid: every segment opens to Delta
        closed = np.ones(len(q1), dtype=bool)
    for name in what:
        if name == "torque":
            values[name] = torque
        elif name == "tip":
            values[name] = ideal.tip
        elif name == "tip_displacement":
            values[name] = tip_displacement
        elif name == "min_margin":
            values[name] = margin
        elif name == "closed":
            values[name] = closed
        elif name == "max_pin_force":
            forces = np.concatenate([st.force_D, st.force_E, st.force_C], axis=-2)
            values[name] = np.sqrt(np.sum(forces * forces, axis=-1)).max(axis=-1)
    return values


def _min_margin(margins: np.ndarray, q1, q2) -> np.ndarray:
    """Smallest margin over the crossing segments (NaN where the frame did not close); a design
    without crossing segments (n = 1) has the rigid margin pi - Delta."""
    if margins.shape[-1] == 0:
        return np.pi - (np.asarray(q2) - np.asarray(q1))
    return margins.min(axis=-1)


def run_blocks(run: Callable[[int], None], starts: Iterable[int], threads: int | None) -> None:
    starts = list(starts)
    threads = worker_threads(threads)
    if threads <= 1 or len(starts) <= 1:
        for start in starts:
            run(start)
        return
    with ThreadPoolExecutor(max_workers=min(threads, len(starts))) as pool:
        for _ in pool.map(run, starts):  # re-raises the first error
            pass


def evaluate(
    design: ScissorDesign,
    q1,
    q2,
    load=None,
    *,
    what: Iterable[str] | None = None,
    model: str = "statics",
    clearance=None,
    chunk: int = 200_000,
    progress: bool = False,
    scheduler=None,
    threads: int | None = None,
) -> BatchResult:
    """Evaluate ``model`` at every posture, ``chunk`` postures at a time.

    ``q1``, ``q2`` rad and ``load`` (tip load W, N, batch + (2,); default no load) broadcast
    together to the batch shape. ``what``: names from :data:`QUANTITIES` (default
    :data:`DEFAULT_WHAT` of the model). ``model``: ``"statics"`` (rigid-body joint forces and
    torques, eqs. 5-15) or ``"paper"`` (the paper's deformation, eqs. 16-23). ``clearance``
    (``"paper"`` only): Ga, m (default the design's), or a per-joint mapping
    (:func:`mera.deformation.paper.joint_gaps`) broadcast to the batch. ``progress``: a tqdm
    bar over the postures. ``scheduler``: ``None`` (here), ``"local"``, a scheduler address, or
    a ``distributed.Client``. ``threads``: threads per chunk (default one per core, up to 4).

    Postures are checked (:func:`mera.kinematics.check_postures` rules) chunk by chunk.
    Returns a :class:`BatchResult` whose arrays have shape batch + trailing shape.
    """
    if model not in MODELS:
        raise MeraError(f"unknown model {model!r}: use one of {', '.join(MODELS)}")
    what = tuple(DEFAULT_WHAT[model] if what is None else what)
    unknown = [w for w in what if w not in QUANTITIES]
    if unknown:
        raise MeraError(
            f"unknown quantities {', '.join(map(repr, unknown))}: "
            f"choose from {', '.join(QUANTITIES)}"
        )
    if int(chunk) < 1:
        raise MeraError("chunk must be at least 1 posture")
    chunk = int(chunk)
    if clearance is not None and model != "paper":
        raise MeraError("clearance applies to the paper model only")
    q1 = np.asarray(q1, dtype=float)
    q2 = np.asarray(q2, dtype=float)
    load = np.zeros(2) if load is None else np.asarray(load, dtype=float)
    if load.ndim == 0 or load.shape[-1] != 2:
        raise MeraError("load must be (Wx, Wy) in N, shape batch + (2,)")
    if model == "paper" and clearance is None:
        clearance = design.joints.clearance
    gaps = _gaps(design, clearance)
    shapes = [q1.shape, q2.shape, load.shape[:-1]] + [g.shape[:-1] for g, _ in gaps.values()]
    try:
        batch = np.broadcast_shapes(*shapes)
        views = {
            "q1": (np.broadcast_to(q1, batch), ()),
            "q2": (np.broadcast_to(q2, batch), ()),
            "load": (np.broadcast_to(load, batch + (2,)), (2,)),
        }
        for key, (g, size) in gaps.items():
            views[f"gap_{key}"] = (np.broadcast_to(g, batch + (size,)), (size,))
    except ValueError:
        raise MeraError("q1, q2, load and clearance do not broadcast together") from None
    total = math.prod(batch)
    scalar_gap = None if gaps else clearance
    data = design.to_dict()

    def chunk_args(start: int) -> tuple:
        stop = min(start + chunk, total)
        part = {k: _flat_slice(v, tail, start, stop) for k, (v, tail) in views.items()}
        _check(part["q1"], part["q2"])
        gap = scalar_gap if not gaps else {k: part[f"gap_{k}"] for k in gaps}
        return (data, model, what, part["q1"], part["q2"], part["load"], gap, threads)

    out = {
        name: np.empty((total,) + QUANTITIES[name][0], dtype=QUANTITIES[name][1]) for name in what
    }
    starts = list(range(0, total, chunk))
    with progress_bar(total, progress, model) as bar:
        for start, result in chunk_mapper(scheduler)(evaluate_chunk, starts, chunk_args):
            stop = min(start + chunk, total)
            for name, value in result.items():
                out[name][start:stop] = value
            bar.update(stop - start)
    arrays = {name: value.reshape(batch + value.shape[1:]) for name, value in out.items()}
    return BatchResult(model=model, batch_shape=tuple(batch), arrays=arrays)


def _gaps(design: ScissorDesign, clearance) -> dict[str, tuple[np.ndarray, int]]:
    """A per-joint clearance as ``{key: (array, size)}`` (checked); ``{}`` for a scalar one."""
    if not isinstance(clearance, Mapping):
        if clearance is not None and not (np.isfinite(clearance) and clearance >= 0):
            raise MeraError("clearance must be a finite value >= 0 m")
        return {}
    from ..deformation.paper import checked_joint_clearance

    return {
        key: (g if g.ndim else g[None], 2 if key == "O" else design.n)
        for key, g in checked_joint_clearance(clearance).items()
    }


def _flat_slice(view: np.ndarray, tail: tuple[int, ...], start: int, stop: int) -> np.ndarray:
    """Postures ``start:stop`` of a broadcast view (batch + tail), flattened to (m,) + tail,
    without copying the other postures."""
    width = math.prod(tail)
    if view.flags.c_contiguous:
        flat = view.reshape(-1)[start * width : stop * width]
    else:  # a broadcast view: copy only this chunk
        flat = np.array(view.flat[start * width : stop * width], dtype=view.dtype)
    return flat.reshape((stop - start,) + tail)


def _check(q1: np.ndarray, q2: np.ndarray) -> None:
    from ..kinematics import check_postures

    check_postures(q1, q2)


def progress_bar(total: int, progress: bool, desc: str, unit: str = "posture"):
    """One stage of :mod:`mera.compute.progress` over ``total`` items: a tqdm bar on a
    terminal, one line when standard error is not one, nothing without ``progress``; a
    context manager whose value has ``update(n)``."""
    from .progress import Progress

    return Progress(desc, enabled=progress).stage("", total, unit)


# ---- where the chunks run -------------------------------------------------------------------
def chunk_mapper(scheduler=None):
    """``mapper(fn, starts, make_args)`` yielding ``(start, fn(*make_args(start)))`` in order:
    here (``scheduler=None``) or on Dask (``"local"``, an address, or a ``distributed.Client``)."""
    return _local_map if scheduler is None else _dask_map(scheduler)


def _local_map(fn, starts, make_args) -> Iterator[tuple[int, Any]]:
    for start in starts:
        yield start, fn(*make_args(start))


def _dask_map(scheduler):
    """The chunks on a Dask cluster (:func:`mera.compute.distributed.map_ordered`: a bounded
    number in flight, in order)."""

    def mapper(fn, starts, make_args):
        from .distributed import client_for, map_ordered

        starts = list(starts)
        with client_for(scheduler) as client:
            yield from zip(
                starts, map_ordered(client, fn, (make_args(s) for s in starts)), strict=True
            )

    return mapper


# ---- files ----------------------------------------------------------------------------------
def save_npz(path: str | Path, **arrays) -> Path:
    """Write ``arrays`` to ``path`` (``.npz``, uncompressed) so that no reader ever sees a
    partial file: written beside it under a temporary name and renamed over it when complete.
    On any error the target is left as it was and the temporary file is removed."""
    from ..present.output import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:  # a file: np.savez adds no suffix
        np.savez(fh, **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    return path


def load_npz(path: str | Path) -> dict[str, np.ndarray]:
    """The arrays of a file written by :func:`save_npz`."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}
