"""Monte Carlo of per-joint clearance: how likely a build is to lock, and how far it sags.

Every pin of the scissor (or every pin group: one bearing lot each) gets its own radial
clearance, drawn in a band [low, high) (the paper's bearing data: 5-10 um), uniformly or as
a normal truncated to the band (:func:`clearance_draws`). Each draw is solved at one posture
(by default the contracted one, where the verdict's lock is decided,
:mod:`mera.analysis.critical`) by a deformation model:

* ``"nonlinear"`` (the default): the large-deflection frame with each pin's own clearance
  (:mod:`mera.deformation.nonlinear`), the model that can lock. For each draw one
  continuation follows its gap vector scaled up to the lock (started near it, from the
  uniform clearance's lock: :class:`LockAnchor`): the factor s* by which the drawn
  clearances may grow before the frame has no stable equilibrium, or a segment reaches
  180 deg (:func:`lock_scales`; the verdict engine's ``no_equilibrium`` or ``singular`` at
  that posture). The draw *locks* where s* < 1. The run reports the probability of a lock
  with its exact (Clopper-Pearson) 95 % interval, the percentiles of s*, a first-order
  estimate of both from the fold's pin weights (:func:`mera.analysis.sensitivity.pin_weights`)
  and how far the sampled values are from it, and the percentiles of the tip displacement,
  the lost motion and the smallest margin over the draws that do not lock (solved directly);
* ``"paper"``: eqs. 16-23 with each pin taking up its own gap along its force
  (:mod:`mera.deformation.paper`). It is linear and cannot show a lock: its "closes" only says
  whether the redraw closes, and every summary says so.

A draw has ``3 n + 2`` gaps, in the order of :func:`clearance_draws`: the two base links on
the shaft O, D_0..D_{n-1}, E_0..E_{n-1}, C_1..C_n. Draws come in fixed blocks of
``DRAW_BLOCK``, block b from ``numpy.random.default_rng([seed, b])``, so draw i is the same
whatever the chunk size, the number of draws and wherever the chunks run (here or on a Dask
cluster): a draw can be re-evaluated alone, and a run of N draws is the prefix of a longer one.

    >>> from mera import resolve_design
    >>> from mera.analysis.montecarlo import clearance_monte_carlo
    >>> mc = clearance_monte_carlo(resolve_design("iros2019"), 100)
    >>> mc.tip_displacement.shape, mc.lock_scale.shape
    ((100, 2), (100,))
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..compute.batch import run_blocks, chunk_mapper, evaluate_chunk, progress_bar, save_npz
from ..design import ScissorDesign, design_from_dict
from ..errors import MeraError

#: Draws per block of the random stream (fixed: it defines which numbers draw i gets).
DRAW_BLOCK = 65_536
#: Percentiles reported by :attr:`MonteCarloResult.summary`.
PERCENTILES = (1, 5, 50, 95, 99)
_WHAT = ("tip_displacement", "min_margin", "closed")
#: The models a Monte Carlo runs: the one that can lock first (the default).
MC_MODELS = ("nonlinear", "paper")
#: The confidence of the interval around the probability of a lock.
CONFIDENCE = 0.95
#: How a gap is drawn in its band (:func:`clearance_draws`).
DISTRIBUTIONS = ("uniform", "normal")
#: What one random number sets: one pin, or one pin group (:func:`clearance_draws`).
PER = ("pin", "group")
#: A normal band is the mean +- this many standard deviations, and truncated there.
NORMAL_SIGMAS = 3.0
#: Draws one batched continuation follows to their lock together, and then solves directly
#: where they stand (each row's tangent is a dense (M, M) matrix: 128 rows of the prototype
#: are about 22 MB).
SCALE_BLOCK = 128
#: A draw's continuation starts at this share of its first-order lock scale
#: (:class:`LockAnchor`), not at no clearance (dimensionless).
WARM_START = 0.98


@dataclass(frozen=True)
class LockAnchor:
    """The uniform clearance's lock at one posture and load: where each draw's continuation
    to its lock scale starts (:func:`lock_scales`), and the first-order estimate of s*.

    Attributes
    ----------
    critical : float
        The critical clearance Ga* with every gap equal, m (a fold).
    weights : ndarray, shape (P,)
        The fold's pin weights (:func:`mera.analysis.sensitivity.pin_weights`), 1/m: a gap
        vector g locks to first order at the scale ``critical / (g . weights)``.
    state : ndarray, shape (3N,)
        The frame's equilibrium with every gap at ``WARM_START * critical``, m and rad.
    """

    critical: float
    weights: np.ndarray
    state: np.ndarray


def lock_anchor(design: ScissorDesign, q1: float, q2: float, load, solver=None):
    """The :class:`LockAnchor` of a posture and load, or None where the uniform clearance's
    path does not fold (it locks without clearance, reaches 180 deg or the bound first, or
    no equilibrium is found at the start share): every draw is then followed from no
    clearance.

    Examples
    --------
    >>> from mera import resolve_design
    >>> from mera.analysis.montecarlo import lock_anchor
    >>> d = resolve_design("iros2019")
    >>> anchor = lock_anchor(d, *d.contracted_posture, (0.0, 0.0))
    >>> round(anchor.critical * 1e6, 2)  # um
    19.5
    """
    from ..deformation.nonlinear import FrameSolver
    from .critical import critical_clearance
    from .sensitivity import pin_weights

    solver = solver or FrameSolver(design)
    load = np.asarray(load, dtype=float).reshape(2)
    value = critical_clearance(design, q1, q2, load, pattern=1.0, solver=solver)[0]
    if value.located is None or value.located.event != "fold":
        return None
    weights = pin_weights(design, value.located)
    start = solver.solve(
        np.array([q1]), np.array([q2]), load[None], WARM_START * float(value.critical)
    )
    if not (start.converged[0] and np.all(np.isfinite(start.u))):
        return None
    return LockAnchor(float(value.critical), weights, start.u[0])


def _warm_starts(solver, anchor: LockAnchor | None, g, q1, q2, load):
    """Each draw's start on its way to the lock (gap vectors ``g`` (b, P), m): the scale
    ``WARM_START`` times its first-order s* and the equilibrium there, from the anchor's by
    one gap predictor and Newton on the ring law. Returns ``(scale, u, warm)``; where no
    stable start with every pin bearing is found (or no anchor), scale 0, the state NaN
    and ``warm`` False (that draw is followed from no clearance)."""
    from ..deformation.continuation import pins_bear

    b, P = g.shape
    scale = np.zeros(b)
    u = np.full((b, 3 * solver.frame.n_nodes), np.nan)
    if anchor is None:
        return scale, u, np.zeros(b, dtype=bool)
    effective = g @ anchor.weights  # m: where it reaches Ga*, the draw locks to first order
    warm = effective > 0
    s0 = np.where(warm, WARM_START * anchor.critical / np.where(warm, effective, 1.0), 0.0)
    X = solver.frame.positions(np.full(b, q1), np.full(b, q2))
    start = np.repeat(anchor.state[None], b, axis=0)
    gap = s0[:, None] * g
    with np.errstate(all="ignore"):
        start += solver.gap_predictor(X, start, np.full((b, P), WARM_START * anchor.critical), gap)
        F_ext = solver.external(np.broadcast_to(np.asarray(load, float), (b, 2)).copy())
        ok, _ = solver._newton(X, start, F_ext, gap, warm.copy(), bilateral=True)
    warm &= ok & pins_bear(solver.frame, start, gap) & np.all(np.isfinite(start), axis=1)
    scale[warm] = s0[warm]
    u[warm] = start[warm]
    return scale, u, warm


def clearance_draws(
    design: ScissorDesign,
    start: int,
    stop: int,
    low: float = 5e-6,
    high: float = 10e-6,
    seed: int = 0,
    distribution: str = "uniform",
    per: str = "pin",
) -> dict[str, np.ndarray]:
    """Per-joint gaps of draws ``start .. stop - 1`` in the band [low, high).

    Draw i comes from block ``i // DRAW_BLOCK`` of the stream seeded ``[seed, block]``
    (module notes), so it is the same whichever range it is drawn in. Each draw takes one row
    of ``3 n + 2`` uniform numbers u in [0, 1) from the stream, and maps them to gaps:

    * ``distribution``: "uniform", ``low + (high - low) u``; or "normal", the band read as the
      mean +- 3 sigma and the normal truncated to it, ``mean + sigma Phi^-1(Phi(-3) + u
      (Phi(3) - Phi(-3)))`` (a bearing's tolerance band as a process that stays within it);
    * ``per``: "pin", every pin its own number; or "group", the first four numbers of the row
      for the four pin groups (base, outer, crossing, tip: one bearing lot each).

    Parameters
    ----------
    design : ScissorDesign
        The scissor; its segment count n sets the number of joints.
    start, stop : int
        Range of draws, ``0 <= start <= stop``.
    low, high : float, default 5e-6, 10e-6
        Bounds of each gap, m (the paper's bearing data).
    seed : int, default 0
        Seed of the random stream.
    distribution : str, default "uniform"
        One of :data:`DISTRIBUTIONS`.
    per : str, default "pin"
        One of :data:`PER`.

    Returns
    -------
    dict of str to ndarray
        Gaps, m: ``"O"`` (m, 2) for the two base links on the shaft, ``"D"`` (m, n),
        ``"E"`` (m, n) and ``"C"`` (m, n), with m = stop − start.

    Raises
    ------
    MeraError
        If not ``0 <= start <= stop``, or for an unknown distribution or grouping.

    Examples
    --------
    >>> import numpy as np
    >>> from mera import resolve_design
    >>> from mera.analysis.montecarlo import clearance_draws
    >>> design = resolve_design("iros2019")
    >>> gaps = clearance_draws(design, 0, 3)
    >>> {name: g.shape for name, g in gaps.items()}
    {'O': (3, 2), 'D': (3, 8), 'E': (3, 8), 'C': (3, 8)}
    >>> all(bool(((g >= 5e-6) & (g < 10e-6)).all()) for g in gaps.values())
    True

    Draw 1 drawn alone is draw 1 of the longer run:

    >>> alone = clearance_draws(design, 1, 2)
    >>> all(np.array_equal(alone[name], gaps[name][1:2]) for name in gaps)
    True

    One number per pin group: every crossing pin of a draw has the same gap:

    >>> lots = clearance_draws(design, 0, 3, distribution="normal", per="group")
    >>> bool((np.ptp(lots["C"][:, :-1], axis=1) == 0).all())
    True
    """
    if not 0 <= start <= stop:
        raise MeraError("draws need 0 <= start <= stop")
    if distribution not in DISTRIBUTIONS:
        raise MeraError(f"distribution: one of {', '.join(DISTRIBUTIONS)}, not {distribution!r}")
    if per not in PER:
        raise MeraError(f"per: one of {', '.join(PER)}, not {per!r}")
    n = design.n
    width = 3 * n + 2
    first, last = start // DRAW_BLOCK, (stop - 1) // DRAW_BLOCK if stop > start else -1
    parts = []
    for block in range(first, last + 1):
        rng = np.random.default_rng([int(seed), block])
        values = rng.random((DRAW_BLOCK, width))
        lo = max(start - block * DRAW_BLOCK, 0)
        hi = min(stop - block * DRAW_BLOCK, DRAW_BLOCK)
        parts.append(values[lo:hi])
    u = np.concatenate(parts) if parts else np.empty((0, width))
    if distribution == "uniform":
        gaps = low + (high - low) * u
    else:
        from scipy.special import ndtr, ndtri

        edge = ndtr(-NORMAL_SIGMAS)
        z = ndtri(edge + u * (1.0 - 2.0 * edge))
        gaps = 0.5 * (low + high) + (high - low) / (2 * NORMAL_SIGMAS) * z
    if per == "group":
        base, outer, crossing, tip = (gaps[:, k : k + 1] for k in range(4))
        C = np.concatenate([np.repeat(crossing, n - 1, axis=1), tip], axis=1)
        return {
            "O": np.repeat(base, 2, axis=1),
            "D": np.repeat(outer, n, axis=1),
            "E": np.repeat(outer, n, axis=1),
            "C": C,
        }
    return {
        "O": gaps[:, :2],
        "D": gaps[:, 2 : 2 + n],
        "E": gaps[:, 2 + n : 2 + 2 * n],
        "C": gaps[:, 2 + 2 * n :],
    }


def monte_carlo_chunk(
    design_data: dict[str, Any],
    start: int,
    stop: int,
    low: float,
    high: float,
    seed: int,
    q1: float,
    q2: float,
    load,
    threads: int | None = 1,
    model: str = "nonlinear",
    distribution: str = "uniform",
    per: str = "pin",
    processes: int | None = 1,
    anchor: LockAnchor | None | str = "compute",
) -> dict[str, np.ndarray]:
    """Draws ``start .. stop - 1`` evaluated with ``model`` (plain data in and out).

    Parameters
    ----------
    design_data : dict
        The design as :meth:`ScissorDesign.to_dict` gives it.
    start, stop : int
        Range of draws.
    low, high : float
        Bounds of each gap, m.
    seed : int
        Seed of the random stream.
    q1, q2 : float
        The posture, rad.
    load : array_like, shape (2,)
        Tip load W at C_n, N.
    threads : int or None, default 1
        Threads for the chunk (None: one per core, up to 4).
    model : str, default "nonlinear"
        One of :data:`MC_MODELS`.
    distribution, per : str
        How the gaps are drawn (:func:`clearance_draws`).
    processes : int or None, default 1
        Processes for the nonlinear chunk's blocks (:func:`lock_scales`).
    anchor : LockAnchor or None, optional
        The posture's :func:`lock_anchor` for :func:`lock_scales` (computed by default).

    Returns
    -------
    dict of str to ndarray
        ``tip_displacement`` (m, 2), m; ``min_margin`` (m,), rad (over segments 1..n; NaN
        where the frame has no equilibrium); ``closed`` (m,) bool (nonlinear: False where the
        draw locks); nonlinear only: ``lock_scale`` (m,), the factor s* by which the draw's
        gaps may grow together before the frame locks (:func:`lock_scales`), and
        ``lock_kind`` (m,) int, its event (an index into :data:`SCALE_KINDS`).

    Examples
    --------
    Every draw's tip sag lies between those of all gaps at 5 µm (13.96 mm) and all at
    10 µm (22.82 mm):

    >>> from mera import resolve_design
    >>> from mera.analysis.montecarlo import monte_carlo_chunk
    >>> design = resolve_design("iros2019")
    >>> out = monte_carlo_chunk(design.to_dict(), 0, 4, 5e-6, 10e-6, 0,
    ...                         *design.contracted_posture, (0.0, 0.0), model="paper")
    >>> dy = out["tip_displacement"][:, 1]
    >>> bool(out["closed"].all()), bool(((dy < -13.96e-3) & (dy > -22.82e-3)).all())
    (True, True)
    """
    design = design_from_dict(design_data)
    gaps = clearance_draws(design, start, stop, low, high, seed, distribution, per)
    m = stop - start
    if model == "nonlinear":
        return _nonlinear_chunk(design, gaps, q1, q2, load, threads, processes, anchor)
    if model != "paper":
        raise MeraError(f"--model: a Monte Carlo runs {' or '.join(MC_MODELS)}, not {model!r}")
    return evaluate_chunk(
        design_data,
        "paper",
        _WHAT,
        np.full(m, q1),
        np.full(m, q2),
        np.broadcast_to(np.asarray(load, dtype=float), (m, 2)),
        gaps,
        threads,
    )


#: The events that end a draw's continuation (``lock_kind`` indexes this): a lock ("fold",
#: "bifurcation", "singular", "unstable_start": s* is where it is), none up to the bound
#: ("bound": s* = inf), or no answer ("contact", "stalled": s* NaN, the direct solve decides).
SCALE_KINDS = ("fold", "bifurcation", "singular", "unstable_start", "bound", "contact", "stalled")


def lock_scales(
    design: ScissorDesign,
    gaps,
    q1: float,
    q2: float,
    load,
    threads: int | None = 1,
    solver=None,
    processes: int | None = 1,
    anchor: LockAnchor | None | str = "compute",
) -> tuple[np.ndarray, np.ndarray]:
    """The factor s* by which each draw's gap vector may grow before the frame locks.

    One continuation per draw along its own gap vector scaled, that of
    :func:`mera.analysis.critical.critical_clearance` with the draw as ``pattern`` (its
    ``extra["scale"]``), :data:`SCALE_BLOCK` draws per batch; the draw locks where s* < 1.

    Each continuation starts at :data:`WARM_START` (0.98) of the draw's first-order s*
    (:class:`LockAnchor`), from the uniform clearance's equilibrium there carried to the
    draw's gaps by one gap predictor and Newton, not at no clearance: the same fold in about
    half the time, and located more surely (a long path's last step near the fold is long).
    Assumption: the draw's path below that start is free of events, as the uniform
    clearance's is up to its fold (the start is checked to be a stable equilibrium with
    every pin bearing). A draw whose start is not, or whose path then ends without an answer
    ("unstable_start", "contact", "stalled"), is followed from no clearance instead; so is
    every draw where the uniform path does not fold. Checked against continuations from no
    clearance with short steps (tests/test_lock_chance.py).

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    gaps : mapping
        The draws' per-joint gaps (:func:`clearance_draws`), m.
    q1, q2 : float
        The posture, rad.
    load : array_like, shape (2,)
        Tip load W at C_n, N.
    threads : int or None, default 1
        Threads over the batches (where ``processes`` is 1).
    solver : FrameSolver, optional
        A frame solver of ``design`` to reuse.
    processes : int or None, default 1
        Processes over the batches (:func:`mera.compute.forked.fork_map`; None: one per
        core). The numbers do not depend on it.
    anchor : LockAnchor or None, optional
        The posture's :func:`lock_anchor` (computed by default; None: every draw from no
        clearance).

    Returns
    -------
    scale : ndarray, shape (m,)
        s* (0 where even no clearance is unstable, inf where the frame is stable up to the
        bound of 1 mm, NaN where the path gave no answer).
    kind : ndarray of int, shape (m,)
        The event, an index into :data:`SCALE_KINDS`.

    Examples
    --------
    Every gap of the paper's 5-10 um band may grow some 2.6-fold before the prototype locks
    under its self-weight (its critical clearance is 19.50 um):

    >>> from mera import resolve_design
    >>> from mera.analysis.montecarlo import clearance_draws, lock_scales
    >>> d = resolve_design("iros2019")
    >>> scale, kind = lock_scales(d, clearance_draws(d, 0, 4), *d.contracted_posture, (0, 0))
    >>> bool(((scale > 2.2) & (scale < 3.0)).all())
    True
    """
    from ..analysis.critical import CLEARANCE_BOUND
    from ..deformation.clearance import frame_gaps
    from ..deformation.continuation import Continuation, ParameterPath
    from ..deformation.nonlinear import FrameSolver

    solver = solver or FrameSolver(design)
    m = len(gaps["O"])
    g = frame_gaps(gaps, design.n, (m,))
    top = g.max(axis=1)
    scale = np.full(m, np.nan)
    kind = np.full(m, SCALE_KINDS.index("stalled"))
    load = np.asarray(load, dtype=float).reshape(2)
    if isinstance(anchor, str):
        anchor = lock_anchor(design, q1, q2, load, solver)
    cold: list[np.ndarray] = []  # the state at no clearance, solved once if a draw needs it

    def from_no_clearance(b: int) -> np.ndarray:
        """b copies of the equilibrium without clearance, where a draw not started warm
        starts (the same state for every draw)."""
        if not cold:
            cold.append(
                solver.solve(
                    np.array([q1]), np.array([q2]), load[None], 0.0, load_steps=1, retry_steps=8
                ).u
            )
        return np.repeat(cold[0], b, axis=0)

    def follow(rows: np.ndarray, p0: np.ndarray, u0: np.ndarray):
        b = len(rows)
        pattern = g[rows] / np.where(top[rows] > 0, top[rows], 1.0)[:, None]
        path = ParameterPath(
            solver,
            "clearance",
            np.full(b, q1),
            np.full(b, q2),
            np.broadcast_to(load, (b, 2)),
            np.zeros(b),
            gap_pattern=pattern,
        )
        event = Continuation(path, p0, u0, CLEARANCE_BOUND).run()
        return np.asarray(event.kind, dtype=object), event.parameter

    def run(first: int) -> tuple[np.ndarray, np.ndarray]:
        rows = np.arange(first, min(first + SCALE_BLOCK, m))
        s0, u0, warm = _warm_starts(solver, anchor, g[rows], q1, q2, load)
        if not warm.all():
            u0[~warm] = from_no_clearance(int((~warm).sum()))
        names, parameter = follow(rows, s0 * top[rows], u0)
        # no answer from the warm start: that draw from no clearance after all
        again = warm & np.isin(names, ("unstable_start", "contact", "stalled"))
        if again.any():
            redo = rows[again]
            names[again], parameter[again] = follow(
                redo, np.zeros(len(redo)), from_no_clearance(len(redo))
            )
        found = parameter / np.where(top[rows] > 0, top[rows], np.nan)
        return np.array([SCALE_KINDS.index(str(k)) for k in names]), np.where(
            names == "bound",
            np.inf,
            np.where(np.isin(names, ("contact", "stalled")), np.nan, found),
        )

    starts = range(0, m, SCALE_BLOCK)
    blocks = map_blocks(run, starts, threads, processes)
    for first, (kinds, scales) in zip(starts, blocks, strict=True):
        kind[first : first + SCALE_BLOCK] = kinds
        scale[first : first + SCALE_BLOCK] = scales
    return scale, kind


def map_blocks(run, starts, threads: int | None, processes: int | None) -> list:
    """``[run(s) for s in starts]``, on ``processes`` forked processes where more than one
    (:func:`mera.compute.forked.fork_map`), else on ``threads`` threads (``run_blocks``)."""
    from ..compute.forked import default_processes, fork_map

    starts = list(starts)
    if (default_processes() if processes is None else processes) > 1:
        return fork_map(run, starts, processes)
    results: dict[int, Any] = {}

    def keep(start: int) -> None:
        results[start] = run(start)

    run_blocks(keep, starts, threads)
    return [results[s] for s in starts]


def _nonlinear_chunk(
    design: ScissorDesign, gaps, q1, q2, load, threads, processes=1, anchor="compute"
) -> dict[str, np.ndarray]:
    """The draws' lock scales (:func:`lock_scales`), and their sag and margins on the
    large-deflection frame where they do not lock: both for each block of
    :data:`SCALE_BLOCK` draws in one task (one shared solver: it keeps no state between
    calls), so that the processes share one queue of equal tasks."""
    from ..deformation.nonlinear import FrameSolver, deform_nonlinear

    m = len(gaps["O"])
    solver = FrameSolver(design)
    if isinstance(anchor, str):
        anchor = lock_anchor(design, q1, q2, load, solver)

    def run(first: int) -> tuple[np.ndarray, ...]:
        part = slice(first, min(first + SCALE_BLOCK, m))
        block = {k: v[part] for k, v in gaps.items()}
        scale, kind = lock_scales(design, block, q1, q2, load, 1, solver, 1, anchor)
        # the lock decided by s*; where the path gave no answer, by the direct solve
        decided = np.isfinite(scale) | (scale == np.inf)
        closed = decided & (scale >= 1.0)
        tip = np.full((len(scale), 2), np.nan)
        margin = np.full(len(scale), np.nan)
        solve = np.flatnonzero(~decided | (scale >= 1.0))  # the draws that may stand: their sag
        if len(solve):
            r = deform_nonlinear(
                design, q1, q2, load, {k: v[solve] for k, v in block.items()}, solver=solver
            )
            tip[solve] = np.where(r.closed[:, None], r.tip_displacement, np.nan)
            margin[solve] = np.where(r.closed, r.margin.min(axis=-1), np.nan)
            closed[solve] = np.where(decided[solve], closed[solve], r.closed)
        return scale, kind, closed, tip, margin

    starts = range(0, m, SCALE_BLOCK)
    blocks = map_blocks(run, starts, threads, processes)
    names = ("lock_scale", "lock_kind", "closed", "tip_displacement", "min_margin")
    columns = zip(*blocks, strict=True)  # each block's five arrays, by name
    return {name: np.concatenate(parts) for name, parts in zip(names, columns, strict=True)}


def lock_interval(locked: int, draws: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The exact (Clopper-Pearson) interval of a probability from ``locked`` of ``draws``.

    Parameters
    ----------
    locked, draws : int
        Draws that lock, and all draws (at least 1).
    confidence : float, default 0.95
        The interval's confidence.

    Returns
    -------
    tuple of float
        (low, high), probabilities.

    Examples
    --------
    None of 100 draws locking still leaves up to 3.6 % (the rule of three: about 3/100):

    >>> from mera.analysis.montecarlo import lock_interval
    >>> low, high = lock_interval(0, 100)
    >>> print(low, round(high, 4))
    0.0 0.0362
    """
    from scipy.stats import binomtest

    ci = binomtest(int(locked), int(draws)).proportion_ci(confidence, method="exact")
    return float(ci.low), float(ci.high)


def _percentiles(values: np.ndarray) -> dict[str, float]:
    """:data:`PERCENTILES`, mean and std of finite or infinite values (NaN when empty).

    A percentile that falls among infinite values (draws stable up to the search's bound)
    is inf: numpy's linear interpolation would give NaN there (inf - inf)."""
    values = np.sort(np.asarray(values, dtype=float))
    empty = values.size == 0
    stats = {f"p{p}": float("nan") if empty else _percentile(values, p) for p in PERCENTILES}
    with np.errstate(invalid="ignore"):
        stats["mean"] = float("nan") if empty else float(values.mean())
        stats["std"] = float("nan") if empty else float(values.std())
    return stats


def _percentile(ordered: np.ndarray, p: float) -> float:
    """The p-th percentile of sorted values by linear interpolation (numpy's default); inf
    where it falls on an inf value or between a value and an inf one."""
    at = p / 100 * (len(ordered) - 1)
    low, high = int(np.floor(at)), int(np.ceil(at))
    if at == low:
        return float(ordered[low])
    if np.isinf(ordered[high]):
        return float(ordered[high])
    return float(np.percentile(ordered, p))


@dataclass(frozen=True)
class MonteCarloResult:
    """The results of a clearance Monte Carlo, one entry per draw (N draws), SI units.

    Attributes
    ----------
    design : str
        Name of the design.
    q1, q2 : float
        The posture, rad.
    load : ndarray, shape (2,)
        Tip load W at C_n, N.
    low, high : float
        Bounds of each gap, m.
    seed : int
        Seed of the random stream.
    model : str
        The deformation model of every draw (:data:`MC_MODELS`).
    tip_displacement : ndarray, shape (N, 2)
        Deformed minus rigid tip, m.
    min_margin : ndarray, shape (N,)
        Smallest margin of the opening angles to 180°, rad; NaN where the frame does not close.
    closed : ndarray of bool, shape (N,)
        Whether the frame closes (nonlinear: has a stable equilibrium below 180°; a draw that
        does not, locks).
    no_clearance_tip_displacement : ndarray, shape (2,)
        Tip displacement with every Ga = 0, m.
    distribution, per : str
        How the gaps were drawn (:func:`clearance_draws`).
    lock_scale : ndarray, shape (N,)
        s*, the factor by which each draw's gaps may grow before it locks
        (:func:`lock_scales`; NaN for the paper's model, which cannot lock).
    lock_kind : ndarray of int, shape (N,)
        Its event, an index into :data:`SCALE_KINDS` (-1 for the paper's model).
    first_order_scale : ndarray, shape (N,)
        The first-order estimate of s*: the critical clearance with every gap equal over
        the draw's effective clearance (:func:`mera.analysis.sensitivity.pin_weights`).
    uniform_critical_clearance : float
        That critical clearance, m (NaN for the paper's model).

    Examples
    --------
    >>> from mera import resolve_design
    >>> from mera.analysis.montecarlo import clearance_monte_carlo
    >>> mc = clearance_monte_carlo(resolve_design("iros2019"), 20, load=(0.0, 0.0))
    >>> mc.draws, mc.model, sorted(mc.summary())  # doctest: +NORMALIZE_WHITESPACE
    (20, 'nonlinear', ['can_lock', 'closed_fraction', 'distribution', 'draws', 'first_order',
                       'lock_probability', 'lock_scale', 'lost_motion_norm', 'min_margin',
                       'model', 'per', 'tip_dx', 'tip_dy', 'tip_norm', 'undecided', 'unsolved'])
    """

    design: str
    q1: float  # rad
    q2: float  # rad
    load: np.ndarray  # (2,), N
    low: float  # m
    high: float  # m
    seed: int
    model: str
    tip_displacement: np.ndarray = field(repr=False)  # (N, 2), m
    min_margin: np.ndarray = field(repr=False)  # (N,), rad; NaN where the frame does not close
    closed: np.ndarray = field(repr=False)  # (N,) bool
    no_clearance_tip_displacement: np.ndarray = field(repr=False)  # (2,), m, every Ga = 0
    distribution: str = "uniform"
    per: str = "pin"
    lock_scale: np.ndarray | None = field(default=None, repr=False)  # (N,) s*
    lock_kind: np.ndarray | None = field(default=None, repr=False)  # (N,) SCALE_KINDS index
    first_order_scale: np.ndarray | None = field(default=None, repr=False)  # (N,)
    uniform_critical_clearance: float = float("nan")  # m

    @property
    def draws(self) -> int:
        """Number of draws N."""
        return len(self.closed)

    @property
    def lost_motion(self) -> np.ndarray:
        """Tip displacement due to the clearances alone (minus the Ga = 0 one), m, (N, 2)."""
        return self.tip_displacement - self.no_clearance_tip_displacement

    def summary(self) -> dict[str, Any]:
        """Statistics over the draws whose frame closes, and the chance of a lock.

        Percentiles (:data:`PERCENTILES`), mean and std over the draws whose frame closes:
        tip displacement x, y and magnitude (m), lost motion magnitude (m), smallest margin
        (rad), and the fraction of draws that close. ``lock_probability``: ``{"value", "low",
        "high", "confidence", "locked"}`` for the nonlinear model; None for the paper's, which
        cannot lock (``can_lock`` False)."""
        ok = self.closed & np.isfinite(self.tip_displacement[:, 1])
        tip = self.tip_displacement[ok]
        series = {
            "tip_dx": tip[:, 0],
            "tip_dy": tip[:, 1],
            "tip_norm": np.hypot(tip[:, 0], tip[:, 1]),
            "lost_motion_norm": np.linalg.norm(self.lost_motion[ok], axis=-1),
            "min_margin": self.min_margin[ok],
        }
        can_lock = self.model == "nonlinear"
        locked = int((~self.closed).sum())
        lock = None
        if can_lock and self.draws:
            low, high = lock_interval(locked, self.draws)
            lock = {
                "value": locked / self.draws,
                "low": low,
                "high": high,
                "confidence": CONFIDENCE,
                "locked": locked,
            }
        out: dict[str, Any] = {
            "draws": self.draws,
            "model": self.model,
            "can_lock": can_lock,
            "lock_probability": lock,
            "closed_fraction": float(self.closed.mean()) if self.draws else float("nan"),
            "distribution": self.distribution,
            "per": self.per,
        }
        if can_lock and self.lock_scale is not None:
            out.update(self._scale_summary())
        for name, values in series.items():
            out[name] = _percentiles(values)
        return out

    def _scale_summary(self) -> dict[str, Any]:
        """The lock scale s*'s percentiles, the draws the path left undecided, and the
        first-order estimate beside the sampled one."""
        scale = self.lock_scale
        undecided = ~(np.isfinite(scale) | (scale == np.inf))
        decided = scale[~undecided]
        stats = _percentiles(decided)
        lin = self.first_order_scale
        out: dict[str, Any] = {
            "lock_scale": stats,
            "undecided": int(undecided.sum()),
            # a draw that stands by s* whose direct solve found no equilibrium (sag unknown)
            "unsolved": int((self.closed & ~np.isfinite(self.tip_displacement[:, 1])).sum()),
        }
        if lin is not None:
            p_lin = float((lin < 1.0).mean())
            both = np.isfinite(scale) & np.isfinite(lin) & (scale > 0)
            error = np.abs(lin[both] / scale[both] - 1.0)
            out["first_order"] = {
                "uniform_critical_clearance": self.uniform_critical_clearance,
                "lock_probability": p_lin,
                "difference": float((~self.closed).mean()) - p_lin,
                "lock_scale": _percentiles(lin),
                "relative_error": {
                    "median": float(np.median(error)) if error.size else float("nan"),
                    "max": float(error.max()) if error.size else float("nan"),
                },
                "disagree": int(((lin < 1.0) != ~self.closed).sum()),
            }
        return out

    def save(self, path: str | Path) -> Path:
        """Every draw's results and the run's parameters as ``.npz``, written atomically.

        Parameters
        ----------
        path : str or Path
            The file to write.

        Returns
        -------
        Path
            The file written.
        """
        return save_npz(
            path,
            design=np.array(self.design),
            q1=np.array(self.q1),
            q2=np.array(self.q2),
            load=self.load,
            low=np.array(self.low),
            high=np.array(self.high),
            seed=np.array(self.seed),
            model=np.array(self.model),
            tip_displacement=self.tip_displacement,
            min_margin=self.min_margin,
            closed=self.closed,
            no_clearance_tip_displacement=self.no_clearance_tip_displacement,
            distribution=np.array(self.distribution),
            per=np.array(self.per),
            lock_scale=np.full(self.draws, np.nan) if self.lock_scale is None else self.lock_scale,
            lock_kind=np.full(self.draws, -1) if self.lock_kind is None else self.lock_kind,
            first_order_scale=np.full(self.draws, np.nan)
            if self.first_order_scale is None
            else self.first_order_scale,
            uniform_critical_clearance=np.array(self.uniform_critical_clearance),
        )


def clearance_monte_carlo(
    design: ScissorDesign,
    draws: int,
    low: float = 5e-6,
    high: float = 10e-6,
    load=(0.0, 0.0),
    seed: int = 0,
    *,
    posture: tuple[float, float] | None = None,
    model: str = "nonlinear",
    distribution: str = "uniform",
    per: str = "pin",
    chunk: int | None = None,
    progress: bool = False,
    scheduler=None,
    threads: int | None = None,
    processes: int | None = None,
) -> MonteCarloResult:
    """Monte Carlo of per-joint clearances: the chance of a lock, the sag and the margins.

    Tip displacement, smallest opening-angle margin and whether the frame locks, for
    ``draws`` random per-joint clearances, each gap uniform in [low, high) m, with ``model``
    (module notes: the nonlinear frame can lock, the paper's model cannot).

    ``posture``: (q1, q2), rad (default: the contracted posture of the design); ``load`` W at
    C_n, N. ``chunk`` draws are generated and evaluated at a time (bounded memory); ``progress``
    shows a tqdm bar; ``scheduler`` runs the chunks on Dask (``"local"``, an address or a
    ``distributed.Client``) with identical numbers; ``threads`` per chunk (default one per
    core, up to 4); ``processes`` per chunk of the nonlinear model (forked, default one per
    core here and 1 on Dask, whose workers are the processes). The numbers do not depend on
    ``chunk``, ``scheduler``, ``threads`` or ``processes``.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    draws : int
        Number of draws, at least 1.
    low, high : float, default 5e-6, 10e-6
        Bounds of each gap, m (the paper's bearing data).
    load : array_like, shape (2,), default (0, 0)
        Tip load W at C_n, N.
    seed : int, default 0
        Seed of the random stream.
    posture : tuple of float, optional
        (q1, q2), rad; default the contracted posture.
    model : str, default "nonlinear"
        One of :data:`MC_MODELS`.
    distribution, per : str, default "uniform", "pin"
        How each gap is drawn in the band (:func:`clearance_draws`).
    chunk : int, optional
        Draws generated and evaluated at a time (default 200000 for the paper's model, 2048
        for the nonlinear one).
    progress : bool, default False
        Show a tqdm bar.
    scheduler : str or distributed.Client, optional
        Run the chunks on Dask.
    threads : int, optional
        Threads per chunk.
    processes : int, optional
        Forked processes per chunk (nonlinear model).

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    MeraError
        For fewer than one draw, bounds outside 0 <= low <= high, a chunk below 1, or a
        posture out of range.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section IV-C (eqs. 16–23;
       the bearings' 5–10 µm radial clearance).

    Examples
    --------
    The prototype, fully contracted under self-weight, with the paper's model: the median sag
    lies between those of all gaps at 5 µm (13.96 mm) and all at 10 µm (22.82 mm), and the
    chunk size does not change a number:

    >>> import numpy as np
    >>> from mera import resolve_design
    >>> from mera.analysis.montecarlo import clearance_monte_carlo
    >>> design = resolve_design("iros2019")
    >>> mc = clearance_monte_carlo(design, 500, model="paper")
    >>> print(f"{mc.summary()['tip_dy']['p50'] * 1e3:.1f} mm")
    -18.3 mm
    >>> small = clearance_monte_carlo(design, 500, model="paper", chunk=64)
    >>> bool(np.array_equal(mc.tip_displacement, small.tip_displacement))
    True

    With the nonlinear frame and the paper's 1 kg, every draw locks: each one's clearances
    are above the 1.925 µm critical clearance (:func:`mera.analysis.critical.critical_clearance`):

    >>> locked = clearance_monte_carlo(design, 8, load=design.payload_force)
    >>> locked.summary()["lock_probability"]["value"]
    1.0
    """
    from ..deformation import deform_paper
    from ..kinematics import check_postures

    draws = int(draws)
    if draws < 1:
        raise MeraError("a Monte Carlo needs at least one draw")
    if not (np.isfinite(low) and np.isfinite(high) and 0 <= low <= high):
        raise MeraError("clearance bounds need 0 <= low <= high (m)")
    if model not in MC_MODELS:
        raise MeraError(f"--model: a Monte Carlo runs {' or '.join(MC_MODELS)}, not {model!r}")
    clearance_draws(design, 0, 0, low, high, seed, distribution, per)  # checks the choices
    chunk = (2048 if model == "nonlinear" else 200_000) if chunk is None else chunk
    if int(chunk) < 1:
        raise MeraError("chunk must be at least 1 draw")
    chunk = int(chunk)
    q1, q2 = design.contracted_posture if posture is None else posture
    q1, q2 = (float(v) for v in check_postures(q1, q2))
    load = np.asarray(load, dtype=float).reshape(2)
    data = design.to_dict()
    # the uniform clearance's lock: where every draw's continuation starts, and the first
    # order of every s* (one for the whole run, wherever its chunks go)
    anchor = lock_anchor(design, q1, q2, load) if model == "nonlinear" else None
    out = {
        "tip_displacement": np.empty((draws, 2)),
        "min_margin": np.empty(draws),
        "closed": np.empty(draws, dtype=bool),
    }
    if model == "nonlinear":
        out["lock_scale"] = np.empty(draws)
        out["lock_kind"] = np.empty(draws, dtype=int)

    def chunk_args(start: int) -> tuple:
        return (
            data,
            start,
            min(start + chunk, draws),
            float(low),
            float(high),
            int(seed),
            q1,
            q2,
            load,
            threads,
            model,
            distribution,
            per,
            (1 if scheduler is not None else None) if processes is None else processes,
            anchor,
        )

    with progress_bar(draws, progress, f"monte carlo ({model})", unit="draw") as bar:
        mapper = chunk_mapper(scheduler)
        for start, result in mapper(monte_carlo_chunk, range(0, draws, chunk), chunk_args):
            stop = min(start + chunk, draws)
            for name, value in result.items():
                out[name][start:stop] = value
            bar.update(stop - start)
    first: dict[str, Any] = {}
    if model == "nonlinear":
        from ..deformation.nonlinear import deform_nonlinear

        reference = deform_nonlinear(design, q1, q2, load, clearance=0.0)
        first = _first_order(
            design, draws, low, high, seed, distribution, per, q1, q2, load, anchor
        )
    else:
        reference = deform_paper(design, q1, q2, load, clearance=0.0)
    return MonteCarloResult(
        design=design.name,
        q1=q1,
        q2=q2,
        load=load,
        low=float(low),
        high=float(high),
        seed=int(seed),
        model=model,
        no_clearance_tip_displacement=reference.tip_displacement,
        distribution=distribution,
        per=per,
        **first,
        **out,
    )


def _first_order(
    design, draws, low, high, seed, distribution, per, q1, q2, load, anchor=None
) -> dict:
    """The first-order estimate of every draw's s*: the critical clearance Ga* with every gap
    equal, over the draw's effective clearance ``v . g`` (the fold's pin weights,
    :func:`mera.analysis.sensitivity.pin_weights`, those of ``anchor`` where it is given); a
    draw locks to first order where its effective clearance reaches Ga*."""
    from ..deformation.clearance import frame_gaps
    from .critical import critical_clearance
    from .sensitivity import pin_weights

    scale = np.empty(draws)
    if anchor is not None:
        critical, weights = anchor.critical, anchor.weights
    else:
        value = critical_clearance(design, q1, q2, load, pattern=1.0)[0]
        if value.located is None:  # 0: locks without clearance; None (bound): stable to 1 mm
            scale[:] = 0.0 if value.critical == 0 else np.inf
            return {"first_order_scale": scale, "uniform_critical_clearance": value.critical}
        critical, weights = float(value.critical), pin_weights(design, value.located)
    for start in range(0, draws, DRAW_BLOCK):
        stop = min(start + DRAW_BLOCK, draws)
        gaps = clearance_draws(design, start, stop, low, high, seed, distribution, per)
        scale[start:stop] = critical / (frame_gaps(gaps, design.n, (stop - start,)) @ weights)
    return {"first_order_scale": scale, "uniform_critical_clearance": float(critical)}
