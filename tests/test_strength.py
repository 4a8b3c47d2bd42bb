"""The strength checks (:mod:`mera.strength`, issue 22) against independent routes.

* The member forces and moments are checked against the OpenSees oracle, a linear frame at
  Ga = 0, within 0.5 %. The rigid and paper models' are checked directly; the nonlinear
  model's on a frame stiff enough to stay linear, and on the real frame against the
  corotational oracle.
* The pin, wall and bearing stresses are checked against their closed forms, with the force
  taken from the FEM.
* The base link's largest moment is checked to be the motor torque, for every model.
* Euler's and Johnson's buckling loads are checked by hand, and for their meeting at the
  transition slenderness.
* The worst over the path is checked to be never below any posture on it, and to converge with
  the points.
* The CLI's JSON is checked to equal the library's, a bad input to give one ``error:`` line,
  and the verdict's precedence to hold.

The FEM tests are marked ``fem`` and skip without openseespy (unless ``MERA_REQUIRE_FEM=1``).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import assert_user_error, requires_fem_mark, run_cli
from mera.analysis.strength import strength_along
from mera.analysis.verdict import VERDICTS, judge, simulate_extension
from mera.design import design_from_dict, resolve_design
from mera.errors import DesignError
from mera.strength import (
    DEFAULT_SAFETY,
    check_strength,
    critical_loads,
    evaluate_strength,
    member_forces,
    missing_data,
)

requires_fem = requires_fem_mark()  # (conftest: skip, or fail under MERA_REQUIRE_FEM=1)

PROTO = resolve_design("iros2019")
NONUNIFORM = PROTO.with_changes(
    scissor={"segments": 4, "half_link_length": [0.1, 0.15, 0.12, 0.2]},
    joints={"mass_center": 0.03, "mass_tip": 0.05},
)
POSTURES_DEG = {"contracted": (5.0, 175.0), "open": (30.0, 150.0), "tilted": (20.0, 100.0)}
LOADS = {"none": (0.0, 0.0), "payload": (0.0, -9.8), "oblique": (3.0, -2.0)}
RTOL = 5e-3  # the brief's 0.5 %
#: the prototype's section given as explicit A and I (a whole [section] table)
EXPLICIT = {"area": 144e-6, "second_moment": 7872e-12}


def with_section(design, section):
    """``design`` with its whole ``[section]`` table replaced."""
    data = design.to_dict()
    data["section"] = section
    return design_from_dict(data)


def fem(design, q1, q2, load, **kwargs):
    from _opensees_oracle import build_and_solve

    return build_and_solve(design, q1, q2, load, **kwargs)


def assert_close(actual, expected, what, rtol=RTOL):
    """|actual - expected| <= rtol * max |expected| over the whole array."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    scale = max(float(np.max(np.abs(expected))), 1e-12)
    error = float(np.max(np.abs(actual - expected)))
    assert error <= rtol * scale, f"{what}: error {error:.3g} against {scale:.3g}"


def assert_members_match(forces, ref, index=(), rtol=RTOL):
    """Every link's moments at its joints, axial forces at its portions' ends, and every
    joint's force on its forward link, against the oracle's."""
    moments, axials = [], []
    mine_m, mine_a = [], []
    for i, name in enumerate(forces.links):
        expected = ref.link_forces[name]
        joints, portions = len(expected["moment"]), len(expected["axial"])
        moments.append(expected["moment"])
        axials.append(expected["axial"].ravel())
        mine_m.append(np.asarray(forces.moment)[index + (i, slice(0, joints))])
        mine_a.append(np.asarray(forces.axial)[index + (i, slice(0, portions))].ravel())
    assert_close(np.concatenate(mine_m), np.concatenate(moments), "moments", rtol)
    assert_close(np.concatenate(mine_a), np.concatenate(axials), "axial forces", rtol)
    # the joint forces on the forward links: D_k, E_k on a_{k+1}, b_{k+1}; C_k on b_k
    n = len(ref.force_D)
    by_pin = {f"D{k}": ref.force_D[k] for k in range(n)}
    by_pin |= {f"E{k}": ref.force_E[k] for k in range(n)}
    by_pin |= {f"C{k}": ref.force_C[k - 1] for k in range(1, n + 1)}
    by_pin |= {"O1": ref.reaction_O[0], "O2": ref.reaction_O[1]}
    got = np.asarray(forces.joint_force)[index + (slice(None), 1)]
    expected = np.array([by_pin[name] for name in forces.pins])
    assert_close(got, expected, "joint forces", rtol)


# ---- 1. member forces against the OpenSees oracle -----------------------------------------------
@pytest.mark.fem
@requires_fem
@pytest.mark.parametrize("design", [PROTO, NONUNIFORM], ids=["iros2019", "nonuniform"])
@pytest.mark.parametrize("posture", POSTURES_DEG.values(), ids=POSTURES_DEG.keys())
@pytest.mark.parametrize("load", LOADS.values(), ids=LOADS.keys())
def test_rigid_and_paper_member_forces_are_the_linear_fems(design, posture, load):
    q1, q2 = np.radians(posture)
    ref = fem(design, q1, q2, load)
    for model in ("rigid", "paper"):
        forces = member_forces(design, q1, q2, load, model=model)
        assert forces.model == model
        assert_members_match(forces, ref, rtol=1e-6)  # exact statics: round-off only


@pytest.mark.fem
@requires_fem
def test_nonlinear_member_forces_are_the_linear_fems_on_a_stiff_frame():
    """10^4 times stiffer, the deformed frame stays linear: its member forces (read off the
    corotational elements at Ga = 0) are the linear FEM's. The self-weight is lumped at the
    joints, as the frame lumps it, so that both carry the same loads."""
    stiff = PROTO.with_changes(
        idealised=True, material={"youngs_modulus": 1e4 * PROTO.material.youngs_modulus}
    )
    q1, q2 = np.radians(np.array([p for p in POSTURES_DEG.values()])).T
    for load in LOADS.values():
        forces = member_forces(stiff, q1, q2, load, model="nonlinear", clearance=0.0)
        assert forces.solved.all()
        for i in range(len(q1)):
            ref = fem(stiff, q1[i], q2[i], load, self_weight="nodal", elements_per_half=4)
            assert_members_match(forces, ref, (i,))


@pytest.mark.fem
@requires_fem
@pytest.mark.parametrize("posture", POSTURES_DEG.values(), ids=POSTURES_DEG.keys())
def test_nonlinear_member_forces_follow_the_corotational_fem(posture):
    """On the real prototype the deformed frame is markedly nonlinear contracted (its holding
    torque is 4 % above the rigid one): its member forces follow the corotational FEM's to the
    1 % its torques are checked to (tests/test_nonlinear.py)."""
    q1, q2 = np.radians(posture)
    ref = fem(PROTO, q1, q2, (0.0, -4.9), corotational=True, steps=20, self_weight="nodal")
    forces = member_forces(PROTO, q1, q2, (0.0, -4.9), model="nonlinear", clearance=0.0)
    assert_members_match(forces, ref, rtol=0.01)
    rigid = member_forces(PROTO, q1, q2, (0.0, -4.9))
    if posture == POSTURES_DEG["contracted"]:  # and there it is not the rigid statics'
        assert abs(forces.max_moment[0] - rigid.max_moment[0]) > 0.03 * rigid.max_moment[0]


# ---- 2. the pins, walls and bearings against their closed forms ---------------------------------
@pytest.mark.fem
@requires_fem
def test_pin_stresses_are_the_closed_forms_of_the_fems_force():
    """C1 of the prototype, contracted, under its own weight: F from the FEM; double shear
    F / (2 pi d^2 / 4) with d = 8 mm, the wall's F / (d t) with t = 2 mm, F / C0 with
    C0 = 700 N (the preset's assumed pin and bearing)."""
    q1, q2 = np.radians(POSTURES_DEG["contracted"])
    ref = fem(PROTO, q1, q2, (0.0, 0.0))
    F = float(np.linalg.norm(ref.force_C[0]))  # b1 from a1 at C1 (no part at C1: a1 the same)
    assert F == pytest.approx(1300, abs=1)  # the 1.30 kN
    r = check_strength(PROTO, member_forces(PROTO, q1, q2))
    i = r.forces.pins.index("C1")
    assert r.pin_force[i] == pytest.approx(F, rel=1e-6)
    assert r.shear_stress[i] == pytest.approx(F / (2 * math.pi * 0.008**2 / 4), rel=1e-6)
    assert r.bearing_stress[i] == pytest.approx(F / (0.008 * 0.002), rel=1e-6)
    assert r.bearing_utilization[i] == pytest.approx(F / 700.0, rel=1e-6)
    assert r.shear_utilization[i] == pytest.approx(
        F / (2 * math.pi * 0.008**2 / 4) / (640e6 / math.sqrt(3)), rel=1e-6
    )
    assert r.wall_utilization[i] == pytest.approx(F / (0.008 * 0.002) / 110e6, rel=1e-6)


def test_round_numbers_through_every_closed_form():
    """A pin of 1 mm^2 per shear plane (d = 2 / sqrt(pi) mm) through a 1 mm wall: a joint
    force of F N shears it at F / 2 MPa and bears on the wall at F / d MPa; the bearing's
    ratings of 1000 and 2000 N are used at F / 1000."""
    d = 2e-3 / math.sqrt(math.pi)
    design = PROTO.with_changes(
        section={"outer_width": 0.02, "inner_width": 0.018},
        joints={
            "pin_diameter": d,
            "bearing_static_rating": 1000.0,
            "bearing_dynamic_rating": 2000.0,
        },
    )
    r = evaluate_strength(design, *design.contracted_posture, model="rigid")
    F = r.pin_force
    np.testing.assert_allclose(r.shear_stress, F / 2 * 1e6, rtol=1e-12)
    np.testing.assert_allclose(r.bearing_stress, F / d / 1e-3, rtol=1e-12)
    np.testing.assert_allclose(r.bearing_utilization, F / 1000.0, rtol=1e-12)


def test_the_fibre_stress_of_the_base_link_is_its_moment_and_force_by_hand():
    """Base link 1 of the prototype, contracted, 1 kg: |N|/A + |M| c/I with the FEM-checked
    18.97 N m and 1575 N, A = 144 mm^2, I = 7872 mm^4, c = 10 mm."""
    r = evaluate_strength(PROTO, *PROTO.contracted_posture, (0.0, -9.8), model="rigid")
    f = r.forces
    N = float(np.abs(f.axial[0]).max())
    M = float(f.max_moment[0])
    assert M == pytest.approx(18.97, abs=0.005) and N == pytest.approx(1575.3, abs=0.1)
    assert r.member_stress[0] == pytest.approx(N / 144e-6 + M * 0.010 / 7872e-12, rel=1e-9)
    assert r.member_utilization[0] == pytest.approx(r.member_stress[0] / 110e6, rel=1e-12)


# ---- 3. the base link's largest moment is the motor torque, for every model ---------------------
@pytest.mark.parametrize("model", ["rigid", "paper", "nonlinear"])
@pytest.mark.parametrize("clearance", [0.0, 10e-6])
def test_base_links_largest_moment_is_the_motor_torque(model, clearance):
    delta = np.radians([170.0, 150.0, 90.0, 30.0])
    q1, q2 = np.pi / 2 - delta / 2, np.pi / 2 + delta / 2
    for load in ((0.0, 0.0), (0.0, -4.0), (2.0, -3.0)):
        forces = member_forces(PROTO, q1, q2, load, model=model, clearance=clearance)
        ok = forces.solved
        assert ok.sum() >= 3
        if model == "nonlinear":
            torque = simulate_torque(q1[ok], q2[ok], load, clearance)
        else:
            from mera.statics import motor_torques

            torque = motor_torques(PROTO, q1[ok], q2[ok], load)
        np.testing.assert_allclose(forces.max_moment[ok, :2], np.abs(torque), rtol=1e-9)


def simulate_torque(q1, q2, load, clearance):
    """The nonlinear model's holding torque, from its own entry point."""
    from mera.deformation.nonlinear import deform_nonlinear

    return deform_nonlinear(PROTO, q1, q2, load, clearance).motor_torque


def test_each_link_is_in_moment_equilibrium():
    """A pinned end carries no moment: the moment built up from a link's lower end vanishes
    at its upper end (rigid statics, any posture and load)."""
    rng = np.random.default_rng(3)
    delta = rng.uniform(0.3, 2.9, 20)
    tilt = rng.uniform(1.2, 1.9, 20)
    f = member_forces(NONUNIFORM, tilt - delta / 2, tilt + delta / 2, (1.0, -5.0))
    scale = np.abs(f.moment).max()
    assert np.abs(f.moment[:, 2:, 0]).max() < 1e-12 * scale  # the lower ends, pinned
    assert np.abs(f.moment[:, :, 2]).max() < 1e-11 * scale  # the upper ends


# ---- 4. buckling by hand -------------------------------------------------------------------------
def test_euler_above_the_transition_and_johnson_below_it_meet_there():
    """The prototype's tube: E = 68.6 GPa, sy = 110 MPa, I_out = 7872 mm^4, A = 144 mm^2, so
    r = 7.394 mm and the transition slenderness sqrt(2 pi^2 E / sy) = 110.9. Links of half
    the transition length or twice it: Johnson's parabola, then Euler's."""
    E, sy, inertia, area = 68.6e9, 110e6, 7872e-12, 144e-6
    r = math.sqrt(inertia / area)
    transition = math.sqrt(2 * math.pi**2 * E / sy)
    for factor in (0.5, 2.0):
        length = factor * transition * r  # one link of a one-segment scissor: l_1 = length
        design = PROTO.with_changes(scissor={"segments": 1, "half_link_length": length})
        load, effective = critical_loads(design)
        assert effective[2] == pytest.approx(length, rel=1e-12)  # a1, pin to pin
        if factor < 1:
            expected = area * sy * (1 - sy * factor**2 * transition**2 / (4 * math.pi**2 * E))
        else:
            expected = math.pi**2 * E * inertia / length**2
        assert load[2] == pytest.approx(expected, rel=1e-12)
    # at the transition itself the two agree: sy A / 2 both ways
    assert math.pi**2 * E * inertia / (transition * r) ** 2 == pytest.approx(sy * area / 2)


def test_a_longer_effective_length_lowers_the_buckling_load():
    fixed = PROTO.with_changes(joints={"buckling_length_factor": 2.0})
    load1, length1 = critical_loads(PROTO)
    load2, length2 = critical_loads(fixed)
    np.testing.assert_allclose(length2, 2 * length1)
    assert np.all(load2 < load1)
    with pytest.raises(DesignError, match="buckling_length_factor"):
        PROTO.with_changes(joints={"buckling_length_factor": 3.0})


# ---- 5. missing data is skipped and named --------------------------------------------------------
def test_a_check_without_its_data_is_skipped_and_named():
    bare = PROTO.with_changes(
        joints={"bearing_static_rating": None, "bearing_dynamic_rating": None}
    )
    r = evaluate_strength(bare, *bare.contracted_posture, model="rigid")
    assert np.isnan(r.bearing_utilization).all()
    assert any(s.startswith("bearing:") for s in r.skipped)
    assert "bearing" not in {key for _, key in r.parts}
    assert r.limiting_name() == "C1 wall bearing stress"  # the next part to fail
    explicit = with_section(PROTO, EXPLICIT | {"outer_height": 0.02})
    skipped = missing_data(explicit)
    assert any(s.startswith("buckling:") for s in skipped)
    assert any(s.startswith("wall:") for s in skipped)
    assert not any(s.startswith("stress:") for s in skipped)  # c = outer_height / 2
    r = evaluate_strength(explicit, *explicit.contracted_posture, model="rigid")
    full = evaluate_strength(PROTO, *PROTO.contracted_posture, model="rigid")
    np.testing.assert_allclose(r.member_stress, full.member_stress, rtol=1e-12)
    nothing = with_section(
        PROTO.with_changes(
            material={"yield_strength": None},
            joints={
                "pin_diameter": None,
                "pin_yield_strength": None,
                "bearing_static_rating": None,
                "bearing_dynamic_rating": None,
            },
        ),
        EXPLICIT,
    )
    run = simulate_extension(nothing, points=3, model="rigid")
    v = judge(run, safety=DEFAULT_SAFETY)
    assert v.strength is None and v.verdict == judge(run).verdict


@pytest.mark.parametrize(
    "key,value",
    [
        ("material.yield_strength", 1e12),
        ("joints.pin_diameter", 0.5),
        ("joints.bearing_static_rating", -1.0),
    ],
)
def test_implausible_strength_data_is_refused_naming_the_key(key, value):
    table, name = key.split(".")
    with pytest.raises(DesignError, match=name):
        PROTO.with_changes(**{table: {name: value}})


# ---- 6. the worst over the path ------------------------------------------------------------------
@pytest.mark.parametrize("model", ["rigid", "nonlinear"])
def test_the_worst_over_the_path_is_never_below_a_posture_on_it(model):
    path = strength_along(PROTO, (0.0, -2.0), model=model)
    r, worst = path.result, path.worst()
    assert path.evaluated.all()
    for name in (
        "member_stress",
        "pin_force",
        "shear_stress",
        "bearing_stress",
        "bearing_utilization",
        "compression",
        "buckling_ratio",
    ):
        along, top = getattr(r, name), getattr(worst, name)
        assert np.all(top >= along), name
        np.testing.assert_array_equal(top, along.max(axis=0))
    assert worst.utilization >= r.utilization.max()
    # the forces fall as the scissor opens: the worst is the contracted posture's
    assert int(np.argmax(r.utilization)) == 0


def test_the_worst_over_the_path_converges_with_the_points():
    coarse = strength_along(PROTO, points=25).worst()
    fine = strength_along(PROTO, points=49).worst()
    assert fine.utilization == pytest.approx(coarse.utilization, rel=1e-6)
    assert fine.limiting_name() == coarse.limiting_name()


def test_postures_without_an_equilibrium_are_not_checked():
    path = strength_along(PROTO, (0.0, -9.8))  # 1 kg at 10 um: the first postures lock
    assert 0 < int((~path.evaluated).sum()) < len(path.q1)
    assert np.isnan(path.result.utilization[~path.evaluated]).all()
    assert path.to_dict()["not_evaluated"] == int((~path.evaluated).sum())


# ---- 7. the verdict: overstressed and its precedence --------------------------------------------
def test_overstressed_joins_the_verdict_with_its_precedence():
    assert VERDICTS[4] == "overstressed"
    run = simulate_extension(PROTO, (0.0, -9.8), points=5, model="paper")
    assert judge(run).verdict == "extends"  # the mechanism alone
    v = judge(run, safety=1.5)
    assert v.verdict == "overstressed" and v.failure_index == 0
    r = evaluate_strength(PROTO, run.q1[0], run.q2[0], (0.0, -9.8), model="paper")
    assert v.strength["utilization"] == pytest.approx(float(r.utilization), rel=1e-12)
    assert v.strength["limiting"] == r.limiting_name()
    # the same posture over the torque too: the part outranks the torque
    weak = PROTO.with_changes(motors={"continuous_torque": 5.0})
    run = simulate_extension(weak, (0.0, -9.8), points=5, model="paper")
    assert judge(run).verdict == "over_torque"
    assert judge(run, safety=1.5).verdict == "overstressed"
    # a lock at the same posture outranks the part (no equilibrium, no forces to check)
    locked = simulate_extension(PROTO, (0.0, -9.8), points=5)
    assert judge(locked, safety=1.5).verdict == "no_equilibrium"
    # strong parts: the verdict is the mechanism's
    strong = PROTO.with_changes(
        joints={"bearing_static_rating": 1e5, "bearing_dynamic_rating": 2e5},
        material={"yield_strength": 1e9},
    )
    run = simulate_extension(strong, points=5, model="paper")
    v = judge(run, safety=1.5)
    assert v.verdict == "extends" and v.strength["utilization"] < 1 / 1.5
    with pytest.raises(ValueError, match="safety"):
        judge(run, safety=0.5)


def test_a_solution_row_carries_the_utilisation_of_its_verdict():
    from mera.analysis.solutions import evaluate_solutions, standard_solutions

    solutions = standard_solutions(PROTO, (0.0, -9.8), stopper_deg=167.36, tilted=False)
    row = evaluate_solutions([solutions[1]], (0.0, -9.8), points=5, safety=1.5)[0]
    stopped = solutions[1].design
    r = evaluate_strength(stopped, *stopped.contracted_posture, (0.0, -9.8), model="nonlinear")
    assert row["verdict"] == "overstressed"
    assert row["utilization"] == pytest.approx(float(r.utilization), rel=1e-9)
    assert row["limiting"] == r.limiting_name()


# ---- 8. the CLI ----------------------------------------------------------------------------------
def test_cli_json_along_the_path_equals_the_library(capsys):
    code, out, err = run_cli(capsys, "strength", "-d", "iros2019", "--payload", "0", "--json")
    assert code == 0, err
    data = json.loads(out)
    lib = strength_along(PROTO).to_dict()  # the library's default: self-weight only
    assert data["model"] == "nonlinear" and "deformed frame" in data["forces_from"]
    assert data["points"] == 25 and data["not_evaluated"] == 0
    assert data["limiting"] == lib["limiting"] == "C1 bearing rating"
    assert data["utilization"] == pytest.approx(lib["utilization"], rel=1e-12)
    assert data["safety_factor"] == pytest.approx(1 / lib["utilization"], rel=1e-12)
    assert data["required_safety_factor"] == 1.5 and data["verdict"] == "overstressed"
    for key in ("members", "pins", "buckling"):
        for got, want in zip(data[key], lib[key], strict=True):
            for field, value in want.items():
                if isinstance(value, str) or value is None:
                    assert got[field] == value
                else:
                    assert got[field] == pytest.approx(float(value), rel=1e-12), (key, field)


def test_cli_json_at_a_posture_equals_the_library(capsys):
    args = ("strength", "-d", "iros2019", "--q1", "30", "--q2", "150", "--load", "0", "-9.8")
    code, out, err = run_cli(capsys, *args, "--model", "rigid", "--safety", "2", "--json")
    assert code == 0, err
    data = json.loads(out)
    r = evaluate_strength(PROTO, math.radians(30), math.radians(150), (0.0, -9.8), safety=2.0)
    assert data["model"] == "rigid" and data["required_safety_factor"] == 2.0
    assert data["utilization"] == pytest.approx(float(r.utilization), rel=1e-12)
    got = {p["pin"]: p["force_n"] for p in data["pins"]}
    for name, force in zip(r.forces.pins, r.pin_force, strict=True):
        assert got[name] == pytest.approx(float(force), rel=1e-12)
    code, text, err = run_cli(capsys, *args, "--model", "rigid", "--safety", "2")
    assert code == 0, err
    assert "out-of-plane buckling" in text and r.limiting_name() in text


@pytest.mark.parametrize(
    "extra",
    [
        ("--safety", "0.5"),
        ("--safety", "nan"),
        ("--q1", "30"),
        ("--points", "1"),
        ("--load", "0", "1e9"),
        ("--q1", "170", "--q2", "10"),
    ],
)
def test_cli_bad_input_is_one_error_line(capsys, extra):
    code, out, err = run_cli(capsys, "strength", "-d", "iros2019", *extra)
    assert_user_error(code, out, err)


def test_singularity_names_the_part_and_no_strength_gives_the_mechanism(capsys):
    code, out, err = run_cli(capsys, "singularity", "-d", "iros2019", "--model", "paper")
    assert code == 0, err
    assert "OVERSTRESSED" in out and "C1 bearing rating" in out
    code, out, err = run_cli(
        capsys, "singularity", "-d", "iros2019", "--model", "paper", "--no-strength", "--json"
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["verdict"] == "extends" and data["strength"] is None


# ---- 9. the figure and the app's readout ---------------------------------------------------------
def test_the_strength_figure_draws_the_results_arrays(tmp_path):
    from mera.present.plotting import save_figure, strength_figure

    path = strength_along(PROTO, model="rigid", points=7)
    fig = strength_figure([path])
    links, pins = fig.axes[0], fig.axes[1]
    for ax, values in ((links, path.result.link_utilization), (pins, path.result.pin_utilization)):
        lines = [line for line in ax.get_lines() if len(line.get_xdata()) == len(path.q1)]
        assert len(lines) == values.shape[1]
        for line, column in zip(lines, values.T, strict=True):
            np.testing.assert_array_equal(line.get_ydata(), column)
            np.testing.assert_allclose(line.get_xdata(), np.degrees(path.base_angle))
    for suffix in (".png", ".svg"):
        out = save_figure(strength_figure([path]), tmp_path / f"s{suffix}")
        assert out.stat().st_size > 1000


def test_the_designers_readout_is_the_verdicts_strength():
    from mera.analysis.strength import strength_line
    from mera.app.designer import compute
    from mera.app.designer.figures import strength_readout

    ext = compute.extension(PROTO, (0.0, 0.0))
    assert ext["verdict"].verdict == "overstressed"
    assert strength_readout(ext) == strength_line(ext["verdict"].strength)
    assert "C1 bearing rating" in strength_readout(ext)
