"""Design changes that fix the lock, compared side by side under one load and clearance.

Each solution is a modified design (and, for the assist spring, a spring on the base shaft),
evaluated with the same extension simulation and verdict as ``mera singularity``: peak motor
torque, smallest margin to 180 deg, stroke (extended minus contracted length), extension ratio
and the mass it adds, and the utilisation of its most loaded part with that part's name
(:mod:`mera.strength`).

The solutions fix the lock, so the stopper and the tilt are located for the mechanism, with
the lock and the torque limit (:func:`extends`, as the critical angle is). Each row's verdict
then adds the strength checks, so a fix that frees the mechanism but overloads a part reads
``overstressed``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..deformation.clearance import (
    design_clearance,
    largest,
    resolve_clearance,
    to_data,
    uniform_value,
)
from ..design import ScissorDesign
from ..kinematics import tilt_and_length
from .verdict import DEFAULT_POINTS, assess, judge, simulate_extensions
from ..statics import motor_torques


@dataclass(frozen=True)
class AssistSpring:
    """A torsion spring on the base shaft between the two base links (a design solution).

    Its potential is ``PE = k/2 (Δ − Δ_free)²`` with Δ = q2 − q1: it pushes the base links
    together (the arm extends) while Δ > Δ_free, and so takes a share of the motors' gravity
    torque.

    Parameters
    ----------
    stiffness : float
        Torsional stiffness k, N·m/rad.
    free_angle : float
        Base-link angle Δ_free at which the spring is relaxed, rad.

    See Also
    --------
    size_assist_spring : a spring sized to cancel the contracted torque.

    Examples
    --------
    At the contracted posture (Δ = 170°) a spring relaxed at 20° is stretched by 150° = 2.618
    rad, so with k = 2 N·m/rad it gives ±5.236 N·m:

    >>> import numpy as np
    >>> from mera.analysis.solutions import AssistSpring
    >>> spring = AssistSpring(stiffness=2.0, free_angle=np.radians(20.0))
    >>> print(spring.torque(np.radians(5.0), np.radians(175.0)).round(3))
    [ 5.236 -5.236]
    """

    stiffness: float
    free_angle: float

    def torque(self, q1, q2) -> np.ndarray:
        """Torques the spring applies to base links 1 and 2.

        Parameters
        ----------
        q1, q2 : array_like, shape (...)
            Base-link angles, rad, broadcast together.

        Returns
        -------
        ndarray, shape (..., 2)
            ``−∂PE/∂q1 = +k (Δ − Δ_free)`` and ``−∂PE/∂q2 = −k (Δ − Δ_free)``, N·m,
            counter-clockwise positive.
        """
        stretch = self.stiffness * (np.asarray(q2) - np.asarray(q1) - self.free_angle)
        return np.stack([stretch, -stretch], axis=-1)


@dataclass(frozen=True)
class Solution:
    """One design change that may fix the lock, with what it changes and what it costs.

    Attributes
    ----------
    name : str
        Short name ("baseline", "stopper", ...).
    change : str
        What is changed, in words.
    cost : str
        What it costs, in words.
    design : ScissorDesign
        The modified design.
    assist : AssistSpring or None
        A spring on the base shaft (the assist-spring solution).
    tilt : float
        Tilt of the extension path, rad (π/2: vertical).
    note : str
        How the change was chosen, in words (shown under the table).

    Examples
    --------
    >>> from mera import resolve_design
    >>> from mera.analysis.solutions import standard_solutions
    >>> solutions = standard_solutions(resolve_design("iros2019"), stopper_deg=160.0,
    ...                                tilted=False)
    >>> [sol.name for sol in solutions]  # doctest: +NORMALIZE_WHITESPACE
    ['baseline', 'stopper', 'stiffer section', 'preloaded bearings', 'assist spring',
     'tapered segments']
    >>> solutions[1].design.limits.max_base_angle_deg
    160.0
    """

    name: str
    change: str  # what is changed, in words
    cost: str  # what it costs, in words
    design: ScissorDesign
    assist: AssistSpring | None = None
    tilt: float = np.pi / 2  # rad, the tilt of the extension path
    note: str = ""  # how the change was chosen, in words


def stroke(design: ScissorDesign) -> tuple[float, float, float]:
    """Contracted length, extended length and stroke of the vertical extension.

    Parameters
    ----------
    design : ScissorDesign
        The scissor; its angle limits give the two ends.

    Returns
    -------
    contracted, extended, stroke : float
        ρ = L cos(Δ/2) at the contracted and at the extended posture (paper eqs. 1–4), and
        their difference, m.

    Examples
    --------
    L = 2 m: L cos 85° fully contracted (Δ = 170°), L cos 10° fully extended (Δ = 20°):

    >>> from mera import resolve_design
    >>> from mera.analysis.solutions import stroke
    >>> print([round(v, 4) for v in stroke(resolve_design("iros2019"))])
    [0.1743, 1.9696, 1.7953]
    """
    L = design.total_length
    _, rho_c = tilt_and_length(L, *design.contracted_posture)
    _, rho_e = tilt_and_length(L, *design.extended_posture)
    return float(rho_c), float(rho_e), float(rho_e - rho_c)


def size_assist_spring(design: ScissorDesign, load=(0.0, 0.0)) -> AssistSpring:
    """An assist spring that cancels the rigid gravity torque at the contracted posture.

    It is relaxed at full extension: ``k = τ1(contracted) / (Δ_max − Δ_min)``.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    load : array_like, shape (2,), default (0, 0)
        Tip load W at C_n, N, included in the torque it cancels.

    Returns
    -------
    AssistSpring
        Stiffness in N·m/rad, free angle Δ_min in rad.

    Examples
    --------
    The prototype's 9.2 N·m (paper Fig. 13) over 170° − 20° = 150° = 2.618 rad:

    >>> import numpy as np
    >>> from mera import resolve_design
    >>> from mera.analysis.solutions import size_assist_spring
    >>> spring = size_assist_spring(resolve_design("iros2019"))
    >>> print(f"{spring.stiffness:.3f} N·m/rad, free at {np.degrees(spring.free_angle):.0f} deg")
    3.518 N·m/rad, free at 20 deg
    """
    q1, q2 = design.contracted_posture
    tau1 = float(motor_torques(design, q1, q2, load)[0])
    delta_max = q2 - q1
    e1, e2 = design.extended_posture
    delta_min = e2 - e1
    return AssistSpring(stiffness=tau1 / (delta_max - delta_min), free_angle=delta_min)


def extends(
    design: ScissorDesign,
    load=(0.0, 0.0),
    clearance: float | None = None,
    points: int = DEFAULT_POINTS,
    reserve: float = 0.0,
    tilt: float = np.pi / 2,
    safety: float | None = None,
    solver=None,
) -> bool:
    """Whether the design extends from its contracted limit (``mera singularity``'s verdict).

    By default this asks about the mechanism alone, without the strength checks: whether it
    locks and whether the torque suffices, which is what the critical angle locates. Pass
    ``safety`` to add them.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    load : array_like, shape (2,), default (0, 0)
        Tip load W at C_n, N.
    clearance : float, optional
        Joint clearance Ga, m; default the design's.
    points : int, default DEFAULT_POINTS
        Postures along the path.
    reserve : float, default 0
        Fraction of the continuous torque kept free, in [0, 1).
    tilt : float, default π/2
        Tilt of the extension path, rad.
    safety : float, optional
        The required safety factor of the strength checks; None (default): the mechanism.
    solver : FrameSolver, optional
        A frame solver of the design's frame to reuse.

    Returns
    -------
    bool
        True when :func:`mera.analysis.verdict.assess` says "extends".

    Examples
    --------
    The prototype extends under self-weight but locks under 1 kg:

    >>> from mera import resolve_design
    >>> from mera.analysis.solutions import extends
    >>> design = resolve_design("iros2019")
    >>> extends(design, points=5), extends(design, (0.0, -9.8), points=5)
    (True, False)
    """
    verdict = assess(
        design, load, clearance, points, reserve=reserve, tilt=tilt, safety=safety, solver=solver
    )
    return verdict.verdict == "extends"


STOPPER_RESOLUTION_DEG = 0.01  # the located critical angle is rounded down to this


def largest_stopper(
    design: ScissorDesign,
    load=(0.0, 0.0),
    clearance: float | None = None,
    points: int = DEFAULT_POINTS,
    reserve: float = 0.0,
    lowest_deg: float = 120.0,
    *,
    solver=None,
    located=None,
) -> float | None:
    """The largest stopper angle from which the design extends, deg, or None.

    The largest contracted base angle (a stopper), deg, from which the design extends under
    ``load`` and ``clearance``: the critical angle located by continuation
    (:func:`mera.analysis.critical.critical_angle`), rounded down to 0.01 deg, never above the
    design's own limit; None when it lies below ``lowest_deg`` (no useful stopper) or the verdict
    engine does not confirm that the design extends from it.

    Assumes that a design that extends from some contracted angle also extends from any
    smaller one: contracting further only raises the link forces (which grow like tan(Δ/2))
    and shrinks the margin.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    load : array_like, shape (2,), default (0, 0)
        Tip load W at C_n, N.
    clearance : float, optional
        Joint clearance Ga, m; default the design's.
    points : int, default DEFAULT_POINTS
        Postures of the verdict that confirms the stopper.
    reserve : float, default 0
        Fraction of the continuous torque kept free, in [0, 1).
    lowest_deg : float, default 120
        Lowest stopper angle worth having, deg.
    solver : FrameSolver, optional
        A frame solver of the design's frame to reuse.
    located : CriticalValue, optional
        The critical angle under ``load``, ``clearance`` and ``reserve``, if already located
        (the report's, :func:`mera.analysis.verdict.lock_values`).

    Returns
    -------
    float or None
        The stopper angle, deg.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V.

    Examples
    --------
    Under 1 kg the prototype extends from 167.36° (where its motors reach 22 N·m); the sampled
    verdict agrees either side of it:

    >>> from mera import resolve_design
    >>> from mera.analysis.solutions import extends, largest_stopper
    >>> design = resolve_design("iros2019")
    >>> largest_stopper(design, (0.0, -9.8), points=5)
    167.36
    >>> [extends(design.with_changes(limits={"max_base_angle_deg": a}), (0.0, -9.8), points=5)
    ...  for a in (167.0, 168.0)]
    [True, False]
    """
    from .critical import critical_angle

    top = design.limits.max_base_angle_deg
    floor = _search_floor(design, lowest_deg, STOPPER_RESOLUTION_DEG)
    value = located or critical_angle(design, load, clearance, reserve=reserve, solver=solver)[0]
    if value.kind == "bound":
        angle = top
    elif value.kind == "unstable_start":
        return None
    elif value.critical is None:  # the continuation stopped short (a pin unloads): bisect
        return _bisect_stopper(design, load, clearance, points, reserve, floor, solver)
    else:
        angle = min(
            top, math.floor(value.critical / STOPPER_RESOLUTION_DEG) * STOPPER_RESOLUTION_DEG
        )
    angle = round(angle, 6)
    if angle < floor:
        return None
    stopped = design.with_changes(limits={"max_base_angle_deg": angle})
    return angle if extends(stopped, load, clearance, points, reserve, solver=solver) else None


def _bisect_stopper(
    design, load, clearance, points, reserve, floor: float, solver=None
) -> float | None:
    """The largest stopper on the 0.01 deg grid from ``floor`` to the design's limit that the
    verdict engine says extends, by bisection (for cases the continuation cannot follow)."""

    def ok(angle: float) -> bool:
        stopped = design.with_changes(limits={"max_base_angle_deg": angle})
        return extends(stopped, load, clearance, points, reserve, solver=solver)

    top = design.limits.max_base_angle_deg
    if ok(top):
        return top
    grid = floor + STOPPER_RESOLUTION_DEG * np.arange(
        max(0, math.ceil((top - floor) / STOPPER_RESOLUTION_DEG))
    )
    if len(grid) == 0 or not ok(float(grid[0])):
        return None
    good, bad = 0, len(grid)  # invariant: grid[good] extends; grid[bad] (or top) does not
    while bad - good > 1:
        mid = (good + bad) // 2
        good, bad = (mid, bad) if ok(float(grid[mid])) else (good, mid)
    return round(float(grid[good]), 6)


def largest_tilt(
    design: ScissorDesign,
    load=(0.0, 0.0),
    clearance: float | None = None,
    points: int = DEFAULT_POINTS,
    reserve: float = 0.0,
    step_deg: float = 5.0,
    solver=None,
) -> float | None:
    """The steepest tilt along which the design extends from fully contracted, deg, or None.

    The steepest tilt (deg, at most 90, on a ``step_deg`` grid) along which the design
    extends from its full contracted angle: the extension along a tilted path that keeps the
    whole stroke (the arm then raises its tilt extended). The critical clearance at the
    contracted posture of every tilt is found in one batch; the steepest tilt whose critical
    clearance exceeds the case's is then confirmed by the verdict engine (and the next lower
    ones tried if the torque fails). None when no tilt down to ``step_deg`` extends.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    load : array_like, shape (2,), default (0, 0)
        Tip load W at C_n, N.
    clearance : float, optional
        Joint clearance Ga, m; default the design's.
    points : int, default DEFAULT_POINTS
        Postures of the confirming verdict.
    reserve : float, default 0
        Fraction of the continuous torque kept free, in [0, 1).
    step_deg : float, default 5
        Grid of the tilts tried, deg, from 90 down (and :func:`lowest_tilt_deg`).
    solver : FrameSolver, optional
        A frame solver of the design's frame to reuse.

    Returns
    -------
    float or None
        The tilt, deg.

    Examples
    --------
    Under self-weight the vertical extension already extends. Under 1 kg the prototype's
    contracted posture leaves only tilts above 85.5°, and none of them extends:

    >>> from mera import resolve_design
    >>> from mera.analysis.solutions import largest_tilt
    >>> design = resolve_design("iros2019")
    >>> largest_tilt(design, points=5)
    90.0
    >>> print(largest_tilt(design, (0.0, -9.8), points=5))
    None
    """
    from .critical import critical_clearance

    ga = resolve_clearance(design, clearance)
    q1c, q2c = design.contracted_posture
    half = 0.5 * (q2c - q1c)
    lowest = lowest_tilt_deg(design)
    tilts = np.arange(90.0, 0.0, -step_deg)
    tilts = np.append(tilts[tilts >= lowest], lowest)
    phi = np.radians(tilts)
    values = critical_clearance(
        design, phi - half, phi + half, np.asarray(load, float), pattern=ga, solver=solver
    )
    top = largest(ga)  # the critical value is the largest pin's gap at the lock
    stable = [v.kind == "bound" or (v.critical is not None and v.critical > top) for v in values]
    for tilt, ok in zip(tilts, stable, strict=True):
        if ok and extends(design, load, ga, points, reserve, np.radians(tilt), solver=solver):
            return float(tilt)
    return None


def lowest_tilt_deg(design: ScissorDesign) -> float:
    """The lowest tilt at which the contracted posture stays in the frame's range, deg.

    The lowest tilt, deg (on a 0.5 deg grid), at which the contracted posture keeps
    0 < q1 < q2 < 180 deg (the frame's convention; a tilt below it puts base link 1 under
    the horizontal).

    Parameters
    ----------
    design : ScissorDesign
        The scissor; its contracted limit sets the half-angle Δ/2 the tilt must exceed.

    Returns
    -------
    float
        The tilt, deg.

    Examples
    --------
    Fully contracted at Δ = 170°, q1 = φ − 85° is positive only above φ = 85°:

    >>> from mera import resolve_design
    >>> from mera.analysis.solutions import lowest_tilt_deg
    >>> lowest_tilt_deg(resolve_design("iros2019"))
    85.5
    """
    q1c, q2c = design.contracted_posture
    return float(math.floor(np.degrees(0.5 * (q2c - q1c)) * 2 + 1) / 2)


def _search_floor(design: ScissorDesign, lowest_deg: float, resolution_deg: float) -> float:
    """The smallest stopper angle :func:`largest_stopper` accepts, deg: ``lowest_deg``, but
    never at or below the extended limit, nor above the design's own contracted limit."""
    floor = design.limits.min_base_angle_deg + resolution_deg
    return max(floor, min(lowest_deg, design.limits.max_base_angle_deg))


def standard_solutions(
    design: ScissorDesign,
    load=(0.0, 0.0),
    stopper_deg: float | None = None,
    stiffer_section: dict[str, float] | None = None,
    preloaded_clearance: float = 1e-6,
    taper: float = 0.2,
    clearance: float | None = None,
    points: int = DEFAULT_POINTS,
    reserve: float = 0.0,
    tilted: bool = True,
    *,
    pool=None,
    located_angle=None,
) -> list[Solution]:
    """The baseline and the standard fixes of the lock, each a :class:`Solution`.

    The baseline and six fixes: (a) a stopper at ``stopper_deg``, by default the largest
    angle that extends under ``load``, ``clearance``, ``points`` and ``reserve``
    (:func:`largest_stopper`; the lowest angle it tries, 120 deg, if none extends); (b) a stiffer,
    larger section (default 25 x 25 mm tube, 2 mm wall); (c) preloaded bearings
    (``preloaded_clearance``); (d) an assist spring sized by :func:`size_assist_spring`; (e)
    non-uniform segments whose half-links taper by ``taper`` from base to tip at the same total
    length; (f) with ``tilted``, the extension along the steepest tilted path that extends
    (:func:`largest_tilt`), the design unchanged: the arm extends tilted, then raises.

    Parameters
    ----------
    design : ScissorDesign
        The baseline.
    load : array_like, shape (2,), default (0, 0)
        Tip load W at C_n, N, that the stopper, spring and tilt are sized for.
    stopper_deg : float, optional
        Stopper angle, deg; default :func:`largest_stopper`.
    stiffer_section : dict, optional
        Section of the stiffer solution, m (``outer_width``, ``outer_height``,
        ``inner_width``, ``inner_height``).
    preloaded_clearance : float, default 1e-6
        Clearance of the preloaded bearings, m.
    taper : float, default 0.2
        Fractional taper of the half-links from base to tip.
    clearance : float, optional
        Joint clearance Ga, m, at which the stopper and tilt are located; default the
        design's.
    points : int, default DEFAULT_POINTS
        Postures of the verdicts.
    reserve : float, default 0
        Fraction of the continuous torque kept free, in [0, 1).
    tilted : bool, default True
        Add the tilted-extension solution.
    pool : SolverPool, optional
        Frame solvers to share (:class:`mera.deformation.memo.SolverPool`).
    located_angle : CriticalValue, optional
        The design's critical angle under ``load`` and ``clearance``, if already located.

    Returns
    -------
    list of Solution
        The baseline first.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V.

    Examples
    --------
    The tapered half-links keep the total length L = 2 Σ l_i = 2 m:

    >>> from mera import resolve_design
    >>> from mera.analysis.solutions import standard_solutions
    >>> solutions = standard_solutions(resolve_design("iros2019"), stopper_deg=160.0,
    ...                                tilted=False)
    >>> tapered = solutions[-1].design
    >>> print(tapered.half_lengths.round(4), round(tapered.total_length, 9))
    [0.1375 0.1339 0.1304 0.1268 0.1232 0.1196 0.1161 0.1125] 2.0
    """
    from ..deformation.memo import SolverPool

    solver = (pool or SolverPool()).solver(design)
    if stopper_deg is None:
        best = largest_stopper(
            design, load, clearance, points, reserve, solver=solver, located=located_angle
        )
        # (the angle is in the note and the row's max_base_angle_deg: at the 0.01° of its
        # search it has more digits than a table shows)
        if best is None:  # shown at the lowest angle tried: no stopper down to it helps
            stopper_deg = _search_floor(design, 120.0, 0.5)
            stopper_change = "a stopper at the lowest angle tried"
            stopper_note = f"at {stopper_deg:g}°: no contracted angle down to it extends"
        else:
            stopper_deg = best
            stopper_change = "a stopper at the largest angle that extends"
            stopper_note = (
                f"at {best:g}°, the largest contracted angle that extends (located by "
                "continuation, rounded down to 0.01°; bisected on the verdict where the "
                "continuation stops short)"
            )
    else:
        stopper_change = "a stopper at the angle asked for"
        stopper_note = (
            f"at {stopper_deg:g}°, the stopper asked for: it keeps the base angle below it"
        )
    section = stiffer_section or {
        "outer_width": 0.025,
        "outer_height": 0.025,
        "inner_width": 0.021,
        "inner_height": 0.021,
    }
    spring = size_assist_spring(design, load)
    n = design.n
    mean = design.half_lengths.mean()
    tapered = mean * (1 + taper / 2 - taper * np.arange(n) / max(n - 1, 1))
    tapered *= design.half_lengths.sum() / tapered.sum()
    out = [
        Solution("baseline", "the design as it is", "-", design),
        Solution(
            "stopper",
            stopper_change,
            "stroke",
            design.with_changes(limits={"max_base_angle_deg": stopper_deg}),
            note=stopper_note,
        ),
        Solution(
            "stiffer section",
            f"{section['outer_width'] * 1e3:g}×{section['outer_height'] * 1e3:g} mm tube",
            "mass",
            design.with_changes(section=section),
        ),
        Solution(
            "preloaded bearings",
            f"joint clearance {preloaded_clearance * 1e6:g} µm",
            "bearing cost, friction",
            design.with_changes(joints={"clearance": preloaded_clearance}),
        ),
        Solution(
            "assist spring",
            f"a torsion spring on the base shaft, {spring.stiffness:.4g} N·m/rad",
            "spring, its torque at full extension",
            design,
            spring,
            note="it cancels the gravity torque at the contracted posture",
        ),
        Solution(
            "tapered segments",
            f"half-links taper {taper:.0%} from base to tip",
            "longer base links",
            design.with_changes(
                scissor={"segments": n, "half_link_length": [float(v) for v in tapered]}
            ),
        ),
    ]
    if tilted:
        tilt = largest_tilt(design, load, clearance, points, reserve, solver=solver)
        if tilt is None:
            low = lowest_tilt_deg(design)
            out.append(
                Solution(
                    "tilted extension",
                    f"none extends: shown at the tilt of {low:g}°",
                    "-",
                    design,
                    tilt=np.radians(low),
                    note=f"fully contracted, the tilt must stay above {low:g}° "
                    "(0 < q1 < q2 < 180°), and no tilt down to it extends",
                )
            )
        elif tilt == 90.0:
            out.append(
                Solution(
                    "tilted extension",
                    "none needed: the vertical extension extends",
                    "-",
                    design,
                    tilt=np.radians(tilt),
                )
            )
        else:
            out.append(
                Solution(
                    "tilted extension",
                    f"extend along a {tilt:g}° tilt, then raise",
                    "the raise is at full length",
                    design,
                    tilt=np.radians(tilt),
                )
            )
    return out


def evaluate_solutions(
    solutions: list[Solution],
    load=(0.0, 0.0),
    clearance: float | None = None,
    points: int = DEFAULT_POINTS,
    reserve: float = 0.0,
    safety: float | None = None,
    *,
    pool=None,
    progress: bool = False,
) -> list[dict[str, Any]]:
    """Judge every solution under one load and clearance: one row per solution.

    One row per solution, all under the same load and clearance (default: the baseline's;
    a solution that changes the clearance keeps its own), judged by the verdict engine
    (:func:`mera.analysis.verdict.assess`), with each one's critical clearance (under ``load``)
    and limit payload multiplier (at its clearance) at its contracted posture.

    Parameters
    ----------
    solutions : list of Solution
        The baseline first (:func:`standard_solutions`).
    load : array_like, shape (2,), default (0, 0)
        Tip load W at C_n, N.
    clearance : float, optional
        Joint clearance Ga, m; default the baseline's.
    points : int, default DEFAULT_POINTS
        Postures of the verdicts.
    reserve : float, default 0
        Fraction of the continuous torque kept free, in [0, 1).
    safety : float, optional
        The required safety factor of the strength checks (``mera solutions`` and the report
        give :data:`mera.strength.DEFAULT_SAFETY`); None (default): the mechanism alone.
    pool : SolverPool, optional
        Frame solvers to share (:class:`mera.deformation.memo.SolverPool`): the solutions
        that keep the baseline's frame (the stopper, the bearings, the spring, the tilt) share
        one.
    progress : bool, default False
        Say what runs on standard error (:mod:`mera.compute.progress`).

    Returns
    -------
    list of dict
        One row per solution: verdict, peak torques (N·m), smallest margin (deg), lengths and
        stroke (m), extension ratio, mass and added mass (kg), clearance (m), spring stiffness
        (N·m/rad), tilt (deg), critical clearance (m), limit payload multiplier, and the
        strength on the branch: ``utilization`` of the most loaded part and that part
        (``limiting``), both None when not checked, and ``mechanism_verdict``, the verdict
        without the strength checks (the same as ``verdict`` without a safety factor).

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V.

    Examples
    --------
    Under 1 kg the prototype locks (:func:`extends`); a stopper at 167.36° lets it extend, at
    the cost of 46 mm of stroke (L cos 83.68° − L cos 85°). Its critical clearance under the
    load, located by continuation, is then above the 10 µm it has, which agrees with the
    sampled verdict of the mechanism. With the strength checks, its first crossing pin loads
    the assumed 688 bearing to 3.96 times its static rating:

    >>> from mera import resolve_design
    >>> from mera.analysis.solutions import evaluate_solutions, standard_solutions
    >>> solutions = standard_solutions(resolve_design("iros2019"), (0.0, -9.8),
    ...                                stopper_deg=167.36, tilted=False)
    >>> row = evaluate_solutions([solutions[1]], (0.0, -9.8), points=5)[0]
    >>> print(row["name"], row["verdict"], round(row["stroke"], 4),
    ...       f"{row['critical_clearance'] * 1e6:.1f} um")
    stopper extends 1.7495 20.2 um
    >>> row = evaluate_solutions([solutions[1]], (0.0, -9.8), points=5, safety=1.5)[0]
    >>> print(row["verdict"], round(row["utilization"], 2), row["limiting"])
    overstressed 3.96 C1 bearing rating
    """
    from ..compute.progress import Progress
    from ..deformation.memo import SolverPool

    pool = pool or SolverPool()
    load = np.asarray(load, dtype=float)
    base = solutions[0].design
    ga_base = resolve_clearance(base, clearance)
    base_mass = base.total_mass
    cases = []
    for sol in solutions:
        # a solution that changes the clearance (preloaded bearings) keeps its own
        own = design_clearance(sol.design)
        ga = own if to_data(own) != to_data(design_clearance(base)) else ga_base
        q1c, q2c = sol.design.contracted_posture
        half = 0.5 * (q2c - q1c)
        cases.append((ga, (sol.tilt - half, sol.tilt + half)))
    work = Progress("solutions", progress, stages=2)
    with work.stage("critical clearance and limit payload of each", detail="by continuation"):
        critical, payload = _critical_values(solutions, cases, load, pool)
    _solve_locked_starts(solutions, cases, critical, load, pool)
    rows = []
    for sol, (ga, _), ga_star, lam in work.iterate(
        list(zip(solutions, cases, critical, payload, strict=True)), "verdicts", unit="solution"
    ):
        v, mechanism, rigid_peak = _verdicts(sol, ga, ga_star, load, points, reserve, safety, pool)
        strength = v.strength or {}
        rho_c, rho_e, travel = stroke(sol.design)
        rows.append(
            {
                "name": sol.name,
                "change": sol.change,
                "cost": sol.cost,
                "note": sol.note,
                "verdict": v.verdict,
                "mechanism_verdict": mechanism.verdict,
                "peak_torque": v.peak_torque,
                "peak_rigid_torque": rigid_peak,
                "min_margin_deg": None if v.min_margin is None else float(np.degrees(v.min_margin)),
                "contracted_length": rho_c,
                "extended_length": rho_e,
                "stroke": travel,
                "extension_ratio": rho_e / rho_c,
                "mass": sol.design.total_mass,
                # + 0.0: a mass equal to the baseline's to round-off reads 0, never -0
                "added_mass": round(sol.design.total_mass - base_mass, 12) + 0.0,
                "clearance": ga,
                "max_base_angle_deg": sol.design.limits.max_base_angle_deg,
                "spring_stiffness": None if sol.assist is None else sol.assist.stiffness,
                "tilt_deg": float(np.degrees(sol.tilt)),
                "critical_clearance": ga_star.critical,
                "critical_clearance_reason": ga_star.reason,
                "limit_payload": None if lam is None else lam.critical,
                "utilization": strength.get("utilization"),
                "limiting": strength.get("limiting"),
            }
        )
    return rows


def _critical_values(solutions, cases, load, pool):
    """Each solution's critical clearance under ``load`` and limit payload at its clearance,
    at its contracted posture: one batch of continuations per frame (and clearance)."""
    from .critical import critical_clearance, limit_payload
    from ..deformation.memo import frame_key

    def batched(locate, key_of):
        groups: dict[str, list[int]] = {}
        for i, sol in enumerate(solutions):
            groups.setdefault(key_of(i, sol), []).append(i)
        out: list = [None] * len(solutions)
        for members in groups.values():
            design = solutions[members[0]].design
            q1 = np.array([cases[i][1][0] for i in members])
            q2 = np.array([cases[i][1][1] for i in members])
            for i, value in zip(members, locate(design, q1, q2, members), strict=True):
                out[i] = value
        return out

    def pattern(sol):
        return repr(to_data(design_clearance(sol.design)))

    critical = batched(
        lambda d, q1, q2, _: critical_clearance(d, q1, q2, load, solver=pool.solver(d)),
        lambda i, sol: frame_key(sol.design) + pattern(sol),
    )
    if not np.any(load):
        return critical, [None] * len(solutions)
    payload = batched(
        lambda d, q1, q2, members: limit_payload(
            d, q1, q2, load, cases[members[0]][0], solver=pool.solver(d)
        ),
        lambda i, sol: frame_key(sol.design) + repr(to_data(cases[i][0])),
    )
    return critical, payload


def _locks_at_start(sol, ga, ga_star) -> bool:
    """Whether a solution's clearance lies past its critical clearance, so that it locks at
    its contracted posture (the critical clearance was located along the design's own
    pattern: comparable with the case's clearance when both are one Ga for every pin)."""
    from .verdict import past_branch_end

    comparable = (
        uniform_value(ga) is not None and uniform_value(design_clearance(sol.design)) is not None
    )
    return comparable and past_branch_end(ga_star.kind, ga_star.critical, largest(ga))


def _start_posture(sol):
    """A solution's contracted posture (its tilt included), arrays of one."""
    from .extension import extension_path

    q1, q2 = extension_path(sol.design, 2, tilt=sol.tilt, cluster=True)
    return q1[:1], q2[:1]


def _solve_locked_starts(solutions, cases, critical, load, pool) -> None:
    """Solve the contracted postures of the solutions that lock there (:func:`_locks_at_start`)
    without the rescue, one batch per frame, into the pool's memory, where :func:`_verdicts`
    finds them. One batch, since a posture that locks takes the solver's longest route (every
    Newton to its iteration limit), whose cost hardly depends on how many postures share it."""
    from ..deformation.memo import frame_key

    groups: dict[str, list[int]] = {}
    for i, (sol, (ga, _), ga_star) in enumerate(zip(solutions, cases, critical, strict=True)):
        if _locks_at_start(sol, ga, ga_star):
            groups.setdefault(frame_key(sol.design), []).append(i)
    for members in groups.values():
        solver = pool.solver(solutions[members[0]].design)
        starts = [_start_posture(solutions[i]) for i in members]
        solver.solve_past_branch_end(
            np.concatenate([q1 for q1, _ in starts]),
            np.concatenate([q2 for _, q2 in starts]),
            np.repeat(load[None], len(members), axis=0),
            np.concatenate([solver.pin_gaps(cases[i][0], 1) for i in members]),
        )


def _verdicts(sol, ga, ga_star, load, points, reserve, safety, pool):
    """The verdict (with the strength checks when ``safety``), the mechanism's, and the peak
    rigid torque of one solution. A solution whose clearance lies past its critical clearance
    locks at its contracted posture: that posture alone decides (solved without the rescue,
    :meth:`mera.deformation.memo.MemoFrameSolver.solve_past_branch_end`), and the rigid torque
    is the rigid statics' along the path."""
    from .verdict import posture_run

    solver = pool.solver(sol.design)
    if _locks_at_start(sol, ga, ga_star):
        # solved without the rescue beforehand (_solve_locked_starts): answered from memory
        q1, q2 = _start_posture(sol)
        run = posture_run(sol.design, q1, q2, load, ga, solver, sol.assist)
        v = judge(run, reserve, safety=safety)
        if v.failure_index == 0 and v.verdict in ("no_equilibrium", "singular"):
            (rigid,) = simulate_extensions(
                sol.design, [load], ga, points, "rigid", assist=sol.assist, tilt=sol.tilt
            )
            return v, v, float(np.abs(rigid.rigid_torque).max())
    (run,) = simulate_extensions(
        sol.design, [load], ga, points, solver=solver, assist=sol.assist, tilt=sol.tilt
    )
    v = judge(run, reserve, safety=safety)
    # the mechanism's own verdict (the lock and the torque) of the same run
    mechanism = v if safety is None else judge(run, reserve)
    return v, mechanism, v.peak_rigid_torque
