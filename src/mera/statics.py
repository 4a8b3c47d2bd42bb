"""Joint forces and motor torques of the 2-DOF scissor (paper section IV-A, eqs. 5-15).

The frame is statically determinate once both base links are held by their motors
(2n + 2 rigid links, 6n + 6 equations and unknowns), so rigid-body statics gives the exact
joint forces whatever the stiffness. Like the paper, we solve it segment by segment from the
tip links down to the base links: each segment's two links give four equations (force balance
of the pair, eqs. 5-6, and the moment of each link about its crossing pin, eqs. 7-8) for the
four force components at its lower hinges, the crossing-pin force follows from one link's
balance, and the base links give the reaction at O and the motor torques (eq. 15).

Bodies and naming (docs/conventions.md): segment k = 1..n has link ``a_k`` (D_{k-1}-C_k-E_k,
parallel to u2) and link ``b_k`` (E_{k-1}-C_k-D_k, parallel to u1); segment n's links are the
tip links, whose upper portion has length ``l_{n+1} = 0`` (E_n = D_n = C_n).

Sign conventions of the results (all N, in the scissor frame):

* ``force_D[k]``, ``force_E[k]``: the force that the pin at D_k (E_k) exerts on the *forward*
  link, the one further from the base: a_{k+1} at D_k, b_{k+1} at E_k. The back link
  (b_k or base link 1 at D_k) receives ``w_pin - force`` (the pin's own weight goes to it).
* ``force_C[k-1]`` (C_1..C_n): the force on link b_k from link a_k through the crossing pin.
  The crossing pin's weight, and at C_n the pin's weight and the payload W, are carried by a_k.
* ``reaction_O[i]``: the force of the base shaft on base link i + 1.
* ``motor_torque[i]``: the torque motor i + 1 applies to its base link to hold the posture,
  counter-clockwise positive.

Assumptions where the extracted text is silent (also in docs/model.md):

* Link self-weight is distributed uniformly along each link (the paper, section V, lumps it
  at the crossing pin C_i, which is the same resultant for a crossing link with equal halves).
* Joint parts are point masses at their joint: ``mass_outer`` at each D_k, E_k,
  ``mass_center`` at C_1..C_{n-1}, ``mass_tip`` at C_n.
* Statics on the undeformed geometry (the paper's model); the large-deflection model
  re-solves equilibrium on the deformed frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import GRAVITY, ScissorDesign
from .kinematics import JointPositions, joint_positions, unit
from .vectors import cross2


@dataclass(frozen=True)
class LoadCase:
    """The point and link weights of a design, N (vertical components; gravity is -y)."""

    outer: float  # weight of the joint part at each D_k / E_k
    center: float  # at each C_k, k < n
    tip: float  # at C_n
    link: np.ndarray  # weight of link a_k (and b_k), k = 1..n, shape (n,)
    base: float  # weight of each base link

    @classmethod
    def of(cls, design: ScissorDesign) -> LoadCase:
        j = design.joints
        w = design.mass_per_length * GRAVITY
        return cls(
            outer=j.mass_outer * GRAVITY,
            center=j.mass_center * GRAVITY,
            tip=j.mass_tip * GRAVITY,
            link=w * design.link_lengths,
            base=w * design.half_lengths[0],
        )


def down(weight) -> np.ndarray:
    """A weight (N, scalar or array) as a force vector (0, -w)."""
    weight = np.asarray(weight, dtype=float)
    return np.stack([np.zeros_like(weight), -weight], axis=-1)


@dataclass(frozen=True)
class StaticsResult:
    """Joint forces and motor torques for a batch of postures (batch shape B); see module doc."""

    positions: JointPositions
    motor_torque: np.ndarray  # B + (2,), N m
    force_D: np.ndarray  # B + (n, 2), N
    force_E: np.ndarray  # B + (n, 2), N
    force_C: np.ndarray  # B + (n, 2), N, C_1..C_n
    reaction_O: np.ndarray  # B + (2, 2), N

    def back_link_force_D(self, design: ScissorDesign) -> np.ndarray:
        """Force on the back link (b_k, or base link 1) at each D_k, N."""
        return down(LoadCase.of(design).outer) - self.force_D

    def back_link_force_E(self, design: ScissorDesign) -> np.ndarray:
        """Force on the back link (a_k, or base link 2) at each E_k, N."""
        return down(LoadCase.of(design).outer) - self.force_E


def segment_lower_forces(
    u_a: np.ndarray,
    u_b: np.ndarray,
    half_length: float,
    moment_a: np.ndarray,
    moment_b: np.ndarray,
    known_sum: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Lower-hinge forces of one segment, paper eqs. (5)-(10) and (13)-(14).

    Link a (direction ``u_a``) and link b (``u_b``) cross at pin C, each with its lower hinge
    at distance ``half_length`` (m) below C along its own direction. With ``moment_a`` /
    ``moment_b`` the moments about C (N m) of the known forces on each link and ``known_sum``
    the sum of all known forces on the pair (N), the unknown forces F_a, F_b at the lower
    hinges satisfy

    * eqs. (7)-(8), moments about C:  ``u_a x F_a = M_a / l``,  ``u_b x F_b = M_b / l``
      (the lower hinge sits at ``-l u``, so ``(-l u) x F + M = 0``);
    * eqs. (5)-(6), force balance of the pair: ``F_a + F_b = -S``.

    Writing ``F_a = alpha u_a + beta n_a`` and ``F_b = gamma u_b + delta n_b`` (n = u rotated
    +90 deg) gives ``beta``, ``delta`` directly and a 2 x 2 system for the axial parts whose
    determinant is ``u_b x u_a = -sin(Delta)``: the statics is singular at Delta = 180 deg,
    the posture the paper analyses. Returns ``(F_a, F_b)``, N.
    """
    u_a, u_b, known_sum = np.asarray(u_a), np.asarray(u_b), np.asarray(known_sum)
    (fax, fay), (fbx, fby) = _segment_lower_forces_xy(
        u_a[..., 0], u_a[..., 1], u_b[..., 0], u_b[..., 1], half_length,
        np.asarray(moment_a), np.asarray(moment_b), known_sum[..., 0], known_sum[..., 1])
    return np.stack([fax, fay], axis=-1), np.stack([fbx, fby], axis=-1)


def _segment_lower_forces_xy(uax, uay, ubx, uby, half_length, moment_a, moment_b, sx, sy):
    """:func:`segment_lower_forces` on x / y components (one array over the batch each; the
    (..., 2) slices of (..., n, 2) arrays make numpy loop over pairs): same operations, same
    order, same bits. Returns ``((F_a x, F_a y), (F_b x, F_b y))``."""
    nax, nay, nbx, nby = -uay, uax, -uby, ubx  # n = u rotated +90 deg
    beta = moment_a / half_length
    delta = moment_b / half_length
    rx = (-sx - beta * nax) - delta * nbx
    ry = (-sy - beta * nay) - delta * nby
    alpha = (rx * uby - ry * ubx) / (uax * uby - uay * ubx)  # cross2(u_a, u_b) = -sin(Delta)
    gamma = (rx * uay - ry * uax) / (ubx * uay - uby * uax)
    return ((alpha * uax + beta * nax, alpha * uay + beta * nay),
            (gamma * ubx + delta * nbx, gamma * uby + delta * nby))


def base_link_torque(hinge: np.ndarray, hinge_force: np.ndarray, centroid, weight) -> np.ndarray:
    """Motor torque holding a base link, paper eq. (15), N m.

    Moment balance of the base link about O: ``tau + r_hinge x F_hinge + r_c x W = 0``,
    with ``F_hinge`` the force on the base link at its outer hinge (N), ``r`` from O (m).
    """
    return -(cross2(hinge, hinge_force) + cross2(centroid, weight))


def solve_statics(design: ScissorDesign, q1, q2, load=(0.0, 0.0)) -> StaticsResult:
    """Joint forces and motor torques for a batch of postures and tip loads.

    ``q1``, ``q2``: rad, any broadcastable shapes; ``load``: tip load W = (Wx, Wy) at C_n, N,
    shape broadcastable to batch + (2,). Postures are not checked here (use
    :func:`mera.kinematics.check_postures` on user input).
    """
    q1 = np.asarray(q1, dtype=float)
    q2 = np.asarray(q2, dtype=float)
    load = np.asarray(load, dtype=float)
    batch = np.broadcast_shapes(q1.shape, q2.shape, load.shape[:-1])
    q1, q2 = np.broadcast_to(q1, batch), np.broadcast_to(q2, batch)
    load = np.broadcast_to(load, batch + (2,))

    n = design.n
    lengths = np.append(design.half_lengths, 0.0)  # l_1..l_n, l_{n+1} = 0
    weights = LoadCase.of(design)
    pos = joint_positions(design, q1, q2)
    u1, u2 = unit(q1), unit(q2)
    w_outer = down(weights.outer)
    # The recursion on x / y components, one array over the batch each: the same operations
    # in the same order as on (..., 2) vectors, so the same bits, 1.4x faster.
    u1x, u1y, u2x, u2y = u1[..., 0], u1[..., 1], u2[..., 0], u2[..., 1]
    wo = -weights.outer  # a joint part's weight (0, wo), N
    zero = np.zeros(batch)
    comps = [[None] * n for _ in range(6)]  # D x, D y, E x, E y, C x, C y per segment
    on_a_x = on_a_y = on_b_x = on_b_y = zero
    for k in range(n, 0, -1):  # loop over segments (tip to base), never over postures
        lower, upper = lengths[k - 1], lengths[k]
        wl = -weights.link[k - 1]  # the link's weight (0, wl), N
        centroid_offset = 0.5 * (upper - lower)  # link centroid relative to C_k, along u
        if k < n:
            on_a_x, on_a_y = 0.0 - comps[2][k], wo - comps[3][k]  # a_k is the back link at E_k
            on_b_x, on_b_y = 0.0 - comps[0][k], wo - comps[1][k]
            pin_x, pin_y = 0.0 + zero, -weights.center + zero
        else:
            pin_x, pin_y = 0.0 + load[..., 0], -weights.tip + load[..., 1]
        # cross2(a, b) = a_x b_y - a_y b_x
        moment_a = (((upper * u2x) * on_a_y - (upper * u2y) * on_a_x)
                    + ((centroid_offset * u2x) * wl - (centroid_offset * u2y) * 0.0))
        moment_b = (((upper * u1x) * on_b_y - (upper * u1y) * on_b_x)
                    + ((centroid_offset * u1x) * wl - (centroid_offset * u1y) * 0.0))
        known_x = ((on_a_x + on_b_x) + 2 * 0.0) + pin_x
        known_y = ((on_a_y + on_b_y) + 2 * wl) + pin_y
        (fa_x, fa_y), (fb_x, fb_y) = _segment_lower_forces_xy(
            u2x, u2y, u1x, u1y, lower, moment_a, moment_b, known_x, known_y)
        comps[0][k - 1], comps[1][k - 1] = fa_x, fa_y
        comps[2][k - 1], comps[3][k - 1] = fb_x, fb_y
        comps[4][k - 1] = -((fb_x + on_b_x) + 0.0)
        comps[5][k - 1] = -((fb_y + on_b_y) + wl)
    force_D, force_E, force_C = (
        np.stack([np.stack(comps[2 * j], axis=-1), np.stack(comps[2 * j + 1], axis=-1)], axis=-1)
        for j in range(3)
    )

    w_base = down(weights.base)
    on_base1 = w_outer - force_D[..., 0, :]
    on_base2 = w_outer - force_E[..., 0, :]
    half = 0.5 * design.half_lengths[0]
    tau1 = base_link_torque(pos.D[..., 0, :], on_base1, half * u1, w_base)
    tau2 = base_link_torque(pos.E[..., 0, :], on_base2, half * u2, w_base)
    reaction = np.stack([-(on_base1 + w_base), -(on_base2 + w_base)], axis=-2)
    return StaticsResult(
        positions=pos,
        motor_torque=np.stack([tau1, tau2], axis=-1),
        force_D=force_D,
        force_E=force_E,
        force_C=force_C,
        reaction_O=reaction,
    )


def motor_torques(design: ScissorDesign, q1, q2, load=(0.0, 0.0)) -> np.ndarray:
    """Motor torques (tau_1, tau_2), N m, batch + (2,): see :func:`solve_statics`."""
    return solve_statics(design, q1, q2, load).motor_torque
