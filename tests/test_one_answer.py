"""One verdict engine: the same case gives the same numbers wherever it is shown (issue 11).

The case of the issue: the prototype at its 170 deg contracted angle, 1 kg and 10 um. Before,
`mera singularity`, the sweep table and `mera solutions` showed three peaks (22.36, 24.28 and
21.59 N m) taken from postures beyond the lock. Now every place says it locks at the contracted
posture, shows no peak or margin, and gives the same located critical values.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mera.analysis.critical import critical_angle, critical_clearance
from mera.analysis.verdict import assess
from mera.analysis.sweeps import lock_boundary

from conftest import run_cli

G = 9.80665


def run_json(capsys, *argv):
    code, out, err = run_cli(capsys, *argv)
    assert code == 0, err
    return json.loads(out)


def test_the_issue_case_gives_one_answer(capsys):
    single = run_json(
        capsys,
        "singularity",
        "-d",
        "iros2019",
        "--load",
        "0",
        "-9.80665",
        "--clearance",
        "10um",
        "--json",
    )
    sweep = run_json(
        capsys,
        "sweep",
        "-d",
        "iros2019",
        "--angles",
        "170",
        "--clearances",
        "10um",
        "--payloads",
        "1",
        "--json",
    )["cells"][0]
    sols = run_json(
        capsys,
        "solutions",
        "-d",
        "iros2019",
        "--load",
        "0",
        "-9.80665",
        "--clearance",
        "10um",
        "--json",
    )["solutions"]
    extend = run_json(
        capsys,
        "extend",
        "-d",
        "iros2019",
        "--load",
        "0",
        "-9.80665",
        "--clearance",
        "10um",
        "--json",
    )
    base = sols[0]
    for where in (single, sweep, base, extend):
        assert where["verdict"] == "no_equilibrium"
        assert where["peak_torque"] is None and where["min_margin_deg"] is None
    assert single["locked_at_contracted"]
    # the same located values: the verdict's explanation, the sweep's boundary, the solutions'
    # columns and the stopper, and `mera critical`
    crit = single["critical"]
    assert sweep["critical_clearance"] == pytest.approx(
        crit["clearance_under_load"]["critical"], rel=1e-9
    )
    assert base["critical_clearance"] == pytest.approx(
        crit["clearance_under_load"]["critical"], rel=1e-9
    )
    assert base["limit_payload"] == pytest.approx(crit["payload"]["critical"], rel=1e-9)
    angle = run_json(
        capsys,
        "critical",
        "-d",
        "iros2019",
        "--vary",
        "angle",
        "--load",
        "0",
        "-9.80665",
        "--clearance",
        "10um",
        "--json",
    )
    assert angle["critical"] == pytest.approx(crit["angle"]["critical"], rel=1e-12)
    stopper = sols[1]
    assert stopper["max_base_angle_deg"] == math.floor(angle["critical"] * 100) / 100
    assert f"{stopper['max_base_angle_deg']:g}°" in stopper["note"]
    # the critical clearance lies below the case's: consistent with the lock
    assert crit["clearance_under_load"]["critical"] < 10e-6


@pytest.mark.parametrize("load, ga", [((0.0, 0.0), 10e-6), ((0.0, -G), 0.0), ((4.0, -3.0), 5e-6)])
def test_numbers_converge_with_points(proto, load, ga):
    """Doubling the resolution moves the peak by < 0.5 % and the margin by < 0.05 deg."""
    coarse = assess(proto, load, ga, points=25)
    fine = assess(proto, load, ga, points=50)
    assert coarse.verdict == fine.verdict
    assert fine.peak_torque == pytest.approx(coarse.peak_torque, rel=5e-3)
    assert abs(math.degrees(fine.min_margin - coarse.min_margin)) < 0.05


def test_app_verdict_is_the_cli_verdict(proto):
    from mera.app.designer.compute import extension, path_points
    from mera.analysis.verdict import DEFAULT_POINTS

    assert path_points(proto) == DEFAULT_POINTS
    app = extension(proto, (0.0, -G))["verdict"]
    cli = assess(proto, (0.0, -G))
    assert app.verdict == cli.verdict and app.peak_torque == cli.peak_torque


def test_lock_boundary_is_monotone_and_matches_the_cells(proto):
    angles = (160.0, 165.0, 170.0)
    payloads = (0.0, 0.5, 1.0)
    ga = lock_boundary(proto, angles, payloads)
    assert np.all(np.diff(ga, axis=1) < 0)  # heavier: a smaller clearance locks
    assert np.all(np.diff(ga, axis=0) < 0)  # more contracted: a smaller clearance locks
    # the sampled verdict on either side of the located boundary (the contracted posture only:
    # a design stopped at the angle, judged by the path's first posture)
    for a, angle in enumerate(angles):
        d = proto.with_changes(limits={"max_base_angle_deg": angle})
        for k, kg in enumerate(payloads):
            if not np.isfinite(ga[a, k]) or ga[a, k] > 200e-6:
                continue
            for factor, locks in ((0.98, False), (1.02, True)):
                v = assess(d, (0.0, -kg * G), factor * ga[a, k], points=3)
                assert (v.locked_at_contracted) == locks, (angle, kg, factor)


def test_critical_angle_is_the_largest_that_extends(proto):
    value = critical_angle(proto, (0.0, -G), 10e-6)[0]
    below = proto.with_changes(limits={"max_base_angle_deg": value.critical - 0.02})
    above = proto.with_changes(limits={"max_base_angle_deg": value.critical + 0.02})
    assert assess(below, (0.0, -G), 10e-6).verdict == "extends"
    assert assess(above, (0.0, -G), 10e-6).verdict != "extends"


def test_report_explains_the_lock(proto, tmp_path):
    from mera.present.report import QUICK_SWEEP, build_report

    page = build_report(proto, tmp_path / "out", sweep_spec=QUICK_SWEEP).read_text()
    q1, q2 = proto.contracted_posture
    ga_load = critical_clearance(proto, q1, q2, (0.0, -G))[0].critical
    assert "Where it locks" in page
    assert f"{ga_load * 1e6:.3f} µm" in page
    assert "Fix: a stopper at" in page
    assert "critical_mode.png" in page and (tmp_path / "out" / "critical_mode.png").is_file()


def test_the_app_names_the_same_critical_clearance(proto):
    from mera.app.designer.compute import extension
    from mera.app.designer.figures import verdict_words

    load = (0.0, -G)
    _, _, text, _ = verdict_words(proto, extension(proto, load), load)
    located = critical_clearance(proto, *proto.contracted_posture, load)[0].critical
    assert f"{located * 1e6:.3f} µm" in text
