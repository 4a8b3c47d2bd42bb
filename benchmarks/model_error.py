"""Tip deflection of the paper model and the nonlinear model against OpenSeesPy (linear and
corotational), iros2019 preset, Ga = 0: the measured model error quoted in docs/model.md.

    python benchmarks/model_error.py
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from mera.deformation import deform_paper
from mera.deformation.nonlinear import deform_nonlinear
from mera.design import resolve_design

# the FEM oracle is a test helper, not part of the package
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from _opensees_oracle import build_and_solve  # noqa: E402


def main() -> None:
    d = resolve_design("iros2019")
    print(
        "| q1, q2 (deg) | load (N) | paper dy (mm) | FEM linear dy (mm) | nonlinear dy (mm) "
        "| FEM corot. dy (mm) | τ1 rigid | τ1 nonlinear | τ1 FEM corot. |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for q1d, q2d in [(5, 175), (10, 170), (20, 160), (45, 135), (75, 105)]:
        for W in [(0.0, 0.0), (0.0, -9.8)]:
            q1, q2 = math.radians(q1d), math.radians(q2d)
            paper = deform_paper(d, q1, q2, W, clearance=0.0)
            lin = build_and_solve(d, q1, q2, W, corotational=False)
            cor = build_and_solve(d, q1, q2, W, corotational=True, steps=20, self_weight="nodal")
            nl = deform_nonlinear(d, q1, q2, W, clearance=0.0)
            print(
                f"| {q1d}, {q2d} | {W[1]:g} | {paper.tip_displacement[1] * 1e3:.3f} | "
                f"{lin.tip_displacement[1] * 1e3:.3f} | {nl.tip_displacement[1] * 1e3:.3f} | "
                f"{cor.tip_displacement[1] * 1e3:.3f} | {paper.motor_torque[0]:.3f} | "
                f"{nl.motor_torque[0]:.3f} | {cor.motor_torque[0]:.3f} |"
            )


if __name__ == "__main__":
    np.set_printoptions(precision=4)
    main()
