"""Design search: the lightest scissor that reaches, carries its payload and extends.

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
    side, wall = TUBES[name]
    inner = side - 2 * wall
    return {"outer_width": side, "outer_height": side, "inner_width": inner, "inner_height": inner}


@dataclass(frozen=True)
class Requirements:
    reach: float  # m, extended length at least this
    payload: float  # kg at the tip
    reserve: float = 0.2  # fraction of the motor's continuous torque kept free
    margin_deg: float = 5.0  # smallest margin to 180 deg along the extension
    clearance: float | None = None  # m, default the base design's


@dataclass(frozen=True)
class Bounds:
    segments: tuple[int, ...] = (6, 7, 8, 9, 10, 11, 12)
    half_link_length: tuple[float, ...] = (0.10, 0.11, 0.12, 0.125, 0.13, 0.14, 0.15)
    tubes: tuple[str, ...] = tuple(TUBES)
    #: contracted base-link angle (a stopper), deg: the design variable that moves the lock
    max_base_angle_deg: tuple[float, ...] = (150.0, 155.0, 160.0, 165.0, 170.0)


def candidates(base: ScissorDesign, bounds: Bounds) -> list[ScissorDesign]:
    """Every design of the bounds, lightest first."""
    out = []
    grid = itertools.product(bounds.segments, bounds.half_link_length, bounds.tubes,
                             bounds.max_base_angle_deg)
    for n, half_length, tube, angle in grid:
        out.append(base.with_changes(
            name=f"{base.name}-n{n}-l{half_length * 1e3:g}mm-{tube}-{angle:g}deg",
            scissor={"segments": n, "half_link_length": half_length},
            section=tube_section(tube),
            limits={"max_base_angle_deg": angle},
        ))
    # lightest first; at equal mass the longest stroke (largest contracted angle) first
    return sorted(out, key=lambda d: (round(d.total_mass, 9), -d.limits.max_base_angle_deg))


def check(design: ScissorDesign, req: Requirements, points: int = 9) -> dict[str, Any]:
    """Every constraint of ``req`` for one design: reach first (cheap), then the verdict."""
    _, extended, _ = stroke(design)
    result = {"design": design.name, "mass": design.total_mass, "reach": extended,
              "reach_ok": extended >= req.reach}
    if not result["reach_ok"]:
        result.update(feasible=False, failed="reach")
        return result
    load = (0.0, -req.payload * GRAVITY)
    run = simulate_extensions(design, [load], req.clearance, points)[0]
    v = judge(run, req.reserve)
    margin = None if v.min_margin is None else float(np.degrees(v.min_margin))
    result.update(verdict=v.verdict, peak_torque=v.peak_torque, allowed_torque=v.allowed_torque,
                  min_margin_deg=margin)
    if v.verdict != "extends":
        result.update(feasible=False, failed=v.verdict)
    elif margin is None or margin < req.margin_deg:
        result.update(feasible=False, failed="margin")
    else:
        result.update(feasible=True, failed=None)
    return result


def search(base: ScissorDesign, req: Requirements, bounds: Bounds = Bounds(),
           points: int = 9, confirm_points: int = 25, progress: bool = False) -> dict[str, Any]:
    """The lightest feasible design (or None), with every lighter candidate's failed check.

    Candidates are screened on a ``points``-posture extension path; a candidate that passes is
    confirmed on a ``confirm_points`` path before it is accepted.
    """
    from tqdm import tqdm

    tried = []
    best = None
    pool = candidates(base, bounds)
    for design in tqdm(pool, desc="search", unit="design", disable=not progress, leave=False):
        result = check(design, req, points)
        if result["feasible"] and confirm_points > points:
            result = check(design, req, confirm_points)
        tried.append(result)
        if result["feasible"]:
            best = design
            break
    return {"best": best, "best_check": tried[-1] if best else None, "tried": tried,
            "candidates": len(pool)}
