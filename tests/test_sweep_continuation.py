"""The sweep read off the continuation (issue 23): every cell as the verdict engine says.

The cells of `mera sweep` follow from the located critical clearances and one extension path per
(angle, payload) instead of every cell's whole path. These tests sample cells on both sides of
the lock boundary with the verdict engine itself (:func:`mera.analysis.verdict.assess`), check
the fallback to whole paths, and check the two shortcuts the sweep takes: a remembered
equilibrium is the one a fresh solve gives, and a posture past its critical clearance is
solved the same without the solver's rescue.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import mera.analysis.sweeps as sweeps
from mera.analysis.sweeps import SweepSpec, lock_boundary, run_sweep
from mera.analysis.verdict import VERDICTS, assess
from mera.deformation.memo import MemoFrameSolver
from mera.deformation.nonlinear import FrameSolver
from mera.design import resolve_design

G = 9.80665  # standard gravity, m/s^2 (written here, not imported)
POINTS = 7
SAFETY = 1.5


@pytest.fixture(scope="module")
def proto():
    return resolve_design("iros2019")


@pytest.fixture(scope="module")
def around_boundary(proto):
    """A sweep whose clearances sit 3 % either side of each (angle, payload)'s located
    critical clearance, and those critical clearances."""
    angles, payloads = (165.0, 170.0), (0.0, 1.0)
    critical = lock_boundary(proto, angles, payloads)
    gaps = sorted({0.0} | {round(f * g, 12) for g in critical.ravel() for f in (0.97, 1.03)})
    spec = SweepSpec(angles, tuple(gaps), payloads, points=POINTS, safety=SAFETY)
    return spec, critical, run_sweep(proto, spec)


def test_cells_either_side_of_the_boundary_are_the_verdict_engines(proto, around_boundary):
    spec, critical, result = around_boundary
    checked = {"below": 0, "above": 0}
    for a, angle in enumerate(spec.max_base_angle_deg):
        design = proto.with_changes(limits={"max_base_angle_deg": angle})
        for k, kg in enumerate(spec.payload):
            for c, ga in enumerate(spec.clearance):
                side = ga / critical[a, k]
                if not (0.96 < side < 1.04 or ga == 0.0):
                    continue  # the cells at the other rows' boundaries: covered by the rows
                load = (0.0, -kg * G)
                v = assess(design, load, ga, points=POINTS, safety=SAFETY)
                mechanism = assess(design, load, ga, points=POINTS)
                where = (angle, ga, kg)
                assert VERDICTS[result.verdict[a, c, k]] == v.verdict, where
                assert VERDICTS[result.mechanism_verdict[a, c, k]] == mechanism.verdict, where
                # the boundary says which side locks, and the engine agrees
                assert mechanism.locked_at_contracted == (ga > critical[a, k]), where
                if v.peak_torque is None:
                    assert np.isnan(result.peak_torque[a, c, k]), where
                    assert np.isnan(result.min_margin_deg[a, c, k]), where
                else:
                    assert result.peak_torque[a, c, k] == pytest.approx(v.peak_torque, rel=1e-12)
                    assert result.min_margin_deg[a, c, k] == pytest.approx(
                        math.degrees(v.min_margin), rel=1e-12
                    )
                u = v.strength["utilization"]
                if u is None:
                    assert np.isnan(result.utilization[a, c, k])
                else:
                    assert result.utilization[a, c, k] == pytest.approx(u, rel=1e-12)
                    assert result.limiting[a, c, k] == v.strength["limiting"]
                if ga:
                    checked["below" if side < 1 else "above"] += 1
    assert checked == {"below": 4, "above": 4}
    # both shortcuts were taken: cells read off their contracted posture alone, and cells of
    # rows whose contracted posture is the worst of the path
    assert {0, 1} <= set(np.unique(result.decided_by).tolist())


def test_whole_paths_where_the_contracted_posture_is_not_the_worst(
    proto, around_boundary, monkeypatch
):
    """The fallback: with every row's check failing, each passing cell's whole path is
    solved, and the numbers are the same."""
    spec, _, quick = around_boundary
    monkeypatch.setattr(sweeps, "_contracted_is_worst", lambda run, safety: False)
    slow = run_sweep(proto, spec)
    assert 2 in slow.decided_by and 1 not in slow.decided_by
    for name in ("verdict", "mechanism_verdict", "peak_torque", "min_margin_deg", "utilization"):
        np.testing.assert_array_equal(getattr(slow, name), getattr(quick, name), err_msg=name)


def test_the_maps_from_the_continuation_equal_every_path_sampled(proto):
    """The sampled route (every cell's whole path: the paper model's and Dask's) and the
    continuation's give the same arrays, bit for bit, on a map with every kind of cell."""
    spec = SweepSpec((150.0, 170.0, 175.0), (0.0, 10e-6), (0.0, 2.0), points=5, safety=SAFETY)
    fast = run_sweep(proto, spec)
    sampled = run_sweep(proto, spec, mapper=lambda fn, calls: (fn(*c) for c in calls))
    assert sampled.decided_by is None
    for name in ("verdict", "mechanism_verdict", "peak_torque", "min_margin_deg", "utilization"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(sampled, name), err_msg=name)
    assert set(fast.verdict_names().ravel()) >= {"singular", "no_equilibrium", "overstressed"}


def test_a_remembered_equilibrium_is_a_fresh_solve(proto):
    q1 = np.radians([5.0, 12.0, 30.0, 5.0])
    q2 = np.radians([175.0, 168.0, 150.0, 175.0])
    load = np.array([[0.0, -G], [0.0, -G], [0.0, 0.0], [0.0, 0.0]])  # two lock, two hold
    fresh = FrameSolver(proto).solve(q1, q2, load, 10e-6)
    assert fresh.converged.tolist() == [False, True, True, True]
    memo = MemoFrameSolver(proto)
    memo.solve(q1[1:3], q2[1:3], load[1:3], 10e-6)  # part of the batch first
    again = memo.solve(q1, q2, load, 10e-6)
    for name in ("u", "holding_torque", "pin_displacement", "converged", "load_factor"):
        np.testing.assert_array_equal(getattr(again, name), getattr(fresh, name), err_msg=name)
    # (the rescue of a locking posture solves it at Ga = 0 too: through the memo as well)
    held = memo.remembered
    twice = memo.solve(q1, q2, load, 10e-6)
    assert twice.iterations == 0 and memo.remembered == held  # nothing solved again
    # other options or another clearance are other entries
    memo.solve(q1[2:3], q2[2:3], load[2:3], 10e-6, load_steps=3)
    memo.solve(q1[2:3], q2[2:3], load[2:3], 11e-6)
    assert memo.remembered == held + 2


@pytest.mark.parametrize(
    "angle, kg, ga",
    [(170.0, 1.0, 5e-6), (175.0, 0.0, 10e-6), (175.0, 1.0, 10e-6)],
    ids=["past a fold", "unstable start, none found", "unstable start, snapped through"],
)
def test_past_the_branch_end_the_rescue_changes_nothing(proto, angle, kg, ga):
    """The rescue follows the clearance from 0 along the branch whose end the critical
    clearance locates: past it, the solve without the rescue is the solve with it."""
    half = math.radians(angle) / 2
    q1, q2 = np.array([math.pi / 2 - half]), np.array([math.pi / 2 + half])
    load = np.array([[0.0, -kg * G]])
    (critical,) = sweeps.boundary_values(proto, [angle], [kg])
    assert critical.kind in ("fold", "unstable_start") and ga > critical.critical
    full = FrameSolver(proto).solve(q1, q2, load, ga)
    memo = MemoFrameSolver(proto)
    quick = memo.solve_past_branch_end(q1, q2, load, ga)
    recalled = memo.solve(q1, q2, load, ga)
    assert recalled.iterations == 0
    for name in ("u", "holding_torque", "converged"):
        np.testing.assert_array_equal(getattr(quick, name), getattr(full, name))
        np.testing.assert_array_equal(getattr(recalled, name), getattr(full, name))


def test_postures_of_several_clearances_past_their_branch_end_share_one_batch(proto):
    """The sweep and the solutions solve every locked posture in one batch, each row with its
    own clearance: each row is what the full solve (with its rescue) gives that posture alone,
    and is then recalled for its own clearance given as one number."""
    cases = [(170.0, 1.0, 5e-6), (175.0, 0.0, 10e-6), (175.0, 1.0, 10e-6), (170.0, 1.0, 15e-6)]
    half = np.radians([a for a, _, _ in cases]) / 2
    q1, q2 = math.pi / 2 - half, math.pi / 2 + half
    load = np.array([[0.0, -kg * G] for _, kg, _ in cases])
    memo = MemoFrameSolver(proto)
    gaps = np.concatenate([memo.pin_gaps(ga, 1) for _, _, ga in cases])
    batch = memo.solve_past_branch_end(q1, q2, load, gaps)
    alone = FrameSolver(proto)
    for i, (_, _, ga) in enumerate(cases):
        row = slice(i, i + 1)
        full = alone.solve(q1[row], q2[row], load[row], ga)
        recalled = memo.solve(q1[row], q2[row], load[row], ga)
        assert recalled.iterations == 0  # remembered under its own clearance
        for name in ("u", "holding_torque", "converged"):
            np.testing.assert_array_equal(getattr(batch, name)[row], getattr(full, name))
            np.testing.assert_array_equal(getattr(recalled, name), getattr(full, name))
