"""Make src/mera/examples/measurements_synthetic.csv (package data): SYNTHETIC measurements
of the prototype, made by mera's own nonlinear model with known parameters and noise (not a
real arm).

    python examples/make_measurements_synthetic.py [--out FILE (default: that CSV)]

The true design is the built-in `iros2019` with the parameters of TRUE below changed; 30
postures with the base angle uniform in 40-150 deg and the tilt in 60-120 deg, each with a
payload of 0, 0.5 or 1 kg; the tip C_8 and the joint D3 measured with Gaussian noise of
sigma = 0.1 mm on every coordinate. Calibrating `iros2019` against it must recover TRUE within
the reported 95 % intervals (tests/test_calibration.py checks it):

    mera calibrate --design iros2019 --data src/mera/examples/measurements_synthetic.csv \
        --fit clearance,youngs_modulus,mass_outer,q1_offset,q2_offset
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from mera.calibration import apply_parameters, format_measurements
from mera.calibration.synthetic import random_postures, synthesize
from mera.design import resolve_design
from mera.present.output import write_text_atomic

START = "iros2019"
TRUE = {
    "clearance": 13e-6,  # m (the preset: 10 um)
    "youngs_modulus": 65e9,  # Pa (the preset: 68.6 GPa)
    "mass_outer": 0.024,  # kg (the preset: 21 g)
    "q1_offset": 0.06,  # deg (the preset: 0)
    "q2_offset": -0.04,  # deg
}
ROWS = 30
SIGMA = 1e-4  # m
POINTS = ("tip", "D3")
SEED = 15


def make() -> str:
    rng = np.random.default_rng(SEED)
    true = apply_parameters(resolve_design(START), TRUE)
    q1, q2, load = random_postures(true, ROWS, rng)
    data = synthesize(true, q1, q2, load, SIGMA, rng, points=POINTS, model="nonlinear")
    stated = ", ".join(f"{k} = {v:g}" for k, v in TRUE.items())
    comments = [
        "SYNTHETIC DATA, not measured on a real arm.",
        "Made by examples/make_measurements_synthetic.py with mera's nonlinear model",
        f"(deform_nonlinear) from the {START} design with {stated}",
        "(SI units; offsets in deg: base link i stands at reading q{i}_deg + offset).",
        f"{ROWS} postures: base angle 40-150 deg, tilt 60-120 deg, payload 0 / 0.5 / 1 kg;",
        f"tip and D3 with Gaussian noise sigma = {SIGMA * 1e3:g} mm on each coordinate, "
        f"seed {SEED}.",
        "Columns: docs/calibration.md.",
    ]
    return format_measurements(data, comments)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=Path(__file__).resolve().parents[1]
        / "src"
        / "mera"
        / "examples"
        / "measurements_synthetic.csv",
    )
    args = parser.parse_args()
    write_text_atomic(args.out, make())
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
