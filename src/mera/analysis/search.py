"""Design search: the lightest scissor that reaches, carries its payload and extends.

With a safety factor in the requirements (``mera search``'s default), a candidate must also be
strong enough (:mod:`mera.strength`); the catalogue varies the tube only, so the pins and
bearings are the base design's.

Candidates are every combination of a segment count, a half-link length and a tube from a
catalogue of standard square aluminium tubes (material, joint parts, motors and angle limits
come from a base design). They are sorted by mass and checked in that order with the same
verdict as ``mera singularity``; the first that passes every constraint is the lightest
feasible design, and every lighter candidate has been shown to violate one.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design import GRAVITY, ScissorDesign
from .verdict import judge, simulate_extensions
from .solutions import stroke

#: Standard square tubes (outer side, wall), m, as sold for aluminium extrusions (EN 755-style
#: sizes); the section dict is built from them.
TUBES: dict[str, tuple[float, float]] = {
    "15x15x1.5": (0.015, 0.0015),
    "20x20x1.5": (0.020, 0.0015),
    "20x20x2": (0.020, 0.002),
    "25x25x1.5": (0.025, 0.0015),
    "25x25x2": (0.025, 0.002),
    "30x30x2": (0.030, 0.002),
    "30x30x3": (0.030, 0.003),
    "40x40x2": (0.040, 0.002),
    "40x40x3": (0.040, 0.003),
}


def tube_section(name: str) -> dict[str, float]:
    """The section of a catalogue tube, as the design's ``[section]`` table takes it.

    Parameters
    ----------
    name : str
        A key of :data:`TUBES`, e.g. "20x20x2" (outer side x side x wall, mm).

    Returns
    -------
    dict of str to float
        ``outer_width``, ``outer_height``, ``inner_width``, ``inner_height``, m.

    Raises
    ------
    KeyError
        If ``name`` is not in the catalogue.

    Examples
    --------
    The paper's prototype tube (section V): 20 mm outside, 16 mm inside:

    >>> from mera.analysis.search import tube_section
    >>> tube_section("20x20x2")
    {'outer_width': 0.02, 'outer_height': 0.02, 'inner_width': 0.016, 'inner_height': 0.016}
    """
    side, wall = TUBES[name]
    inner = side - 2 * wall
    return {"outer_width": side, "outer_height": side, "inner_width": inner, "inner_height": inner}


@dataclass(frozen=True)
class Requirements:
    """What a searched design must do.

    Attributes
    ----------
    reach : float
        Smallest extended length, m.
    payload : float
        Payload at the tip, kg (a force of ``payload`` x :data:`mera.design.GRAVITY`, N).
    reserve : float, default 0.2
        Fraction of the motors' continuous torque kept free.
    margin_deg : float, default 5
        Smallest margin to 180° along the extension, deg.
    clearance : float or None
        Joint clearance Ga, m; default the base design's.
    safety : float or None
        The required safety factor of the strength checks (:mod:`mera.strength`; ``mera
        search`` gives :data:`mera.strength.DEFAULT_SAFETY`); None: the mechanism alone.

    Examples
    --------
    >>> from mera.analysis.search import Requirements
    >>> Requirements(reach=1.9, payload=0.5)  # doctest: +NORMALIZE_WHITESPACE
    Requirements(reach=1.9, payload=0.5, reserve=0.2, margin_deg=5.0, clearance=None,
                 safety=None)
    """

    reach: float  # m, extended length at least this
    payload: float  # kg at the tip
    reserve: float = 0.2  # fraction of the motor's continuous torque kept free
    margin_deg: float = 5.0  # smallest margin to 180 deg along the extension
    clearance: float | None = None  # m, default the base design's
    safety: float | None = None  # the strength checks' safety factor; None: not checked


@dataclass(frozen=True)
class Bounds:
    """The grid of the search: every combination is a candidate.

    Attributes
    ----------
    segments : tuple of int
        Segment counts n.
    half_link_length : tuple of float
        Uniform half-link lengths l, m.
    tubes : tuple of str
        Keys of :data:`TUBES`.
    max_base_angle_deg : tuple of float
        Contracted base-link angles (stoppers), deg: the design variable that moves the lock.

    Examples
    --------
    The default grid: 7 segment counts, 7 lengths, the 9 catalogue tubes and 5 stoppers:

    >>> from mera.analysis.search import Bounds
    >>> b = Bounds()
    >>> len(b.segments) * len(b.half_link_length) * len(b.tubes) * len(b.max_base_angle_deg)
    2205
    """

    segments: tuple[int, ...] = (6, 7, 8, 9, 10, 11, 12)
    half_link_length: tuple[float, ...] = (0.10, 0.11, 0.12, 0.125, 0.13, 0.14, 0.15)
    tubes: tuple[str, ...] = tuple(TUBES)
    #: contracted base-link angle (a stopper), deg: the design variable that moves the lock
    max_base_angle_deg: tuple[float, ...] = (150.0, 155.0, 160.0, 165.0, 170.0)


def candidates(base: ScissorDesign, bounds: Bounds) -> list[ScissorDesign]:
    """Every design of the bounds, lightest first.

    Parameters
    ----------
    base : ScissorDesign
        Gives the material, joint parts, motors and the other limits.
    bounds : Bounds
        The grid.

    Returns
    -------
    list of ScissorDesign
        Sorted by mass; at equal mass the largest contracted angle (longest stroke) first.

    Examples
    --------
    The prototype's geometry has 4 m of tube (2 L) of 144 mm² at 2690 kg/m³ and 16 hinges
    of 21 g (paper section V): 1.549 + 0.336 kg:

    >>> from mera import resolve_design
    >>> from mera.analysis.search import Bounds, candidates
    >>> bounds = Bounds(segments=(8,), half_link_length=(0.125,),
    ...                 tubes=("20x20x2", "25x25x2"), max_base_angle_deg=(160.0, 170.0))
    >>> for d in candidates(resolve_design("iros2019"), bounds):
    ...     print(d.name, f"{d.total_mass:.4f} kg")
    iros2019-n8-l125mm-20x20x2-170deg 1.8854 kg
    iros2019-n8-l125mm-20x20x2-160deg 1.8854 kg
    iros2019-n8-l125mm-25x25x2-170deg 2.3158 kg
    iros2019-n8-l125mm-25x25x2-160deg 2.3158 kg
    """
    out = []
    grid = itertools.product(
        bounds.segments, bounds.half_link_length, bounds.tubes, bounds.max_base_angle_deg
    )
    for n, half_length, tube, angle in grid:
        out.append(
            base.with_changes(
                name=f"{base.name}-n{n}-l{half_length * 1e3:g}mm-{tube}-{angle:g}deg",
                scissor={"segments": n, "half_link_length": half_length},
                section=tube_section(tube),
                limits={"max_base_angle_deg": angle},
            )
        )
    # lightest first; at equal mass the longest stroke (largest contracted angle) first
    return sorted(out, key=lambda d: (round(d.total_mass, 9), -d.limits.max_base_angle_deg))


def check(design: ScissorDesign, req: Requirements, points: int = 9) -> dict[str, Any]:
    """Every constraint of ``req`` for one design: reach first (cheap), then the verdict.

    Parameters
    ----------
    design : ScissorDesign
        The candidate.
    req : Requirements
        What it must do.
    points : int, default 9
        Postures of the extension path (:func:`mera.analysis.verdict.simulate_extensions`, the
        nonlinear model).

    Returns
    -------
    dict
        ``design``, ``mass`` (kg), ``reach`` (m), ``reach_ok``, then (when it reaches)
        ``verdict``, ``peak_torque`` and ``allowed_torque`` (N·m), ``min_margin_deg``, the
        strength's ``utilization`` and ``limiting`` part (None when not checked);
        ``feasible`` and ``failed`` (the first failed check or None).

    Examples
    --------
    The prototype reaches 1.97 m but locks under 1 kg:

    >>> from mera import resolve_design
    >>> from mera.analysis.search import Requirements, check
    >>> result = check(resolve_design("iros2019"), Requirements(reach=1.9, payload=1.0),
    ...                points=5)
    >>> result["reach_ok"], result["feasible"], result["failed"]
    (True, False, 'no_equilibrium')
    """
    _, extended, _ = stroke(design)
    result = {
        "design": design.name,
        "mass": design.total_mass,
        "reach": extended,
        "reach_ok": extended >= req.reach,
    }
    if not result["reach_ok"]:
        result.update(feasible=False, failed="reach")
        return result
    load = (0.0, -req.payload * GRAVITY)
    run = simulate_extensions(design, [load], req.clearance, points)[0]
    v = judge(run, req.reserve, safety=req.safety)
    margin = None if v.min_margin is None else float(np.degrees(v.min_margin))
    strength = v.strength or {}
    result.update(
        verdict=v.verdict,
        peak_torque=v.peak_torque,
        allowed_torque=v.allowed_torque,
        min_margin_deg=margin,
        utilization=strength.get("utilization"),
        limiting=strength.get("limiting"),
    )
    if v.verdict != "extends":
        result.update(feasible=False, failed=v.verdict)
    elif margin is None or margin < req.margin_deg:
        result.update(feasible=False, failed="margin")
    else:
        result.update(feasible=True, failed=None)
    return result


def search(
    base: ScissorDesign,
    req: Requirements,
    bounds: Bounds = Bounds(),
    points: int = 9,
    confirm_points: int = 25,
    progress: bool = False,
) -> dict[str, Any]:
    """The lightest feasible design (or None), with every lighter candidate's failed check.

    Candidates are screened on a ``points``-posture extension path; a candidate that passes is
    confirmed on a ``confirm_points`` path before it is accepted.

    Parameters
    ----------
    base : ScissorDesign
        Gives the material, joint parts, motors and the other limits.
    req : Requirements
        What the design must do.
    bounds : Bounds, optional
        The grid; default :class:`Bounds`' own.
    points : int, default 9
        Postures of the screening verdict.
    confirm_points : int, default 25
        Postures of the confirming verdict.
    progress : bool, default False
        Say what runs on standard error (:mod:`mera.compute.progress`).

    Returns
    -------
    dict
        ``best`` (ScissorDesign or None), ``best_check`` (its :func:`check`), ``tried`` (every
        checked candidate, lightest first) and ``candidates`` (their number).

    Examples
    --------
    0.5 kg is just over the prototype's limit payload at 170° (0.499 kg, located by
    continuation, :func:`mera.analysis.critical.limit_payload`), so the lightest design that
    carries it is the same arm with a stopper at 160°:

    >>> from mera import resolve_design
    >>> from mera.analysis.search import Bounds, Requirements, search
    >>> bounds = Bounds(segments=(8,), half_link_length=(0.125,),
    ...                 tubes=("20x20x2", "25x25x2"), max_base_angle_deg=(160.0, 170.0))
    >>> found = search(resolve_design("iros2019"), Requirements(reach=1.9, payload=0.5),
    ...                bounds, points=5, confirm_points=9)
    >>> found["best"].name
    'iros2019-n8-l125mm-20x20x2-160deg'
    >>> [(t["design"], t["failed"]) for t in found["tried"]]  # doctest: +NORMALIZE_WHITESPACE
    [('iros2019-n8-l125mm-20x20x2-170deg', 'no_equilibrium'),
     ('iros2019-n8-l125mm-20x20x2-160deg', None)]
    """
    from ..compute.progress import Progress

    tried = []
    best = None
    pool = candidates(base, bounds)
    work = Progress("search", progress)
    for design in work.iterate(pool, "candidates, lightest first", unit="design"):
        result = check(design, req, points)
        if result["feasible"] and confirm_points > points:
            result = check(design, req, confirm_points)
        tried.append(result)
        if result["feasible"]:
            best = design
            break
    return {
        "best": best,
        "best_check": tried[-1] if best else None,
        "tried": tried,
        "candidates": len(pool),
    }
