"""Named designs, as plain dicts in the TOML layout (validated when resolved).

``iros2019`` is the prototype of section V of Teshigawara & Asada (IROS 2019): Al 6063-T5,
a 20 x 20 mm square tube with a 16 x 16 mm bore, n = 8 segments of 125 mm half-links
(L = 2.0 m), 21 g joint parts, contracted at q1 = 5 deg, q2 = 175 deg, 22 N m motors.

Placement of the 21 g joint parts: the paper lists "joint parts weight 21 g" without saying
which joints carry them. Only one placement reproduces both published torques at the
contracted posture (9.2 N m without payload, 19 N m with 9.8 N): one 21 g part at every outer
hinge D_k and E_k (2n = 16 parts) and none at the crossing pins C_k or the tip pin C_n:
9.21 N m and 18.97 N m. The other placements are tabulated in docs/model.md
(``mera design placements`` recomputes them).
"""

from __future__ import annotations

from typing import Any

IROS2019: dict[str, Any] = {
    "name": "iros2019",
    "scissor": {"segments": 8, "half_link_length": 0.125},
    "section": {
        "outer_width": 0.020,
        "outer_height": 0.020,
        "inner_width": 0.016,
        "inner_height": 0.016,
    },
    "material": {"density": 2690.0, "youngs_modulus": 68.6e9},
    "joints": {
        "mass_outer": 0.021,
        "mass_center": 0.0,
        "mass_tip": 0.0,
        # The paper's bearing data sheet: 5-10 um radial internal clearance.
        "clearance": 10e-6,
    },
    "motors": {"continuous_torque": 22.0},
    "limits": {
        "max_base_angle_deg": 170.0,
        "min_base_angle_deg": 20.0,
        "min_tilt_deg": 0.0,
        "max_tilt_deg": 180.0,
    },
}

#: Every built-in design by name.
PRESETS: dict[str, dict[str, Any]] = {"iros2019": IROS2019}
