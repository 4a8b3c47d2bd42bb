"""Singularity analysis (paper section V): the extension simulation and the locking verdict.

The extension simulation ramps the base links from the contracted posture towards full
extension (vertical tilt) and solves every posture of the path with a deformation model
(the large-deflection model by default), all postures as one batch. The verdict walks the
path from the contracted end and reports the first thing that stops the arm:

* ``no_equilibrium``: no stable equilibrium exists (a fold of the deformed frame: the upper
  segments snap through -- the lock the paper observed);
* ``singular``: a segment's opening angle reaches 180 deg;
* ``over_torque``: a motor torque (holding, plus the joints' friction while extending when
  the design has a friction coefficient) exceeds the motor's continuous torque less the
  reserve;
* ``overstressed``: a link, pin, wall or bearing is loaded beyond its capacity over the
  required safety factor, or a link buckles out of plane (:mod:`mera.strength`; the forces of
  the run's model, :func:`mera.analysis.strength.run_strength`), when :func:`judge` is given
  the required safety factor. Checks whose design data is missing are skipped; without a
  safety factor the verdict is the mechanism's alone;
* otherwise ``extends``.

At one posture the precedence is ``no_equilibrium`` > ``singular`` > ``overstressed`` >
``over_torque``. A posture without an equilibrium, or at 180°, has no member forces to check.
A part that breaks fails whatever the motors can hold. The same rule holds in every command,
the report and the app: they all take their verdicts from :func:`judge`, with the safety
factor :data:`mera.strength.DEFAULT_SAFETY` unless told otherwise (``--safety``). The critical
values (:mod:`mera.analysis.critical`) and the sweeps locate the mechanism's limits: the lock
and the torque.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any, Protocol

import numpy as np

from ..deformation import DeformationResult
from ..deformation.clearance import Clearance, largest, resolve_clearance, to_data
from ..deformation.clearance import describe as describe_clearance
from ..deformation.memo import MemoFrameSolver
from ..reprs import short_repr
from ..deformation.models import get_model
from ..deformation.nonlinear import FrameSolver
from ..design import ScissorDesign
from .extension import extension_path
from ..kinematics import tilt_and_length

# (a code is an index; "overstressed" came last so that the older codes stay as they were)
VERDICTS = ("extends", "over_torque", "singular", "no_equilibrium", "overstressed")

# One resolution for every place that shows a verdict (singularity, extend, sweep, solutions,
# report, app): the same case gives the same numbers everywhere.
DEFAULT_POINTS = 25
REFINE_POINTS, REFINE_ROUNDS = 9, 3  # interior extremum refinement (see :func:`judge`)


class BaseShaftTorque(Protocol):
    """Anything on the base shaft that takes a share of the motors' load.

    Anything on the base shaft that takes part of the motors' load, e.g. the assist spring
    of :mod:`mera.analysis.solutions`: its torque on base links 1 and 2, N m, batch + (2,).

    Examples
    --------
    The assist spring is one; what it gives, the motors need not (:attr:`ExtensionRun.torque`
    is the holding torque less the spring's):

    >>> import numpy as np
    >>> from mera import resolve_design
    >>> from mera.analysis.solutions import AssistSpring
    >>> from mera.analysis.verdict import simulate_extensions
    >>> spring = AssistSpring(stiffness=2.0, free_angle=np.radians(20.0))
    >>> design = resolve_design("iros2019")
    >>> plain, = simulate_extensions(design, (0.0, 0.0), points=3, model="rigid")
    >>> helped, = simulate_extensions(design, (0.0, 0.0), points=3, model="rigid",
    ...                               assist=spring)
    >>> print((plain.torque - helped.torque)[0].round(3))  # k (170° − 20°) = 2 x 2.618
    [ 5.236 -5.236]
    """

    def torque(self, q1, q2) -> np.ndarray:
        """Torques on base links 1 and 2, N·m, shape batch + (2,), for angles q1, q2 in rad."""
        ...


@dataclass(frozen=True)
class ExtensionRun:
    """Every posture of one extension path (P postures) under one load, SI units.

    One case of :func:`simulate_extensions`: the path solved with the deformation model at
    the case's clearance and again at Ga = 0 (for the lost motion).

    Attributes
    ----------
    design : ScissorDesign
        The scissor.
    model : str
        Name of the deformation model (:func:`mera.deformation.models.get_model`).
    load : ndarray, shape (2,)
        Tip load W at C_n, N.
    clearance : float or mapping
        Joint clearance Ga, m: one value, or each pin's (:mod:`mera.deformation.clearance`).
    q1, q2 : ndarray, shape (P,)
        Base-link angles of the path, rad, contracted first.
    length : ndarray, shape (P,)
        Commanded length ρ = L cos(Δ/2), m (paper eqs. 1–4).
    result : DeformationResult
        The path solved with clearance.
    assist : AssistSpring or None
        A spring on the base shaft that shares the motors' load.
    solver : FrameSolver or None
        The frame solver of a nonlinear run (a :class:`mera.deformation.memo.MemoFrameSolver`
        remembers the path's equilibria, so that the strength checks of the same postures
        are not solved again); None for the other models.

    Examples
    --------
    The paper's model at the contracted posture: the motors hold 9.2 N·m (Fig. 13), and the
    10 µm clearance adds about 17 mm of sag to the tip:

    >>> from mera import resolve_design
    >>> from mera.analysis.verdict import simulate_extension
    >>> run = simulate_extension(resolve_design("iros2019"), points=5, model="paper")
    >>> print(run.torque[0].round(2), f"{run.lost_motion[0, 1] * 1e3:.1f} mm")
    [ 9.21 -9.21] -17.1 mm
    >>> run.margin.shape  # segments 1..8: 7 crossing segments and the tip links
    (5, 8)
    """

    design: ScissorDesign
    model: str
    load: np.ndarray  # (2,), N
    clearance: Clearance  # m: one Ga, or each pin's (mera.deformation.clearance)
    q1: np.ndarray  # (P,), rad
    q2: np.ndarray  # (P,), rad
    length: np.ndarray  # (P,), m, commanded rho = L cos(Delta/2)
    result: DeformationResult  # with clearance
    assist: BaseShaftTorque | None = None  # a spring on the base shaft sharing the motors' load
    solver: FrameSolver | None = None  # the nonlinear run's solver (its memo holds the path)

    def __repr__(self) -> str:
        return short_repr(
            "ExtensionRun",
            design=self.design.name,
            model=self.model,
            load=self.load,
            clearance=describe_clearance(self.clearance),
            postures=len(self.q1),
            base_angle_deg=np.degrees(self.base_angle[[0, -1]]),
            solved=int(self.solved.sum()),
        )

    def __getstate__(self) -> dict:
        """Pickled without its frame solver: the solver's memory of equilibria is a cache of
        the process that made the run, not part of it (a figure worker gets the run without
        it, :mod:`mera.present.drawing`); what the run has computed (:attr:`no_gap`) stays."""
        state = dict(self.__dict__)
        state["solver"] = None
        return state

    @cached_property
    def no_gap(self) -> DeformationResult:
        """The same path solved with Ga = 0 (for the lost motion), solved when first asked."""
        if largest(self.clearance) <= 0:
            return self.result
        return _solve_postures(self, self.q1, self.q2, clearance=0.0)

    @property
    def base_angle(self) -> np.ndarray:
        """Base-link angle Δ = q2 − q1 of each posture, rad, shape (P,)."""
        return self.q2 - self.q1

    def _motor_share_at(self, result: DeformationResult, q1, q2) -> np.ndarray:
        """Motor torques to extend (holding less the spring, plus friction) at other
        postures of the same case (the extremum refinement of :func:`judge`)."""
        from ..friction import EXTENDING, friction_torques

        holding = result.motor_torque
        if self.assist is not None:
            holding = holding - self.assist.torque(q1, q2)
        return holding + friction_torques(self.design, q1, q2, self.load, EXTENDING)

    def _motor_share(self, holding: np.ndarray) -> np.ndarray:
        """What the motors supply of a holding torque once the assist spring takes its part."""
        if self.assist is None:
            return holding
        return holding - self.assist.torque(self.q1, self.q2)

    @property
    def rigid_torque(self) -> np.ndarray:
        """Motor torques from rigid statics, N m, (P, 2)."""
        return self._motor_share(self.result.rigid_motor_torque)

    @property
    def torque(self) -> np.ndarray:
        """Motor torques holding the deformed frame, N m, (P, 2)."""
        return self._motor_share(self.result.motor_torque)

    @cached_property
    def friction_torque(self) -> np.ndarray:
        """Friction's share of the motor torques while the arm extends, N·m, (P, 2).

        What the joints' Coulomb friction adds to the motor torques while the arm extends,
        N m, (P, 2) (:mod:`mera.friction`; zero without a friction coefficient)."""
        from ..friction import EXTENDING, friction_torques

        return friction_torques(self.design, self.q1, self.q2, self.load, EXTENDING)

    @property
    def extending_torque(self) -> np.ndarray:
        """Motor torques to extend: holding plus friction, N·m, (P, 2).

        Motor torques to move the deformed frame towards extension: holding plus friction,
        N m, (P, 2). The verdict judges these."""
        return self.torque + self.friction_torque

    @property
    def solved(self) -> np.ndarray:
        """Postures where the model found a stable equilibrium, bool, shape (P,)."""
        return np.isfinite(self.result.motor_torque).all(axis=-1)

    @property
    def margin(self) -> np.ndarray:
        """Margin of each crossing segment to 180 deg, rad, (P, n - 1)."""
        return self.result.margin

    @property
    def lost_motion(self) -> np.ndarray:
        """Tip displacement caused by the clearance (with Ga minus without), m, (P, 2)."""
        return self.result.tip_displacement - self.no_gap.tip_displacement


def simulate_extensions(
    design: ScissorDesign,
    loads,
    clearance: Clearance | None = None,
    points: int = DEFAULT_POINTS,
    model: str = "nonlinear",
    solver: FrameSolver | None = None,
    assist: BaseShaftTorque | None = None,
    tilt: float = np.pi / 2,
) -> list[ExtensionRun]:
    """Solve the extension path for several tip loads at once.

    The postures of :func:`mera.analysis.extension.extension_path` (clustered at the contracted end)
    for all K loads x P postures are solved as one batch by the deformation model with the
    clearance: the extension simulation of the paper's section V. The same path without
    clearance (for the lost motion, :attr:`ExtensionRun.lost_motion`) is solved when first
    asked for.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    loads : array_like, shape (2,) or (K, 2)
        Tip loads W = (Wx, Wy) at C_n, N.
    clearance : float or mapping, optional
        Joint clearance Ga, m, or each pin's (:mod:`mera.deformation.clearance`); default
        the design's.
    points : int, default 25
        Postures along the path, at least 2.
    model : str, default "nonlinear"
        A deformation model of the registry (:func:`mera.deformation.models.get_model`):
        "nonlinear" (large deflection with clearance), "paper" (eqs. 16–23) or "rigid".
    solver : FrameSolver, optional
        A frame solver of ``design`` to reuse (nonlinear model only; default a new
        :class:`mera.deformation.memo.MemoFrameSolver`).
    assist : AssistSpring, optional
        A spring on the base shaft that shares the motors' load.
    tilt : float, default π/2
        Tilt of the path, rad.

    Returns
    -------
    list of ExtensionRun
        One run per load, in the order of ``loads``.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V.

    Examples
    --------
    >>> from mera import resolve_design
    >>> from mera.analysis.verdict import simulate_extensions
    >>> runs = simulate_extensions(resolve_design("iros2019"), [(0.0, 0.0), (0.0, -9.8)],
    ...                            points=5, model="paper")
    >>> print([round(float(run.torque[0, 0]), 2) for run in runs])  # Fig. 13: 9.2, 19 N·m
    [9.21, 18.97]
    """
    ga = resolve_clearance(design, clearance)
    loads = np.atleast_2d(np.asarray(loads, dtype=float))
    q1, q2 = extension_path(design, points, tilt=tilt, cluster=True)
    Q1 = np.broadcast_to(q1, (len(loads), points))
    Q2 = np.broadcast_to(q2, (len(loads), points))
    W = np.broadcast_to(loads[:, None, :], (len(loads), points, 2))
    entry = get_model(model)
    model = entry.name
    if model == "nonlinear":  # one frame solver that remembers the path's equilibria
        solver = solver or MemoFrameSolver(design)
        with_gap = entry.solve(design, Q1, Q2, W, ga, solver=solver)
    else:
        solver = None
        with_gap = entry.solve(design, Q1, Q2, W, ga)
    _, length = tilt_and_length(design.total_length, q1, q2)
    return [
        ExtensionRun(
            design=design,
            model=model,
            load=loads[k],
            clearance=ga,
            q1=q1,
            q2=q2,
            length=length,
            result=with_gap.select(k),
            assist=assist,
            solver=solver,
        )
        for k in range(len(loads))
    ]


#: Half-width of the band around a located critical clearance within which a posture is
#: not taken to lie past it (:func:`past_branch_end`), m: ten times the location tolerance of
#: the continuation (0.001 µm).
BOUNDARY_BAND = 1e-8

#: The kinds of a located critical clearance past which nothing stable is left on the branch.
BRANCH_ENDS = ("fold", "bifurcation", "singular", "unstable_start")


def past_branch_end(kind: str, critical: float | None, clearance: float) -> bool:
    """Whether a posture at ``clearance`` (one Ga for every pin, m) lies past the end of its
    stable branch in clearance: its critical clearance (``kind`` and value ``critical``, m,
    of :func:`mera.analysis.critical.critical_clearance`) ended the branch, by more than
    :data:`BOUNDARY_BAND`, below it. Such a posture locks before the arm moves.

    Examples
    --------
    >>> from mera.analysis.verdict import past_branch_end
    >>> past_branch_end("fold", 1.93e-6, 10e-6), past_branch_end("fold", 1.93e-6, 1.9e-6)
    (True, False)
    >>> past_branch_end("bound", None, 10e-6), past_branch_end("unstable_start", 0.0, 0.0)
    (False, False)
    """
    if kind not in BRANCH_ENDS or critical is None:
        return False
    return bool(clearance > critical + BOUNDARY_BAND)


def posture_run(
    design: ScissorDesign,
    q1,
    q2,
    load,
    clearance: Clearance | None = None,
    solver: FrameSolver | None = None,
    assist: BaseShaftTorque | None = None,
    result: DeformationResult | None = None,
) -> ExtensionRun:
    """A run of the nonlinear model over the given postures, a part of an extension path
    (contracted first): what :func:`judge` needs to judge them as :func:`simulate_extensions`
    would. The sweep and the solutions judge a contracted posture alone this way where it
    decides the verdict (it fails there).

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    q1, q2 : array_like, shape (P,)
        Base-link angles, rad.
    load : array_like, shape (2,)
        Tip load W at C_n, N.
    clearance : float or mapping, optional
        Ga, m; default the design's.
    solver : FrameSolver, optional
        A frame solver of ``design`` to reuse (default a new
        :class:`mera.deformation.memo.MemoFrameSolver`).
    assist : AssistSpring, optional
        A spring on the base shaft that shares the motors' load.
    result : DeformationResult, optional
        The postures already solved (batch (P,)).

    Returns
    -------
    ExtensionRun

    Examples
    --------
    The prototype's contracted posture under 1 kg at 10 µm decides its verdict alone:

    >>> from mera import resolve_design
    >>> from mera.analysis.verdict import judge, posture_run
    >>> d = resolve_design("iros2019")
    >>> q1, q2 = d.contracted_posture
    >>> judge(posture_run(d, [q1], [q2], (0.0, -9.80665))).verdict
    'no_equilibrium'
    """
    q1 = np.asarray(q1, dtype=float)
    q2 = np.asarray(q2, dtype=float)
    load = np.asarray(load, dtype=float)
    ga = resolve_clearance(design, clearance)
    solver = solver or MemoFrameSolver(design)
    if result is None:
        result = get_model("nonlinear").solve(
            design, q1, q2, np.broadcast_to(load, q1.shape + (2,)), ga, solver=solver
        )
    _, length = tilt_and_length(design.total_length, q1, q2)
    return ExtensionRun(
        design=design,
        model="nonlinear",
        load=load,
        clearance=ga,
        q1=q1,
        q2=q2,
        length=length,
        result=result,
        assist=assist,
        solver=solver,
    )


def simulate_extension(
    design: ScissorDesign,
    load=(0.0, 0.0),
    clearance: Clearance | None = None,
    points: int = DEFAULT_POINTS,
    model: str = "nonlinear",
    solver: FrameSolver | None = None,
) -> ExtensionRun:
    """Solve the extension path under one load, with and without clearance.

    The one-load case of :func:`simulate_extensions`.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    load : array_like, shape (2,), default (0, 0)
        Tip load W at C_n, N.
    clearance : float or mapping, optional
        Joint clearance Ga, m, or each pin's (:mod:`mera.deformation.clearance`); default
        the design's.
    points : int, default DEFAULT_POINTS
        Postures along the path.
    model : str, default "nonlinear"
        A deformation model of the registry.
    solver : FrameSolver, optional
        A frame solver of ``design`` to reuse (nonlinear model).

    Returns
    -------
    ExtensionRun

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V.

    Examples
    --------
    With self-weight only and the prototype's 10 µm clearance, the large-deflection model finds
    an equilibrium at every posture of the path:

    >>> from mera import resolve_design
    >>> from mera.analysis.verdict import simulate_extension
    >>> run = simulate_extension(resolve_design("iros2019"), points=5)
    >>> bool(run.solved.all())
    True
    """
    return simulate_extensions(design, [load], clearance, points, model, solver)[0]


@dataclass(frozen=True)
class Verdict:
    """The verdict of one extension (module notes), SI units.

    ``peak_torque`` and ``min_margin`` are taken on the stable branch that starts at the
    contracted posture: the postures before the first failure (and the failing posture itself
    for ``over_torque``, whose torque is what exceeds); an extremum inside the path is refined
    between its neighbours, so that the numbers converge with ``points``. A design that locks
    at its contracted posture has neither (None): its lock is described by the critical values
    (``critical``, from :func:`explain_lock`), not by torques of postures beyond the lock.

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`: "extends", "over_torque", "singular" or "no_equilibrium".
    peak_torque : float or None
        Largest |motor torque| (holding plus friction while extending) on the branch, N·m.
    peak_rigid_torque : float
        Largest |motor torque| of the rigid statics over the whole path, N·m.
    allowed_torque : float or None
        The motors' continuous torque times (1 − reserve), N·m; None without a limit.
    min_margin : float or None
        Smallest margin of a crossing segment to 180° on the branch, rad.
    failure_index : int or None
        Index into the path of the first failing posture; None if the arm extends.
    run : ExtensionRun
        The simulated extension.
    branch_end : int
        Postures ``[0, branch_end)`` form the stable branch.
    critical : dict or None
        :func:`explain_lock`'s values, when asked for.
    strength : dict or None
        The strength on the branch (:func:`mera.analysis.strength.branch_summary`: the
        limiting part, its utilisation, the safety factor it leaves and the required one);
        None when it was not checked.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V.

    Examples
    --------
    >>> from mera import resolve_design
    >>> from mera.analysis.verdict import assess
    >>> v = assess(resolve_design("iros2019"), (0.0, -9.8), points=5)
    >>> v.verdict, v.locked_at_contracted, v.peak_torque
    ('no_equilibrium', True, None)
    >>> posture = v.to_dict()["failure_posture"]
    >>> print(round(posture["q1_deg"], 6), round(posture["q2_deg"], 6))
    5.0 175.0
    """

    verdict: str
    peak_torque: float | None  # N m, largest |motor torque| (holding + friction) on the branch
    peak_rigid_torque: float  # N m
    allowed_torque: float | None  # N m, continuous torque x (1 - reserve)
    min_margin: float | None  # rad, smallest margin to 180 deg on the branch
    failure_index: int | None  # index into the path
    run: ExtensionRun
    branch_end: int = 0  # postures [0, branch_end) form the stable branch
    critical: dict[str, Any] | None = None  # explain_lock's values, when asked for
    strength: dict[str, Any] | None = None  # the strength on the branch (mera.strength)

    def __repr__(self) -> str:
        strength = self.strength or {}
        return short_repr(
            "Verdict",
            verdict=self.verdict,
            design=self.run.design.name,
            load=self.run.load,
            clearance=describe_clearance(self.run.clearance),
            peak_torque=self.peak_torque,
            allowed_torque=self.allowed_torque,
            min_margin_deg=_deg(self.min_margin),
            failure_index=self.failure_index,
            limiting=strength.get("limiting"),
            utilization=strength.get("utilization"),
        )

    @property
    def locked_at_contracted(self) -> bool:
        """Whether the arm locks (no equilibrium, or a segment at 180°) before it moves."""
        return self.failure_index == 0 and self.verdict in ("no_equilibrium", "singular")

    def to_dict(self) -> dict[str, Any]:
        """The verdict as plain data (SI; angles in deg): the JSON of ``mera singularity``."""
        run = self.run
        i = self.failure_index
        margins = run.margin[: self.branch_end]
        segments = []
        for k in range(margins.shape[1]):
            along = margins[:, k]
            segments.append(
                {
                    "k": k + 1,
                    "margin_contracted_deg": _deg(along[0]) if len(along) else None,
                    "min_margin_deg": _deg(along.min()) if along.size else None,
                }
            )
        return {
            "design": run.design.name,
            "model": run.model,
            "load": run.load,
            "clearance": to_data(run.clearance),
            "points": len(run.q1),
            "verdict": self.verdict,
            "locked_at_contracted": self.locked_at_contracted,
            "peak_torque": self.peak_torque,
            "peak_rigid_torque": self.peak_rigid_torque,
            "allowed_torque": self.allowed_torque,
            "min_margin_deg": _deg(self.min_margin),
            "failure_posture": None
            if i is None
            else {"q1_deg": float(np.degrees(run.q1[i])), "q2_deg": float(np.degrees(run.q2[i]))},
            "segments": segments,
            "critical": self.critical,
            "strength": self.strength,
        }


def _deg(value) -> float | None:
    """An angle in rad as a float in deg; None for None or a non-finite value."""
    return None if value is None or not np.isfinite(value) else float(np.degrees(value))


def _failure_codes(
    run: ExtensionRun, allowed: float | None, overstressed: np.ndarray | None = None
) -> np.ndarray:
    """Per posture: 0 fine, 1 over torque, 2 a segment at 180 deg, 3 no equilibrium,
    4 overstressed (``overstressed``: bool (P,), None: not checked)."""
    solved = run.solved
    torque = np.abs(run.extending_torque).max(axis=-1)
    opening = run.result.opening_angle
    past_180 = (~run.result.closed & solved) | (np.nan_to_num(opening, nan=0) >= np.pi).any(axis=-1)
    over = solved & (torque > allowed) if allowed is not None else np.zeros_like(solved)
    broken = np.zeros_like(solved) if overstressed is None else solved & overstressed
    # at one posture no equilibrium outranks a segment at 180 deg, which outranks a part
    # overstressed, which outranks the torque (module notes)
    return np.select([~solved, past_180, broken, over], [3, 2, 4, 1], default=0)


def _refine_extrema(run: ExtensionRun, end: int, peak: float, margin: float):
    """Peak torque and smallest margin with any interior extremum of the branch [0, end)
    refined: REFINE_ROUNDS rounds of REFINE_POINTS postures between the extremum's
    neighbours (a bracket that shrinks each round), solved like the path."""
    if end < 3:
        return peak, margin
    torque = np.abs(run.extending_torque[:end]).max(axis=-1)
    tilt = 0.5 * (run.q1[0] + run.q2[0])
    wanted = [(torque, 1.0)]
    if run.margin.shape[-1]:  # a one-segment scissor has no crossing segment, no margin
        wanted.append((run.margin[:end].min(axis=-1), -1.0))
    for values, sign in wanted:
        i = int(np.argmax(sign * values))
        if i == 0 or i == end - 1:
            continue
        lo, hi = run.base_angle[i - 1], run.base_angle[i + 1]
        for _ in range(REFINE_ROUNDS):
            delta = np.linspace(lo, hi, REFINE_POINTS)
            extra = _solve_postures(run, tilt - delta / 2, tilt + delta / 2)
            ok = np.isfinite(extra.motor_torque).all(axis=-1) & extra.closed
            if not ok.any():
                break
            tq = np.abs(run._motor_share_at(extra, tilt - delta / 2, tilt + delta / 2)).max(-1)
            mg = extra.margin.min(axis=-1)
            vals = np.where(ok, tq if sign > 0 else mg, -np.inf if sign > 0 else np.inf)
            j = int(np.argmax(sign * vals))
            if sign > 0:
                peak = max(peak, float(vals[j]))
            else:
                margin = min(margin, float(vals[j]))
            lo, hi = delta[max(j - 1, 0)], delta[min(j + 1, len(delta) - 1)]
    return peak, margin


def _solve_postures(run: ExtensionRun, q1, q2, clearance: Clearance | None = None):
    """Other postures solved like ``run``'s path (same design, model, load and, unless
    given, clearance), with the run's frame solver."""
    ga = run.clearance if clearance is None else clearance
    extra = {} if run.solver is None else {"solver": run.solver}
    return get_model(run.model).solve(run.design, q1, q2, run.load, ga, **extra)


def judge(
    run: ExtensionRun,
    reserve: float = 0.0,
    explain: bool = False,
    safety: float | None = None,
) -> Verdict:
    """The verdict of an extension run: the first thing that stops the arm along its path.

    The path is walked from the contracted end; the first posture with no equilibrium, a
    segment at 180°, or a motor torque over the allowed torque decides (module notes,
    :class:`Verdict`).

    Parameters
    ----------
    run : ExtensionRun
        A simulated extension (:func:`simulate_extensions`).
    reserve : float, default 0
        Fraction of the motors' continuous torque kept free, in [0, 1).
    explain : bool, default False
        For a design that does not extend (nonlinear model), attach the critical values of
        :func:`explain_lock` (a few continuations, about a second).
    safety : float, optional
        The required safety factor of the strength checks (:mod:`mera.strength`, at least 1;
        :data:`mera.strength.DEFAULT_SAFETY` in every command, the report and the app). None
        (the default) judges the mechanism alone: no ``overstressed``.

    Returns
    -------
    Verdict

    Raises
    ------
    ValueError
        If ``reserve`` is outside [0, 1), or ``safety`` below 1.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V.

    Examples
    --------
    With the paper's model, 1 kg needs 19 N·m fully contracted (Fig. 13): within the motors'
    22 N·m, but over the 17.6 N·m left with a 20 % reserve:

    >>> from mera import resolve_design
    >>> from mera.analysis.verdict import judge, simulate_extension
    >>> run = simulate_extension(resolve_design("iros2019"), (0.0, -9.8), points=5,
    ...                          model="paper")
    >>> judge(run).verdict
    'extends'
    >>> v = judge(run, reserve=0.2)
    >>> print(v.verdict, v.failure_index, round(v.allowed_torque, 2), round(v.peak_torque, 2))
    over_torque 0 17.6 18.97

    With the strength checks at a safety factor of 1.5, the first crossing pin's 2.87 kN is
    4.1 times the assumed bearing's static rating. A part overstressed outranks the torque at
    the same posture:

    >>> v = judge(run, reserve=0.2, safety=1.5)
    >>> print(v.verdict, v.failure_index, v.strength["limiting"],
    ...       round(v.strength["utilization"], 2))
    overstressed 0 C1 bearing rating 4.1
    """
    if not 0 <= reserve < 1:
        raise ValueError("reserve must be in [0, 1)")
    limit = run.design.motors.continuous_torque
    allowed = None if limit is None else limit * (1 - reserve)
    strength = None
    if safety is not None:
        from .strength import run_strength

        if not (np.isfinite(safety) and safety >= 1.0):
            raise ValueError("the safety factor must be at least 1")
        strength = run_strength(run, safety)
    code = _failure_codes(run, allowed, None if strength is None else strength.overstressed)
    # the arm meets the path in order: the first failing posture decides
    failing = np.flatnonzero(code)
    index = int(failing[0]) if failing.size else None
    verdict = VERDICTS[code[index]] if index is not None else "extends"
    if index is None:
        end = len(code)
    elif code[index] in (1, 4):
        end = index + 1  # the torque that exceeds (the part overstressed) belongs to the branch
    else:
        end = index
    torque = np.abs(run.extending_torque[:end]).max(axis=-1)
    margins = run.margin[:end]
    peak = float(torque.max()) if end else None
    min_margin = float(margins.min()) if margins.size else None
    if end and run.model != "rigid":
        peak, min_margin = _refine_extrema(run, end, peak, min_margin)
    critical = None
    # the critical values explain a lock or a torque limit, not a part overstressed
    if explain and verdict not in ("extends", "overstressed") and run.model == "nonlinear":
        critical = explain_lock(run.design, run.load, run.clearance, reserve)
    if strength is not None:
        from .strength import branch_summary

        strength_summary = branch_summary(strength, end, index, run.q1, run.q2)
    else:
        strength_summary = None
    return Verdict(
        verdict=verdict,
        peak_torque=peak,
        peak_rigid_torque=float(np.abs(run.rigid_torque).max()),
        allowed_torque=allowed,
        min_margin=min_margin,
        failure_index=index,
        run=run,
        branch_end=end,
        critical=critical,
        strength=strength_summary,
    )


def assess(
    design: ScissorDesign,
    load=(0.0, 0.0),
    clearance: Clearance | None = None,
    points: int = DEFAULT_POINTS,
    model: str = "nonlinear",
    reserve: float = 0.0,
    assist: BaseShaftTorque | None = None,
    explain: bool = False,
    tilt: float = np.pi / 2,
    safety: float | None = None,
    solver: FrameSolver | None = None,
) -> Verdict:
    """The one verdict engine: the extension simulated and judged.

    :func:`simulate_extensions` then :func:`judge`. Every command and the app call this, with
    :data:`DEFAULT_POINTS` unless the user asks for another resolution.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    load : array_like, shape (2,), default (0, 0)
        Tip load W at C_n, N.
    clearance : float or mapping, optional
        Joint clearance Ga, m, or each pin's (:mod:`mera.deformation.clearance`); default
        the design's.
    points : int, default DEFAULT_POINTS
        Postures along the path.
    model : str, default "nonlinear"
        A deformation model of the registry.
    reserve : float, default 0
        Fraction of the continuous torque kept free, in [0, 1).
    assist : AssistSpring, optional
        A spring on the base shaft that shares the motors' load.
    explain : bool, default False
        Attach the critical values of a design that does not extend.
    tilt : float, default π/2
        Tilt of the extension path, rad.
    safety : float, optional
        The required safety factor of the strength checks (the commands', the report's and
        the app's: :data:`mera.strength.DEFAULT_SAFETY`); None: the mechanism alone.
    solver : FrameSolver, optional
        A frame solver of ``design`` to reuse (nonlinear model).

    Returns
    -------
    Verdict

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V.

    Examples
    --------
    Under self-weight the prototype's critical clearance is 19.5 µm (located by continuation,
    :func:`mera.analysis.critical.critical_clearance`); the sampled verdict agrees on either side:

    >>> from mera import resolve_design
    >>> from mera.analysis.verdict import assess
    >>> design = resolve_design("iros2019")
    >>> assess(design, clearance=15e-6, points=5).verdict
    'extends'
    >>> assess(design, clearance=25e-6, points=5).verdict
    'no_equilibrium'

    The strength checks (:mod:`mera.strength`) then find the first crossing pin's bearing
    overloaded:

    >>> v = assess(design, clearance=15e-6, points=5, safety=1.5)
    >>> v.verdict, v.strength["limiting"]
    ('overstressed', 'C1 bearing rating')
    """
    run = simulate_extensions(
        design, [load], clearance, points, model, solver, assist=assist, tilt=tilt
    )[0]
    return judge(run, reserve, explain, safety)


def lock_values(
    design: ScissorDesign,
    load,
    clearance: Clearance | None = None,
    reserve: float = 0.0,
    solver: FrameSolver | None = None,
) -> dict[str, Any]:
    """How far a design is from its lock, at its contracted posture.

    The critical values of :mod:`mera.analysis.critical`, located by continuation of the
    large-deflection frame.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    load : array_like, shape (2,)
        Tip load W at C_n, N.
    clearance : float or mapping, optional
        Joint clearance Ga, m, at which the payload and angle are located; default the
        design's.
    reserve : float, default 0
        Fraction of the continuous torque kept free, in [0, 1) (for the angle).
    solver : FrameSolver, optional
        A frame solver of ``design`` to reuse.

    Returns
    -------
    dict of str to CriticalValue or None
        ``clearance_self_weight`` and ``clearance_under_load`` (the critical clearance, m),
        ``payload`` (the limit multiplier of ``load`` at ``clearance``; None without a load)
        and ``angle`` (the largest contracted angle that extends, deg: the stopper that fixes
        a lock).

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V.

    Examples
    --------
    The prototype's 10 µm lies between its critical clearances with and without 1 kg, so it
    extends under self-weight and locks under the payload (as :func:`assess` finds):

    >>> from mera import resolve_design
    >>> from mera.analysis.verdict import lock_values
    >>> values = lock_values(resolve_design("iros2019"), (0.0, -9.8))
    >>> print(f"{values['clearance_self_weight'].critical * 1e6:.1f} um, "
    ...       f"{values['clearance_under_load'].critical * 1e6:.2f} um")
    19.5 um, 1.94 um
    >>> print(f"{values['payload'].critical:.2f} x the load, "
    ...       f"stopper at {values['angle'].critical:.2f} deg")
    0.50 x the load, stopper at 167.36 deg
    """
    from .critical import critical_angle, critical_clearance, limit_payload

    ga = resolve_clearance(design, clearance)
    solver = solver or FrameSolver(design)
    q1, q2 = design.contracted_posture
    load = np.asarray(load, dtype=float)
    ga_sw, ga_load = critical_clearance(
        design, q1, q2, np.stack([np.zeros(2), load]), solver=solver, pattern=ga
    )
    return {
        "clearance_self_weight": ga_sw,
        "clearance_under_load": ga_load,
        "payload": (
            limit_payload(design, q1, q2, load, ga, solver=solver)[0] if np.any(load) else None
        ),
        "angle": critical_angle(design, load, ga, reserve=reserve, solver=solver)[0],
    }


def explain_lock(
    design: ScissorDesign,
    load,
    clearance: Clearance | None = None,
    reserve: float = 0.0,
    values: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """:func:`lock_values` as plain data (SI; angles in deg), with the segment that leads.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    load : array_like, shape (2,)
        Tip load W at C_n, N.
    clearance : float or mapping, optional
        Joint clearance Ga, m, or each pin's (:mod:`mera.deformation.clearance`); default
        the design's.
    reserve : float, default 0
        Fraction of the continuous torque kept free, in [0, 1).
    values : dict, optional
        :func:`lock_values`' result, if already computed.

    Returns
    -------
    dict
        Each value's :meth:`mera.analysis.critical.CriticalValue.to_dict` (None where absent), and
        ``mode_segment``: the 1-based segment that leads the snap under the load (from the
        clearance or payload fold; n for the tip links), or None.

    Examples
    --------
    Under 1 kg the prototype's fold is led by its tip links (segment n = 8), as the paper saw
    the upper segments lock (its Fig. 5):

    >>> from mera import resolve_design
    >>> from mera.analysis.verdict import explain_lock
    >>> out = explain_lock(resolve_design("iros2019"), (0.0, -9.8))
    >>> out["mode_segment"], out["clearance_under_load"]["kind"]
    (8, 'fold')
    """
    values = values or lock_values(design, load, clearance, reserve)
    out = {k: None if v is None else v.to_dict() for k, v in values.items()}
    segs = [
        v["mode_segment"]
        for v in (out["clearance_under_load"], out["payload"] or {})
        if v.get("mode_segment")
    ]
    out["mode_segment"] = segs[0] if segs else None
    return out
