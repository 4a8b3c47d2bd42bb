"""Sweeps, Dask, design solutions, design search, the report and their CLI commands.

Every figure is checked against an independent route: the single-posture command a sweep
batches, kinematics and geometry recomputed here, virtual work on potentials written here,
and the verdict recomputed with ``judge(simulate_extension(...))``.
"""

from __future__ import annotations

import csv
import html
import itertools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from mera.design import resolve_design
from mera.analysis.search import TUBES, Bounds, Requirements, check, search, tube_section
from mera.analysis.solutions import AssistSpring
from mera.analysis.verdict import VERDICTS, judge, simulate_extension, simulate_extensions
from mera.analysis.solutions import (
    evaluate_solutions,
    size_assist_spring,
    standard_solutions,
    stroke,
)
from mera.statics import solve_statics
from mera.analysis.sweeps import SweepSpec, run_sweep, sweep_cell
from test_statics import potential_energy
from conftest import assert_user_error, run_cli

G = 9.80665  # standard gravity, m/s^2 (written here, not imported)

SPEC = SweepSpec(
    max_base_angle_deg=(160.0, 170.0), clearance=(0.0, 10e-6), payload=(0.0, 1.0), points=7
)

SOLUTION_NAMES = [
    "baseline",
    "stopper",
    "stiffer section",
    "preloaded bearings",
    "assist spring",
    "tapered segments",
    "tilted extension",
]


# ---- helpers (independent recomputations) ----------------------------------------------------
run = run_cli  # (exit status, stdout, stderr) of an in-process mera run


def run_json(capsys, *argv: str) -> dict:
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def my_length(design) -> float:
    """L = 2 sum(l_i) from the design's raw half-link lengths."""
    lengths = design.scissor.half_link_length
    lengths = list(lengths) if isinstance(lengths, tuple) else [lengths] * design.scissor.segments
    return 2.0 * sum(lengths)


def my_rho(design, delta_deg: float) -> float:
    """rho = L cos(Delta/2)."""
    return my_length(design) * math.cos(math.radians(delta_deg) / 2)


def my_mass(design) -> float:
    """Tube area x total link length x density + joint parts, counted from the layout."""
    s = design.section
    area = s.outer_width * s.outer_height - s.inner_width * s.inner_height
    n = design.scissor.segments
    raw = design.scissor.half_link_length
    half_lengths = list(raw) if isinstance(raw, tuple) else [raw] * n
    l_next = half_lengths[1:] + [0.0]  # l_{n+1} = 0
    link_length = 2 * half_lengths[0] + sum(
        2 * (half_lengths[k] + l_next[k]) for k in range(n)
    )  # base + a_k, b_k
    j = design.joints
    parts = 2 * n * j.mass_outer + (n - 1) * j.mass_center + 1 * j.mass_tip
    return area * link_length * design.material.density + parts


def my_tube_mass_per_length(name: str, density: float) -> float:
    side, wall = TUBES[name]
    return (side**2 - (side - 2 * wall) ** 2) * density


def my_tau1(design, q1: float, q2: float, load) -> float:
    """Rigid motor torque 1 by virtual work: dPE/dq1 - W . dp_tip/dq1 (complex step)."""
    h = 1e-30
    dpe = np.imag(potential_energy(design, q1 + 1j * h, q2)) / h
    dtip = 0.5 * my_length(design) * np.array([-math.sin(q1), math.cos(q1)])
    return float(dpe - np.dot(load, dtip))


def peak_abs(torque: np.ndarray) -> float:
    solved = np.isfinite(torque).all(axis=-1)
    return float(np.abs(torque[solved]).max())


@pytest.fixture(scope="module")
def proto():
    return resolve_design("iros2019")


@pytest.fixture(scope="module")
def serial(proto):
    return run_sweep(proto, SPEC)


# ---- 1. sweeps equal the single-posture command they batch -----------------------------------
def test_sweep_cells_equal_single_runs(proto, serial):
    A, C, K = len(SPEC.max_base_angle_deg), len(SPEC.clearance), len(SPEC.payload)
    assert (
        serial.verdict.shape == serial.peak_torque.shape == serial.min_margin_deg.shape == (A, C, K)
    )
    seen = set()
    for a, angle in enumerate(SPEC.max_base_angle_deg):
        d = proto.with_changes(limits={"max_base_angle_deg": angle})
        for c, ga in enumerate(SPEC.clearance):
            for k, m in enumerate(SPEC.payload):
                v = judge(simulate_extension(d, (0.0, -m * G), ga, points=7))
                seen.add(v.verdict)
                assert VERDICTS[serial.verdict[a, c, k]] == v.verdict, (angle, ga, m)
                if v.peak_torque is None:  # locked at the contracted posture: no branch
                    assert v.locked_at_contracted and v.min_margin is None
                    assert np.isnan(serial.peak_torque[a, c, k])
                    assert np.isnan(serial.min_margin_deg[a, c, k])
                    continue
                assert serial.peak_torque[a, c, k] == pytest.approx(
                    v.peak_torque, rel=1e-9, abs=1e-9
                )
                assert serial.min_margin_deg[a, c, k] == pytest.approx(
                    math.degrees(v.min_margin), rel=1e-9, abs=1e-9
                )
    assert len(seen) >= 2  # the small spec covers more than one verdict
    # sweep_cell (the sampled route: the cell's whole path) gives the same numbers as the
    # cells found from the continuation
    out = sweep_cell(proto.to_dict(), 170.0, 10e-6, (0.0, 1.0), 7, "nonlinear", 0.0)
    np.testing.assert_array_equal(out["verdict"], serial.verdict[1, 1])
    np.testing.assert_array_equal(out["peak_torque"], serial.peak_torque[1, 1])
    np.testing.assert_array_equal(out["min_margin_deg"], serial.min_margin_deg[1, 1])


def test_sweep_cli_equals_singularity_cli(proto, capsys, tmp_path):
    data = run_json(
        capsys,
        "sweep",
        "-d",
        "iros2019",
        "--angles",
        "160,170",
        "--clearances",
        "0,10um",
        "--payloads",
        "0,1",
        "--points",
        "7",
    )
    assert set(data) == {"design", "safety_factor", "cells"}
    assert data["safety_factor"] == 1.5  # the strength checks, as `mera singularity`'s
    cells = data["cells"]
    assert len(cells) == 8
    keys = {
        "max_base_angle_deg",
        "clearance",
        "payload_kg",
        "verdict",
        "mechanism_verdict",
        "peak_torque",
        "min_margin_deg",
        "utilization",
        "limiting",
        "critical_clearance",
    }
    for cell in cells:
        assert set(cell) == keys
    combos = {(c["max_base_angle_deg"], c["clearance"], c["payload_kg"]) for c in cells}
    assert combos == set(itertools.product((160.0, 170.0), (0.0, 1e-5), (0.0, 1.0)))
    for cell in cells:
        path = tmp_path / f"d{cell['max_base_angle_deg']:g}.toml"
        if not path.exists():
            path.write_text(
                proto.with_changes(
                    limits={"max_base_angle_deg": cell["max_base_angle_deg"]}
                ).to_toml()
            )
        case = (
            "--design",
            str(path),
            "--points",
            "7",
            "--clearance",
            repr(cell["clearance"]),
            "--load",
            "0",
            repr(0.0 - cell["payload_kg"] * G),
        )
        single = run_json(capsys, "singularity", *case)
        mechanism = run_json(capsys, "singularity", "--no-strength", *case)
        assert single["verdict"] == cell["verdict"], cell
        assert mechanism["verdict"] == cell["mechanism_verdict"], cell
        strength = single["strength"]
        assert cell["limiting"] == strength["limiting"]
        if strength["utilization"] is None:  # locked: no posture to check the parts at
            assert cell["utilization"] is None
        else:
            assert cell["utilization"] == pytest.approx(strength["utilization"], rel=1e-9)
        if single["peak_torque"] is None:  # locked at the contracted posture: no branch
            assert cell["peak_torque"] is None and cell["min_margin_deg"] is None
            assert single["min_margin_deg"] is None
            continue
        assert cell["peak_torque"] == pytest.approx(single["peak_torque"], rel=1e-9, abs=1e-9)
        assert cell["min_margin_deg"] == pytest.approx(single["min_margin_deg"], rel=1e-9, abs=1e-9)
    assert {c["verdict"] for c in cells} >= {"overstressed", "no_equilibrium"}


# ---- 2. Dask gives identical arrays ------------------------------------------------------------
def _assert_same(a, b):
    """Dask samples every cell's path; the serial sweep reads them off the continuation: the
    same numbers either way."""
    np.testing.assert_array_equal(a.verdict, b.verdict)
    np.testing.assert_array_equal(a.mechanism_verdict, b.mechanism_verdict)
    np.testing.assert_array_equal(a.peak_torque, b.peak_torque)
    np.testing.assert_array_equal(a.min_margin_deg, b.min_margin_deg)


def test_dask_local_equals_serial(proto, serial):
    from mera.compute.distributed import dask_mapper

    _assert_same(run_sweep(proto, SPEC, mapper=dask_mapper("local")), serial)


def test_dask_scheduler_address_equals_serial(proto, serial):
    from distributed import LocalCluster

    from mera.compute.distributed import dask_mapper

    with LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        result = run_sweep(proto, SPEC, mapper=dask_mapper(cluster.scheduler_address))
    _assert_same(result, serial)


# ---- 3. design solutions recomputed -------------------------------------------------------------
LOAD = np.array([0.0, -9.8])
POINTS = 9


@pytest.fixture(scope="module")
def solved(proto):
    sols = standard_solutions(proto, LOAD, points=POINTS)
    rows = evaluate_solutions(sols, LOAD, points=POINTS)
    return sols, rows


def test_solution_rows_stroke_and_mass(proto, solved):
    sols, rows = solved
    assert [r["name"] for r in rows] == SOLUTION_NAMES == [s.name for s in sols]
    base_mass = my_mass(proto)
    for sol, row in zip(sols, rows, strict=True):
        d = sol.design
        rc, re_ = my_rho(d, d.limits.max_base_angle_deg), my_rho(d, d.limits.min_base_angle_deg)
        assert row["contracted_length"] == pytest.approx(rc, rel=1e-12)
        assert row["extended_length"] == pytest.approx(re_, rel=1e-12)
        assert row["stroke"] == pytest.approx(re_ - rc, rel=1e-12)
        assert row["extension_ratio"] == pytest.approx(re_ / rc, rel=1e-12)
        assert stroke(d) == pytest.approx((rc, re_, re_ - rc), rel=1e-12)
        assert row["mass"] == pytest.approx(my_mass(d), rel=1e-12)
        assert row["added_mass"] == pytest.approx(my_mass(d) - base_mass, abs=1e-9)
    by = dict(zip(SOLUTION_NAMES, zip(sols, rows, strict=True), strict=True))
    # the stopper's angle: contracted length L cos(angle / 2), L = 2.0 m
    angle = by["stopper"][0].design.limits.max_base_angle_deg
    assert angle < proto.limits.max_base_angle_deg
    assert by["stopper"][1]["contracted_length"] == pytest.approx(
        2.0 * math.cos(math.radians(angle / 2)), rel=1e-12
    )
    # stiffer 25x25x2 tube: (625 - 441) - (400 - 256) = 40 mm^2 more over 4.0 m of links
    assert by["stiffer section"][1]["added_mass"] == pytest.approx(40e-6 * 4.0 * 2690.0, rel=1e-9)
    # tapered: same n and L, linear taper of 20 % of the mean from base to tip, no added mass
    tap = by["tapered segments"][0].design
    h = np.asarray(tap.scissor.half_link_length, dtype=float)
    assert len(h) == proto.n
    assert 2 * h.sum() == pytest.approx(2.0, rel=1e-12)
    steps = np.diff(h)
    assert np.all(steps < 0) and np.allclose(steps, steps[0], rtol=1e-9)
    assert (h[0] - h[-1]) / h.mean() == pytest.approx(0.2, rel=1e-9)
    assert by["tapered segments"][1]["added_mass"] == pytest.approx(0.0, abs=1e-9)
    assert by["preloaded bearings"][1]["clearance"] == pytest.approx(1e-6)


def test_solution_verdicts_equal_single_runs(proto, solved):
    sols, rows = solved
    for sol, row in zip(sols, rows, strict=True):
        if sol.assist is not None:
            continue
        ga = 1e-6 if sol.name == "preloaded bearings" else proto.joints.clearance
        v = judge(simulate_extensions(sol.design, [LOAD], ga, POINTS, tilt=sol.tilt)[0])
        assert row["verdict"] == v.verdict, sol.name
        # the verdict engine and the continuation agree on the lock at the contracted posture
        if row["critical_clearance"] is not None and v.verdict in ("extends", "no_equilibrium"):
            assert (row["critical_clearance"] > ga) == (v.verdict == "extends"), sol.name
        if v.peak_torque is None:  # locked at its contracted posture: no branch
            assert row["peak_torque"] is None and row["min_margin_deg"] is None
            continue
        assert row["peak_torque"] == pytest.approx(v.peak_torque, rel=1e-9)
        assert row["min_margin_deg"] == pytest.approx(math.degrees(v.min_margin), rel=1e-9)


def test_assist_spring_torque_is_minus_gradient_of_its_energy():
    def energy(k, free, a, b):  # a torsion spring on the included angle q2 - q1
        return 0.5 * k * (b - a - free) ** 2

    rng = np.random.default_rng(3)
    for _ in range(5):
        k, free = rng.uniform(0.5, 20), rng.uniform(0.2, 1.0)
        spring = AssistSpring(stiffness=k, free_angle=free)
        q1 = rng.uniform(0.01, 0.5, size=4)
        q2 = rng.uniform(2.0, 3.1, size=4)
        h = 1e-6
        d1 = (energy(k, free, q1 + h, q2) - energy(k, free, q1 - h, q2)) / (2 * h)
        d2 = (energy(k, free, q1, q2 + h) - energy(k, free, q1, q2 - h)) / (2 * h)
        torque = spring.torque(q1, q2)
        assert torque.shape == (4, 2)
        np.testing.assert_allclose(torque[:, 0], -d1, rtol=1e-7, atol=1e-8)
        np.testing.assert_allclose(torque[:, 1], -d2, rtol=1e-7, atol=1e-8)


def test_assist_spring_sizing_by_virtual_work(proto):
    for load in ((0.0, 0.0), (0.0, -9.8), (3.0, -5.0)):
        spring = size_assist_spring(proto, load)
        q1, q2 = math.radians(5.0), math.radians(175.0)  # contracted at 170 deg
        tau1 = my_tau1(proto, q1, q2, np.asarray(load))
        t = spring.torque(q1, q2)
        assert t[0] == pytest.approx(tau1, rel=1e-9)
        assert t[1] == pytest.approx(-tau1, rel=1e-9)
        assert spring.free_angle == pytest.approx(math.radians(20.0), rel=1e-12)
        e = spring.torque(math.radians(80.0), math.radians(100.0))  # relaxed at full extension
        assert e == pytest.approx([0.0, 0.0], abs=1e-9)
    # the prototype's published self-weight torque at the contracted posture: about 9.2 N m
    assert my_tau1(proto, math.radians(5.0), math.radians(175.0), np.zeros(2)) == pytest.approx(
        9.2, abs=0.05
    )


def test_assist_spring_subtracts_exactly_its_torque(proto, solved):
    sols, rows = solved
    spring = next(s.assist for s in sols if s.name == "assist spring")
    ga = proto.joints.clearance
    bare = simulate_extensions(proto, [LOAD], ga, POINTS)[0]
    helped = simulate_extensions(proto, [LOAD], ga, POINTS, assist=spring)[0]

    # the spring's torques as minus the gradient of its energy k/2 (Delta - Delta_free)^2,
    # by complex step (not its torque formula)
    def energy(q1, q2):
        return 0.5 * spring.stiffness * (q2 - q1 - spring.free_angle) ** 2

    h = 1e-30
    mine = -np.stack(
        [
            np.imag(energy(bare.q1 + 1j * h, bare.q2)) / h,
            np.imag(energy(bare.q1, bare.q2 + 1j * h)) / h,
        ],
        axis=-1,
    )
    np.testing.assert_allclose(helped.torque, bare.result.motor_torque - mine, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        helped.rigid_torque, bare.result.rigid_motor_torque - mine, rtol=0, atol=1e-12
    )
    assert np.all(np.isfinite(bare.result.rigid_motor_torque))
    # rigid motor torque 1 at the contracted posture is cancelled by the spring
    assert helped.rigid_torque[0, 0] == pytest.approx(0.0, abs=1e-9)
    by = dict(zip(SOLUTION_NAMES, rows, strict=True))
    # the spring loads the clamped base links only: the frame, and so its lock, is unchanged.
    # Both lock at the contracted posture, so neither has a branch to take a peak on.
    np.testing.assert_array_equal(helped.solved, bare.solved)
    assert not bare.solved[0]
    assert by["baseline"]["peak_torque"] is None and by["assist spring"]["peak_torque"] is None
    # the rigid peak with the spring: rigid statics less the spring's torque over the path
    rigid = solve_statics(proto, bare.q1, bare.q2, np.broadcast_to(LOAD, (len(bare.q1), 2)))
    assert by["assist spring"]["peak_rigid_torque"] == pytest.approx(
        float(np.abs(rigid.motor_torque - mine).max()), rel=1e-12
    )
    assert by["assist spring"]["spring_stiffness"] == pytest.approx(spring.stiffness)


# ---- 4. design search --------------------------------------------------------------------------
REQ = Requirements(reach=1.8, payload=1.0, reserve=0.2, margin_deg=5.0)
TUBE_NAMES = ("15x15x1.5", "20x20x1.5", "20x20x2")
BOUNDS = Bounds(
    segments=(6, 7, 8),
    half_link_length=(0.12, 0.13, 0.14),
    tubes=TUBE_NAMES,
    max_base_angle_deg=(160.0, 165.0, 170.0),
)


@pytest.fixture(scope="module")
def found(proto):
    return search(proto, REQ, BOUNDS)


def _variant(proto, n, half_length, tube, angle):
    return proto.with_changes(
        scissor={"segments": n, "half_link_length": half_length},
        section=tube_section(tube),
        limits={"max_base_angle_deg": angle},
    )


def test_search_answer_meets_every_constraint(proto, found):
    best = found["best"]
    assert best is not None
    assert my_rho(best, best.limits.min_base_angle_deg) >= REQ.reach
    v = judge(simulate_extension(best, (0.0, -REQ.payload * G), None, points=25), REQ.reserve)
    assert v.verdict == "extends"
    assert math.degrees(v.min_margin) >= REQ.margin_deg
    assert v.peak_torque <= 22.0 * (1 - REQ.reserve)
    # its section is one of the catalogue tubes of the bounds
    tube = [t for t in TUBE_NAMES if tube_section(t) == best.section.model_dump(exclude_none=True)]
    assert best.total_mass == pytest.approx(my_mass(best), rel=1e-12)
    assert found["candidates"] == 3 * 3 * 3 * 3
    assert len(tube) == 1


def test_search_lighter_candidates_all_fail(proto, found):
    best = found["best"]
    best_mass = my_mass(best)
    load = (0.0, -REQ.payload * G)
    lighter = []
    for n, half_length, tube, angle in itertools.product(
        BOUNDS.segments, BOUNDS.half_link_length, TUBE_NAMES, BOUNDS.max_base_angle_deg
    ):
        d = _variant(proto, n, half_length, tube, angle)
        if my_mass(d) < best_mass - 1e-9:
            lighter.append(d)
    assert lighter
    for d in lighter:
        if my_rho(d, d.limits.min_base_angle_deg) >= REQ.reach:
            v = judge(simulate_extension(d, load, None, points=9), REQ.reserve)
            assert v.verdict != "extends" or math.degrees(v.min_margin) < REQ.margin_deg, d.name
        assert not check(d, REQ)["feasible"], d.name
    # the search tried candidates in order of mass and rejected all but the last
    masses = [t["mass"] for t in found["tried"]]
    assert masses == sorted(masses)
    assert all(not t["feasible"] for t in found["tried"][:-1]) and found["tried"][-1]["feasible"]


def test_search_neighbours_violate_a_constraint(proto, found):
    best = found["best"]
    n, half_length = best.scissor.segments, best.scissor.half_link_length
    angle = best.limits.max_base_angle_deg
    tube = next(
        t for t in TUBE_NAMES if tube_section(t) == best.section.model_dump(exclude_none=True)
    )
    density = best.material.density
    checked = 0
    # the next shorter half-length, same n, tube and stopper: too short
    shorter = [v for v in BOUNDS.half_link_length if v < half_length]
    if shorter:
        d = _variant(proto, n, max(shorter), tube, angle)
        assert my_mass(d) < my_mass(best)
        assert my_rho(d, d.limits.min_base_angle_deg) < REQ.reach
        result = check(d, REQ)
        assert not result["feasible"] and result["failed"] == "reach"
        checked += 1
    # the next lighter tube of the bounds (masses computed here), same n, length and stopper
    lighter_tubes = [
        t
        for t in TUBE_NAMES
        if my_tube_mass_per_length(t, density) < my_tube_mass_per_length(tube, density)
    ]
    if lighter_tubes:
        t = max(lighter_tubes, key=lambda t: my_tube_mass_per_length(t, density))
        d = _variant(proto, n, half_length, t, angle)
        assert not check(d, REQ)["feasible"]
        checked += 1
    # a larger contracted angle (longer stroke) at the same mass was tried first and fails
    larger = [a for a in BOUNDS.max_base_angle_deg if a > angle]
    if larger:
        d = _variant(proto, n, half_length, tube, min(larger))
        assert my_mass(d) == pytest.approx(my_mass(best), rel=1e-12)
        v = judge(simulate_extension(d, (0.0, -REQ.payload * G), None, points=9), REQ.reserve)
        assert v.verdict != "extends" or math.degrees(v.min_margin) < REQ.margin_deg
        checked += 1
    assert checked >= 1


# ---- 5. the report -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def report(proto, tmp_path_factory):
    from mera.present.report import QUICK_SWEEP, build_report

    parent = tmp_path_factory.mktemp("report")
    page = build_report(proto, parent / "out", sweep_spec=QUICK_SWEEP)
    return parent, page


def test_report_figures_and_tables(proto, report):
    import matplotlib.image as mpimg

    parent, page = report
    assert page == parent / "out" / "report.html"
    text = page.read_text(encoding="utf-8")
    sources = re.findall(r'<img\s+src="([^"]+)"', text)
    assert len(sources) >= 5
    for src in sources:
        path = page.parent / src
        assert path.is_file(), src
        image = mpimg.imread(path)
        assert image.ndim >= 2 and image.size > 0 and min(image.shape[:2]) > 10, src
    v = judge(simulate_extension(proto, (0.0, -9.8), proto.joints.clearance, points=25))
    assert f'class="verdict {v.verdict}"' in text
    for name in SOLUTION_NAMES:
        assert f"<tr><td>{name}</td>" in text, name
    assert [p.name for p in parent.iterdir()] == ["out"]  # no stray scratch directories


def test_report_has_a_strength_section_with_its_assumption_and_figure(proto, report):
    """The report states the buckling assumption, draws every link's and pin's utilisation
    along the extension, and its numbers are the library's (mera.strength)."""
    from mera.analysis.strength import strength_along, strength_line
    from mera.present.output import format_cells

    parent, page = report
    text = page.read_text(encoding="utf-8")
    assert "<h2>Strength</h2>" in text and 'src="strength.png"' in text
    assert "the pin-to-pin length with pinned ends (K = 1)" in text
    data = json.loads((page.parent / "report.json").read_text())
    worst = strength_along(proto, (0.0, 0.0)).worst()
    first = data["strength"][0]
    assert first["limiting"] == worst.limiting_name() == "C1 bearing rating"
    assert first["utilization"] == pytest.approx(float(worst.utilization), rel=1e-12)
    shown = format_cells([[float(worst.utilization)]])[0][0]
    assert f"C1 bearing rating at {shown} of its capacity" in text
    v = judge(simulate_extension(proto, (0.0, -9.8), proto.joints.clearance, points=25), safety=1.5)
    assert strength_line(v.strength).split(";")[0] in html.unescape(text)
    assert {r["name"]: r["utilization"] for r in data["solutions"]}["stopper"] is not None


def _small(proto):
    return proto.with_changes(name="small", scissor={"segments": 3, "half_link_length": 0.125})


TINY = SweepSpec(max_base_angle_deg=(160.0,), clearance=(0.0,), payload=(0.0,), points=3)


def test_report_interrupted_in_a_figure_leaves_nothing(proto, tmp_path, monkeypatch):
    import mera.present.plotting
    from mera.present.report import build_report

    real = mera.present.plotting.sweep_figure

    def failing(sweep, quantity):
        # the second map of its worker (two workers draw the four maps, two each), after the
        # first one was written
        if quantity == "mechanism_verdict":
            raise RuntimeError(f"boom at the map of {quantity}")
        return real(sweep, quantity)

    monkeypatch.setattr(mera.present.plotting, "sweep_figure", failing)
    out = tmp_path / "out"
    # the worker's error is raised here, after the rest of the report
    with pytest.raises(RuntimeError, match="boom at the map of mechanism_verdict"):
        build_report(_small(proto), out, sweep_spec=TINY)
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_report_interrupted_while_writing_keeps_old_report(proto, tmp_path, monkeypatch):
    import mera.present.plotting
    from mera.present.report import build_report

    from mera.present.output import staged_directory

    out = tmp_path / "out"
    with staged_directory(out) as earlier:  # an earlier mera report, with its marker
        (earlier / "report.html").write_text("old report")
    marker = (out / ".mera-output").read_text()
    real = mera.present.plotting.save_figure
    calls = []

    def failing(fig, path):
        calls.append(path)  # (in the figure worker: an interrupt while it writes)
        if len(calls) == 3:
            raise KeyboardInterrupt(Path(path).name)
        return real(fig, path)

    monkeypatch.setattr(mera.present.plotting, "save_figure", failing)
    with pytest.raises(KeyboardInterrupt) as raised:
        build_report(_small(proto), out, sweep_spec=TINY)
    assert raised.value.args == ("deformed_contracted.png",)  # the third figure of the first batch
    assert sorted(p.name for p in out.iterdir()) == [".mera-output", "report.html"]
    assert (out / "report.html").read_text() == "old report"
    assert (out / ".mera-output").read_text() == marker
    assert [p.name for p in tmp_path.iterdir()] == ["out"]

    # and from scratch: no out directory at all
    calls.clear()
    fresh = tmp_path / "fresh"
    with pytest.raises(KeyboardInterrupt):
        build_report(_small(proto), fresh, sweep_spec=TINY)
    assert not fresh.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


# ---- 6. CLI --------------------------------------------------------------------------------------
def test_sweep_cli_csv(capsys, tmp_path):
    path = tmp_path / "sweep.csv"
    data = run_json(
        capsys,
        "sweep",
        "-d",
        "iros2019",
        "--angles",
        "170",
        "--clearances",
        "0,10um",
        "--payloads",
        "0",
        "--points",
        "5",
        "--csv",
        str(path),
    )
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(data["cells"]) == 2
    for row, cell in zip(rows, data["cells"], strict=True):
        assert set(row) == set(cell)
        assert row["verdict"] == cell["verdict"]
        assert float(row["clearance"]) == cell["clearance"]
        assert float(row["peak_torque"]) == pytest.approx(cell["peak_torque"], rel=1e-12)
        assert float(row["min_margin_deg"]) == pytest.approx(cell["min_margin_deg"], rel=1e-12)


def test_sweep_cli_bad_angles(capsys, tmp_path):
    path = tmp_path / "sweep.csv"
    code, out, err = run(
        capsys,
        "sweep",
        "-d",
        "iros2019",
        "--angles",
        "10,170",
        "--clearances",
        "0",
        "--payloads",
        "0",
        "--points",
        "3",
        "--csv",
        str(path),
    )
    line = assert_user_error(code, out, err)
    assert "--angles" in line
    assert not path.exists()
    assert list(tmp_path.iterdir()) == []


def test_search_cli_writes_a_readable_toml(capsys, tmp_path, found):
    path = tmp_path / "best.toml"
    code, out, err = run(
        capsys,
        "search",
        "-d",
        "iros2019",
        "--reach",
        "1.8",
        "--payload",
        "1",
        "--segments",
        "6:8:1",
        "--lengths",
        "120mm,130mm,140mm",
        "--angles",
        "160,165,170",
        "--tubes",
        ",".join(TUBE_NAMES),
        "--no-strength",  # as the library's search of the fixture (REQ has no safety factor)
        "--toml",
        str(path),
    )
    assert code == 0, err
    assert path.is_file()
    code, shown, err = run(capsys, "design", "show", str(path), "--toml")
    assert code == 0, err
    assert shown == path.read_text()
    loaded = resolve_design(path)
    assert loaded.to_dict() == found["best"].to_dict()
    assert my_rho(loaded, loaded.limits.min_base_angle_deg) >= 1.8


def test_solutions_cli_json(capsys):
    data = run_json(capsys, "solutions", "-d", "iros2019", "--points", "5", "--stopper", "160")
    rows = data["solutions"]
    assert [r["name"] for r in rows] == SOLUTION_NAMES
    for r in rows:
        assert r["verdict"] in VERDICTS
        assert {"peak_torque", "min_margin_deg", "stroke", "extension_ratio", "added_mass"} <= set(
            r
        )
    assert rows[1]["contracted_length"] == pytest.approx(
        2.0 * math.cos(math.radians(80)), rel=1e-12
    )


def test_largest_stopper_is_the_edge_of_extending(proto):
    """The search's angle extends and the next angle up (0.5 deg) does not, both judged as
    `mera singularity` does; the prototype without payload needs no stopper; with 2 kg no
    stopper down to 120 deg helps (the motors are too weak), and the solution falls back."""
    from mera.analysis.verdict import judge, simulate_extension
    from mera.analysis.solutions import largest_stopper

    ga = 10e-6
    angle = largest_stopper(proto, LOAD, ga, points=POINTS)
    assert angle is not None and 150 < angle < proto.limits.max_base_angle_deg

    def verdict(a):
        d = proto.with_changes(limits={"max_base_angle_deg": a})
        return judge(simulate_extension(d, LOAD, ga, POINTS)).verdict

    assert verdict(angle) == "extends"
    assert verdict(angle + 0.5) != "extends"
    assert largest_stopper(proto, (0.0, 0.0), ga, points=POINTS) == proto.limits.max_base_angle_deg
    heavy = (0.0, -2 * 9.80665)
    assert largest_stopper(proto, heavy, ga, points=POINTS) is None
    assert "no contracted angle" in standard_solutions(proto, heavy, points=POINTS)[1].note


def test_stopper_never_widens_the_design(capsys):
    """A stopper only narrows the range: with no extending angle the fallback stays within the
    design's own limit, and `--stopper` above the limit is a user error."""
    from conftest import assert_user_error, run_cli

    narrow = resolve_design("iros2019").with_changes(limits={"max_base_angle_deg": 110.0})
    heavy = (0.0, -400.0)
    sols = standard_solutions(narrow, heavy, points=3)
    stopper = sols[1].design.limits.max_base_angle_deg
    assert stopper <= narrow.limits.max_base_angle_deg
    assert "no contracted angle" in sols[1].note
    assert stroke(sols[1].design)[2] <= stroke(narrow)[2] + 1e-12
    line = assert_user_error(*run_cli(capsys, "solutions", "-d", "iros2019", "--stopper", "175"))
    assert "--stopper" in line
