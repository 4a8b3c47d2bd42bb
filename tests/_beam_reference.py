"""An Euler-Bernoulli beam solved by finite elements, as a reference for the paper's bending
formulas (eqs. 17-18) that does not restate them.

Straight beam on the x axis, cubic Hermite elements (deflection w and slope per node), which
are exact at the nodes for point loads; supports and loads sit on nodes.
"""

from __future__ import annotations

import numpy as np


def beam_deflection(nodes, bending_stiffness: float, pinned=(), clamped=(), loads=None):
    """Deflections w (m) at ``nodes`` (m, increasing) of a beam with E I = ``bending_stiffness``
    (N m^2), w = 0 at the ``pinned`` node indices, w = slope = 0 at the ``clamped`` ones, under
    ``loads`` {node index: transverse force, N}."""
    x = np.asarray(nodes, dtype=float)
    k = np.zeros((2 * len(x), 2 * len(x)))
    for i, h in enumerate(np.diff(x)):
        ke = (
            bending_stiffness
            / h**3
            * np.array(
                [
                    [12, 6 * h, -12, 6 * h],
                    [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                    [-12, -6 * h, 12, -6 * h],
                    [6 * h, 2 * h * h, -6 * h, 4 * h * h],
                ]
            )
        )
        k[2 * i : 2 * i + 4, 2 * i : 2 * i + 4] += ke
    f = np.zeros(2 * len(x))
    for i, force in (loads or {}).items():
        f[2 * i] += force
    fixed = {2 * i for i in pinned} | {2 * i for i in clamped} | {2 * i + 1 for i in clamped}
    free = [d for d in range(2 * len(x)) if d not in fixed]
    u = np.zeros(2 * len(x))
    u[free] = np.linalg.solve(k[np.ix_(free, free)], f[free])
    return u[0::2]


def overhang_tip_compliance(
    span: float, overhang: float, bending_stiffness: float, elements: int = 6
) -> float:
    """Deflection per unit load (m/N) at the free end of a beam on pin supports ``span`` apart
    that overhangs the second support by ``overhang``, loaded at that end."""
    x = np.linspace(0.0, span, elements + 1)
    if overhang > 0:  # else the load sits on the support
        x = np.concatenate([x, span + np.linspace(0.0, overhang, elements + 1)[1:]])
    last = len(x) - 1
    return float(
        beam_deflection(x, bending_stiffness, pinned=(0, elements), loads={last: 1.0})[last]
    )


def cantilever_tip_compliance(length: float, bending_stiffness: float, elements: int = 6) -> float:
    """Deflection per unit load (m/N) at the free end of a cantilever loaded there."""
    x = np.linspace(0.0, length, elements + 1)
    return float(
        beam_deflection(x, bending_stiffness, clamped=(0,), loads={elements: 1.0})[elements]
    )
