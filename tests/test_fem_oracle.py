"""The OpenSeesPy FEM oracle against rigid-body statics (validation ladder, step 4).

The frame is statically determinate, so the LINEAR FEM's reactions, motor torques and pin
forces must equal :func:`mera.statics.solve_statics` whatever the stiffness: any mismatch
beyond round-off is a bug in one of the two.

Skipped when openseespy cannot be imported, unless ``MERA_REQUIRE_FEM=1`` (then it fails).
"""

from __future__ import annotations


import numpy as np
import pytest

from conftest import require_opensees

require_opensees(module=True)  # before the oracle, which imports OpenSeesPy

from mera.design import resolve_design  # noqa: E402
from _opensees_oracle import build_and_solve  # noqa: E402
from mera.statics import solve_statics  # noqa: E402

pytestmark = pytest.mark.fem

QUANTITIES = ("motor_torque", "reaction_O", "force_D", "force_E", "force_C")
POSTURES_DEG = {
    "contracted": (5.0, 175.0),
    "open": (30.0, 150.0),
    "tilted": (20.0, 100.0),
    "extended": (60.0, 120.0),
}
LOADS = {"none": (0.0, 0.0), "payload": (0.0, -9.8), "oblique": (3.0, -2.0)}
RTOL = 1e-6


def _designs():
    base = resolve_design("iros2019")
    nonuniform = base.with_changes(
        scissor={"segments": 4, "half_link_length": [0.1, 0.15, 0.12, 0.2]}
    )
    return {
        "iros2019": base,
        "nonuniform": nonuniform,
        # joint parts at the crossing and tip pins too: checks where the FEM puts them
        "nonuniform-pin-masses": nonuniform.with_changes(
            joints={"mass_center": 0.03, "mass_tip": 0.05}
        ),
        "n1": base.with_changes(scissor={"segments": 1, "half_link_length": 0.3}),
    }


DESIGNS = _designs()


def assert_matches(actual, expected, name, rtol=RTOL):
    """|actual - expected| <= rtol * max|expected| over the whole array (N or N m)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, name
    scale = max(float(np.max(np.abs(expected))), 1e-12)
    error = float(np.max(np.abs(actual - expected)))
    assert error <= rtol * scale, f"{name}: max error {error:.3g} vs scale {scale:.3g}"


@pytest.mark.parametrize("design_name", DESIGNS)
@pytest.mark.parametrize("posture", POSTURES_DEG.values(), ids=POSTURES_DEG.keys())
@pytest.mark.parametrize("load", LOADS.values(), ids=LOADS.keys())
def test_linear_fem_equals_statics(design_name, posture, load):
    design = DESIGNS[design_name]
    q1, q2 = np.radians(posture)
    fem = build_and_solve(design, q1, q2, load)
    ref = solve_statics(design, q1, q2, load)
    for name in QUANTITIES:
        assert_matches(getattr(fem, name), getattr(ref, name), name)


def test_iros2019_contracted_torques_are_the_papers():
    fem = build_and_solve(resolve_design("iros2019"), np.radians(5), np.radians(175))
    np.testing.assert_allclose(fem.motor_torque, [9.2, -9.2], atol=0.05)


def test_displacement_report():
    design = DESIGNS["nonuniform"]
    fem = build_and_solve(design, np.radians(20), np.radians(100), (3.0, -2.0))
    n = design.n
    expected = {"O"} | {f"{p}{k}" for p in "DE" for k in range(n)}
    expected |= {f"C{k}" for k in range(1, n + 1)}
    assert set(fem.displacements) == expected
    assert np.all(fem.displacements["O"] == 0.0)
    np.testing.assert_array_equal(fem.tip_displacement, fem.displacements[f"C{n}"])
    assert fem.tip_displacement[1] < 0  # sags under gravity and a downward load


def test_pin_forces_do_not_depend_on_pin_stiffness():
    design = DESIGNS["iros2019"]
    q1, q2 = np.radians(30), np.radians(150)
    soft = build_and_solve(design, q1, q2, (3.0, -2.0), pin_stiffness_factor=1e3)
    stiff = build_and_solve(design, q1, q2, (3.0, -2.0), pin_stiffness_factor=1e8)
    for name in QUANTITIES:
        assert_matches(getattr(soft, name), getattr(stiff, name), name, rtol=1e-9)
    # the pins' compliance only moves the tip a little
    np.testing.assert_allclose(soft.tip_displacement, stiff.tip_displacement, rtol=1e-3)


@pytest.mark.parametrize("self_weight", ["element", "nodal"])
def test_corotational_approaches_linear_for_small_loads(self_weight):
    # 1e4 times stiffer: displacements 1e4 times smaller, geometric effects negligible
    design = resolve_design("iros2019")
    stiff = design.with_changes(
        idealised=True,  # beyond the plausible E, as an idealisation
        material={"youngs_modulus": 1e4 * design.material.youngs_modulus},
    )
    q1, q2 = np.radians(5), np.radians(175)
    load = (0.0, -9.8)
    linear = build_and_solve(stiff, q1, q2, load, self_weight=self_weight)
    corot = build_and_solve(
        stiff, q1, q2, load, corotational=True, steps=2, self_weight=self_weight
    )
    for name in QUANTITIES:
        assert_matches(getattr(corot, name), getattr(linear, name), name, rtol=1e-3)
    for joint, u in linear.displacements.items():
        scale = np.max(np.abs(linear.tip_displacement))
        np.testing.assert_allclose(corot.displacements[joint], u, rtol=0, atol=1e-3 * scale)

    # ... while on the real design the contracted posture is markedly nonlinear
    soft_linear = build_and_solve(design, q1, q2, load, self_weight=self_weight)
    soft_corot = build_and_solve(
        design, q1, q2, load, corotational=True, steps=10, self_weight=self_weight
    )
    assert abs(soft_corot.tip_displacement[1]) > 1.2 * abs(soft_linear.tip_displacement[1])
