"""The chance of a lock (issue 21, item 4): each Monte Carlo draw followed to its lock scale s*,
checked against the scalar critical clearance, the critical clearance of the draw's own
pattern, the verdict engine draw by draw, and the first-order estimate."""

from __future__ import annotations

import numpy as np
import pytest

from mera import resolve_design
from mera.analysis.critical import critical_clearance
from mera.analysis.montecarlo import (
    SCALE_KINDS,
    clearance_draws,
    clearance_monte_carlo,
    lock_scales,
)
from mera.analysis.critical import CLEARANCE_BOUND
from mera.analysis.verdict import judge, simulate_extension
from mera.deformation.clearance import group_masks, joint_mapping, frame_gaps
from mera.deformation.continuation import PARAMETER_TOLERANCE, Continuation, ParameterPath
from mera.deformation.nonlinear import FrameSolver

PROTO = resolve_design("iros2019")
Q = PROTO.contracted_posture
SELF_WEIGHT = (0.0, 0.0)


def _draw(gaps, i):
    return {k: v[i] for k, v in gaps.items()}


#: Two located folds of the same path agree to twice the located tolerance (m), whichever
#: start and steps led to them.
LOCATED = 2 * PARAMETER_TOLERANCE["clearance"]


def test_uniform_gaps_give_the_scalar_critical_clearance():
    """Every gap equal to g: s* = Ga* / g, Ga* the scalar critical clearance (followed from
    Ga = 0, where each draw starts near its fold)."""
    located = critical_clearance(PROTO, *Q, SELF_WEIGHT)[0].critical
    g = 12e-6
    for per in ("pin", "group"):
        mc = clearance_monte_carlo(PROTO, 3, low=g, high=g, load=SELF_WEIGHT, per=per)
        np.testing.assert_allclose(mc.lock_scale, located / g, rtol=LOCATED / located)
        assert (mc.lock_kind == SCALE_KINDS.index("fold")).all()
        assert mc.summary()["first_order"]["relative_error"]["max"] < LOCATED / located


def test_each_draw_is_the_critical_clearance_of_its_own_pattern():
    """A batch member's s* is `critical_clearance(..., pattern=draw)`'s extra["scale"]."""
    gaps = clearance_draws(PROTO, 0, 6, 5e-6, 10e-6, seed=3)
    scale, kind = lock_scales(PROTO, gaps, *Q, SELF_WEIGHT)
    for i in (0, 4):
        alone = critical_clearance(PROTO, *Q, SELF_WEIGHT, pattern=_draw(gaps, i))[0]
        assert alone.extra["scale"] == pytest.approx(scale[i], abs=LOCATED / alone.critical)
        assert SCALE_KINDS[kind[i]] == alone.kind


@pytest.mark.parametrize("load", [SELF_WEIGHT, PROTO.payload_force], ids=["self-weight", "1 kg"])
def test_lock_scales_against_short_steps_from_no_clearance(load):
    """Each draw's s* (started near its fold, and followed from Ga = 0 with the default
    steps) against continuations from Ga = 0 whose steps stay short (max_step 1, some 25
    steps to the fold under self-weight instead of 12). Draws 14, 82, 87 and 123 of seed 0
    are those whose last default step from Ga = 0 was long enough that the fold was once
    located 0.7-0.9 % early: the bracket's trials failed to converge and were taken for
    points past it."""
    solver = FrameSolver(PROTO)
    rows = (14, 82, 87, 123)
    gaps = {
        k: np.concatenate([clearance_draws(PROTO, i, i + 1)[k] for i in rows])
        for k in clearance_draws(PROTO, 0, 1)
    }
    g = frame_gaps(gaps, PROTO.n, (len(rows),))
    top = g.max(axis=1)
    load = np.asarray(load, dtype=float)
    b = len(rows)
    path = ParameterPath(
        solver,
        "clearance",
        np.full(b, Q[0]),
        np.full(b, Q[1]),
        np.tile(load, (b, 1)),
        np.zeros(b),
        gap_pattern=g / top[:, None],
    )
    start = solver.solve(np.array([Q[0]]), np.array([Q[1]]), load[None], 0.0)
    short = Continuation(
        path,
        np.zeros(b),
        np.repeat(start.u, b, axis=0),
        CLEARANCE_BOUND,
        max_step=1.0,
        max_steps=4000,
    ).run()
    assert (short.kind == "fold").all()
    for anchor in ("compute", None):  # near the fold; from Ga = 0 with the default steps
        scale, kind = lock_scales(PROTO, gaps, *Q, load, solver=solver, anchor=anchor)
        assert (kind == SCALE_KINDS.index("fold")).all()
        np.testing.assert_allclose(scale * top, short.parameter, rtol=0, atol=LOCATED)


def test_lock_probability_matches_the_verdict_engine_draw_by_draw():
    """In a 15-25 um band under self-weight (Ga* = 19.5 um) most draws lock: s* < 1 agrees
    with the verdict engine's own solve of every draw of a subsample."""
    mc = clearance_monte_carlo(PROTO, 24, low=15e-6, high=25e-6, load=SELF_WEIGHT, seed=5)
    gaps = clearance_draws(PROTO, 0, 24, 15e-6, 25e-6, seed=5)
    locks = 0
    for i in range(0, 24, 2):
        if abs(mc.lock_scale[i] - 1.0) < 1e-4:  # at the lock itself to the located tolerance
            continue
        run = simulate_extension(
            PROTO,
            SELF_WEIGHT,
            joint_mapping(frame_gaps(_draw(gaps, i), PROTO.n), PROTO.n),
            points=2,
        )
        locked = judge(run).locked_at_contracted
        assert locked == (mc.lock_scale[i] < 1.0), (i, mc.lock_scale[i])
        locks += locked
    assert 0 < locks < 12  # both outcomes are seen
    s = mc.summary()
    assert s["lock_probability"]["locked"] == int((mc.lock_scale < 1).sum())
    assert 0.5 < s["lock_probability"]["value"] < 0.95


def test_first_order_estimate_is_close_and_its_distance_is_reported():
    mc = clearance_monte_carlo(PROTO, 32, low=5e-6, high=10e-6, load=SELF_WEIGHT, per="group")
    first = mc.summary()["first_order"]
    assert first["uniform_critical_clearance"] == pytest.approx(19.4989e-6, rel=1e-4)
    assert first["relative_error"]["median"] < 2e-3
    assert first["lock_probability"] == 0.0 and first["difference"] == 0.0
    s = mc.summary()["lock_scale"]
    assert 2.0 < s["p1"] < s["p50"] < s["p99"] < 4.0  # 19.5 um over 5-10 um gaps


def test_group_draws_move_whole_groups_and_normal_stays_in_its_band():
    gaps = clearance_draws(PROTO, 0, 500, 5e-6, 10e-6, distribution="normal", per="group")
    g = frame_gaps(gaps, PROTO.n, (500,))
    for mask in group_masks(PROTO.n).values():
        assert (np.ptp(g[:, mask], axis=1) == 0).all()
    assert ((g >= 5e-6) & (g <= 10e-6)).all()
    # the normal's mass sits in the middle: about 68 % within the middle third (+-1 sigma)
    middle = np.mean(np.abs(g[:, 0] - 7.5e-6) < 2.5e-6 / 3)
    assert 0.6 < middle < 0.76


def test_percentiles_among_draws_stable_to_the_bound_are_inf_not_nan():
    """A draw stable up to the search's bound has s* = inf: a percentile that falls among such
    draws is inf (numpy's interpolation gives NaN there), elsewhere numpy's own value."""
    from mera.analysis.montecarlo import _percentiles

    mixed = _percentiles(np.array([3.0, np.inf, 1.0, 2.0]))
    assert mixed["p50"] == pytest.approx(2.5) and mixed["p1"] == pytest.approx(1.03)
    assert mixed["p95"] == np.inf and mixed["p99"] == np.inf
    assert all(v == np.inf for k, v in _percentiles(np.full(5, np.inf)).items() if k[0] == "p")
    # the open posture 30 deg / 150 deg under self-weight: no draw locks below 1 mm
    mc = clearance_monte_carlo(
        PROTO, 4, load=SELF_WEIGHT, posture=(np.radians(30), np.radians(150))
    )
    assert (mc.lock_kind == SCALE_KINDS.index("bound")).all()
    assert mc.summary()["lock_scale"]["p50"] == np.inf
