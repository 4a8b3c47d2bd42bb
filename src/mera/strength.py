"""Strength of the scissor's parts: link stresses, pins, bearings, out-of-plane buckling.

Batch first: every function takes arrays of postures and tip loads and returns arrays.

The internal forces come from the chosen deformation model:

* The rigid and the paper model use the joint forces of the rigid-body statics (eqs. 5-15,
  :func:`mera.statics.solve_statics`). The scissor is statically determinate, so these are
  the joint forces whatever the stiffness. Each link carries its own weight spread evenly
  along it, as in :mod:`mera.statics`.
* The nonlinear model uses the member forces of the deformed frame. The frame is solved by
  :class:`mera.deformation.nonlinear.FrameSolver`, and
  :func:`~mera.deformation.nonlinear.corotational_beam` reads the element end forces off its
  displacements. There the links' weight is lumped at their joints, as in the frame.

Links and joints are named as in docs/conventions.md:

* the links ``base1``, ``base2`` and ``a1``, ``b1``, ..., ``an``, ``bn``, where ``an`` and
  ``bn`` are the tip links;
* the pins ``O1`` and ``O2`` (the base links on the shaft), ``D0``, ``E0``, ... and
  ``C1`` ... ``Cn``.

A link's stations are its joints from its lower end: O (or D_{k-1}, E_{k-1}), C_k, then
E_k (or D_k).

Sign conventions:

* The axial force N is positive in tension.
* The bending moment M(s) at a cut at distance s from the lower end is the moment that the
  upper part applies to the lower part, counter-clockwise positive. So at the base shaft
  M = -tau, minus the motor torque.

The checks, each against the design's data. A check whose data is missing is skipped and
named in ``skipped``, as :mod:`mera.motors` does for missing motor data. The assumptions
where the paper is silent are also in docs/model.md, "Strength".

* Links: the combined fibre stress |N|/A + |M| c/I of the gross section, against
  ``material.yield_strength``. c is half the in-plane depth ``section.outer_height``. An
  explicit section (``area``, ``second_moment``) needs ``outer_height`` for c; it is taken as
  symmetric about its neutral axis. N and M are taken together over each portion between two
  joints: the portion's largest |N| with its largest |M|.
* Pins: the joint force F is the largest force that the joint puts on one of the links it
  joins. Double shear gives tau = F / (2 pi d^2 / 4), against the von Mises shear yield
  ``pin_yield_strength / sqrt(3)``.
* Walls: the bearing stress on the tube wall is F / (d t). t is the wall thickness along
  the pin, (outer_width - inner_width) / 2, and the check is against
  ``material.yield_strength``. One wall is taken to carry the whole force. This is
  conservative: two walls share it only once the pin bears on both.
* Bearings: F against the bearing's static rating C0 and its dynamic rating C. The larger
  of F / C0 and F / C counts. The bearing is one per link and joint, and the force on it is
  taken as purely radial.
* Buckling: each link is a pinned-pinned column out of the plane. Its length is K times the
  pin-to-pin length between its end joints (K is ``joints.buckling_length_factor``, 1 by
  default). It carries the largest compressive force along it. The out-of-plane second moment
  of the tube is (outer_height outer_width^3 - inner_height inner_width^3) / 12, about the
  in-plane axis across the link. The critical load is Euler's, pi^2 E I / (K L)^2, or
  Johnson's parabola, A sy (1 - sy (K L / r)^2 / (4 pi^2 E)), where the slenderness is
  below the transition sqrt(2 pi^2 E / sy). An explicit section has no out-of-plane second
  moment, so its buckling check is skipped. In-plane, the frame's own bifurcation is the
  continuation's (:mod:`mera.deformation.continuation`).

A part's utilisation is its demand over its capacity. It is overstressed when its
utilisation times the required safety factor exceeds 1, that is when its reserve
1 / utilisation is below the factor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .design import GRAVITY, ScissorDesign
from .statics import LoadCase, down, solve_statics

#: The required safety factor of ``mera strength`` and of the verdict's ``overstressed``:
#: capacity over demand of the part that fails first.
DEFAULT_SAFETY = 1.5

#: The kinds of check, in the order reports list them: (key, what it says).
CHECKS = (
    ("stress", "combined fibre stress"),
    ("shear", "pin double shear"),
    ("wall", "wall bearing stress"),
    ("bearing", "bearing rating"),
    ("buckling", "out-of-plane buckling"),
)


def link_names(n: int) -> tuple[str, ...]:
    """Names of the 2n + 2 links: ``base1``, ``base2``, then ``a1``, ``b1``, ..., ``an``, ``bn``.

    Parameters
    ----------
    n : int
        Number of segments.

    Returns
    -------
    tuple of str
        In the order of every per-link array (the frame's order, :mod:`mera.deformation.frame`).

    Examples
    --------
    >>> from mera.strength import link_names
    >>> link_names(2)
    ('base1', 'base2', 'a1', 'b1', 'a2', 'b2')
    """
    return ("base1", "base2", *(f"{p}{k}" for k in range(1, n + 1) for p in "ab"))


def pin_names(n: int) -> tuple[str, ...]:
    """Names of the 3n + 2 pins: ``O1``, ``O2``, ``D0``, ``E0``, ..., then ``C1`` ... ``Cn``.

    Parameters
    ----------
    n : int
        Number of segments.

    Returns
    -------
    tuple of str
        In the order of every per-pin array (the frame's ``pin_names``).

    Examples
    --------
    >>> from mera.strength import pin_names
    >>> pin_names(2)
    ('O1', 'O2', 'D0', 'E0', 'D1', 'E1', 'C1', 'C2')
    """
    hinges = tuple(f"{p}{k}" for k in range(n) for p in "DE")
    return ("O1", "O2", *hinges, *(f"C{k}" for k in range(1, n + 1)))


def _pin_links(n: int) -> np.ndarray:
    """(P, 2, 2) int: for every pin, the (link, station) of the two links it joins
    [back, forward]; the shaft's pins O1, O2 join only their base link (given twice)."""

    def a(k: int) -> int:  # the link index of a_k (b_k follows it)
        return 2 * k

    def b(k: int) -> int:
        return 2 * k + 1

    rows = [[(0, 0), (0, 0)], [(1, 0), (1, 0)]]
    for k in range(n):
        back_d = (0, 1) if k == 0 else (b(k), 2)
        back_e = (1, 1) if k == 0 else (a(k), 2)
        rows += [[back_d, (a(k + 1), 0)], [back_e, (b(k + 1), 0)]]
    rows += [[(a(k), 1), (b(k), 1)] for k in range(1, n + 1)]
    return np.array(rows)


@dataclass(frozen=True)
class SectionProperties:
    """What the strength checks need of the links' section, SI (None: not given).

    Attributes
    ----------
    area : float
        A, m^2.
    second_moment : float
        I about z (in-plane bending), m^4.
    fibre_distance : float or None
        c, m: half the in-plane depth ``outer_height``.
    out_of_plane_second_moment : float or None
        I about the in-plane axis across the link, m^4 (tubes only).
    wall : float or None
        t, m: the wall thickness along the pin (z), (outer_width - inner_width) / 2 (tubes).

    Examples
    --------
    The prototype's 20 x 20 mm tube with a 2 mm wall:

    >>> from mera.design import resolve_design
    >>> from mera.strength import SectionProperties
    >>> s = SectionProperties.of(resolve_design("iros2019"))
    >>> round(s.fibre_distance * 1e3, 6), round(s.wall * 1e3, 6)
    (10.0, 2.0)
    >>> round(s.out_of_plane_second_moment * 1e12, 3)  # (20^4 - 16^4) / 12 mm^4, square
    7872.0
    """

    area: float
    second_moment: float
    fibre_distance: float | None
    out_of_plane_second_moment: float | None
    wall: float | None

    @classmethod
    def of(cls, design: ScissorDesign) -> SectionProperties:
        """The section properties of ``design``'s links."""
        sec = design.section
        depth = sec.outer_height
        if sec.area is not None:  # explicit A and I: no bore, no out-of-plane I, no wall
            return cls(
                sec.cross_section_area,
                sec.in_plane_second_moment,
                None if depth is None else depth / 2,
                None,
                None,
            )
        ow, oh, iw, ih = sec._tube()
        return cls(
            area=sec.cross_section_area,
            second_moment=sec.in_plane_second_moment,
            fibre_distance=oh / 2,
            out_of_plane_second_moment=(oh * ow**3 - ih * iw**3) / 12.0,
            wall=(ow - iw) / 2,
        )


@dataclass(frozen=True)
class MemberForces:
    """Internal forces of every link and the force of every joint on its links (batch B).

    The conventions are those of the module notes. L = 2n + 2 links, each with 3 stations
    (its joints from the lower end) and 2 portions between them. A link with fewer joints
    (the base links and the tip links) has a last portion of length 0 that carries nothing.

    Attributes
    ----------
    model : str
        The deformation model the forces come from.
    links, pins : tuple of str
        The names (:func:`link_names`, :func:`pin_names`).
    station : numpy.ndarray, shape (L, 3)
        Distance of each station from the link's lower end, m (undeformed).
    axial : numpy.ndarray, shape B + (L, 2, 2)
        N at the [start, end] of each portion, N, tension positive.
    shear : numpy.ndarray, shape B + (L, 2, 2)
        V at the [start, end] of each portion, N.
    moment : numpy.ndarray, shape B + (L, 3)
        M at each station, N m.
    peak_moment : numpy.ndarray, shape B + (L, 2)
        The largest |M| over each portion, N m. It includes an extremum inside the portion,
        which the rigid models' spread self-weight can give.
    joint_force : numpy.ndarray, shape B + (P, 2, 2)
        The force of each joint on the [back, forward] link it joins, N. A joint force
        includes the joint part and, at C_n, the payload it holds. The base links' pins O1
        and O2 give their one link twice.
    motor_torque : numpy.ndarray, shape B + (2,)
        The model's holding torques, N m.
    solved : numpy.ndarray of bool, shape B
        The model has an equilibrium there. Elsewhere every force is NaN.

    Examples
    --------
    See :func:`member_forces`.
    """

    model: str
    links: tuple[str, ...]
    pins: tuple[str, ...]
    station: np.ndarray
    axial: np.ndarray
    shear: np.ndarray
    moment: np.ndarray
    peak_moment: np.ndarray
    joint_force: np.ndarray
    motor_torque: np.ndarray
    solved: np.ndarray

    @property
    def pin_force(self) -> np.ndarray:
        """|F| of each joint on the link it loads most, N, shape B + (P,)."""
        return np.linalg.norm(self.joint_force, axis=-1).max(axis=-1)

    @property
    def max_moment(self) -> np.ndarray:
        """The largest |M| along each link, N m, shape B + (L,)."""
        return self.peak_moment.max(axis=-1)

    @property
    def compression(self) -> np.ndarray:
        """The largest compressive force along each link, N (0 in tension), B + (L,)."""
        return np.maximum(-self.axial.min(axis=(-2, -1)), 0.0)


def _link_geometry(design: ScissorDesign):
    """Per link: the index of its direction (0: u1, 1: u2) and its stations s (L, 3), m."""
    n = design.n
    half = design.half_lengths
    upper = np.append(half[1:], 0.0)  # l_{k+1}, l_{n+1} = 0
    stations = [[0.0, half[0], half[0]], [0.0, half[0], half[0]]]
    direction = [0, 1]
    for k in range(n):  # a_{k+1} along u2, b_{k+1} along u1
        s = [0.0, half[k], half[k] + upper[k]]
        stations += [s, s]
        direction += [1, 0]
    return np.array(direction), np.array(stations)


def _rigid_joint_forces(design: ScissorDesign, st, load: np.ndarray) -> np.ndarray:
    """The force of each joint on each link at its stations, B + (L, 3, 2), N, from the
    statics (module notes of :mod:`mera.statics`: the joint parts at D_k, E_k ride on the
    back link, the crossing pin's part and the payload on a_k)."""
    n = design.n
    w = LoadCase.of(design)
    batch = st.motor_torque.shape[:-1]
    F = np.zeros(batch + (2 * n + 2, 3, 2))
    part = down(w.outer)
    F[..., 0, 0, :] = st.reaction_O[..., 0, :]
    F[..., 1, 0, :] = st.reaction_O[..., 1, :]
    F[..., 0, 1, :] = part - st.force_D[..., 0, :]
    F[..., 1, 1, :] = part - st.force_E[..., 0, :]
    a = 2 * np.arange(1, n + 1)  # link indices of a_1..a_n, b_k = a_k + 1
    F[..., a, 0, :] = st.force_D  # a_k is the forward link at D_{k-1}
    F[..., a + 1, 0, :] = st.force_E  # b_k at E_{k-1}
    carried = np.broadcast_to(down(w.center), batch + (n, 2)).copy()
    carried[..., n - 1, :] = load + down(w.tip)  # the tip pin's part and the payload
    F[..., a, 1, :] = carried - st.force_C
    F[..., a + 1, 1, :] = st.force_C
    F[..., a[:-1], 2, :] = part - st.force_E[..., 1:, :]  # a_k is the back link at E_k
    F[..., a[:-1] + 1, 2, :] = part - st.force_D[..., 1:, :]  # b_k at D_k
    return F


def _statics_forces(design: ScissorDesign, q1, q2, load, model: str) -> MemberForces:
    """:class:`MemberForces` from the rigid-body statics (module notes)."""
    st = solve_statics(design, q1, q2, load)
    batch = st.motor_torque.shape[:-1]
    load = np.broadcast_to(np.asarray(load, dtype=float), batch + (2,))
    F = _rigid_joint_forces(design, st, load)
    direction, s = _link_geometry(design)
    u = np.stack([np.stack([np.cos(q1), np.sin(q1)], -1), np.stack([np.cos(q2), np.sin(q2)], -1)])
    u = np.broadcast_to(u, (2,) + batch + (2,))
    t = np.moveaxis(u[direction], 0, -2)  # B + (L, 2): each link's direction
    normal = np.stack([-t[..., 1], t[..., 0]], axis=-1)
    w = design.mass_per_length * GRAVITY
    along = (F * t[..., None, :]).sum(-1)  # B + (L, 3): F_j . t
    across = (F * normal[..., None, :]).sum(-1)  # F_j . n = t x F_j
    q_t, q_n = -w * t[..., 1], -w * t[..., 0]  # the weight per length along t and n
    tau = np.zeros(batch + (2 * design.n + 2,))
    tau[..., :2] = st.motor_torque
    # the lower part of a cut in portion p carries the joints 0..p and its weight q s
    sum_along = np.cumsum(along, axis=-1)[..., :2]  # B + (L, 2), joints 0..p
    sum_across = np.cumsum(across, axis=-1)[..., :2]
    ends = np.stack([s[:, :2], s[:, 1:]], axis=-1)  # (L, 2 portions, [start, end])
    axial = -(sum_along[..., None] + ends * q_t[..., None, None])
    shear = -(sum_across[..., None] + ends * q_n[..., None, None])
    # M(s) = -tau + sum_{j <= p} (t x F_j)(s - s_j) + (s^2 / 2)(t x q), t x q = q_n
    moment_of_joints = np.cumsum(across * s, axis=-1)[..., :2]  # sum_j (t x F_j) s_j

    def bend(x, p):  # M at positions x (B + (L,) or (L,)) in portion p
        return -tau + sum_across[..., p] * x - moment_of_joints[..., p] + 0.5 * x**2 * q_n

    moment = np.stack([bend(s[:, 0], 0), bend(s[:, 1], 0), bend(s[:, 2], 1)], axis=-1)
    peaks = []
    for p in range(2):  # the two portions; an extremum inside where dM/ds = 0
        with np.errstate(divide="ignore", invalid="ignore"):
            x = -sum_across[..., p] / q_n
        inside = np.isfinite(x) & (x > s[:, p]) & (x < s[:, p + 1])
        inner = np.where(inside, np.abs(bend(np.where(inside, x, 0.0), p)), 0.0)
        peaks.append(
            np.maximum(np.maximum(np.abs(moment[..., p]), np.abs(moment[..., p + 1])), inner)
        )
    peak = np.stack(peaks, axis=-1)
    # a portion of length 0 (base and tip links) carries nothing
    empty = (s[:, 2] == s[:, 1])[:, None, None]
    axial = np.where(empty & (np.arange(2)[:, None] == 1), 0.0, axial)
    shear = np.where(empty & (np.arange(2)[:, None] == 1), 0.0, shear)
    peak = np.where(empty[..., 0] & (np.arange(2) == 1), 0.0, peak)
    return MemberForces(
        model=model,
        links=link_names(design.n),
        pins=pin_names(design.n),
        station=s,
        axial=axial,
        shear=shear,
        moment=moment,
        peak_moment=peak,
        joint_force=_joint_forces_by_pin(design.n, F),
        motor_torque=st.motor_torque,
        solved=np.isfinite(st.motor_torque).all(axis=-1),
    )


def _joint_forces_by_pin(n: int, F: np.ndarray) -> np.ndarray:
    """B + (P, 2, 2): each pin's force on its [back, forward] link from F, B + (L, 3, 2)."""
    which = _pin_links(n)
    return F[..., which[..., 0], which[..., 1], :]


def _frame_forces(design, q1, q2, load, clearance, solver) -> MemberForces:
    """:class:`MemberForces` of the deformed frame (module notes): the corotational element
    forces of :meth:`FrameSolver.solve`'s equilibria."""
    from .deformation.clearance import resolve_clearance
    from .deformation.nonlinear import FrameSolver, corotational_beam, flat_postures

    ga = resolve_clearance(design, clearance)
    batch, q1f, q2f, loadf = flat_postures(q1, q2, load)
    solver = solver or FrameSolver(design)
    frame = solver.frame
    sol = solver.solve(q1f, q2f, loadf, ga)
    B = len(q1f)
    n_links = 2 * design.n + 2
    f, _, _ = corotational_beam(sol.X, np.nan_to_num(sol.u), frame, need_tangent=False)
    nodes = sol.X + np.nan_to_num(sol.u).reshape(B, -1, 3)[..., :2]
    el = frame.elements
    chord = nodes[:, el[:, 1]] - nodes[:, el[:, 0]]
    r = chord / np.linalg.norm(chord, axis=-1)[..., None]
    z = np.stack([-r[..., 1], r[..., 0]], axis=-1)
    # each element's resisting forces at its ends: the forces the nodes apply to it. The
    # upper part's force on the lower part is f_j at a cut just below node j, -f_i just above
    # node i; likewise the moments (f_theta_j, -f_theta_i).
    n_axial = (f[..., 3:5] * r).sum(-1)
    n_shear = (f[..., 3:5] * z).sum(-1)
    m_start, m_end = -f[..., 2], f[..., 5]
    link_of = frame.node_link[el[:, 0]]
    portion = np.zeros(len(el), dtype=int)
    for link in range(n_links):  # the elements of a link in order (one per portion)
        mine = np.flatnonzero(link_of == link)
        if len(mine) > 2:
            raise ValueError("strength needs the frame of one element per portion")
        portion[mine] = np.arange(len(mine))
    axial = np.zeros((B, n_links, 2, 2))
    shear = np.zeros((B, n_links, 2, 2))
    axial[:, link_of, portion] = n_axial[..., None]
    shear[:, link_of, portion] = n_shear[..., None]
    moment = np.zeros((B, n_links, 3))
    moment[:, link_of, portion + 1] = m_end
    moment[:, link_of[portion == 0], 0] = m_start[:, portion == 0]
    peak = np.zeros((B, n_links, 2))
    peak[:, link_of, portion] = np.maximum(np.abs(m_start), np.abs(m_end))
    # the force of the joint on each link's node: the elements' resisting forces there less
    # the link's own weight lumped at the node (node equilibrium), as frame.build_frame lumps it
    at_node = np.zeros((B, frame.n_nodes, 2))
    at_node[:, el[:, 0]] += f[..., 0:2]
    at_node[:, el[:, 1]] += f[..., 3:5]
    half_weight = np.zeros(frame.n_nodes)
    lumped = 0.5 * design.mass_per_length * GRAVITY * _element_lengths(frame)
    np.add.at(half_weight, el[:, 0], lumped)
    np.add.at(half_weight, el[:, 1], lumped)
    at_node[..., 1] += half_weight
    F = np.zeros((B, n_links, 3, 2))
    for link in range(n_links):  # a link's nodes in order are its stations
        mine = np.flatnonzero(frame.node_link == link)
        F[:, link, : len(mine)] = at_node[:, mine]
    _, s = _link_geometry(design)
    solved = sol.converged
    nan = ~solved

    def shaped(a):
        a = np.where(nan.reshape((B,) + (1,) * (a.ndim - 1)), np.nan, a)
        return a.reshape(batch + a.shape[1:])

    return MemberForces(
        model="nonlinear",
        links=link_names(design.n),
        pins=pin_names(design.n),
        station=s,
        axial=shaped(axial),
        shear=shaped(shear),
        moment=shaped(moment),
        peak_moment=shaped(peak),
        joint_force=shaped(_joint_forces_by_pin(design.n, F)),
        motor_torque=shaped(sol.holding_torque),
        solved=solved.reshape(batch),
    )


def _element_lengths(frame) -> np.ndarray:
    """Undeformed length of every element, m (any posture: the links are rigid bodies)."""
    X = frame.positions(math.radians(60.0), math.radians(120.0))
    el = frame.elements
    return np.linalg.norm(X[el[:, 1]] - X[el[:, 0]], axis=-1)


def member_forces(
    design: ScissorDesign,
    q1,
    q2,
    load=(0.0, 0.0),
    model: str = "rigid",
    clearance: float | None = None,
    solver=None,
) -> MemberForces:
    """Internal forces of every link and joint for a batch of postures (module notes).

    Parameters
    ----------
    design : ScissorDesign
        The design.
    q1, q2 : array_like, shape B
        Base-link angles, rad.
    load : array_like, shape B + (2,), optional
        Tip load W at C_n, N.
    model : str, optional
        A deformation model of the registry (:func:`mera.deformation.models.get_model`).
        Models whose torques are rigid-body (``rigid``, ``paper``) use the statics. The
        ``nonlinear`` model uses the deformed frame.
    clearance : float, optional
        Ga, m, for the nonlinear model (default the design's).
    solver : FrameSolver, optional
        A frame solver of ``design`` (nonlinear model, one element per portion) to reuse.

    Returns
    -------
    MemberForces
        Batch shape B; NaN where the model has no equilibrium.

    Examples
    --------
    The base link's largest moment is the motor torque (the shaft clamps it), and the
    prototype's first crossing pin carries 1.30 kN under its own weight, contracted:

    >>> from mera.design import resolve_design
    >>> from mera.strength import member_forces
    >>> d = resolve_design("iros2019")
    >>> f = member_forces(d, *d.contracted_posture)
    >>> round(float(f.max_moment[0]), 2), round(float(f.motor_torque[0]), 2)
    (9.21, 9.21)
    >>> round(float(f.pin_force[f.pins.index("C1")]), 0)
    1300.0
    """
    from .deformation.models import get_model

    entry = get_model(model)
    if entry.deformed_torque:
        return _frame_forces(design, q1, q2, load, clearance, solver)
    q1 = np.asarray(q1, dtype=float)
    q2 = np.asarray(q2, dtype=float)
    load = np.asarray(load, dtype=float)
    batch = np.broadcast_shapes(q1.shape, q2.shape, load.shape[:-1])
    q1, q2 = np.broadcast_to(q1, batch), np.broadcast_to(q2, batch)
    return _statics_forces(design, q1, q2, np.broadcast_to(load, batch + (2,)), entry.name)


def critical_loads(design: ScissorDesign) -> tuple[np.ndarray, np.ndarray] | None:
    """Out-of-plane buckling load and length of every link, (L,) N and (L,) m.

    Each link is a pinned-pinned column (module notes). Euler's load applies above the
    transition slenderness sqrt(2 pi^2 E / sy) and Johnson's parabola below it; without a
    yield strength, Euler's applies everywhere. An explicit section has no out-of-plane
    second moment and gives None.

    Parameters
    ----------
    design : ScissorDesign
        The design.

    Returns
    -------
    tuple of numpy.ndarray or None
        (critical load, effective length K L) per link, in :func:`link_names` order.

    Examples
    --------
    The prototype's crossing links are stocky, 0.25 m for a 7.4 mm radius of gyration
    (slenderness 34, transition 111), so Johnson's parabola applies:

    >>> from mera.design import resolve_design
    >>> from mera.strength import critical_loads
    >>> load, length = critical_loads(resolve_design("iros2019"))
    >>> round(float(length[2]), 3), round(float(load[2]) / 1e3, 2)  # link a1, kN
    (0.25, 15.1)
    """
    sec = SectionProperties.of(design)
    if sec.out_of_plane_second_moment is None:
        return None
    k = design.joints.buckling_length_factor or 1.0
    lengths = np.concatenate([[design.half_lengths[0]] * 2, np.repeat(design.link_lengths, 2)])
    effective = k * lengths
    E, inertia, A = design.material.youngs_modulus, sec.out_of_plane_second_moment, sec.area
    euler = math.pi**2 * E * inertia / effective**2
    sy = design.material.yield_strength
    if sy is None:
        return euler, effective
    slender = effective / math.sqrt(inertia / A)
    transition = math.sqrt(2 * math.pi**2 * E / sy)
    johnson = A * sy * (1 - sy * slender**2 / (4 * math.pi**2 * E))
    return np.where(slender < transition, johnson, euler), effective


@dataclass(frozen=True)
class StrengthResult:
    """Stresses, utilisations and the verdict of every part for a batch (shape B).

    Built by :func:`check_strength`. Utilisations are demand over capacity; NaN where the
    check is skipped (its data missing, named in ``skipped``) or the posture has no
    equilibrium.

    Attributes
    ----------
    forces : MemberForces
        The internal forces the checks use.
    safety : float
        The required safety factor.
    member_stress, member_utilization : numpy.ndarray, shape B + (L,)
        The largest combined fibre stress along each link, Pa, and over the yield strength.
    pin_force, shear_stress, bearing_stress : numpy.ndarray, shape B + (P,)
        F (N), the pin's double-shear stress and the wall's bearing stress (Pa).
    shear_utilization, wall_utilization, bearing_utilization : numpy.ndarray, shape B + (P,)
        The pin against its shear yield, the wall against the yield strength, F against the
        bearing's ratings.
    compression, buckling_ratio : numpy.ndarray, shape B + (L,)
        The largest compressive force along each link (N) and over its critical load.
    critical_load, buckling_length : numpy.ndarray, shape (L,)
        Out-of-plane buckling load (N) and effective length (m); NaN when skipped.
    skipped : tuple of str
        The checks not made and why.

    Examples
    --------
    See :func:`check_strength`.
    """

    forces: MemberForces
    safety: float
    member_stress: np.ndarray
    member_utilization: np.ndarray
    pin_force: np.ndarray
    shear_stress: np.ndarray
    shear_utilization: np.ndarray
    bearing_stress: np.ndarray
    wall_utilization: np.ndarray
    bearing_utilization: np.ndarray
    compression: np.ndarray
    buckling_ratio: np.ndarray
    critical_load: np.ndarray
    buckling_length: np.ndarray
    skipped: tuple[str, ...] = field(default=())

    @property
    def parts(self) -> tuple[tuple[str, str], ...]:
        """(part, check key) of every column of :attr:`utilizations` (checks not skipped)."""
        return tuple(
            (name, key)
            for key, names, _ in self._columns()
            if not self._is_skipped(key)
            for name in names
        )

    def _is_skipped(self, key: str) -> bool:
        return any(s.startswith(key + ":") for s in self.skipped)

    def _columns(self):
        f = self.forces
        return (
            ("stress", f.links, self.member_utilization),
            ("shear", f.pins, self.shear_utilization),
            ("wall", f.pins, self.wall_utilization),
            ("bearing", f.pins, self.bearing_utilization),
            ("buckling", f.links, self.buckling_ratio),
        )

    def __repr__(self) -> str:
        from .reprs import short_repr

        u = np.asarray(self.utilization)
        if u.ndim == 0:
            return short_repr(
                "StrengthResult",
                limiting=self.limiting_name(),
                utilization=float(u),
                safety=self.safety,
                overstressed=bool(np.asarray(self.overstressed)),
            )
        return short_repr(
            "StrengthResult",
            batch=u.shape,
            largest_utilization=float(np.nanmax(u)) if np.isfinite(u).any() else None,
            safety=self.safety,
        )

    @property
    def utilizations(self) -> np.ndarray:
        """Every part's utilisation, B + (K,), in the order of :attr:`parts`."""
        cols = [v for key, _, v in self._columns() if not self._is_skipped(key)]
        batch = self.forces.solved.shape
        if not cols:
            return np.zeros(batch + (0,))
        return np.concatenate(cols, axis=-1)

    @property
    def utilization(self) -> np.ndarray:
        """The largest utilisation of any part, shape B (NaN: nothing checked or no
        equilibrium)."""
        u = self.utilizations
        if u.shape[-1] == 0:
            return np.full(u.shape[:-1], np.nan)
        finite = np.isfinite(u).any(axis=-1)
        return np.where(finite, np.nanmax(np.where(np.isfinite(u), u, -np.inf), axis=-1), np.nan)

    @property
    def limiting(self) -> np.ndarray:
        """Index into :attr:`parts` of the part that fails first, shape B (-1: none)."""
        u = self.utilizations
        if u.shape[-1] == 0:
            return np.full(u.shape[:-1], -1)
        finite = np.isfinite(u).any(axis=-1)
        return np.where(finite, np.argmax(np.where(np.isfinite(u), u, -np.inf), axis=-1), -1)

    @property
    def link_utilization(self) -> np.ndarray:
        """Each link's largest utilisation (stress or buckling), B + (L,); NaN: unchecked."""
        return np.fmax(self.member_utilization, self.buckling_ratio)

    @property
    def pin_utilization(self) -> np.ndarray:
        """Each pin's largest utilisation (shear, wall or bearing), B + (P,); NaN: unchecked."""
        return np.fmax(
            np.fmax(self.shear_utilization, self.wall_utilization), self.bearing_utilization
        )

    @property
    def overstressed(self) -> np.ndarray:
        """Where a part's utilisation times the required safety factor exceeds 1, bool B."""
        return np.nan_to_num(self.utilization, nan=0.0) * self.safety > 1.0

    def limiting_name(self, index=()) -> str | None:
        """``"C1 bearing rating"``: the part that fails first at one posture, or None."""
        i = int(np.asarray(self.limiting)[index])
        if i < 0:
            return None
        part, key = self.parts[i]
        return f"{part} {dict(CHECKS)[key]}"

    def worst(self) -> StrengthResult:
        """The largest of every quantity over the whole batch (postures with an equilibrium),
        batch shape (): the worst along a path is never below its value at any posture."""

        def top(a: np.ndarray, ndim: int) -> np.ndarray:
            a = np.asarray(a, dtype=float)
            axes = tuple(range(a.ndim - ndim))
            if not axes:
                return a
            finite = np.isfinite(a)
            best = np.where(finite, a, -np.inf).max(axis=axes)
            return np.where(finite.any(axis=axes), best, np.nan)

        f = self.forces
        forces = MemberForces(
            model=f.model,
            links=f.links,
            pins=f.pins,
            station=f.station,
            axial=_worst_signed(f.axial, 3),
            shear=_worst_signed(f.shear, 3),
            moment=_worst_signed(f.moment, 2),
            peak_moment=top(f.peak_moment, 2),
            joint_force=_worst_signed(f.joint_force, 3),
            motor_torque=_worst_signed(f.motor_torque, 1),
            solved=np.asarray(np.asarray(f.solved).any()),
        )
        return StrengthResult(
            forces=forces,
            safety=self.safety,
            member_stress=top(self.member_stress, 1),
            member_utilization=top(self.member_utilization, 1),
            pin_force=top(self.pin_force, 1),
            shear_stress=top(self.shear_stress, 1),
            shear_utilization=top(self.shear_utilization, 1),
            bearing_stress=top(self.bearing_stress, 1),
            wall_utilization=top(self.wall_utilization, 1),
            bearing_utilization=top(self.bearing_utilization, 1),
            compression=top(self.compression, 1),
            buckling_ratio=top(self.buckling_ratio, 1),
            critical_load=self.critical_load,
            buckling_length=self.buckling_length,
            skipped=self.skipped,
        )

    def to_dict(self) -> dict[str, Any]:
        """One posture's result (batch shape ()) as plain data, SI: the JSON of
        ``mera strength`` (its ``members``, ``pins``, ``buckling``, ``limiting``,
        ``utilization``, ``safety_factor``, ``required_safety_factor``, ``verdict``)."""
        if np.asarray(self.utilization).ndim:
            raise ValueError("to_dict needs one posture: take .worst() of a batch")
        f = self.forces
        u = float(self.utilization)
        checked = math.isfinite(u)
        return {
            "model": f.model,
            "members": [
                {
                    "link": name,
                    "max_stress_pa": self.member_stress[i],
                    "utilization": self.member_utilization[i],
                    "max_moment_nm": f.max_moment[i],
                    "max_axial_n": np.abs(f.axial[i]).max(),
                }
                for i, name in enumerate(f.links)
            ],
            "pins": [
                {
                    "pin": name,
                    "force_n": self.pin_force[i],
                    "shear_stress_pa": self.shear_stress[i],
                    "bearing_stress_pa": self.bearing_stress[i],
                    "bearing_utilization": self.bearing_utilization[i],
                    "shear_utilization": self.shear_utilization[i],
                    "wall_utilization": self.wall_utilization[i],
                }
                for i, name in enumerate(f.pins)
            ],
            "buckling": [
                {
                    "link": name,
                    "axial_n": self.compression[i],
                    "critical_n": self.critical_load[i],
                    "ratio": self.buckling_ratio[i],
                    "length_m": self.buckling_length[i],
                }
                for i, name in enumerate(f.links)
            ],
            "limiting": self.limiting_name(),
            "utilization": u if checked else None,
            "safety_factor": 1.0 / u if checked and u > 0 else None,
            "required_safety_factor": self.safety,
            "verdict": verdict_word(u, self.safety),
            "skipped": list(self.skipped),
        }


def verdict_word(utilization: float, safety: float) -> str:
    """``ok``, ``overstressed`` or ``unchecked`` (nothing could be checked) for a utilisation.

    Parameters
    ----------
    utilization : float
        The largest utilisation (NaN: nothing checked).
    safety : float
        The required safety factor.

    Returns
    -------
    str

    Examples
    --------
    >>> from mera.strength import verdict_word
    >>> verdict_word(0.5, 1.5), verdict_word(0.7, 1.5), verdict_word(float("nan"), 1.5)
    ('ok', 'overstressed', 'unchecked')
    """
    if not math.isfinite(utilization):
        return "unchecked"
    return "overstressed" if utilization * safety > 1.0 else "ok"


def _worst_signed(a: np.ndarray, ndim: int) -> np.ndarray:
    """The value of largest magnitude over the batch axes, sign kept (NaN ignored)."""
    a = np.asarray(a, dtype=float)
    axes = a.ndim - ndim
    if axes == 0:
        return a
    flat = a.reshape((-1,) + a.shape[axes:])
    size = np.where(np.isfinite(flat), np.abs(flat), -np.inf)
    pick = np.argmax(size, axis=0)
    out = np.take_along_axis(flat, pick[None], axis=0)[0]
    return np.where(np.isfinite(size).any(axis=0), out, np.nan)


def missing_data(design: ScissorDesign) -> tuple[str, ...]:
    """The checks ``design`` has no data for, each ``"key: why"`` (empty: every check runs).

    Parameters
    ----------
    design : ScissorDesign
        The design.

    Returns
    -------
    tuple of str
        In the order of :data:`CHECKS`.

    Examples
    --------
    >>> from mera.design import resolve_design
    >>> from mera.strength import missing_data
    >>> d = resolve_design("iros2019")
    >>> missing_data(d)
    ()
    >>> missing_data(d.with_changes(joints={"bearing_static_rating": None,
    ...                                     "bearing_dynamic_rating": None}))
    ('bearing: no joints.bearing_static_rating or bearing_dynamic_rating',)
    """
    sec = SectionProperties.of(design)
    j = design.joints
    sy = design.material.yield_strength

    def absent(**keys) -> str:
        return ", ".join(name for name, value in keys.items() if value is None)

    out = []
    if sy is None:
        out.append("stress: no material.yield_strength")
    elif sec.fibre_distance is None:
        out.append("stress: an explicit section needs section.outer_height for the fibre")
    if j.pin_diameter is None or j.pin_yield_strength is None:
        names = absent(pin_diameter=j.pin_diameter, pin_yield_strength=j.pin_yield_strength)
        out.append(f"shear: no joints.{names.replace(', ', ', joints.')}")
    if j.pin_diameter is None or sy is None:
        names = absent(**{"joints.pin_diameter": j.pin_diameter, "material.yield_strength": sy})
        out.append(f"wall: no {names}")
    elif sec.wall is None:
        out.append("wall: an explicit section has no wall thickness")
    if j.bearing_static_rating is None and j.bearing_dynamic_rating is None:
        out.append("bearing: no joints.bearing_static_rating or bearing_dynamic_rating")
    if sec.out_of_plane_second_moment is None:
        out.append("buckling: an explicit section has no out-of-plane second moment")
    return tuple(out)


def check_strength(
    design: ScissorDesign, forces: MemberForces, safety: float = DEFAULT_SAFETY
) -> StrengthResult:
    """Every part's stress and utilisation from the internal forces (module notes).

    Parameters
    ----------
    design : ScissorDesign
        The design (section, materials, pin and bearing data).
    forces : MemberForces
        The internal forces (:func:`member_forces`), batch shape B.
    safety : float, optional
        The required safety factor, at least 1.

    Returns
    -------
    StrengthResult

    Raises
    ------
    ValueError
        For a safety factor below 1 or not finite.

    Examples
    --------
    The prototype under its own weight, contracted: the first crossing pin's 1.30 kN is
    1.86 times the assumed 688 bearing's static rating of 0.7 kN, the part that fails first:

    >>> from mera.design import resolve_design
    >>> from mera.strength import check_strength, member_forces
    >>> d = resolve_design("iros2019")
    >>> r = check_strength(d, member_forces(d, *d.contracted_posture))
    >>> r.limiting_name(), round(float(r.utilization), 2), bool(r.overstressed)
    ('C1 bearing rating', 1.86, True)
    >>> i = r.forces.pins.index("C1")
    >>> round(float(r.shear_stress[i]) / 1e6, 2)  # 1300 N / (2 pi (8 mm)^2 / 4), MPa
    12.93
    """
    if not (math.isfinite(safety) and safety >= 1.0):
        raise ValueError("the safety factor must be at least 1")
    sec = SectionProperties.of(design)
    j = design.joints
    sy = design.material.yield_strength
    skipped = missing_data(design)
    nan = np.nan
    # links: the combined fibre stress of each portion, the largest along the link
    c = nan if sec.fibre_distance is None else sec.fibre_distance
    portion_axial = np.abs(forces.axial).max(axis=-1)  # B + (L, 2)
    stress = (portion_axial / sec.area + forces.peak_moment * c / sec.second_moment).max(-1)
    member_u = stress / (nan if sy is None else sy)
    # pins, walls and bearings
    F = forces.pin_force
    d = nan if j.pin_diameter is None else j.pin_diameter
    shear = F / (2 * math.pi * d**2 / 4)
    shear_u = shear / (nan if j.pin_yield_strength is None else j.pin_yield_strength / math.sqrt(3))
    wall = F / (d * (nan if sec.wall is None else sec.wall))
    wall_u = wall / (nan if sy is None else sy)
    ratings = [r for r in (j.bearing_static_rating, j.bearing_dynamic_rating) if r is not None]
    bearing_u = F / min(ratings) if ratings else np.full_like(F, nan)
    # out-of-plane buckling
    compression = forces.compression
    crit = critical_loads(design)
    if crit is None:
        critical = np.full(len(forces.links), nan)
        length = np.full(len(forces.links), nan)
    else:
        critical, length = crit
    ratio = compression / critical
    return StrengthResult(
        forces=forces,
        safety=float(safety),
        member_stress=stress,
        member_utilization=member_u,
        pin_force=F,
        shear_stress=shear,
        shear_utilization=shear_u,
        bearing_stress=wall,
        wall_utilization=wall_u,
        bearing_utilization=bearing_u,
        compression=compression,
        buckling_ratio=ratio,
        critical_load=critical,
        buckling_length=length,
        skipped=skipped,
    )


def evaluate_strength(
    design: ScissorDesign,
    q1,
    q2,
    load=(0.0, 0.0),
    model: str = "rigid",
    clearance: float | None = None,
    safety: float = DEFAULT_SAFETY,
    solver=None,
) -> StrengthResult:
    """:func:`member_forces` then :func:`check_strength`: the strength of a batch of postures.

    Parameters
    ----------
    design : ScissorDesign
        The design.
    q1, q2 : array_like, shape B
        Base-link angles, rad.
    load : array_like, shape B + (2,), optional
        Tip load W at C_n, N.
    model : str, optional
        The deformation model the forces come from (:func:`member_forces`).
    clearance : float, optional
        Ga, m (nonlinear model; default the design's).
    safety : float, optional
        The required safety factor.
    solver : FrameSolver, optional
        A frame solver of ``design`` to reuse (nonlinear model).

    Returns
    -------
    StrengthResult

    Examples
    --------
    Along the extension the forces fall as the scissor opens, so the worst of a path is at
    its contracted end:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.strength import evaluate_strength
    >>> d = resolve_design("iros2019")
    >>> delta = np.radians([170.0, 120.0, 60.0])
    >>> r = evaluate_strength(d, np.pi / 2 - delta / 2, np.pi / 2 + delta / 2)
    >>> print(np.round(r.utilization, 3))
    [1.857 0.281 0.094]
    >>> round(float(r.worst().utilization), 3)
    1.857
    """
    forces = member_forces(design, q1, q2, load, model, clearance, solver)
    return check_strength(design, forces, safety)
