"""Synthetic measurements from the model itself: for examples, tests and benchmarks."""

from __future__ import annotations

import numpy as np

from ..design import GRAVITY, ScissorDesign
from .fit import predict
from .measurements import Measurements


def random_postures(
    design: ScissorDesign,
    count: int,
    rng: np.random.Generator,
    base_angle_deg=(40.0, 150.0),
    tilt_deg=(60.0, 120.0),
    payloads_kg=(0.0, 0.5, 1.0),
):
    """``count`` motor readings (q1, q2), rad, and tip loads (count, 2), N: base angle and
    tilt uniform in the given ranges (within the design's limits; the tilt range narrowed
    where a base link would leave 0..180 deg), each row's payload drawn
    from ``payloads_kg`` (hanging: load (0, -m g)). The readings are the base-link angles
    minus the design's zero offsets."""
    lim = design.limits
    lo = max(base_angle_deg[0], lim.min_base_angle_deg)
    hi = min(base_angle_deg[1], lim.max_base_angle_deg)
    delta = rng.uniform(lo, hi, count)
    # the tilt range, narrowed where a base link would leave 0..180 deg (2 deg margin)
    t_lo = np.maximum(max(tilt_deg[0], lim.min_tilt_deg), delta / 2 + 2)
    t_hi = np.minimum(min(tilt_deg[1], lim.max_tilt_deg), 180 - delta / 2 - 2)
    tilt = np.radians(t_lo + (t_hi - t_lo) * rng.uniform(0, 1, count))
    delta = np.radians(delta)
    offsets = design.motors.zero_offsets
    q1, q2 = tilt - delta / 2 - offsets[0], tilt + delta / 2 - offsets[1]
    mass = rng.choice(np.asarray(payloads_kg, dtype=float), count)
    load = np.stack([np.zeros(count), -mass * GRAVITY], axis=-1)
    return q1, q2, load


def synthesize(
    true_design: ScissorDesign,
    q1,
    q2,
    load,
    sigma: float,
    rng: np.random.Generator,
    points=("tip",),
    model: str = "nonlinear",
) -> Measurements:
    """Measurements of ``true_design`` (its zero offsets included) at the readings ``q1``,
    ``q2`` (rad) under ``load``: the model's points plus Gaussian noise of ``sigma`` m on
    every coordinate, ``sigma_m`` = sigma on every row."""
    q1, q2 = np.asarray(q1, dtype=float), np.asarray(q2, dtype=float)
    rows = len(q1)
    blank = Measurements(
        q1=q1,
        q2=q2,
        load=np.asarray(load, dtype=float),
        points=tuple(points),
        measured=np.zeros((rows, len(points), 2)),
        sigma=np.full(rows, sigma),
        lines=np.arange(rows) + 2,
        source="synthetic",
    )
    pred, closed = predict(true_design, blank, model)
    if not closed.all():
        raise ValueError(f"the true design locks at {int((~closed).sum())} of the postures")
    noisy = pred + rng.normal(0.0, sigma, pred.shape)
    return Measurements(
        q1=q1,
        q2=q2,
        load=blank.load,
        points=blank.points,
        measured=noisy,
        sigma=blank.sigma,
        lines=blank.lines,
        source="synthetic",
    )
