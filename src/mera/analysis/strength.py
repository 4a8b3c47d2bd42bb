"""The strength checks of :mod:`mera.strength` along the extension.

These give ``mera strength``'s worst over the path, the verdict's ``overstressed`` and the
report's figure.

The path is the verdict engine's: :func:`mera.analysis.extension.extension_path` at
:data:`mera.analysis.verdict.DEFAULT_POINTS` postures, clustered at the contracted end. Its
forces come from the chosen deformation model. A posture where the model finds no
equilibrium has no forces, so it is not checked, and the result counts such postures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..deformation.clearance import resolve_clearance, to_data
from ..design import ScissorDesign
from ..strength import CHECKS, DEFAULT_SAFETY, StrengthResult, evaluate_strength, missing_data
from .extension import extension_path

if TYPE_CHECKING:  # the verdict imports this module lazily (inside judge)
    from .verdict import ExtensionRun


@dataclass(frozen=True)
class PathStrength:
    """The strength of every posture of an extension path (P postures), SI.

    Attributes
    ----------
    design : ScissorDesign
        The scissor.
    model : str
        The deformation model of the forces.
    load : numpy.ndarray, shape (2,)
        Tip load W at C_n, N.
    clearance : float
        Ga, m (the nonlinear model's).
    q1, q2 : numpy.ndarray, shape (P,)
        The postures, rad, contracted first.
    result : mera.strength.StrengthResult
        Batch shape (P,).

    Examples
    --------
    See :func:`strength_along`.
    """

    design: ScissorDesign
    model: str
    load: np.ndarray
    clearance: float | dict  # m: one Ga, or each pin's (mera.deformation.clearance)
    q1: np.ndarray
    q2: np.ndarray
    result: StrengthResult

    def __repr__(self) -> str:
        from ..reprs import short_repr

        worst = self.worst()
        return short_repr(
            "PathStrength",
            design=self.design.name,
            model=self.model,
            load=self.load,
            postures=len(self.q1),
            limiting=worst.limiting_name(),
            utilization=float(worst.utilization),
        )

    @property
    def base_angle(self) -> np.ndarray:
        """Base-link angle of each posture, rad, (P,)."""
        return self.q2 - self.q1

    @property
    def evaluated(self) -> np.ndarray:
        """Postures with an equilibrium, whose parts are checked, bool (P,)."""
        return np.asarray(self.result.forces.solved)

    def worst(self) -> StrengthResult:
        """Every quantity at its largest over the evaluated postures (batch shape ())."""
        return self.result.worst()

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``mera strength`` along the extension: the worst over the path.

        It holds the design, the model, the load, the clearance, the points, how many
        postures were not evaluated, and :meth:`mera.strength.StrengthResult.to_dict` of
        the worst, with the posture where its limiting part peaks."""
        worst = self.worst()
        out = {
            "design": self.design.name,
            "model": self.model,
            "load": self.load,
            "clearance": to_data(self.clearance),
            "points": len(self.q1),
            "not_evaluated": int((~self.evaluated).sum()),
            **worst.to_dict(),
        }
        i = _worst_posture(self.result)
        out["limiting_posture"] = (
            None
            if i is None
            else {"q1_deg": math.degrees(self.q1[i]), "q2_deg": math.degrees(self.q2[i])}
        )
        return out


def _worst_posture(result: StrengthResult) -> int | None:
    """Index of the posture with the largest utilisation (None: nothing checked)."""
    u = np.asarray(result.utilization)
    if not np.isfinite(u).any():
        return None
    return int(np.nanargmax(u))


def strength_along(
    design: ScissorDesign,
    load=(0.0, 0.0),
    clearance: float | None = None,
    points: int | None = None,
    model: str = "nonlinear",
    safety: float = DEFAULT_SAFETY,
    tilt: float = np.pi / 2,
    solver=None,
) -> PathStrength:
    """The strength of every posture of the verdict engine's extension path.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    load : array_like, shape (2,), default (0, 0)
        Tip load W at C_n, N.
    clearance : float, optional
        Ga, m; default the design's (nonlinear model).
    points : int, optional
        Postures along the path; default :data:`mera.analysis.verdict.DEFAULT_POINTS`.
    model : str, default "nonlinear"
        The deformation model of the forces (:func:`mera.strength.member_forces`).
    safety : float, default DEFAULT_SAFETY
        The required safety factor.
    tilt : float, default π/2
        Tilt of the path, rad.
    solver : FrameSolver, optional
        A frame solver of ``design`` to reuse (nonlinear model): one that remembers the path's
        equilibria (:class:`mera.deformation.memo.MemoFrameSolver`, an
        :attr:`mera.analysis.verdict.ExtensionRun.solver`) answers from its memory.

    Returns
    -------
    PathStrength

    Examples
    --------
    The prototype under its own weight with the rigid statics: the worst over the path is the
    contracted posture's, the first crossing pin's bearing at 1.86 times its static rating:

    >>> from mera import resolve_design
    >>> from mera.analysis.strength import strength_along
    >>> path = strength_along(resolve_design("iros2019"), model="rigid")
    >>> worst = path.worst()
    >>> worst.limiting_name(), round(float(worst.utilization), 3)
    ('C1 bearing rating', 1.857)
    >>> {k: round(v, 6) for k, v in path.to_dict()["limiting_posture"].items()}
    {'q1_deg': 5.0, 'q2_deg': 175.0}
    """
    from .verdict import DEFAULT_POINTS

    ga = resolve_clearance(design, clearance)
    points = DEFAULT_POINTS if points is None else points
    q1, q2 = extension_path(design, points, tilt=tilt, cluster=True)
    load = np.asarray(load, dtype=float)
    result = evaluate_strength(design, q1, q2, load, model, ga, safety, solver)
    return PathStrength(design, result.forces.model, load, ga, q1, q2, result)


def run_strength(run: ExtensionRun, safety: float = DEFAULT_SAFETY) -> StrengthResult | None:
    """The strength of every posture of an extension run, with the run's model, load and
    clearance (the verdict's ``overstressed``).

    Only the postures where the run found an equilibrium, below 180°, are checked, with the
    run's frame solver (whose memory, :class:`mera.deformation.memo.MemoFrameSolver`, holds
    their equilibria: they are not solved again). The others are NaN, since the verdict judges
    them as locks. The result is None when the design has data for no check at all.

    Parameters
    ----------
    run : mera.analysis.verdict.ExtensionRun
        A simulated extension.
    safety : float, default DEFAULT_SAFETY
        The required safety factor.

    Returns
    -------
    mera.strength.StrengthResult or None
        Batch shape (P,).

    Examples
    --------
    >>> from mera import resolve_design
    >>> from mera.analysis.verdict import simulate_extension
    >>> from mera.analysis.strength import run_strength
    >>> run = simulate_extension(resolve_design("iros2019"), points=3, model="paper")
    >>> print(run_strength(run).utilization.round(3))
    [1.857 0.369 0.029]
    """
    design = run.design
    if len(missing_data(design)) == len(CHECKS):
        return None
    ok = np.asarray(run.solved & run.result.closed)
    if ok.any():
        result = evaluate_strength(
            design, run.q1[ok], run.q2[ok], run.load, run.model, run.clearance, safety, run.solver
        )
    else:  # nothing to check: a result of the right shape, every posture NaN
        result = evaluate_strength(design, run.q1[:1], run.q2[:1], run.load, "rigid", 0.0, safety)
    return _expanded(result, ok)


def _expanded(result: StrengthResult, where: np.ndarray) -> StrengthResult:
    """``result`` (batch of the True entries of ``where``) spread to ``where``'s batch, NaN
    elsewhere."""
    from dataclasses import fields, replace

    count = int(where.sum())

    def spread(a: np.ndarray) -> np.ndarray:
        a = np.asarray(a)
        if a.dtype == bool:
            out = np.zeros(where.shape + a.shape[1:], dtype=bool)
        else:
            out = np.full(where.shape + a.shape[1:], np.nan)
        out[where] = a[:count]
        return out

    forces = result.forces
    batch_fields = (
        "axial",
        "shear",
        "moment",
        "peak_moment",
        "joint_force",
        "motor_torque",
        "solved",
    )
    forces = replace(forces, **{name: spread(getattr(forces, name)) for name in batch_fields})
    skip = {"forces", "safety", "critical_load", "buckling_length", "skipped"}
    changed = {
        f.name: spread(getattr(result, f.name)) for f in fields(result) if f.name not in skip
    }
    return replace(result, forces=forces, **changed)


def branch_summary(
    result: StrengthResult | None, end: int, failure_index: int | None, q1, q2
) -> dict[str, Any] | None:
    """The strength part of a verdict, as plain data, or None when nothing was checked.

    The summary covers the postures ``[0, end)`` of the branch, or the failing posture when
    the verdict is ``overstressed`` there. It gives the limiting part, its utilisation, the
    safety factor it leaves, the required factor, the posture, and the checks skipped."""
    if result is None:
        return None
    u = np.asarray(result.utilization)[:end]
    finite = np.isfinite(u)
    base = {"required_safety_factor": result.safety, "skipped": list(result.skipped)}
    if not finite.any():
        return base | {
            "utilization": None,
            "safety_factor": None,
            "limiting": None,
            "posture": None,
        }
    i = int(np.nanargmax(np.where(finite, u, -np.inf)))
    if failure_index is not None and failure_index < end and result.overstressed[failure_index]:
        i = failure_index
    value = float(u[i])
    return base | {
        "utilization": value,
        "safety_factor": 1.0 / value if value > 0 else None,
        "limiting": result.limiting_name(i),
        "posture": {"q1_deg": math.degrees(q1[i]), "q2_deg": math.degrees(q2[i])},
    }


def strength_line(summary: dict[str, Any] | None) -> str:
    """One line on the strength part of a verdict (:func:`branch_summary`), worded the same
    in every command, the report and the app (numbers by the tables' rule).

    Parameters
    ----------
    summary : dict or None
        The verdict's ``strength``.

    Returns
    -------
    str

    Examples
    --------
    >>> from mera.analysis.strength import strength_line
    >>> print(strength_line({"utilization": 1.8571, "safety_factor": 0.53847,
    ...                      "required_safety_factor": 1.5, "limiting": "C1 bearing rating",
    ...                      "posture": None, "skipped": []}))
    strength: C1 bearing rating at 1.857 of its capacity: safety factor 0.5385 (1.5 required)
    """
    from ..present.output import format_cells

    if summary is None:
        return "strength: not checked"
    skipped = f"; not checked: {'; '.join(summary['skipped'])}" if summary["skipped"] else ""
    if summary["utilization"] is None:
        return "strength: no posture with an equilibrium to check" + skipped
    u, sf, req = format_cells(
        [[summary["utilization"], summary["safety_factor"], summary["required_safety_factor"]]],
        quantity_per_row=True,
    )[0]
    return (
        f"strength: {summary['limiting']} at {u} of its capacity: safety factor {sf} "
        f"({req} required)" + skipped
    )
