"""Sweeps of the locking verdict over contracted angle x clearance x payload.

One cell of a sweep is one (contracted base-link angle, clearance) pair: every payload and every
posture of the extension path are solved there as one batch (:func:`simulate_extensions`), and
each payload is judged exactly as ``mera singularity`` judges it. Cells are independent and
pure, so they run one after another here, with a progress bar, or on a Dask cluster
(:mod:`mera.compute.distributed`) with identical numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable

import numpy as np

from ..design import GRAVITY, ScissorDesign, design_from_dict
from .verdict import DEFAULT_POINTS, VERDICTS, judge, simulate_extensions


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep covers (SI except the angles, which are named in degrees)."""

    max_base_angle_deg: tuple[float, ...]
    clearance: tuple[float, ...]  # m
    payload: tuple[float, ...]  # kg
    points: int = DEFAULT_POINTS
    model: str = "nonlinear"
    reserve: float = 0.0

    def cells(self) -> list[tuple[int, int]]:
        return [(a, c) for a in range(len(self.max_base_angle_deg)) for c in range(len(self.clearance))]


def sweep_cell(design_data: dict[str, Any], angle_deg: float, clearance: float,
               payloads: tuple[float, ...], points: int, model: str, reserve: float):
    """Verdict code, peak holding torque (N m) and smallest margin (deg) for each payload (kg)
    of one (contracted angle, clearance) cell. Takes and returns plain data (picklable)."""
    base = design_from_dict(design_data)
    design = base.with_changes(limits={"max_base_angle_deg": float(angle_deg)})
    loads = np.array([[0.0, -m * GRAVITY] for m in payloads])
    runs = simulate_extensions(design, loads, clearance, points, model)
    codes, peaks, margins = [], [], []
    for run in runs:
        v = judge(run, reserve)
        codes.append(VERDICTS.index(v.verdict))
        peaks.append(np.nan if v.peak_torque is None else v.peak_torque)
        margins.append(np.nan if v.min_margin is None else np.degrees(v.min_margin))
    return np.array(codes), np.array(peaks), np.array(margins)


@dataclass(frozen=True)
class SweepResult:
    """Maps over (angle, clearance, payload): shape (A, C, K) each."""

    design: str
    spec: SweepSpec
    verdict: np.ndarray  # int codes into mera.analysis.verdict.VERDICTS
    peak_torque: np.ndarray  # N m (NaN where no posture had an equilibrium)
    min_margin_deg: np.ndarray  # deg (NaN where the cell locks: no margin without a branch)
    # (A, K) m: the lock boundary, the critical clearance at each contracted angle and payload
    # (located by continuation, mera.analysis.critical); inf where stable up to its bound; None if
    # not computed
    critical_clearance: np.ndarray | None = None

    def verdict_names(self) -> np.ndarray:
        return np.array(VERDICTS, dtype=object)[self.verdict]

    def rows(self) -> list[dict[str, Any]]:
        """One dict per cell and payload: the sweep as a table."""
        out = []
        s = self.spec
        for a, angle in enumerate(s.max_base_angle_deg):
            for c, ga in enumerate(s.clearance):
                for k, kg in enumerate(s.payload):
                    out.append({
                        "max_base_angle_deg": angle, "clearance": ga, "payload_kg": kg,
                        "verdict": VERDICTS[self.verdict[a, c, k]],
                        "peak_torque": self.peak_torque[a, c, k],
                        "min_margin_deg": self.min_margin_deg[a, c, k],
                        "critical_clearance": None if self.critical_clearance is None
                        else self.critical_clearance[a, k],
                    })
        return out


Mapper = Callable[[Callable, Iterable[tuple]], Iterable]


def lock_boundary(design: ScissorDesign, angles_deg, payloads_kg) -> np.ndarray:
    """The critical clearance (m) at each contracted base-link angle (deg) and payload (kg),
    (A, K): the lock boundary of the sweep maps, all A x K continuations as one batch
    (:func:`mera.analysis.critical.critical_clearance`); inf where stable up to its bound."""
    from .critical import critical_clearance

    delta = np.radians(np.asarray(angles_deg, dtype=float))[:, None]
    loads = np.stack(np.broadcast_arrays(0.0, -np.asarray(payloads_kg, float)[None, :] * GRAVITY),
                     axis=-1)
    q1, q2 = np.pi / 2 - delta / 2, np.pi / 2 + delta / 2
    values = critical_clearance(design, q1, q2, loads)
    ga = np.array([np.inf if v.critical is None else v.critical for v in values])
    return ga.reshape(len(delta), -1)


def run_sweep(design: ScissorDesign, spec: SweepSpec, *, progress: bool = False,
              mapper: Mapper | None = None, boundary: bool = True) -> SweepResult:
    """Evaluate every cell of ``spec``; ``mapper(fn, argument_tuples)`` yields the cells' results
    in order (default: here, one after another, with a progress bar if ``progress``)."""
    for angle in spec.max_base_angle_deg:
        if not design.limits.min_base_angle_deg < angle < 180:
            raise ValueError(
                f"contracted angle {angle:g} deg must lie between min_base_angle_deg "
                f"({design.limits.min_base_angle_deg:g}) and 180"
            )
    data = design.to_dict()
    cells = spec.cells()
    args = [
        (data, spec.max_base_angle_deg[a], spec.clearance[c], spec.payload, spec.points,
         spec.model, spec.reserve)
        for a, c in cells
    ]
    if mapper is None:
        mapper = _local_mapper(progress)
    shape = (len(spec.max_base_angle_deg), len(spec.clearance), len(spec.payload))
    verdict = np.zeros(shape, dtype=int)
    peak = np.full(shape, np.nan)
    margin = np.full(shape, np.nan)
    for (a, c), (codes, peaks, margins) in zip(cells, mapper(sweep_cell, args), strict=True):
        verdict[a, c], peak[a, c], margin[a, c] = codes, peaks, margins
    critical = (lock_boundary(design, spec.max_base_angle_deg, spec.payload)
                if boundary and spec.model == "nonlinear" else None)
    return SweepResult(design=design.name, spec=spec, verdict=verdict, peak_torque=peak,
                       min_margin_deg=margin, critical_clearance=critical)


def _local_mapper(progress: bool) -> Mapper:
    def mapper(fn, args):
        from tqdm import tqdm

        for a in tqdm(args, desc="sweep", unit="cell", disable=not progress, leave=False):
            yield fn(*a)

    return mapper
