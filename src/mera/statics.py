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

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from .design import GRAVITY, ScissorDesign
from .compute.threads import worker_threads
from .kinematics import JointPositions
from .vectors import cross2


@dataclass(frozen=True)
class LoadCase:
    """The point and link weights of a design, N (vertical magnitudes; gravity is -y).

    Attributes
    ----------
    outer : float
        Weight of the joint part at each outer hinge D_k / E_k.
    center : float
        Weight at each crossing pin C_k, k < n.
    tip : float
        Weight at the tip pin C_n.
    link : numpy.ndarray, shape (n,)
        Weight of link a_k (and of b_k), k = 1..n.
    base : float
        Weight of each base link.

    Examples
    --------
    >>> from mera.design import resolve_design
    >>> from mera.statics import LoadCase
    >>> w = LoadCase.of(resolve_design("iros2019"))
    >>> round(w.outer, 4)  # 21 g x 9.80665 m/s^2
    0.2059
    """

    outer: float  # weight of the joint part at each D_k / E_k
    center: float  # at each C_k, k < n
    tip: float  # at C_n
    link: np.ndarray  # weight of link a_k (and b_k), k = 1..n, shape (n,)
    base: float  # weight of each base link

    @classmethod
    def of(cls, design: ScissorDesign) -> LoadCase:
        """The weights of ``design`` (its joint masses and link mass per metre, times g)."""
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
    """A weight as a force vector ``(0, -w)``.

    Parameters
    ----------
    weight : array_like, shape (...)
        Weight, N.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        The force, N (gravity is -y).

    Examples
    --------
    >>> from mera.statics import down
    >>> down(2.0).tolist()
    [0.0, -2.0]
    """
    weight = np.asarray(weight, dtype=float)
    return np.stack([np.zeros_like(weight), -weight], axis=-1)


@dataclass(frozen=True)
class StaticsResult:
    """Joint forces and motor torques for a batch of postures (batch shape B).

    The sign conventions are those of the module notes (and docs/conventions.md).

    Attributes
    ----------
    positions : mera.kinematics.JointPositions
        The rigid joint positions, m.
    motor_torque : numpy.ndarray, shape B + (2,)
        (tau_1, tau_2), N m, the holding torques of eq. (15).
    force_D, force_E : numpy.ndarray, shape B + (n, 2)
        Force of the pin at D_k (E_k) on the forward link, N.
    force_C : numpy.ndarray, shape B + (n, 2)
        Force on link b_k from link a_k through C_1 .. C_n, N.
    reaction_O : numpy.ndarray, shape B + (2, 2)
        Force of the base shaft on base link 1 and 2, N.

    Examples
    --------
    One posture under two tip loads is a batch of two:

    >>> from mera.design import resolve_design
    >>> from mera.statics import solve_statics
    >>> d = resolve_design("iros2019")
    >>> st = solve_statics(d, *d.contracted_posture, load=[(0.0, 0.0), (0.0, -9.8)])
    >>> st.motor_torque.shape, st.force_C.shape, st.reaction_O.shape
    ((2, 2), (2, 8, 2), (2, 2, 2))
    """

    positions: JointPositions
    motor_torque: np.ndarray  # B + (2,), N m
    force_D: np.ndarray  # B + (n, 2), N
    force_E: np.ndarray  # B + (n, 2), N
    force_C: np.ndarray  # B + (n, 2), N, C_1..C_n
    reaction_O: np.ndarray  # B + (2, 2), N

    def __repr__(self) -> str:
        from .reprs import short_repr

        torque = np.asarray(self.motor_torque)
        if torque.ndim == 1:
            return short_repr("StaticsResult", motor_torque=torque, segments=self.force_C.shape[-2])
        return short_repr("StaticsResult", batch=torque.shape[:-1], segments=self.force_C.shape[-2])

    def back_link_force_D(self, design: ScissorDesign) -> np.ndarray:
        """Force on the back link (b_k, or base link 1) at each D_k, N, shape B + (n, 2).

        The pin's own weight goes to the back link: ``(0, -w_outer) - force_D``.
        """
        return down(LoadCase.of(design).outer) - self.force_D

    def back_link_force_E(self, design: ScissorDesign) -> np.ndarray:
        """Force on the back link (a_k, or base link 2) at each E_k, N, shape B + (n, 2)."""
        return down(LoadCase.of(design).outer) - self.force_E


def segment_lower_forces(
    u_a: np.ndarray,
    u_b: np.ndarray,
    half_length: float,
    moment_a: np.ndarray,
    moment_b: np.ndarray,
    known_sum: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Lower-hinge forces of one segment, paper eqs. (5)-(10) and (13)-(14) [1]_.

    Link a (direction ``u_a``) and link b (``u_b``) cross at pin C, each with its lower hinge
    at distance ``half_length`` below C along its own direction. With ``moment_a`` /
    ``moment_b`` the moments about C of the known forces on each link and ``known_sum``
    the sum of all known forces on the pair, the unknown forces F_a, F_b at the lower
    hinges satisfy

    * eqs. (7)-(8), moments about C:  ``u_a x F_a = M_a / l``,  ``u_b x F_b = M_b / l``
      (the lower hinge sits at ``-l u``, so ``(-l u) x F + M = 0``);
    * eqs. (5)-(6), force balance of the pair: ``F_a + F_b = -S``.

    Writing ``F_a = alpha u_a + beta n_a`` and ``F_b = gamma u_b + delta n_b`` (n = u rotated
    +90 deg) gives ``beta``, ``delta`` directly and a 2 x 2 system for the axial parts whose
    determinant is ``u_b x u_a = -sin(Delta)``: the statics is singular at Delta = 180 deg,
    the posture the paper analyses.

    Parameters
    ----------
    u_a, u_b : array_like, shape (..., 2)
        Unit directions of links a and b.
    half_length : float
        l, m, from each lower hinge to C.
    moment_a, moment_b : array_like, shape (...)
        Moments about C of the known forces on link a and on link b, N m.
    known_sum : array_like, shape (..., 2)
        Sum S of the known forces on the pair, N.

    Returns
    -------
    F_a : numpy.ndarray, shape (..., 2)
        Force on link a at its lower hinge, N.
    F_b : numpy.ndarray, shape (..., 2)
        Force on link b at its lower hinge, N.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    A weight of 2 N hanging at the crossing of two links at +/- 45 deg is carried half by
    each hinge (1 N up each, with the horizontal parts cancelling):

    >>> import numpy as np
    >>> from mera.statics import segment_lower_forces
    >>> u_a = np.array([-1.0, 1.0]) / np.sqrt(2)
    >>> u_b = np.array([1.0, 1.0]) / np.sqrt(2)
    >>> F_a, F_b = segment_lower_forces(u_a, u_b, 0.1, 0.0, 0.0, np.array([0.0, -2.0]))
    >>> [round(float(v), 4) for v in F_a], [round(float(v), 4) for v in F_b]
    ([-1.0, 1.0], [1.0, 1.0])
    """
    u_a, u_b, known_sum = (np.asarray(v, dtype=float) for v in (u_a, u_b, known_sum))
    moment_a, moment_b = np.asarray(moment_a, dtype=float), np.asarray(moment_b, dtype=float)
    batch = np.broadcast_shapes(
        u_a.shape[:-1], u_b.shape[:-1], moment_a.shape, moment_b.shape, known_sum.shape[:-1]
    )
    u_a, u_b, known_sum = (np.broadcast_to(v, batch + (2,)) for v in (u_a, u_b, known_sum))
    moment = np.stack([np.broadcast_to(moment_a, batch), np.broadcast_to(moment_b, batch)])
    axes = _SegmentAxes.of(u_a[..., 0], u_a[..., 1], u_b[..., 0], u_b[..., 1])
    forces = _segment_solve(axes, half_length, moment, np.moveaxis(known_sum, -1, 0))
    return np.moveaxis(forces[0], 0, -1), np.moveaxis(forces[1], 0, -1)  # (2, 2) + batch


@dataclass(frozen=True)
class _SegmentAxes:
    """The link directions of a segment and what :func:`_segment_solve` derives from them
    alone (the same for every segment of a posture, so computed once per batch), stacked for
    component-wise arithmetic: shape (2, 2) + batch, [link a / b][x / y] unless noted."""

    u: np.ndarray  # [[u_a x, u_a y], [u_b x, u_b y]]
    u_swapped: np.ndarray  # [[u_a y, u_a x], [u_b y, u_b x]]
    normal: np.ndarray  # n = u rotated +90 deg: [[-u_a y, u_a x], [-u_b y, u_b x]]
    crossing: np.ndarray  # [[u_b y, u_b x], [u_a y, u_a x]]
    det: np.ndarray  # (2,) + batch: [cross2(u_a, u_b), cross2(u_b, u_a)] = [-sin, sin](Delta)

    @classmethod
    def of(cls, uax, uay, ubx, uby) -> _SegmentAxes:
        uax, uay, ubx, uby = np.broadcast_arrays(uax, uay, ubx, uby)
        return cls(
            u=_pairs(uax, uay, ubx, uby),
            u_swapped=_pairs(uay, uax, uby, ubx),
            normal=_pairs(-uay, uax, -uby, ubx),
            crossing=_pairs(uby, ubx, uay, uax),
            det=np.stack([uax * uby - uay * ubx, ubx * uay - uby * uax]),
        )


def _pairs(a, b, c, d) -> np.ndarray:
    """[[a, b], [c, d]] stacked on two leading axes (one copy of each)."""
    a = np.asarray(a)
    out = np.empty((2, 2) + a.shape)
    out[0, 0], out[0, 1], out[1, 0], out[1, 1] = a, b, c, d
    return out


def _segment_solve(axes: _SegmentAxes, half_length, moment, known, out=None) -> np.ndarray:
    """Eqs. (5)-(10) and (13)-(14) for both links of a segment at once, see
    :func:`segment_lower_forces`: ``moment`` (2,) + batch [M_a, M_b], N m; ``known``
    (2,) + batch [S_x, S_y], N. Returns the forces [[F_a x, F_a y], [F_b x, F_b y]], N,
    (2, 2) + batch, written into ``out`` if given.

    Each element sees the operations of the component formulas, in their order:
    ``beta = M_a / l``, ``delta = M_b / l``; ``r = (-S - beta n_a) - delta n_b``;
    ``alpha = cross2(r, u_b) / cross2(u_a, u_b)``, ``gamma = cross2(r, u_a) / cross2(u_b, u_a)``;
    ``F_a = alpha u_a + beta n_a``, ``F_b = gamma u_b + delta n_b``."""
    beta_delta = moment / half_length
    normal_parts = beta_delta[:, None] * axes.normal  # [beta n_a, delta n_b]
    r = (-known - normal_parts[0]) - normal_parts[1]
    products = r[None] * axes.crossing  # [[r_x u_b y, r_y u_b x], [r_x u_a y, r_y u_a x]]
    alpha_gamma = (products[:, 0] - products[:, 1]) / axes.det
    return np.add(alpha_gamma[:, None] * axes.u, normal_parts, out=out)


def base_link_torque(hinge: np.ndarray, hinge_force: np.ndarray, centroid, weight) -> np.ndarray:
    """Motor torque holding a base link, paper eq. (15) [1]_.

    Moment balance of the base link about O: ``tau + r_hinge x F_hinge + r_c x W = 0``.

    Parameters
    ----------
    hinge : array_like, shape (..., 2)
        Outer hinge (D_0 or E_0) from O, m.
    hinge_force : array_like, shape (..., 2)
        Force on the base link at its outer hinge, N.
    centroid : array_like, shape (..., 2)
        The link's centre of mass from O, m.
    weight : array_like, shape (..., 2)
        The link's weight as a force vector, N.

    Returns
    -------
    numpy.ndarray, shape (...)
        tau, N m, counter-clockwise positive.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    A horizontal 0.125 m base link with 1 N down at its hinge needs 0.125 N m
    counter-clockwise:

    >>> import numpy as np
    >>> from mera.statics import base_link_torque
    >>> tau = base_link_torque(np.array([0.125, 0.0]), np.array([0.0, -1.0]),
    ...                        np.array([0.0625, 0.0]), np.zeros(2))
    >>> round(float(tau), 4)
    0.125
    """
    return -(cross2(hinge, hinge_force) + cross2(centroid, weight))


#: Postures per chunk of :func:`solve_statics`: small enough that the temporaries of the
#: recursion stay in cache, large enough that numpy's per-call cost is small beside its
#: loops. The numbers do not depend on it: every operation is elementwise per posture.
_CHUNK = 8192


def _output_shapes(n: int) -> dict[str, tuple[int, ...]]:
    """Trailing shape of each per-posture output of :func:`solve_statics`, n segments."""
    return {
        "D": (n, 2),
        "E": (n, 2),
        "C": (n + 1, 2),
        "motor_torque": (2,),
        "force_D": (n, 2),
        "force_E": (n, 2),
        "force_C": (n, 2),
        "reaction_O": (2, 2),
    }


def solve_statics(design: ScissorDesign, q1, q2, load=(0.0, 0.0)) -> StaticsResult:
    """Joint forces and motor torques for a batch of postures and tip loads, eqs. (5)-(15) [1]_.

    The rigid-body statics of the whole frame, solved segment by segment from the tip links
    down to the base links (module notes). Postures are not checked here (use
    :func:`mera.kinematics.check_postures` on user input).

    The batch is solved ``_CHUNK`` postures at a time into preallocated outputs (the working
    memory is a few chunks, whatever the batch), on one thread per core (up to 4) when there
    is more than one chunk: numpy releases the GIL in its loops, and each chunk writes its own
    rows. The numbers are the same bits whatever the chunking and the threads. (A caller that
    already works in blocks of at most ``_CHUNK`` postures, as :mod:`mera.compute.batch` and
    :func:`mera.deformation.deform_paper` do, gets one chunk and no threads of its own.)

    Parameters
    ----------
    design : ScissorDesign
        The design (geometry, link and joint weights).
    q1, q2 : array_like, shape B
        Base-link angles, rad, any broadcastable shapes.
    load : array_like, shape B + (2,), optional
        Tip load W = (Wx, Wy) at C_n, N (default none). A carried mass m is ``(0, -m g)``.

    Returns
    -------
    StaticsResult
        Joint forces, base reactions and motor torques, batch shape the broadcast of
        ``q1``, ``q2`` and ``load[..., 0]``.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    The base shaft carries the whole weight of the scissor (vertical equilibrium):

    >>> import numpy as np
    >>> from mera.design import GRAVITY, resolve_design
    >>> from mera.statics import solve_statics
    >>> d = resolve_design("iros2019")
    >>> st = solve_statics(d, *d.contracted_posture)
    >>> round(float(st.reaction_O[..., 1].sum()), 4), round(d.total_mass * GRAVITY, 4)
    (18.4899, 18.4899)
    """
    q1 = np.asarray(q1, dtype=float)
    q2 = np.asarray(q2, dtype=float)
    load = np.asarray(load, dtype=float)
    batch = np.broadcast_shapes(q1.shape, q2.shape, load.shape[:-1])
    total = math.prod(batch)
    n = design.n
    out = {name: np.empty((total,) + shape) for name, shape in _output_shapes(n).items()}
    sources = [
        _chunk_source(q1, batch, ()),
        _chunk_source(q2, batch, ()),
        _chunk_source(load, batch, (2,)),
    ]
    constants = _Constants.of(design)

    def run(start: int) -> None:
        stop = min(start + _CHUNK, total)
        q1_part, q2_part, load_part = (part(start, stop) for part in sources)
        _solve_chunk(
            constants,
            q1_part,
            q2_part,
            load_part,
            {name: value[start:stop] for name, value in out.items()},
        )

    starts = range(0, total, _CHUNK)
    if len(starts) <= 1:
        for start in starts:
            run(start)
    else:
        with ThreadPoolExecutor(max_workers=min(worker_threads(None), len(starts))) as pool:
            for _ in pool.map(run, starts):  # re-raises the first error
                pass
    shaped = {name: value.reshape(batch + value.shape[1:]) for name, value in out.items()}
    return StaticsResult(
        positions=JointPositions(D=shaped["D"], E=shaped["E"], C=shaped["C"]),
        motor_torque=shaped["motor_torque"],
        force_D=shaped["force_D"],
        force_E=shaped["force_E"],
        force_C=shaped["force_C"],
        reaction_O=shaped["reaction_O"],
    )


def _chunk_source(value: np.ndarray, batch: tuple[int, ...], tail: tuple[int, ...]):
    """``part(start, stop)``: postures start:stop of ``value`` broadcast to batch + tail, as
    (stop - start,) + tail. A value shared by the whole batch (a scalar angle, one load) is
    returned as it is, to broadcast inside the chunk; a partly broadcast one is copied chunk
    by chunk, so that no input is ever copied whole."""
    if value.size == math.prod(tail):
        shared = value.reshape(tail)
        return lambda start, stop: shared
    full = np.broadcast_to(value, batch + tail)
    if full.flags.c_contiguous:
        flat = full.reshape((-1,) + tail)
        return lambda start, stop: flat[start:stop]
    width = math.prod(tail)
    return lambda start, stop: full.flat[start * width : stop * width].reshape((-1,) + tail)


@dataclass(frozen=True)
class _Constants:
    """What :func:`_solve_chunk` needs of a design, computed once per call."""

    n: int
    half_lengths: np.ndarray  # l_1..l_n, m
    cumulative: np.ndarray  # l_1 + ... + l_k, k = 0..n, m
    lengths: np.ndarray  # l_1..l_n, l_{n+1} = 0, m
    weights: LoadCase

    @classmethod
    def of(cls, design: ScissorDesign) -> _Constants:
        half = design.half_lengths
        return cls(
            n=design.n,
            half_lengths=half,
            cumulative=np.concatenate([[0.0], np.cumsum(half)]),
            lengths=np.append(half, 0.0),
            weights=LoadCase.of(design),
        )


class _Products:
    """``scaled(s, v)`` = ``s * v`` for a scalar ``s`` and a per-posture array ``v``, computed
    once per distinct (s, v) while ``v`` lives: segments of equal length share it (the same
    bits)."""

    def __init__(self) -> None:
        self._cache: dict = {}

    def __call__(self, scalar, values: np.ndarray) -> np.ndarray:
        key = (float(scalar), math.copysign(1.0, scalar), id(values))  # 0.0 and -0.0 apart
        if key not in self._cache:
            self._cache[key] = scalar * values
        return self._cache[key]


def _solve_chunk(c: _Constants, q1, q2, load, out: dict[str, np.ndarray]) -> None:
    """Statics of one chunk of m postures into ``out`` (the chunk's rows of every output).

    ``q1``, ``q2``: (m,) or one shared value; ``load``: (m, 2) or (2,). Every element sees
    the operations of :func:`mera.kinematics.joint_positions` and of the recursion written on
    (..., 2) vectors (eqs. 5-15), in their order, so the bits are the same; only the layout
    differs. Every quantity is held component-major, rows of m contiguous values with the
    components (link, x / y) on leading axes: one numpy call then covers both links and both
    components with a long inner loop (on the outputs' trailing (n, 2) axes numpy's inner loop
    would run over 2 values). Each output is written once, at the end, by a transposing copy.
    """
    n, lengths, weights = c.n, c.lengths, c.weights
    m = out["force_D"].shape[0]
    q1, q2 = np.broadcast_to(q1, (m,)), np.broadcast_to(q2, (m,))
    # unit(q), component by component (the same bits as its stacked columns)
    u1 = np.stack([np.cos(q1), np.sin(q1)])  # (2, m)
    u2 = np.stack([np.cos(q2), np.sin(q2)])
    # joint_positions: C_k = cum_k (u1 + u2), D_k = C_k + l_{k+1} u1, E_k = C_k + l_{k+1} u2
    rows_C = c.cumulative[:, None, None] * (u1 + u2)  # (n + 1, 2, m)
    rows_D = rows_C[:-1] + c.half_lengths[:, None, None] * u1  # (n, 2, m)
    rows_E = rows_C[:-1] + c.half_lengths[:, None, None] * u2
    # The recursion, tip to base. Forces are [link a / b][x / y] stacks, (2, 2, m): the
    # lower-hinge forces of segment k are [force_D, force_E][k - 1] (a_k's at D_{k-1},
    # b_k's at E_{k-1}). What depends on the posture alone is computed once (the axes, the
    # products by a length that several segments share): no bit changes.
    axes = _SegmentAxes.of(u2[0], u2[1], u1[0], u1[1])  # link a_k along u2, b_k along u1
    scaled, weight_moments = _Products(), {}
    wo = -weights.outer  # a joint part's weight (0, wo), N
    joint_weight = np.array([0.0, wo])[:, None]
    rows_F = np.empty((2, n, 2, m))  # [force_D, force_E] rows
    rows_fC = np.empty((n, 2, m))
    for k in range(n, 0, -1):  # loop over segments (tip to base), never over postures
        lower, upper = lengths[k - 1], lengths[k]
        wl = -weights.link[k - 1]  # the link's weight (0, wl), N
        centroid_offset = 0.5 * (upper - lower)  # link centroid relative to C_k, along u
        # the link weight's moment about C_k, cross2(offset u, (0, wl)), for [a_k, b_k]
        key = (float(centroid_offset), math.copysign(1.0, centroid_offset), float(wl))
        if key not in weight_moments:
            offset_u = scaled(centroid_offset, axes.u)
            weight_moments[key] = offset_u[:, 0] * wl - offset_u[:, 1] * 0.0
        weight_moment = weight_moments[key]
        if k < n:
            # the forces from segment k + 1's lower hinges: a_k is the back link at E_k, b_k
            # at D_k, and each carries the joint part there: [(0, wo) - F_E, (0, wo) - F_D]
            on = np.empty((2, 2, m))
            np.subtract(joint_weight, rows_F[1, k], out=on[0])
            np.subtract(joint_weight, rows_F[0, k], out=on[1])
            pin = np.array([0.0, -weights.center + 0.0])[:, None]  # the pin C_k's weight
        else:  # the tip links: nothing above; the tip pin's weight and the payload at C_n
            on = np.zeros((2, 2, m))
            pin = np.stack([0.0 + load[..., 0], -weights.tip + load[..., 1]])
            pin = pin if pin.ndim == 2 else pin[:, None]
        # moments about C_k: cross2(upper u, on) + the weight's, for [a_k, b_k]; products
        # of swapped factors (a * b and b * a are the same bits) keep every stride positive,
        # which numpy's loops need to run fast
        products = scaled(upper, axes.u_swapped) * on  # [[u_y on_x, u_x on_y]] per link
        moment = (products[:, 1] - products[:, 0]) + weight_moment
        # everything known on the pair: ((on_a + on_b) + 2 (0, wl)) + the pin's load
        known = ((on[0] + on[1]) + np.array([0.0, 2 * wl])[:, None]) + pin
        forces = _segment_solve(axes, lower, moment, known, out=rows_F[:, k - 1])
        # the crossing pin's force on b_k, from b_k's balance: -((F_b + on_b) + (0, wl))
        np.negative((forces[1] + on[1]) + np.array([0.0, wl])[:, None], out=rows_fC[k - 1])

    # the base links, eq. (15) (base_link_torque) and the reaction at O, for [base 1, base 2]:
    # the force on each at its hinge D_0 / E_0 is (0, wo) - F_D[0] / F_E[0]
    on = joint_weight - rows_F[:, 0]
    hinges_swapped = _pairs(rows_D[0, 1], rows_D[0, 0], rows_E[0, 1], rows_E[0, 0])
    products = hinges_swapped * on  # [[hinge_y on_x, hinge_x on_y]] per base link
    base_u = np.stack([u1, u2])
    wb = -weights.base  # a base link's weight (0, wb), N
    half = 0.5 * c.half_lengths[0]
    weight_moment = scaled(half, base_u)[:, 0] * wb - scaled(half, base_u)[:, 1] * 0.0
    rows_torque = -((products[:, 1] - products[:, 0]) + weight_moment)  # (2, m)
    rows_reaction = -(on + np.array([0.0, wb])[:, None])  # (2, 2, m)

    for name, rows in (
        ("C", rows_C),
        ("D", rows_D),
        ("E", rows_E),
        ("force_D", rows_F[0]),
        ("force_E", rows_F[1]),
        ("force_C", rows_fC),
        ("motor_torque", rows_torque),
        ("reaction_O", rows_reaction),
    ):
        np.copyto(out[name].reshape(m, -1), rows.reshape(-1, m).T)


def motor_torques(design: ScissorDesign, q1, q2, load=(0.0, 0.0)) -> np.ndarray:
    """Holding torques of the two motors, eq. (15) [1]_ via :func:`solve_statics`.

    Parameters
    ----------
    design : ScissorDesign
        The design.
    q1, q2 : array_like, shape B
        Base-link angles, rad.
    load : array_like, shape B + (2,), optional
        Tip load W at C_n, N.

    Returns
    -------
    numpy.ndarray, shape B + (2,)
        (tau_1, tau_2), N m, counter-clockwise positive.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    The prototype at its contracted posture: the paper's section V reports 9.2 N m without
    payload and 19 N m with 1 kg (9.8 N):

    >>> from mera.design import resolve_design
    >>> from mera.statics import motor_torques
    >>> d = resolve_design("iros2019")
    >>> [round(float(t), 2) for t in motor_torques(d, *d.contracted_posture)]
    [9.21, -9.21]
    >>> [round(float(t), 2) for t in motor_torques(d, *d.contracted_posture, load=(0.0, -9.8))]
    [18.97, -18.97]
    """
    return solve_statics(design, q1, q2, load).motor_torque
