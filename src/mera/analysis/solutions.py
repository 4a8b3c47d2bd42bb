"""Design changes that fix the lock, compared side by side under one load and clearance.

Each solution is a modified design (and, for the assist spring, a spring on the base shaft),
evaluated with the same extension simulation and verdict as ``mera singularity``: peak motor
torque, smallest margin to 180 deg, stroke (extended minus contracted length), extension ratio
and the mass it adds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design import ScissorDesign
from ..kinematics import tilt_and_length
from .verdict import DEFAULT_POINTS, assess
from ..statics import motor_torques


@dataclass(frozen=True)
class AssistSpring:
    """A torsion spring on the base shaft between the two base links.

    Potential ``PE = k/2 (Delta - Delta_free)^2`` with ``Delta = q2 - q1``: it pushes the base
    links together (the arm extends) while ``Delta > Delta_free``. ``stiffness`` k in N m/rad,
    ``free_angle`` in rad.
    """

    stiffness: float
    free_angle: float

    def torque(self, q1, q2) -> np.ndarray:
        """Torque the spring applies to base links 1 and 2, N m, shape batch + (2,):
        ``-dPE/dq1 = +k (Delta - Delta_free)`` and ``-dPE/dq2 = -k (Delta - Delta_free)``."""
        stretch = self.stiffness * (np.asarray(q2) - np.asarray(q1) - self.free_angle)
        return np.stack([stretch, -stretch], axis=-1)


@dataclass(frozen=True)
class Solution:
    name: str
    change: str  # what is changed, in words
    cost: str  # what it costs, in words
    design: ScissorDesign
    assist: AssistSpring | None = None
    tilt: float = np.pi / 2  # rad, the tilt of the extension path


def stroke(design: ScissorDesign) -> tuple[float, float, float]:
    """(contracted length, extended length, stroke), m, along the vertical extension."""
    L = design.total_length
    _, rho_c = tilt_and_length(L, *design.contracted_posture)
    _, rho_e = tilt_and_length(L, *design.extended_posture)
    return float(rho_c), float(rho_e), float(rho_e - rho_c)


def size_assist_spring(design: ScissorDesign, load=(0.0, 0.0)) -> AssistSpring:
    """A spring that cancels the rigid-body gravity torque at the contracted posture and is
    relaxed at full extension: ``k = tau_1(contracted) / (Delta_max - Delta_min)``."""
    q1, q2 = design.contracted_posture
    tau1 = float(motor_torques(design, q1, q2, load)[0])
    delta_max = q2 - q1
    e1, e2 = design.extended_posture
    delta_min = e2 - e1
    return AssistSpring(stiffness=tau1 / (delta_max - delta_min), free_angle=delta_min)


def extends(design: ScissorDesign, load=(0.0, 0.0), clearance: float | None = None,
            points: int = DEFAULT_POINTS, reserve: float = 0.0, tilt: float = np.pi / 2) -> bool:
    """Whether the design extends from its contracted limit (the verdict of ``mera
    singularity``)."""
    return assess(design, load, clearance, points, reserve=reserve, tilt=tilt).verdict == "extends"


STOPPER_RESOLUTION_DEG = 0.01  # the located critical angle is rounded down to this


def largest_stopper(design: ScissorDesign, load=(0.0, 0.0), clearance: float | None = None,
                    points: int = DEFAULT_POINTS, reserve: float = 0.0,
                    lowest_deg: float = 120.0) -> float | None:
    """The largest contracted base angle (a stopper), deg, from which the design extends under
    ``load`` and ``clearance``: the critical angle located by continuation
    (:func:`mera.analysis.critical.critical_angle`), rounded down to 0.01 deg, never above the
    design's own limit; None when it lies below ``lowest_deg`` (no useful stopper) or the verdict
    engine does not confirm that the design extends from it.

    Assumes that a design that extends from some contracted angle also extends from any
    smaller one: contracting further only raises the link forces (which grow like tan(Delta/2))
    and shrinks the margin.
    """
    from .critical import critical_angle

    top = design.limits.max_base_angle_deg
    floor = _search_floor(design, lowest_deg, STOPPER_RESOLUTION_DEG)
    value = critical_angle(design, load, clearance, reserve=reserve)[0]
    if value.kind == "bound":
        angle = top
    elif value.kind == "unstable_start":
        return None
    elif value.critical is None:  # the continuation stopped short (a pin unloads): bisect
        return _bisect_stopper(design, load, clearance, points, reserve, floor)
    else:
        angle = min(top, math.floor(value.critical / STOPPER_RESOLUTION_DEG)
                    * STOPPER_RESOLUTION_DEG)
    angle = round(angle, 6)
    if angle < floor:
        return None
    stopped = design.with_changes(limits={"max_base_angle_deg": angle})
    return angle if extends(stopped, load, clearance, points, reserve) else None


def _bisect_stopper(design, load, clearance, points, reserve, floor: float) -> float | None:
    """The largest stopper on the 0.01 deg grid from ``floor`` to the design's limit that the
    verdict engine says extends, by bisection (for cases the continuation cannot follow)."""
    def ok(angle: float) -> bool:
        stopped = design.with_changes(limits={"max_base_angle_deg": angle})
        return extends(stopped, load, clearance, points, reserve)

    top = design.limits.max_base_angle_deg
    if ok(top):
        return top
    grid = floor + STOPPER_RESOLUTION_DEG * np.arange(
        max(0, math.ceil((top - floor) / STOPPER_RESOLUTION_DEG)))
    if len(grid) == 0 or not ok(float(grid[0])):
        return None
    good, bad = 0, len(grid)  # invariant: grid[good] extends; grid[bad] (or top) does not
    while bad - good > 1:
        mid = (good + bad) // 2
        good, bad = (mid, bad) if ok(float(grid[mid])) else (good, mid)
    return round(float(grid[good]), 6)


def largest_tilt(design: ScissorDesign, load=(0.0, 0.0), clearance: float | None = None,
                 points: int = DEFAULT_POINTS, reserve: float = 0.0,
                 step_deg: float = 5.0) -> float | None:
    """The steepest tilt (deg, at most 90, on a ``step_deg`` grid) along which the design
    extends from its full contracted angle: the extension along a tilted path that keeps the
    whole stroke (the arm then raises its tilt extended). The critical clearance at the
    contracted posture of every tilt is found in one batch; the steepest tilt whose critical
    clearance exceeds the case's is then confirmed by the verdict engine (and the next lower
    ones tried if the torque fails). None when no tilt down to ``step_deg`` extends."""
    from .critical import critical_clearance

    ga = design.joints.clearance if clearance is None else float(clearance)
    q1c, q2c = design.contracted_posture
    half = 0.5 * (q2c - q1c)
    lowest = lowest_tilt_deg(design)
    tilts = np.arange(90.0, 0.0, -step_deg)
    tilts = np.append(tilts[tilts >= lowest], lowest)
    phi = np.radians(tilts)
    values = critical_clearance(design, phi - half, phi + half, np.asarray(load, float))
    stable = [v.kind == "bound" or (v.critical is not None and v.critical > ga) for v in values]
    for tilt, ok in zip(tilts, stable, strict=True):
        if ok and extends(design, load, ga, points, reserve, np.radians(tilt)):
            return float(tilt)
    return None


def lowest_tilt_deg(design: ScissorDesign) -> float:
    """The lowest tilt, deg (on a 0.5 deg grid), at which the contracted posture keeps
    0 < q1 < q2 < 180 deg (the frame's convention; a tilt below it puts base link 1 under
    the horizontal)."""
    q1c, q2c = design.contracted_posture
    return float(math.floor(np.degrees(0.5 * (q2c - q1c)) * 2 + 1) / 2)


def _search_floor(design: ScissorDesign, lowest_deg: float, resolution_deg: float) -> float:
    """The smallest stopper angle :func:`largest_stopper` accepts, deg: ``lowest_deg``, but
    never at or below the extended limit, nor above the design's own contracted limit."""
    floor = design.limits.min_base_angle_deg + resolution_deg
    return max(floor, min(lowest_deg, design.limits.max_base_angle_deg))


def standard_solutions(design: ScissorDesign, load=(0.0, 0.0), stopper_deg: float | None = None,
                       stiffer_section: dict[str, float] | None = None,
                       preloaded_clearance: float = 1e-6,
                       taper: float = 0.2, clearance: float | None = None,
                       points: int = DEFAULT_POINTS, reserve: float = 0.0,
                       tilted: bool = True) -> list[Solution]:
    """The baseline and six fixes: (a) a stopper at ``stopper_deg``, by default the largest
    angle that extends under ``load``, ``clearance``, ``points`` and ``reserve``
    (:func:`largest_stopper`; the lowest angle it tries, 120 deg, if none extends); (b) a stiffer,
    larger section (default 25 x 25 mm tube, 2 mm wall); (c) preloaded bearings
    (``preloaded_clearance``); (d) an assist spring sized by :func:`size_assist_spring`; (e)
    non-uniform segments whose half-links taper by ``taper`` from base to tip at the same total
    length; (f) with ``tilted``, the extension along the steepest tilted path that extends
    (:func:`largest_tilt`), the design unchanged: the arm extends tilted, then raises."""
    if stopper_deg is None:
        best = largest_stopper(design, load, clearance, points, reserve)
        if best is None:  # shown at the lowest angle tried: no stopper down to it helps
            stopper_deg = _search_floor(design, 120.0, 0.5)
            stopper_change = (f"a stopper at {stopper_deg:g}°: no contracted angle down to "
                              f"{stopper_deg:g}° extends")
        else:
            stopper_deg = best
            stopper_change = (f"a stopper at {best:g}°, the largest contracted angle that "
                              "extends (located by continuation, rounded down to 0.01°; bisected on the "
                              "verdict where the continuation stops short)")
    else:
        stopper_change = f"a stopper keeps the base angle below {stopper_deg:g}°"
    section = stiffer_section or {"outer_width": 0.025, "outer_height": 0.025,
                                  "inner_width": 0.021, "inner_height": 0.021}
    n = design.n
    mean = design.half_lengths.mean()
    tapered = mean * (1 + taper / 2 - taper * np.arange(n) / max(n - 1, 1))
    tapered *= design.half_lengths.sum() / tapered.sum()
    out = [
        Solution("baseline", "the design as it is", "-", design),
        Solution("stopper", stopper_change,
                 "stroke", design.with_changes(limits={"max_base_angle_deg": stopper_deg})),
        Solution("stiffer section",
                 f"{section['outer_width'] * 1e3:g}×{section['outer_height'] * 1e3:g} mm tube",
                 "mass", design.with_changes(section=section)),
        Solution("preloaded bearings", f"joint clearance {preloaded_clearance * 1e6:g} µm",
                 "bearing cost, friction",
                 design.with_changes(joints={"clearance": preloaded_clearance})),
        Solution("assist spring", "torsion spring on the base shaft cancelling the gravity "
                 "torque at the contracted posture", "spring, its torque at full extension",
                 design, size_assist_spring(design, load)),
        Solution("tapered segments", f"half-links taper {taper:.0%} from base to tip",
                 "longer base links", design.with_changes(
                     scissor={"segments": n, "half_link_length": [float(v) for v in tapered]})),
    ]
    if tilted:
        tilt = largest_tilt(design, load, clearance, points, reserve)
        if tilt is None:
            low = lowest_tilt_deg(design)
            out.append(Solution(
                "tilted extension", f"no tilt extends: fully contracted, the tilt must stay "
                f"above {low:g}° (0 < q1 < q2 < 180°); shown at {low:g}°", "-", design,
                tilt=np.radians(low)))
        elif tilt == 90.0:
            out.append(Solution("tilted extension", "none needed: the vertical extension "
                                "extends", "-", design, tilt=np.radians(tilt)))
        else:
            out.append(Solution("tilted extension", f"extend along a {tilt:g}° tilt, then raise",
                                "the raise is at full length", design, tilt=np.radians(tilt)))
    return out


def evaluate_solutions(solutions: list[Solution], load=(0.0, 0.0), clearance: float | None = None,
                       points: int = DEFAULT_POINTS, reserve: float = 0.0
                       ) -> list[dict[str, Any]]:
    """One row per solution, all under the same load and clearance (default: the baseline's;
    a solution that changes the clearance keeps its own), judged by the verdict engine
    (:func:`mera.analysis.verdict.assess`), with each one's critical clearance (under ``load``)
    and limit payload multiplier (at its clearance) at its contracted posture."""
    from .critical import critical_clearance, limit_payload

    base = solutions[0].design
    ga_base = base.joints.clearance if clearance is None else float(clearance)
    base_mass = base.total_mass
    rows = []
    for sol in solutions:
        own = sol.design.joints.clearance
        ga = own if own != base.joints.clearance else ga_base
        v = assess(sol.design, load, ga, points, reserve=reserve, assist=sol.assist,
                   tilt=sol.tilt)
        q1c, q2c = sol.design.contracted_posture
        half = 0.5 * (q2c - q1c)
        posture = (sol.tilt - half, sol.tilt + half)
        ga_star = critical_clearance(sol.design, *posture, load)[0]
        lam = limit_payload(sol.design, *posture, load, ga)[0] if np.any(load) else None
        rho_c, rho_e, travel = stroke(sol.design)
        rows.append({
            "name": sol.name, "change": sol.change, "cost": sol.cost,
            "verdict": v.verdict,
            "peak_torque": v.peak_torque,
            "peak_rigid_torque": v.peak_rigid_torque,
            "min_margin_deg": None if v.min_margin is None else float(np.degrees(v.min_margin)),
            "contracted_length": rho_c, "extended_length": rho_e, "stroke": travel,
            "extension_ratio": rho_e / rho_c,
            "mass": sol.design.total_mass,
            "added_mass": round(sol.design.total_mass - base_mass, 12),
            "clearance": ga,
            "spring_stiffness": None if sol.assist is None else sol.assist.stiffness,
            "tilt_deg": float(np.degrees(sol.tilt)),
            "critical_clearance": ga_star.critical,
            "critical_clearance_reason": ga_star.reason,
            "limit_payload": None if lam is None else lam.critical,
        })
    return rows
