"""Sweeps of the verdict over contracted angle x clearance x payload, with the lock boundary.

Every cell (contracted base-link angle, clearance, payload) gets the verdict that
``mera singularity`` gives that case: the first thing that stops the arm along its extension
(:func:`mera.analysis.verdict.judge`, with the strength checks when a safety factor is given),
its peak torque and smallest margin on the stable branch, and its most loaded part; beside it
the mechanism's own verdict (the lock and the torque, without the strength checks), and the
lock boundary: the critical clearance of each contracted angle and payload, located by
continuation (:func:`mera.analysis.critical.critical_clearance`).

Two ways give these numbers (:func:`run_sweep`):

* **from the continuation** (the nonlinear model, the default). The A x K critical clearances
  are located first, in one batch. A cell whose clearance lies past its critical clearance
  locks at the contracted posture, before the arm moves: its contracted posture is solved
  without the solver's rescue, which would follow the same branch and stop at the same
  critical clearance (:meth:`mera.deformation.memo.MemoFrameSolver.solve_past_branch_end`;
  every such cell of every clearance in one batch), and judged. Every other cell's contracted
  posture is solved, all in one batch, and judged: a cell that fails there (it locks, a
  segment is at 180°, a motor or a part is over its limit) has its verdict and its numbers.
  For a cell that passes there, the rest of the path decides:
  one extension path per (angle, payload) is solved, at the largest swept clearance whose
  contracted posture passes (the most deformed case). If along it the contracted posture is
  the worst posture of the path (every posture holds, and none needs more torque, has a
  smaller margin or loads a part more), the contracted posture is taken as the worst at every
  smaller clearance too, and those cells extend with the contracted posture's numbers; else
  each such cell's path is solved in full. Assumption (as for the stopper, docs/model.md):
  what holds at the most deformed clearance holds at the less deformed ones. The cells' numbers
  are the verdict engine's own (the same postures, solved by the same solver, judged by
  :func:`judge`): a test samples cells on both sides of the boundary with
  :func:`mera.analysis.verdict.assess`.
* **sampled**: every cell's whole extension path solved and judged (:func:`sweep_cell`, pure
  and picklable), the way of the paper and rigid models and of a Dask cluster
  (:mod:`mera.compute.distributed`), with identical numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Callable, Iterable

import numpy as np

from ..compute.progress import Progress
from ..design import GRAVITY, ScissorDesign, design_from_dict
from ..reprs import short_repr
from .verdict import (
    DEFAULT_POINTS,
    VERDICTS,
    ExtensionRun,
    Verdict,
    judge,
    past_branch_end,
    posture_run,
    simulate_extensions,
)

#: What each verdict of a sweep's map means, in the words a map's reader needs (issue 23: a
#: cell at 175° reads ``no_equilibrium`` under self-weight and ``singular`` under 1-2 kg).
VERDICT_NOTES = {
    "extends": "the arm extends from the contracted angle",
    "over_torque": "a motor needs more than its continuous torque (less the reserve)",
    "overstressed": "a link, pin, wall or bearing is beyond its capacity over the safety "
    "factor (`mera strength`)",
    "singular": "the frame holds only with a segment opened to 180° or past it: the load has "
    "pulled its upper segments through the singular posture (snapped through) before the arm "
    "moves",
    "no_equilibrium": "the frame has no stable equilibrium at the contracted posture, in "
    "either shape: it locks before the arm moves (past the critical clearance)",
}

#: How each cell's numbers were found (:attr:`SweepResult.decided_by`).
DECIDED_BY = ("contracted posture", "contracted posture, the worst of its path", "whole path")


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep covers (SI except the angles, which are named in degrees).

    Attributes
    ----------
    max_base_angle_deg : tuple of float
        Contracted base-link angles (A of them), deg.
    clearance : tuple of float
        Joint clearances Ga (C of them), m: one Ga for every pin.
    payload : tuple of float
        Payloads (K of them), kg: tip forces (0, −m g) with g = :data:`mera.design.GRAVITY`.
    points : int, default DEFAULT_POINTS
        Postures of each extension path.
    model : str, default "nonlinear"
        A deformation model of the registry.
    reserve : float, default 0
        Fraction of the continuous torque kept free, in [0, 1).
    safety : float or None, default None
        The required safety factor of the strength checks (``mera sweep``: 1.5,
        :data:`mera.strength.DEFAULT_SAFETY`); None judges the mechanism alone.

    Examples
    --------
    >>> from mera.analysis.sweeps import SweepSpec
    >>> SweepSpec(max_base_angle_deg=(160.0, 170.0), clearance=(0.0, 1e-5),
    ...           payload=(0.0, 1.0)).cells()
    [(0, 0), (0, 1), (1, 0), (1, 1)]
    """

    max_base_angle_deg: tuple[float, ...]
    clearance: tuple[float, ...]  # m
    payload: tuple[float, ...]  # kg
    points: int = DEFAULT_POINTS
    model: str = "nonlinear"
    reserve: float = 0.0
    safety: float | None = None

    def cells(self) -> list[tuple[int, int]]:
        """Index pairs (angle, clearance) of every cell, angle-major."""
        return [
            (a, c) for a in range(len(self.max_base_angle_deg)) for c in range(len(self.clearance))
        ]

    @property
    def shape(self) -> tuple[int, int, int]:
        """(A, C, K): angles, clearances, payloads."""
        return len(self.max_base_angle_deg), len(self.clearance), len(self.payload)


def _outcome(v: Verdict, mechanism: Verdict) -> tuple:
    """One cell's numbers from its verdicts: codes, peak torque (N·m), margin (deg),
    utilisation and most loaded part (None without the strength checks)."""
    strength = v.strength or {}
    u = strength.get("utilization")
    return (
        VERDICTS.index(v.verdict),
        VERDICTS.index(mechanism.verdict),
        np.nan if v.peak_torque is None else v.peak_torque,
        np.nan if v.min_margin is None else math.degrees(v.min_margin),
        np.nan if u is None else u,
        strength.get("limiting"),
    )


def _judged(run: ExtensionRun, reserve: float, safety: float | None) -> tuple[Verdict, Verdict]:
    """The verdict (with the strength checks when ``safety``) and the mechanism's."""
    v = judge(run, reserve, safety=safety)
    return v, (v if safety is None else judge(run, reserve))


def sweep_cell(
    design_data: dict[str, Any],
    angle_deg: float,
    clearance: float,
    payloads: tuple[float, ...],
    points: int,
    model: str,
    reserve: float,
    safety: float | None = None,
) -> dict[str, np.ndarray]:
    """The verdict of each payload of one (contracted angle, clearance) cell, sampled.

    Every payload's whole extension path is solved (one batch) and judged. Takes and returns
    plain data (picklable), so that a cell can run anywhere.

    Parameters
    ----------
    design_data : dict
        The design as :meth:`ScissorDesign.to_dict` gives it.
    angle_deg : float
        Contracted base-link angle of the cell, deg.
    clearance : float
        Joint clearance Ga, m.
    payloads : tuple of float
        Payloads, kg.
    points : int
        Postures of the extension path.
    model : str
        A deformation model of the registry.
    reserve : float
        Fraction of the continuous torque kept free, in [0, 1).
    safety : float, optional
        The required safety factor of the strength checks; None: the mechanism alone.

    Returns
    -------
    dict of str to ndarray, each shape (K,)
        ``verdict`` and ``mechanism_verdict`` (indices into
        :data:`mera.analysis.verdict.VERDICTS`), ``peak_torque`` (N·m, NaN without a stable
        branch), ``min_margin_deg`` (deg, likewise), ``utilization`` (the most loaded part's,
        NaN unchecked) and ``limiting`` (its name, None unchecked).

    Examples
    --------
    The prototype's cell (170°, 10 µm) extends under self-weight and locks under 1 kg:

    >>> from mera import resolve_design
    >>> from mera.analysis.sweeps import sweep_cell
    >>> out = sweep_cell(resolve_design("iros2019").to_dict(), 170.0, 1e-5, (0.0, 1.0), 5,
    ...                  "nonlinear", 0.0)
    >>> print(out["verdict"], out["peak_torque"].round(2), out["min_margin_deg"].round(2))
    [0 3] [10.55   nan] [6.47  nan]
    """
    base = design_from_dict(design_data)
    design = base.with_changes(limits={"max_base_angle_deg": float(angle_deg)})
    loads = np.array([[0.0, -m * GRAVITY] for m in payloads])
    runs = simulate_extensions(design, loads, clearance, points, model)
    rows = [_outcome(*_judged(run, reserve, safety)) for run in runs]
    return _columns(rows)


def _columns(rows: list[tuple]) -> dict[str, np.ndarray]:
    codes, mech, peak, margin, u, part = zip(*rows, strict=True)
    return {
        "verdict": np.array(codes),
        "mechanism_verdict": np.array(mech),
        "peak_torque": np.array(peak, dtype=float),
        "min_margin_deg": np.array(margin, dtype=float),
        "utilization": np.array(u, dtype=float),
        "limiting": np.array(part, dtype=object),
    }


@dataclass(frozen=True)
class SweepResult:
    """The maps of a sweep over (angle, clearance, payload), shape (A, C, K) each.

    Attributes
    ----------
    design : str
        Name of the design.
    spec : SweepSpec
        What was swept.
    verdict : ndarray of int, shape (A, C, K)
        Indices into :data:`mera.analysis.verdict.VERDICTS`: ``mera singularity``'s verdict
        (with the strength checks when ``spec.safety`` is set).
    peak_torque : ndarray, shape (A, C, K)
        Peak motor torque on the verdict's stable branch, N·m (NaN without one).
    min_margin_deg : ndarray, shape (A, C, K)
        Smallest margin to 180° on the branch, deg (NaN where the cell locks).
    critical_clearance : ndarray, shape (A, K), or None
        The lock boundary: the critical clearance at each contracted angle and payload, m
        (:func:`lock_boundary`); inf where stable up to its bound; None if not computed.
    mechanism_verdict : ndarray of int, shape (A, C, K), or None
        The mechanism's verdict (the lock and the torque alone); equal to ``verdict`` without
        the strength checks.
    utilization : ndarray, shape (A, C, K), or None
        The most loaded part's demand over its capacity on the branch (NaN: unchecked).
    limiting : ndarray of object, shape (A, C, K), or None
        That part and check (None: unchecked).
    critical_kind : ndarray of object, shape (A, K), or None
        What ends each branch of the boundary (fold, bifurcation, unstable_start, bound ...:
        :class:`mera.analysis.critical.CriticalValue`).
    decided_by : ndarray of int, shape (A, C, K), or None
        How each cell's numbers were found: an index into :data:`DECIDED_BY` (the
        continuation's way; None when every cell's path was sampled).
    allowed_torque : float or None
        The motors' continuous torque less the reserve, N·m, against which ``over_torque``
        was judged (None without a motor limit).

    Examples
    --------
    >>> from mera import resolve_design
    >>> from mera.analysis.sweeps import SweepSpec, run_sweep
    >>> spec = SweepSpec((170.0,), (1e-5,), (0.0,), points=5, model="paper")
    >>> result = run_sweep(resolve_design("iros2019"), spec)
    >>> result.verdict_names().tolist()
    [[['extends']]]
    >>> row = result.rows()[0]
    >>> print(row["verdict"], round(float(row["peak_torque"]), 2))  # Fig. 13's 9.2 N·m
    extends 9.21
    """

    design: str
    spec: SweepSpec
    verdict: np.ndarray  # int codes into mera.analysis.verdict.VERDICTS
    peak_torque: np.ndarray  # N m (NaN where no posture had an equilibrium)
    min_margin_deg: np.ndarray  # deg (NaN where the cell locks: no margin without a branch)
    # (A, K) m: the lock boundary, the critical clearance at each contracted angle and payload
    # (located by continuation, mera.analysis.critical); inf where stable up to its bound; None if
    # not computed
    critical_clearance: np.ndarray | None = None
    mechanism_verdict: np.ndarray | None = None  # (A, C, K) codes, without the strength checks
    utilization: np.ndarray | None = None  # (A, C, K), NaN: unchecked
    limiting: np.ndarray | None = None  # (A, C, K) object: the most loaded part, None unchecked
    critical_kind: np.ndarray | None = None  # (A, K) object: what ends each branch
    decided_by: np.ndarray | None = None  # (A, C, K) indices into DECIDED_BY
    allowed_torque: float | None = None  # N m, the motors' continuous torque less the reserve

    def __repr__(self) -> str:
        names, counts = np.unique(self.verdict_names(), return_counts=True)
        return short_repr(
            "SweepResult",
            design=self.design,
            shape=self.verdict.shape,
            verdicts=dict(zip(names.tolist(), counts.tolist(), strict=True)),
            safety=self.spec.safety,
        )

    def verdict_names(self) -> np.ndarray:
        """The verdicts as names, object array of shape (A, C, K)."""
        return np.array(VERDICTS, dtype=object)[self.verdict]

    def rows(self) -> list[dict[str, Any]]:
        """One dict per cell and payload: the sweep as a table."""
        out = []
        s = self.spec
        mech = self.verdict if self.mechanism_verdict is None else self.mechanism_verdict
        for a, angle in enumerate(s.max_base_angle_deg):
            for c, ga in enumerate(s.clearance):
                for k, kg in enumerate(s.payload):
                    u = None if self.utilization is None else self.utilization[a, c, k]
                    out.append(
                        {
                            "max_base_angle_deg": angle,
                            "clearance": ga,
                            "payload_kg": kg,
                            "verdict": VERDICTS[self.verdict[a, c, k]],
                            "mechanism_verdict": VERDICTS[mech[a, c, k]],
                            "peak_torque": self.peak_torque[a, c, k],
                            "min_margin_deg": self.min_margin_deg[a, c, k],
                            "utilization": None if u is None or not np.isfinite(u) else u,
                            "limiting": None if self.limiting is None else self.limiting[a, c, k],
                            "critical_clearance": None
                            if self.critical_clearance is None
                            else self.critical_clearance[a, k],
                        }
                    )
        return out


Mapper = Callable[[Callable, Iterable[tuple]], Iterable]


def _contracted(angles_deg) -> tuple[np.ndarray, np.ndarray]:
    """The vertical contracted postures (q1, q2) of each angle, rad, as the extension path's
    first posture (:func:`mera.analysis.extension.extension_path`) computes them."""
    delta = np.radians(np.asarray(angles_deg, dtype=float))
    return np.pi / 2 - 0.5 * delta, np.pi / 2 + 0.5 * delta


def _payload_loads(payloads_kg) -> np.ndarray:
    """Tip loads (K, 2), N, of payloads in kg: (0, −m g)."""
    m = np.asarray(payloads_kg, dtype=float)
    return np.stack([np.zeros_like(m), -m * GRAVITY], axis=-1)


def boundary_values(design: ScissorDesign, angles_deg, payloads_kg, solver=None) -> list:
    """The critical clearance of every contracted angle and payload, as located values.

    One batch of A x K continuations (:func:`mera.analysis.critical.critical_clearance`) at
    the vertical contracted postures, every pin's clearance alike (a sweep's cells have one
    Ga for every pin).

    Returns
    -------
    list of CriticalValue
        Angle-major: ``values[a * K + k]``.
    """
    from .critical import critical_clearance

    q1, q2 = _contracted(angles_deg)
    loads = _payload_loads(payloads_kg)
    return critical_clearance(
        design, q1[:, None], q2[:, None], loads[None, :, :], solver=solver, pattern=1.0
    )


def lock_boundary(design: ScissorDesign, angles_deg, payloads_kg) -> np.ndarray:
    """The lock boundary: the critical clearance at each contracted angle and payload.

    All A x K continuations run as one batch
    (:func:`mera.analysis.critical.critical_clearance`) at the vertical contracted postures,
    with one clearance for every pin (as a sweep's cells).

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    angles_deg : array_like, shape (A,)
        Contracted base-link angles, deg.
    payloads_kg : array_like, shape (K,)
        Payloads, kg.

    Returns
    -------
    ndarray, shape (A, K)
        Critical clearance, m; inf where stable up to the search's bound.

    Examples
    --------
    A smaller contracted angle or a lighter payload tolerates more clearance:

    >>> from mera import resolve_design
    >>> from mera.analysis.sweeps import lock_boundary
    >>> ga = lock_boundary(resolve_design("iros2019"), [165.0, 170.0], [0.0, 1.0])
    >>> print((ga * 1e6).round(2))
    [[56.19 38.8 ]
     [19.5   1.93]]
    """
    values = boundary_values(design, angles_deg, payloads_kg)
    ga = np.array([np.inf if v.critical is None else v.critical for v in values])
    return ga.reshape(len(np.atleast_1d(angles_deg)), -1)


def run_sweep(
    design: ScissorDesign,
    spec: SweepSpec,
    *,
    progress: bool = False,
    mapper: Mapper | None = None,
    boundary: bool = True,
    solver=None,
) -> SweepResult:
    """Every cell of a sweep, and its lock boundary (module notes).

    With the nonlinear model and no ``mapper``, the cells follow from the located critical
    clearances and one extension path per (angle, payload) (module notes); otherwise every
    cell's path is sampled: ``mapper(fn, argument_tuples)`` yields the cells' results in order
    (default: here, one after another).

    Parameters
    ----------
    design : ScissorDesign
        The scissor; each cell replaces its contracted angle.
    spec : SweepSpec
        What to sweep.
    progress : bool, default False
        Say what runs on standard error (:mod:`mera.compute.progress`).
    mapper : callable, optional
        ``mapper(fn, argument_tuples)``, yielding ``fn(*args)`` in order (e.g. a Dask mapper of
        :mod:`mera.compute.distributed`): every cell sampled there.
    boundary : bool, default True
        Also locate the lock boundary (:func:`lock_boundary`; nonlinear model only). Without
        it every cell is sampled.
    solver : MemoFrameSolver, optional
        A remembering frame solver of ``design`` to share (the report's): the continuation's
        way only.

    Returns
    -------
    SweepResult

    Raises
    ------
    ValueError
        If a contracted angle is not between the design's extended limit and 180°.

    Examples
    --------
    A cell locks exactly where its clearance exceeds the lock boundary located by
    continuation (1.93 µm at 170° under 1 kg, 19.5 µm and more elsewhere):

    >>> import numpy as np
    >>> from mera import resolve_design
    >>> from mera.analysis.sweeps import SweepSpec, run_sweep
    >>> spec = SweepSpec((160.0, 170.0), (1e-5,), (0.0, 1.0), points=5)
    >>> result = run_sweep(resolve_design("iros2019"), spec)
    >>> result.verdict_names()[:, 0].tolist()
    [['extends', 'extends'], ['extends', 'no_equilibrium']]
    >>> (result.critical_clearance < 1e-5).tolist()
    [[False, False], [False, True]]
    """
    for angle in spec.max_base_angle_deg:
        if not design.limits.min_base_angle_deg < angle < 180:
            raise ValueError(
                f"contracted angle {angle:g} deg must lie between min_base_angle_deg "
                f"({design.limits.min_base_angle_deg:g}) and 180"
            )
    nonlinear = spec.model == "nonlinear"
    limit = design.motors.continuous_torque
    allowed = None if limit is None else limit * (1 - spec.reserve)
    if nonlinear and boundary and mapper is None:
        result = _from_continuation(design, spec, Progress("sweep", progress, stages=4), solver)
        return replace(result, allowed_torque=allowed)
    work = Progress("sweep", progress, stages=2 if nonlinear and boundary else 1)
    result = replace(_sampled(design, spec, mapper, work), allowed_torque=allowed)
    if nonlinear and boundary:
        A, _, K = spec.shape
        with work.stage("lock boundary", detail=f"{A * K} critical clearances"):
            values = boundary_values(design, spec.max_base_angle_deg, spec.payload)
        critical, kinds = _boundary_arrays(values, A, K)
        result = SweepResult(
            **{**result.__dict__, "critical_clearance": critical, "critical_kind": kinds}
        )
    return result


def _boundary_arrays(values, A: int, K: int) -> tuple[np.ndarray, np.ndarray]:
    ga = np.array([np.inf if v.critical is None else v.critical for v in values]).reshape(A, K)
    kinds = np.array([v.kind for v in values], dtype=object).reshape(A, K)
    return ga, kinds


def _empty(spec: SweepSpec) -> dict[str, np.ndarray]:
    shape = spec.shape
    return {
        "verdict": np.zeros(shape, dtype=int),
        "mechanism_verdict": np.zeros(shape, dtype=int),
        "peak_torque": np.full(shape, np.nan),
        "min_margin_deg": np.full(shape, np.nan),
        "utilization": np.full(shape, np.nan),
        "limiting": np.full(shape, None, dtype=object),
    }


def _sampled(design: ScissorDesign, spec: SweepSpec, mapper, work: Progress) -> SweepResult:
    """Every cell's whole path, solved and judged (:func:`sweep_cell`)."""
    data = design.to_dict()
    cells = spec.cells()
    args = [
        (
            data,
            spec.max_base_angle_deg[a],
            spec.clearance[c],
            spec.payload,
            spec.points,
            spec.model,
            spec.reserve,
            spec.safety,
        )
        for a, c in cells
    ]
    maps = _empty(spec)
    with work.stage("cells", total=len(cells), unit="cell") as bar:
        results = (mapper or _local_map)(sweep_cell, args)
        for (a, c), out in zip(cells, results, strict=True):
            for name, value in out.items():
                maps[name][a, c] = value
            bar.update()
    return SweepResult(design=design.name, spec=spec, **maps)


def _local_map(fn, args):
    for a in args:
        yield fn(*a)


def _from_continuation(
    design: ScissorDesign, spec: SweepSpec, work: Progress, solver=None
) -> SweepResult:
    """The cells from the located critical clearances and one path per (angle, payload)
    (module notes)."""
    from ..deformation.memo import MemoFrameSolver
    from ..deformation.nonlinear import deform_nonlinear
    from .extension import extension_path

    A, C, K = spec.shape
    # one solver for every cell: the cells' designs differ in their limits only
    solver = solver or MemoFrameSolver(design)
    designs = [
        design.with_changes(limits={"max_base_angle_deg": a}) for a in spec.max_base_angle_deg
    ]
    paths = [extension_path(d, spec.points, cluster=True) for d in designs]
    q1c = np.array([q1[0] for q1, _ in paths])
    q2c = np.array([q2[0] for _, q2 in paths])
    loads = _payload_loads(spec.payload)
    gaps = np.asarray(spec.clearance, dtype=float)

    with work.stage("lock boundary", detail=f"{A * K} critical clearances by continuation"):
        values = boundary_values(design, spec.max_base_angle_deg, spec.payload, solver)
    critical, kinds = _boundary_arrays(values, A, K)
    past = np.array(
        [
            [[past_branch_end(kinds[a, k], critical[a, k], g) for k in range(K)] for g in gaps]
            for a in range(A)
        ],
        dtype=bool,
    ).reshape(A, C, K)

    maps = _empty(spec)
    decided = np.zeros(spec.shape, dtype=int)

    def run_of(a: int, c: int, k: int, result, q1, q2) -> ExtensionRun:
        return posture_run(designs[a], q1, q2, loads[k], float(gaps[c]), solver, result=result)

    def store(a: int, c: int, k: int, outcome: tuple) -> None:
        for name, value in zip(maps, outcome, strict=True):
            maps[name][a, c, k] = value

    # the contracted posture of every cell, one batch per clearance
    needs_path = np.zeros(spec.shape, dtype=bool)
    with work.stage("contracted postures", total=A * C * K, unit="cell") as bar:
        # the cells past their branch's end, at every clearance in one batch: solved without
        # the rescue (module notes) and remembered for the batches below. One batch, since a
        # posture that locks takes the solver's longest route (every Newton to its iteration
        # limit), whose cost hardly depends on how many postures share it.
        a_past, c_past, k_past = np.nonzero(past)
        if len(a_past):
            solver.solve_past_branch_end(
                q1c[a_past],
                q2c[a_past],
                loads[k_past],
                np.concatenate([solver.pin_gaps(float(gaps[c]), 1) for c in c_past]),
            )
        for c, ga in enumerate(gaps):
            cells = [(a, k) for a in range(A) for k in range(K)]
            a_idx = np.array([a for a, _ in cells])
            k_idx = np.array([k for _, k in cells])
            result = deform_nonlinear(
                design, q1c[a_idx], q2c[a_idx], loads[k_idx], float(ga), solver=solver
            )
            for i, (a, k) in enumerate(cells):
                one = result.select(slice(i, i + 1))
                v, mechanism = _judged(
                    run_of(a, c, k, one, q1c[a : a + 1], q2c[a : a + 1]),
                    spec.reserve,
                    spec.safety,
                )
                store(a, c, k, _outcome(v, mechanism))
                # the mechanism passes the contracted posture: the rest of the path decides
                needs_path[a, c, k] = mechanism.failure_index is None
            bar.update(len(cells))

    # one path per (angle, payload): at the largest clearance whose contracted posture passes
    rows = [(a, k) for a in range(A) for k in range(K) if needs_path[a, :, k].any()]
    reference = {(a, k): int(np.flatnonzero(needs_path[a, :, k]).max()) for a, k in rows}
    whole: dict[tuple[int, int, int], ExtensionRun] = {}
    with work.stage("one extension path per angle and payload", total=len(rows), unit="path"):
        chosen = [(a, c, k) for (a, k), c in reference.items()]
        whole.update(_solve_paths(design, solver, paths, loads, gaps, chosen, run_of))
    worst_first = {
        (a, k): _contracted_is_worst(whole[(a, reference[(a, k)], k)], spec.safety) for a, k in rows
    }
    # the rest: each cell's whole path where the contracted posture is not the worst of it
    rest = [
        (a, c, k)
        for a, k in rows
        if not worst_first[(a, k)]
        for c in np.flatnonzero(needs_path[a, :, k])
        if (a, c, k) not in whole
    ]
    with work.stage("whole paths", total=len(rest), unit="path"):
        whole.update(_solve_paths(design, solver, paths, loads, gaps, rest, run_of))
    for a, k in rows:
        for c in np.flatnonzero(needs_path[a, :, k]):
            if worst_first[(a, k)]:
                decided[a, c, k] = 1  # the contracted posture's numbers stand
            else:
                store(a, c, k, _outcome(*_judged(whole[(a, c, k)], spec.reserve, spec.safety)))
                decided[a, c, k] = 2
    return SweepResult(
        design=design.name,
        spec=spec,
        critical_clearance=critical,
        critical_kind=kinds,
        decided_by=decided,
        **maps,
    )


def _solve_paths(design, solver, paths, loads, gaps, cells, run_of):
    """The whole extension path of every cell (a, c, k), one batch per clearance:
    {(a, c, k): ExtensionRun}."""
    from ..deformation.nonlinear import deform_nonlinear

    out = {}
    P = len(paths[0][0]) if paths else 0
    for c in sorted({c for _, c, _ in cells}):
        mine = [(a, k) for a, cc, k in cells if cc == c]
        q1 = np.concatenate([paths[a][0] for a, _ in mine])
        q2 = np.concatenate([paths[a][1] for a, _ in mine])
        w = np.repeat(loads[[k for _, k in mine]], P, axis=0)
        result = deform_nonlinear(design, q1, q2, w, float(gaps[c]), solver=solver)
        for i, (a, k) in enumerate(mine):
            part = slice(i * P, (i + 1) * P)
            out[(a, c, k)] = run_of(a, c, k, result.select(part), paths[a][0], paths[a][1])
    return out


def _contracted_is_worst(run: ExtensionRun, safety: float | None) -> bool:
    """Whether along ``run`` every posture holds and none needs more torque, has a smaller
    margin or loads a part more than the contracted one (module notes)."""
    from .strength import run_strength

    if not (run.solved & run.result.closed).all():
        return False
    torque = np.abs(run.extending_torque).max(axis=-1)
    margin = run.margin.min(axis=-1) if run.margin.shape[-1] else np.zeros(len(torque))
    if not (torque[1:] <= torque[0]).all() or not (margin[1:] >= margin[0]).all():
        return False
    if safety is None:
        return True
    strength = run_strength(run, safety)
    if strength is None:
        return True
    u = np.asarray(strength.utilization)
    return bool(np.isfinite(u).all() and (u[1:] <= u[0]).all())
