"""The paper's deformation model (section IV-B/C, eqs. 16-23), batch first.

Joint forces come from the rigid-body statics (:mod:`mera.statics`) on the undeformed frame.
Each link's bending is taken from the force at its *upper* (overhanging) end, each pin's
clearance shifts the forward link by Ga along the load it transmits, and the frame is redrawn
from the base shaft to the tip.

Decisions where the extracted text is ambiguous (also in docs/model.md):

* Eq. (16) is the projection of the force *on the back link* at its upper end onto that link's
  normal ``n = u rotated +90 deg``: the base link 1 and every b_k (parallel to u1) at D_k,
  base link 2 and every a_k (parallel to u2) at E_k.
* Eq. (17), overhanging beam: link b_k is supported at its lower hinge E_{k-1} and at its
  crossing pin C_k (span l_k) and overhangs by l_{k+1} to D_k:
  ``delta_Dk = P l_{k+1}^2 (l_k + l_{k+1}) / (3 E I)``, perpendicular to the link, positive
  along n. With only end and pin loads this is exact for the joint positions. The tip links
  (segment n) have no overhang (l_{n+1} = 0): their only bending would come from their own
  weight, which the paper model (point loads at joints) does not see.
* Eq. (18): the base links are cantilevers clamped at O by their motors.
* Eqs. (20)-(21): at every pin (O, D_k, E_k, C_k, C_n) the forward link's hole centre sits Ga
  away from the back link's pin centre, *along the force the forward link transmits to the
  pin* (minus the statics ``force``): the load pushes the forward part through the gap. At O
  each base link moves on the shaft; at C_k link b_k moves relative to link a_k. A pin that
  carries no force (|F| < 1e-12 N) takes no shift.
* Eqs. (22)-(23), the redraw, read as a closure from base to tip: the base links are rotated
  to the motor angles about their (shifted) pivots; then, segment by segment, links a_k and b_k
  are pivoted about their (shifted) lower ends until their crossing pins meet with the C_k
  clearance shift between them (two circles of radius l_k, the intersection on the tip side),
  and their upper ends follow with the overhang deflection of eq. (17). When the two circles
  do not meet, the segment has been driven past 180 deg and the frame does not close
  (``closed = False``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design import ScissorDesign
from ..kinematics import JointPositions, unit
from ..statics import cross2, perp, solve_statics
from .result import DeformationResult


def normal_load(force: np.ndarray, link_direction: np.ndarray) -> np.ndarray:
    """Load perpendicular to a link, paper eq. (16), N.

    ``P = F . n`` with ``n = (-sin theta, cos theta)`` the link normal; ``force`` and
    ``link_direction`` (unit) broadcast over the last axis of length 2.
    """
    return np.sum(force * perp(link_direction), axis=-1)


def overhang_deflection(load, span, overhang, bending_stiffness: float):
    """Tip deflection of an overhanging beam, paper eq. (17), m.

    ``delta = P b^2 (a + b) / (3 E I)``: supports a = ``span`` (m) apart, the load P (N) at the
    end of the overhang b = ``overhang`` (m); E I in N m^2. Positive along the load.
    """
    overhang = np.asarray(overhang, dtype=float)
    return np.asarray(load) * overhang**2 * (np.asarray(span) + overhang) / (3 * bending_stiffness)


def cantilever_deflection(load, length, bending_stiffness: float):
    """Tip deflection of a cantilever (the base link), paper eq. (18), m.

    ``delta = P l^3 / (3 E I)``; P in N, l in m, E I in N m^2. Positive along the load.
    """
    return np.asarray(load) * np.asarray(length) ** 3 / (3 * bending_stiffness)


def deflection_vector(deflection, link_direction: np.ndarray) -> np.ndarray:
    """x/y parts of a perpendicular deflection, paper eq. (19), m: ``delta * n``."""
    return np.asarray(deflection)[..., None] * perp(link_direction)


def clearance_shift(force: np.ndarray, clearance: float) -> np.ndarray:
    """Clearance displacement along a force direction, paper eqs. (20)-(21), m.

    ``theta = atan2(Fy, Fx)``, ``G = Ga (cos theta, sin theta)``; zero where |F| < 1e-12 N.
    """
    magnitude = np.linalg.norm(force, axis=-1)
    loaded = magnitude > 1e-12
    theta = np.arctan2(force[..., 1], force[..., 0])
    return np.where(loaded[..., None], clearance * unit(theta), 0.0)


def close_crossing(
    lower_a: np.ndarray,
    lower_b: np.ndarray,
    half_length: float,
    shift_c: np.ndarray,
    forward: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Crossing pin of a segment whose links pivot about given lower ends (eqs. 22-23 redraw).

    Finds C_a on link a with ``|C_a - lower_a| = l`` and ``|C_a + shift_c - lower_b| = l``
    (link b's hole is ``shift_c`` from a's pin), the intersection on the ``forward`` side.
    Returns ``(C_a, closes)``; where the circles do not meet, C_a is the midpoint (the segment
    at 180 deg) and ``closes`` is False.
    """
    centre_b = lower_b - shift_c
    chord = centre_b - lower_a
    half = 0.5 * np.linalg.norm(chord, axis=-1)
    closes = half < half_length
    along = chord / np.maximum(2 * half, 1e-300)[..., None]
    side = perp(along)
    side = np.where((np.sum(side * forward, axis=-1) < 0)[..., None], -side, side)
    height = np.sqrt(np.clip(half_length**2 - half**2, 0.0, None))
    return 0.5 * (lower_a + centre_b) + height[..., None] * side, closes


def opening_angle(a_lower, a_upper, b_lower, b_upper) -> np.ndarray:
    """Opening angle of a segment, rad in [0, 2 pi): chord of a minus chord of b.

    ``a`` is the link D_{k-1}-E_k, ``b`` the link E_{k-1}-D_k. Above pi the segment is past
    the singular posture.
    """
    chord_a, chord_b = a_upper - a_lower, b_upper - b_lower
    angle = np.arctan2(cross2(chord_b, chord_a), np.sum(chord_a * chord_b, axis=-1))
    return np.mod(angle, 2 * np.pi)


@dataclass(frozen=True)
class Redraw:
    """Every link's deformed end points from the base-to-tip redraw (batch shape B), m.

    Base link i runs from ``base_pivot[..., i]`` (its hole on the shaft) to
    ``base_end[..., i]`` (D_0 for i = 0, E_0 for i = 1). For segment k = 1..n (index k - 1):
    link a_k from ``a_lower`` (its hole at D_{k-1}) through its pin ``a_c`` at C_k to
    ``a_upper`` (E_k, or C_n on the tip link); link b_k from ``b_lower`` (at E_{k-1}) through
    its hole ``b_c`` to ``b_upper`` (D_k or C_n).
    """

    base_pivot: np.ndarray
    base_end: np.ndarray
    a_lower: np.ndarray
    a_c: np.ndarray
    a_upper: np.ndarray
    b_lower: np.ndarray
    b_c: np.ndarray
    b_upper: np.ndarray
    closed: np.ndarray
    failed_segment: np.ndarray


def redraw(design: ScissorDesign, st, clearance: float, bending: bool = True) -> Redraw:
    """The redraw of eqs. (19)-(23) from a statics result ``st`` (see the module notes).

    ``bending=False`` keeps the links straight: the purely kinematic displacement field of the
    clearances, which the nonlinear model uses as its predictor.
    """
    ideal = st.positions
    batch = st.motor_torque.shape[:-1]
    n = design.n
    lengths = np.append(design.half_lengths, 0.0)
    ei = design.bending_stiffness if bending else np.inf
    q1 = np.arctan2(ideal.D[..., 0, 1] - ideal.C[..., 0, 1], ideal.D[..., 0, 0] - ideal.C[..., 0, 0])
    q2 = np.arctan2(ideal.E[..., 0, 1] - ideal.C[..., 0, 1], ideal.E[..., 0, 0] - ideal.C[..., 0, 0])
    u1, u2 = unit(q1), unit(q2)
    forward = u1 + u2

    back_D = st.back_link_force_D(design)  # force on b_k / base 1 at D_k
    back_E = st.back_link_force_E(design)
    shift_D = clearance_shift(-st.force_D, clearance)  # forward link relative to the pin
    shift_E = clearance_shift(-st.force_E, clearance)
    shift_C = clearance_shift(-st.force_C, clearance)  # b_k relative to a_k
    shift_O = clearance_shift(-st.reaction_O, clearance)  # base link i relative to the shaft

    nan = lambda *shape: np.full(batch + shape, np.nan)  # noqa: E731
    a_lower, a_c, a_upper = nan(n, 2), nan(n, 2), nan(n, 2)
    b_lower, b_c, b_upper = nan(n, 2), nan(n, 2), nan(n, 2)
    # Base links: rigid rotation to the motor angle about the shifted pivot, cantilever bend.
    l1 = lengths[0]
    pivot = ideal.C[..., 0, None, :] + shift_O
    end = np.stack(
        [
            pivot[..., 0, :] + l1 * u1 + deflection_vector(
                cantilever_deflection(normal_load(back_D[..., 0, :], u1), l1, ei), u1),
            pivot[..., 1, :] + l1 * u2 + deflection_vector(
                cantilever_deflection(normal_load(back_E[..., 0, :], u2), l1, ei), u2),
        ],
        axis=-2,
    )
    top_D, top_E = end[..., 0, :], end[..., 1, :]  # the back link's pins at D_{k-1}, E_{k-1}
    closed = np.ones(batch, dtype=bool)
    failed = np.full(batch, -1, dtype=int)
    for k in range(1, n + 1):  # segments, base to tip
        lo_a = top_D + shift_D[..., k - 1, :]
        lo_b = top_E + shift_E[..., k - 1, :]
        c_pin, closes = close_crossing(lo_a, lo_b, lengths[k - 1], shift_C[..., k - 1, :], forward)
        failed = np.where(closed & ~closes, k, failed)
        closed = closed & closes
        c_pin = np.where(closed[..., None], c_pin, np.nan)
        c_hole = c_pin + shift_C[..., k - 1, :]
        a_lower[..., k - 1, :], a_c[..., k - 1, :] = lo_a, c_pin
        b_lower[..., k - 1, :], b_c[..., k - 1, :] = lo_b, c_hole
        if k == n:
            a_upper[..., k - 1, :] = c_pin
            b_upper[..., k - 1, :] = c_hole
            break
        dir_a = (c_pin - lo_a) / lengths[k - 1]
        dir_b = (c_hole - lo_b) / lengths[k - 1]
        span, over = lengths[k - 1], lengths[k]
        bend_E = overhang_deflection(normal_load(back_E[..., k, :], u2), span, over, ei)
        bend_D = overhang_deflection(normal_load(back_D[..., k, :], u1), span, over, ei)
        top_E = c_pin + over * dir_a + deflection_vector(bend_E, dir_a)
        top_D = c_hole + over * dir_b + deflection_vector(bend_D, dir_b)
        a_upper[..., k - 1, :], b_upper[..., k - 1, :] = top_E, top_D
    return Redraw(base_pivot=pivot, base_end=end, a_lower=a_lower, a_c=a_c, a_upper=a_upper,
                  b_lower=b_lower, b_c=b_c, b_upper=b_upper, closed=closed, failed_segment=failed)


def deform_paper(design: ScissorDesign, q1, q2, load=(0.0, 0.0), clearance=None):
    """The paper's deformation model for a batch of postures (see the module notes).

    ``q1``, ``q2`` rad; ``load`` W at C_n, N; ``clearance`` Ga, m (default: the design's).
    Returns a :class:`~mera.deformation.result.DeformationResult`.
    """
    ga = design.joints.clearance if clearance is None else float(clearance)
    st = solve_statics(design, q1, q2, load)
    r = redraw(design, st, ga)
    n = design.n
    D = np.concatenate([r.base_end[..., :1, :], r.b_upper[..., :-1, :]], axis=-2)
    E = np.concatenate([r.base_end[..., 1:, :], r.a_upper[..., :-1, :]], axis=-2)
    C = np.concatenate([st.positions.C[..., :1, :], r.a_c], axis=-2)
    opening = opening_angle(r.a_lower[..., : n - 1, :], r.a_upper[..., : n - 1, :],
                            r.b_lower[..., : n - 1, :], r.b_upper[..., : n - 1, :])
    return DeformationResult(
        model="paper",
        ideal=st.positions,
        positions=JointPositions(D=D, E=E, C=C),
        opening_angle=opening,
        motor_torque=st.motor_torque,
        rigid_motor_torque=st.motor_torque,
        closed=r.closed,
        failed_segment=r.failed_segment,
    )
