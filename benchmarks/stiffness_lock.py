"""Evidence for docs/model.md, "The lock at high stiffness" (issue 12): the nonlinear model's
verdict at the prototype's contracted posture (self-weight only) against Young's modulus E,
for several joint clearances. Idealised designs (E beyond the plausible range) are built with
``with_changes(idealised=True)``. Run: ``PYTHONPATH=src python benchmarks/stiffness_lock.py``
(about 10 s)."""

from __future__ import annotations

import numpy as np

from mera.deformation.nonlinear import deform_nonlinear
from mera.design import resolve_design

MODULI = (1e10, 6.86e10, 2e11, 6e11, 1.2e12, 3e12, 5e12, 1e13, 1e14, 1e15, 1e16, 3e17)
CLEARANCES = (0.0, 2e-6, 10e-6, 20e-6)


def main() -> None:
    proto = resolve_design("iros2019")
    q1, q2 = proto.contracted_posture
    print(
        "smallest margin to 180 deg at the contracted posture (deg); LOCK: no equilibrium;"
        " tau1 in N m"
    )
    print("Ga (um)  " + "  ".join(f"{e:>9.3g}" for e in MODULI))
    for ga in CLEARANCES:
        cells = []
        for E in MODULI:
            d = proto.with_changes(idealised=True, material={"youngs_modulus": E})
            r = deform_nonlinear(d, q1, q2, np.zeros(2), clearance=ga)
            margin = 180 - np.degrees(np.asarray(r.opening_angle))
            cells.append(
                f"{np.min(margin):6.3f}/{float(np.asarray(r.motor_torque)[0]):.2f}"
                if bool(r.closed)
                else "     LOCK"
            )
        print(f"{ga * 1e6:7.1f}  " + "  ".join(f"{c:>9}" for c in cells))


if __name__ == "__main__":
    main()
