"""Large-deflection model of the scissor with joint clearance, batch first.

The whole scissor is a planar frame (:mod:`mera.deformation.frame`): 2D corotational
Euler-Bernoulli beams (axial and bending stiffness of the design's section), one node per link
end, pins joining two links in translation with a radial clearance Ga, and the base links
clamped in rotation at the commanded angles by their motors (their bearings on the shaft have
the clearance too). Loads keep their direction (gravity, tip load).

Pin law: the relative displacement ``d`` of the forward link's hole from the back link's pin
is free up to ``|d| = Ga``, then bears with a stiff penalty: energy
``k/2 (|d| - Ga)_+^2`` with ``k = pin_stiffness * E A / l_min``. A pin that ends up unloaded
inside its gap gets a vanishing ``k_free = 1e-9 k`` (``FREE_PIN_RATIO``) to keep the system
regular (it costs ``k_free Ga``, under 1 mN at the prototype's scale); it is used only in the
final pass with the physical law, and only for postures where some pin does not bear.

Solution path, per posture (all postures of a batch iterate together):

1. with clearance, the bearing pass: the rigid statics (eqs. 5-15) gives every pin's force;
   then Newton on the displacements and the pin forces together opens every gap at once
   (:meth:`FrameSolver._solve_bearing`). Every pin of the statically determinate frame is
   loaded, so it bears and slides to the side its load pushes it to: the regime the paper's
   eqs. (20)-(21) describe. Taking the pin force as an unknown keeps Newton quadratic where
   the displacement form crawls (a bearing pin is a pendulum of length Ga there);
2. the displacement path, for the postures the bearing pass cannot solve and without
   clearance: load stepping with Ga = 0 (``load_steps`` increments, Newton with a
   backtracking line search on the total potential energy), then a gap continuation that
   opens Ga in increments from a tangent predictor, the pins held on their rings (bilateral
   law), and a last pass with the physical, unilateral law that releases any pin that would
   have to pull.

A posture whose Newton iterations do not converge, or whose converged equilibrium has a
non-positive-definite stiffness (past a limit point: snap-through), is solved again from
scratch with finer load and gap increments; if it fails again it has no equilibrium
(``converged = False``): its result is NaN and the load factor reached is reported. A segment
whose opening angle reaches 180 deg is reported by the caller (``failed_segment``); the
bearing pass never settles there (it could land on the snapped-through branch by jumping to
the full gap), it leaves such postures to the continuation.

Holding torques: the reaction moments at the two clamped base-link rotations of the deformed
equilibrium.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..design import GRAVITY, ScissorDesign
from ..errors import PostureError
from ..kinematics import JointPositions
from ..statics import solve_statics
from .blocksolve import BlockTridiagonal
from .frame import Frame, build_frame
from .result import DeformationResult

# ---- the solver's numerical constants (module notes); none of them is a physical property --
# Floors under a norm before dividing by it: they guard the unit vector of a vector that is
# exactly zero (it then comes out zero, not NaN) and are far below any real value.
TINY_LENGTH = 1e-300  # m: a pin displacement (or a ring force written as a length)
TINY_FORCE = 1e-300  # N: a pin force
# The pin law: the stiffness of a pin unloaded inside its gap, as a share of the contact
# stiffness k (dimensionless): it only keeps the tangent regular (module notes).
FREE_PIN_RATIO = 1e-9
# The contact stiffness of a bearing pin, k = PIN_STIFFNESS_RATIO * E A / l_min: dimensionless,
# a multiple of the axial stiffness E A / l_min (N/m) of the shortest element, so that the
# penalty is stiff beside the links themselves.
PIN_STIFFNESS_RATIO = 1e3
# Newton's convergence: a residual below RESIDUAL_TOLERANCE (dimensionless) of the largest
# member force or load, itself never below MIN_LOAD_SCALE (N, for a frame that carries almost
# nothing), passes; and never asks for less than the round-off of the axial forces,
# AXIAL_ROUND_OFF * E A (dimensionless times N).
RESIDUAL_TOLERANCE = 1e-8
MIN_LOAD_SCALE = 1e-3  # N
AXIAL_ROUND_OFF = 64 * np.finfo(float).eps
MAX_NEWTON_ITERATIONS = 25
# A residual within FLOOR_FACTOR of the tolerance (dimensionless) that no step lowers (or that
# no longer falls to SUFFICIENT_DECREASE of the last one, dimensionless) is at round-off: it
# counts as converged. Also the continuation's corrector's test.
FLOOR_FACTOR = 1e3
SUFFICIENT_DECREASE = 0.5
# The backtracking line search on the total potential energy: at most MAX_BACKTRACKS halvings
# (BACKTRACK_FACTOR, dimensionless) of the Newton step, Armijo's sufficient-decrease constant
# ARMIJO_SLOPE (dimensionless), and the round-off allowed in the energy comparison,
# ENERGY_RELATIVE (dimensionless) of the potential plus ENERGY_ABSOLUTE (J).
MAX_BACKTRACKS = 8
BACKTRACK_FACTOR = 0.5
ARMIJO_SLOPE = 1e-4
ENERGY_RELATIVE = 1e-12
ENERGY_ABSOLUTE = 1e-14  # J
# A pin counts as bearing when |d| >= (1 - BEARING_SLACK) Ga (dimensionless): a bearing pin of
# a ring-law equilibrium sits at |d| = Ga + |f|/k, so the slack only absorbs round-off.
BEARING_SLACK = 1e-9
# Stability: the lowest eigenvalue of the tangent's pivot blocks, each scaled by its largest
# diagonal entry (dimensionless), must exceed -STABILITY_ROUND_OFF (a tangent that is positive
# semi-definite to round-off is stable).
STABILITY_ROUND_OFF = 1e-12
# The solution schedule (counts): load increments and gap increments of the displacement
# path, and the finer increments of a posture solved again after a failed ramp.
LOAD_STEPS = 1
GAP_STEPS = 2
RETRY_STEPS = 8


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def corotational_beam(X: np.ndarray, u: np.ndarray, frame: Frame, need_tangent: bool = True):
    """Internal forces (and tangents) of every beam element, 2D corotational formulation.

    Local strains: axial ``(l - l0)/l0``; end rotations relative to the chord
    ``theta_i - alpha``, ``theta_j - alpha`` (alpha the chord's rigid rotation). Local forces
    ``N = EA (l - l0)/l0``, ``M1, M2 = (2EI/l0)(2 t1 + t2, t1 + 2 t2)``; global force
    ``f = B^T (N, M1, M2)``, tangent ``B^T D B + (N/l) z z^T + ((M1 + M2)/l^2)(r z^T + z r^T)``
    (Crisfield, Non-linear finite element analysis of solids and structures, vol. 1, ch. 7).

    Parameters
    ----------
    X : numpy.ndarray, shape B + (N, 2)
        Undeformed nodes, m.
    u : numpy.ndarray, shape B + (3N,)
        Nodal displacements and rotations (x, y, theta per node), m and rad.
    frame : Frame
        The topology and section stiffnesses.
    need_tangent : bool, optional
        Also return the element tangents.

    Returns
    -------
    f : numpy.ndarray, shape B + (E, 6)
        Element end forces and moments, N and N m.
    K : numpy.ndarray, shape B + (E, 6, 6), or None
        Element tangents (None without ``need_tangent``).
    energy : numpy.ndarray, shape B + (E,)
        Strain energy of each element, J.

    Examples
    --------
    A rigid rotation of the whole frame strains nothing:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.frame import build_frame
    >>> from mera.deformation.nonlinear import corotational_beam
    >>> frame = build_frame(resolve_design("iros2019"))
    >>> X = frame.positions(np.radians(60), np.radians(120))
    >>> turn = 0.1
    >>> R = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    >>> u = np.concatenate([X @ R.T - X, np.full((len(X), 1), turn)], axis=1).reshape(-1)
    >>> f, K, energy = corotational_beam(X, u, frame)
    >>> bool(np.abs(f).max() < 1e-6), bool(np.abs(energy).max() < 1e-12)
    (True, True)
    """
    i, j = frame.elements[:, 0], frame.elements[:, 1]
    d0 = X[..., j, :] - X[..., i, :]
    l0 = np.linalg.norm(d0, axis=-1)
    beta0 = np.arctan2(d0[..., 1], d0[..., 0])
    U = u.reshape(u.shape[:-1] + (-1, 3))
    ui, uj = U[..., i, :], U[..., j, :]
    d = d0 + uj[..., :2] - ui[..., :2]
    length = np.linalg.norm(d, axis=-1)
    c, s = d[..., 0] / length, d[..., 1] / length
    alpha = _wrap(np.arctan2(s, c) - beta0)
    t1 = _wrap(ui[..., 2] - alpha)
    t2 = _wrap(uj[..., 2] - alpha)
    ea, ei = frame.axial_stiffness, frame.bending_stiffness
    axial = ea * (length - l0) / l0
    m1 = 2 * ei / l0 * (2 * t1 + t2)
    m2 = 2 * ei / l0 * (t1 + 2 * t2)
    # the element's B rows as the four vectors V = (r, z, b1, b2) on its 6 DOFs:
    # r the chord direction, z its normal, b_k = e_rotation_k - z / l
    V = np.zeros(c.shape + (4, 6))
    V[..., 0, 0], V[..., 0, 1], V[..., 0, 3], V[..., 0, 4] = -c, -s, c, s
    V[..., 1, 0], V[..., 1, 1], V[..., 1, 3], V[..., 1, 4] = s, -c, -s, c
    inv = 1 / length
    V[..., 2, :] = V[..., 1, :] * -inv[..., None]
    V[..., 3, :] = V[..., 2, :]
    V[..., 2, 2] = 1.0
    V[..., 3, 5] = 1.0
    Vt = np.swapaxes(V, -1, -2)
    f = (Vt[..., [0, 2, 3]] @ np.stack([axial, m1, m2], axis=-1)[..., None])[..., 0]
    energy = 0.5 * axial * (length - l0) + 0.5 * (m1 * t1 + m2 * t2)
    if not need_tangent:
        return f, None, energy
    # K = V^T C V: material k_ax r r^T + k_b (b1, b2)[[2, 1], [1, 2]](b1, b2)^T, geometric
    # (N / l) z z^T + ((M1 + M2) / l^2)(r z^T + z r^T)
    k_b = 2 * ei / l0
    C = np.zeros(c.shape + (4, 4))
    C[..., 0, 0] = ea / l0
    C[..., 1, 1] = axial * inv
    C[..., 0, 1] = C[..., 1, 0] = (m1 + m2) * inv**2
    C[..., 2, 2] = C[..., 3, 3] = 2 * k_b
    C[..., 2, 3] = C[..., 3, 2] = k_b
    K = Vt @ (C @ V)
    return f, K, energy


def opening_angles(frame: Frame, nodes: np.ndarray) -> np.ndarray:
    """Opening angle of every segment (tip links included) from its two links' chords.

    Parameters
    ----------
    frame : Frame
        The topology.
    nodes : numpy.ndarray, shape (B, N, 2)
        Deformed node positions, m.

    Returns
    -------
    numpy.ndarray, shape (B, n)
        rad in [0, 2 pi); pi or more is at or past the singular posture of the paper [1]_.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    In the undeformed frame every segment opens at the base angle Delta:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.frame import build_frame
    >>> from mera.deformation.nonlinear import opening_angles
    >>> frame = build_frame(resolve_design("iros2019"))
    >>> X = frame.positions(np.radians([5.0]), np.radians([175.0]))
    >>> sorted({round(float(a), 6) for a in np.degrees(opening_angles(frame, X)[0])})
    [170.0]
    """
    ch = frame.segment_chords
    chord_a = nodes[:, ch[:, 1]] - nodes[:, ch[:, 0]]
    chord_b = nodes[:, ch[:, 3]] - nodes[:, ch[:, 2]]
    return np.mod(
        np.arctan2(
            chord_b[..., 0] * chord_a[..., 1] - chord_b[..., 1] * chord_a[..., 0],
            np.sum(chord_a * chord_b, axis=-1),
        ),
        2 * np.pi,
    )


def pin_displacement(u: np.ndarray, frame: Frame) -> np.ndarray:
    """Relative displacement of each pin's forward node from its back node.

    Parameters
    ----------
    u : numpy.ndarray, shape B + (3N,)
        Nodal displacements and rotations.
    frame : Frame
        The topology (its ``pins``).

    Returns
    -------
    numpy.ndarray, shape B + (P, 2)
        d, m; for the base links at O, from the (fixed) shaft.

    Examples
    --------
    Translating every node moves no pin relative to its partner, only the base links off
    the shaft:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.frame import build_frame
    >>> from mera.deformation.nonlinear import pin_displacement
    >>> frame = build_frame(resolve_design("iros2019"))
    >>> u = np.tile([1e-3, 0.0, 0.0], frame.n_nodes)
    >>> d = pin_displacement(u, frame)
    >>> d[:2].tolist(), float(np.abs(d[2:]).max())
    ([[0.001, 0.0], [0.001, 0.0]], 0.0)
    """
    U = u.reshape(u.shape[:-1] + (-1, 3))
    back, fwd = frame.pins[:, 0], frame.pins[:, 1]
    u_back = np.where((back >= 0)[:, None], U[..., np.maximum(back, 0), :2], 0.0)
    return U[..., fwd, :2] - u_back


def bearing_pin_compliance(force: np.ndarray, gap, stiffness: float):
    """The bearing pin written in its force ``f`` (B + (P, 2), N, on the forward node).

    A pin that bears sits at ``d = (gap + |f|/k) f/|f|``: its hole touches the pin on the side
    the force pushes it to, plus the contact compliance 1/k. Linearised, ``dd = C df`` with
    ``C = I/k + (gap/|f|)(I - n n^T)``, n = f/|f|: radially the contact, tangentially the
    pin rolling round its ring. Returns ``(n, H)``, H = C^-1 = ``k n n^T + |f|/(gap + |f|/k)
    (I - n n^T)`` (B + (P, 2, 2), N/m), which equals the tangent of the ring law
    :func:`clearance_pin` wherever ``f`` is the ring law's own force. A pin without clearance
    is the linear spring, H = k I.

    Parameters
    ----------
    force : numpy.ndarray, shape B + (P, 2)
        Pin forces on the forward nodes, N.
    gap : float or array_like, shape broadcast to B + (P,)
        Ga of each pin, m.
    stiffness : float
        k, N/m, the contact stiffness.

    Returns
    -------
    n : numpy.ndarray, shape B + (P, 2)
        Unit force directions.
    H : numpy.ndarray, shape B + (P, 2, 2)
        The inverse compliance, N/m.

    Examples
    --------
    Radially the contact stiffness k; tangentially ``|f| / (Ga + |f|/k)``, the pendulum of
    length Ga under |f|:

    >>> import numpy as np
    >>> from mera.deformation.nonlinear import bearing_pin_compliance
    >>> n, H = bearing_pin_compliance(np.array([10.0, 0.0]), 1e-5, 1e6)
    >>> n.tolist(), np.round(H, 3).tolist()
    ([1.0, 0.0], [[1000000.0, 0.0], [0.0, 500000.0]])
    """
    size = np.linalg.norm(force, axis=-1)
    gap = np.broadcast_to(np.asarray(gap, dtype=float), size.shape)
    n = force / np.maximum(size, TINY_FORCE)[..., None]
    nn = n[..., :, None] * n[..., None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        tangential = np.where(gap > 0, size / (gap + size / stiffness), stiffness)
    H = stiffness * nn + tangential[..., None, None] * (np.eye(2) - nn)
    return n, H


def _pin_block(H: np.ndarray) -> np.ndarray:
    """The 4 x 4 pin stiffness on (back x, back y, forward x, forward y) from its 2 x 2 H."""
    return np.concatenate(
        [np.concatenate([H, -H], axis=-1), np.concatenate([-H, H], axis=-1)], axis=-2
    )


def clearance_pin(
    u: np.ndarray,
    frame: Frame,
    stiffness: float,
    gap,
    need_tangent: bool = True,
    bilateral: bool = False,
):
    """Forces (and tangents) of every pin with radial clearance ``gap`` (m).

    Unilateral law (the physics): energy ``k/2 (|d| - gap)_+^2 + k_free/2 |d|^2`` in the
    relative displacement ``d`` of the forward node from the back node (or from the shaft for
    the base links at O): free inside the gap, bearing beyond it.

    Bilateral law (``bilateral=True``, the solver's working law): ``k/2 (|d| - gap)^2``, the
    pin held on the ring ``|d| = gap``. It has no stiffness-free region, so Newton stays
    well posed, and any of its equilibria with every ``|d| >= gap`` is an equilibrium of the
    unilateral law (the two coincide there).

    A pin without clearance (``gap = 0``) is the linear spring ``k d`` in both laws.

    Parameters
    ----------
    u : numpy.ndarray, shape B + (3N,)
        Nodal displacements and rotations.
    frame : Frame
        The topology.
    stiffness : float
        k, N/m.
    gap : float or array_like, shape broadcast to B + (P,)
        Ga of every pin (one value), of every pin of each row (B + (1,)) or of each pin, m
        (:func:`mera.deformation.clearance.frame_gaps`).
    need_tangent : bool, optional
        Also return the tangents.
    bilateral : bool, optional
        The solver's working law instead of the physical one.

    Returns
    -------
    f : numpy.ndarray, shape B + (P, 4)
        Forces on (back x, back y, forward x, forward y), N.
    K : numpy.ndarray, shape B + (P, 4, 4), or None
        Tangents, N/m (None without ``need_tangent``).
    d : numpy.ndarray, shape B + (P, 2)
        Relative displacements, m (:func:`pin_displacement`).
    energy : numpy.ndarray, shape B + (P,)
        J.

    Examples
    --------
    A base link moved 4 um off the shaft: inside a 10 um gap it is free (only the tiny
    regulariser 1e-9 k d), beyond a 1 um gap it bears ``k (4 - 1) um``; the bilateral law
    pulls it back out to its 10 um ring, ``k (4 - 10) um``:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.frame import build_frame
    >>> from mera.deformation.nonlinear import clearance_pin
    >>> frame = build_frame(resolve_design("iros2019"))
    >>> u = np.zeros(frame.n_dof)
    >>> u[3 * frame.root_nodes[0]] = 4e-6
    >>> free, _, _, _ = clearance_pin(u, frame, 1e6, 10e-6, need_tangent=False)
    >>> bearing, _, _, _ = clearance_pin(u, frame, 1e6, 1e-6, need_tangent=False)
    >>> ring, _, _, _ = clearance_pin(u, frame, 1e6, 10e-6, need_tangent=False, bilateral=True)
    >>> round(float(free[0, 2]), 12), round(float(bearing[0, 2]), 6), round(float(ring[0, 2]), 6)
    (4e-09, 3.0, -6.0)
    """
    d = pin_displacement(u, frame)
    rho = np.linalg.norm(d, axis=-1)
    gap = np.broadcast_to(np.asarray(gap, dtype=float), rho.shape)
    linear = ~(gap > 0)  # a pin without clearance: the linear spring k d
    # the in-gap regulariser only matters where a pin can be free: the unilateral law
    k_free = np.where(linear | bilateral, 0.0, FREE_PIN_RATIO * stiffness)
    safe = np.maximum(rho, TINY_LENGTH)
    if bilateral:
        stretch = np.where(linear, rho, rho - gap)
        radial = np.ones(rho.shape)
    else:
        stretch = np.where(linear, rho, np.clip(rho - gap, 0.0, None))
        radial = np.where(linear, 1.0, (rho > gap).astype(float))
    ratio = np.where(linear, 1.0, stretch / safe)
    force_fwd = (stiffness * ratio + k_free)[..., None] * d
    f = np.concatenate([-force_fwd, force_fwd], axis=-1)
    energy = 0.5 * stiffness * stretch**2 + 0.5 * k_free * rho**2
    if not need_tangent:
        return f, None, d, energy
    normal = d / safe[..., None]
    nn = normal[..., :, None] * normal[..., None, :]
    eye = np.eye(2)
    ring = radial[..., None, None] * nn + ratio[..., None, None] * (eye - nn)
    H = stiffness * np.where(linear[..., None, None], eye, ring) + k_free[..., None, None] * eye
    return f, _pin_block(H), d, energy


@dataclass(frozen=True)
class FrameSolution:
    """Equilibrium of a batch of postures (batch flattened to B).

    Attributes
    ----------
    X : numpy.ndarray, shape (B, N, 2)
        Undeformed nodes, m.
    u : numpy.ndarray, shape (B, 3N)
        Displacements and rotations (NaN where not converged).
    holding_torque : numpy.ndarray, shape (B, 2)
        Reaction moments at the clamped base rotations, N m.
    pin_displacement : numpy.ndarray, shape (B, P, 2)
        Forward relative to back, m.
    converged : numpy.ndarray of bool, shape (B,)
        A stable equilibrium was found.
    load_factor : numpy.ndarray, shape (B,)
        Load factor reached (1 when converged).
    iterations : int
        Newton iterations of the whole batch.

    Examples
    --------
    See :class:`FrameSolver`, whose :meth:`~FrameSolver.solve` returns one.
    """

    X: np.ndarray  # (B, N, 2) undeformed nodes
    u: np.ndarray  # (B, 3N) displacements
    holding_torque: np.ndarray  # (B, 2) N m
    pin_displacement: np.ndarray  # (B, P, 2) m, forward relative to back
    converged: np.ndarray  # (B,) bool
    load_factor: np.ndarray  # (B,) load factor reached (1 when converged)
    iterations: int


def _merged(result: FrameSolution, subset: np.ndarray, again: FrameSolution) -> FrameSolution:
    """``result`` with the postures ``subset`` replaced by ``again``'s (same order)."""
    merged = {}
    for name in ("u", "holding_torque", "pin_displacement", "converged", "load_factor"):
        value = getattr(result, name).copy()
        value[subset] = getattr(again, name)
        merged[name] = value
    return FrameSolution(X=result.X, iterations=result.iterations + again.iterations, **merged)


class FrameSolver:
    """Newton solver of the frame for a batch of postures with a common design.

    The solver holds only set-up data (the design, its frame, the pin stiffness, the
    tolerances, the reduced assembly and block partition), fixed at construction: every method
    takes the state it works on as arguments and returns what it produces. So one solver can
    be shared by threads or called from inside its own rescue (the continuation) without the
    calls mixing their states; assigning an attribute after construction raises.

    Parameters
    ----------
    design : ScissorDesign
        The design.
    elements_per_half : int, optional
        Beam elements per link portion (:func:`~mera.deformation.frame.build_frame`).
    pin_stiffness : float, optional
        The pins' contact stiffness as a multiple of ``E A / l_min``.
    tolerance : float, optional
        Relative force tolerance of Newton's iterations.
    max_iterations : int, optional
        Newton iterations per load or gap step.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.nonlinear import FrameSolver
    >>> d = resolve_design("iros2019")
    >>> solver = FrameSolver(d)
    >>> q1, q2 = (np.array([q]) for q in d.contracted_posture)
    >>> sol = solver.solve(q1, q2, np.zeros((1, 2)), 10e-6)
    >>> bool(sol.converged[0]), sol.u.shape
    (True, (1, 150))
    """

    def __init__(
        self,
        design: ScissorDesign,
        elements_per_half: int = 1,
        pin_stiffness: float = PIN_STIFFNESS_RATIO,
        tolerance: float = RESIDUAL_TOLERANCE,
        max_iterations: int = MAX_NEWTON_ITERATIONS,
    ):
        self.design = design
        self.frame = build_frame(design, elements_per_half)
        l_min = float(np.min(design.half_lengths)) / elements_per_half
        self.k_pin = pin_stiffness * design.axial_stiffness / l_min
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        fixed = self.frame.fixed_dofs
        self.free = np.setdiff1d(np.arange(self.frame.n_dof), fixed)
        # one block per segment: base links with segment 0, links a_k, b_k with segment k
        n = self.frame.n_dof
        free_pairs = (self.free[:, None] * n + self.free[None, :]).reshape(-1)
        # scatter straight into the reduced (free x free) tangent: no copies per iteration
        self._assemble_free = self.frame.assemble_tangent.restricted(free_pairs)
        segment_of_node = self.frame.node_link // 2
        m = len(self.free)
        pattern = self._assemble_free.reached().reshape(m, m)
        self.blocks = BlockTridiagonal(np.repeat(segment_of_node, 3)[self.free], pattern)
        self.free.flags.writeable = False
        self._frozen = True

    def __setattr__(self, name, value):
        # the guard of re-entrancy: no method may keep scratch state on a shared solver
        if getattr(self, "_frozen", False):
            raise AttributeError(f"FrameSolver holds set-up data only; cannot set {name!r}")
        object.__setattr__(self, name, value)

    # ---- assembly ---------------------------------------------------------------------------
    def assemble(self, f_el, K_el, f_pin, K_pin):
        """Global internal forces and free tangent from element and pin contributions.

        Parameters
        ----------
        f_el, K_el : numpy.ndarray
            Element forces (B, E, 6) and tangents (B, E, 6, 6) or None.
        f_pin, K_pin : numpy.ndarray
            Pin forces (B, P, 4) and tangents (B, P, 4, 4).

        Returns
        -------
        F : numpy.ndarray, shape (B, 3N)
            Internal forces, N.
        K : numpy.ndarray, shape (B, M, M), or None
            Tangent on the free DOFs (None without the element tangents).
        magnitude : numpy.ndarray, shape (B,)
            The largest member force, N.
        """
        batch = f_el.shape[0]
        vec = np.concatenate([f_el.reshape(batch, -1), f_pin.reshape(batch, -1)], axis=1)
        F = self.frame.assemble_force.add(vec)
        magnitude = np.abs(vec).max(axis=1)
        if K_el is None:
            return F, None, magnitude
        mat = np.concatenate([K_el.reshape(batch, -1), K_pin.reshape(batch, -1)], axis=1)
        m = len(self.free)
        K = self._assemble_free.add(mat).reshape(batch, m, m)
        return F, K, magnitude

    def pin_gaps(self, clearance, batch: int) -> np.ndarray:
        """Every pin's gap for ``batch`` postures, (batch, P), m.

        Parameters
        ----------
        clearance : float, mapping or array_like
            One Ga, the per-joint mapping of :mod:`mera.deformation.clearance`, or the gaps
            in this frame's pin order, shape (P,) or (batch, P).
        batch : int
            Number of postures.

        Returns
        -------
        numpy.ndarray, shape (batch, P)
            A new array.
        """
        from .clearance import frame_gaps

        P = len(self.frame.pins)
        if isinstance(clearance, Mapping) or np.ndim(clearance) == 0:
            gaps = frame_gaps(clearance, self.design.n)
        else:
            gaps = np.asarray(clearance, dtype=float)
            if gaps.shape[-1:] != (P,) or gaps.ndim > 2:
                raise ValueError(f"per-pin gaps need the shape (P,) or (B, P) with P = {P}")
        return np.array(np.broadcast_to(gaps, (batch, P)), dtype=float)

    def internal(self, X, u, gap, need_tangent=True, bilateral=False):
        """Internal forces, free tangent and strain energy of the frame.

        Parameters
        ----------
        X : numpy.ndarray, shape (B, N, 2)
            Undeformed nodes, m.
        u : numpy.ndarray, shape (B, 3N)
            Displacements and rotations.
        gap : float or numpy.ndarray, shape broadcast to (B, P)
            Ga of every pin, of each row's pins (B, 1) or of each pin, m.
        need_tangent : bool, optional
            Also the tangent.
        bilateral : bool, optional
            The ring law instead of the physical pin law (:func:`clearance_pin`).

        Returns
        -------
        F : numpy.ndarray, shape (B, 3N)
            Internal forces, N.
        K : numpy.ndarray, shape (B, M, M), or None
            Tangent on the free DOFs, M = 3N - 2.
        energy : numpy.ndarray, shape (B,)
            Strain energy, J.
        magnitude : numpy.ndarray, shape (B,)
            The largest member force, N. Residuals are judged against it, since the pin
            forces near the singular posture are thousands of times the external load.
        """
        f_el, K_el, e_el = corotational_beam(X, u, self.frame, need_tangent)
        f_pin, K_pin, _, e_pin = clearance_pin(
            u, self.frame, self.k_pin, gap, need_tangent, bilateral
        )
        energy = e_el.sum(axis=-1) + e_pin.sum(axis=-1)
        F, K, magnitude = self.assemble(f_el, K_el, f_pin, K_pin)
        return F, K, energy, magnitude

    def external(self, batch_load: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
        """Nodal load vector: weights down, the tip load at the tip pin C_n.

        The payload hangs on the tip pin, which bears in both tip links: the load is shared
        equally by their two nodes at C_n (:attr:`Frame.tip_nodes`), so that a mirrored frame
        under a mirrored load is the mirror image (docs/conventions.md).

        A third column of ``batch_load`` is a moment about the tip pin C_n (N m, ccw) carried
        by a differential whose side gears are the two tip links (the whole arm's bracket,
        mera.arm): half of it turns each tip link at C_n, whichever node carries the force.

        Parameters
        ----------
        batch_load : numpy.ndarray, shape (B, 2) or (B, 3)
            Tip loads, N (and the tip moment, N m).
        extra : numpy.ndarray, shape (B, 3N), optional
            Further nodal loads beside the weights and the tip load (the inertial, d'Alembert
            loads of a motion: :mod:`mera.analysis.motion_lock`), N and N m.

        Returns
        -------
        numpy.ndarray, shape (B, 3N)
            External forces, N.
        """
        if extra is not None:
            return self.external(batch_load) + extra
        B = batch_load.shape[0]
        F = np.zeros((B, self.frame.n_nodes, 3))
        F[:, :, 1] = -self.frame.weights
        for node in self.frame.tip_nodes:  # the tip force shared by the two tip links
            F[:, node, :2] += 0.5 * batch_load[:, :2]
        if batch_load.shape[1] > 2:  # the differential: M/2 on each tip link at C_n
            for node in self.frame.tip_nodes:
                F[:, node, 2] += 0.5 * batch_load[:, 2]
        return F.reshape(B, -1)

    def _solve(self, Kff: np.ndarray, rhs: np.ndarray, want_inertia: bool = False):
        """Block-tridiagonal solve; a posture whose matrix is singular gets NaN."""
        try:
            return self.blocks.solve(Kff, rhs, want_inertia)
        except np.linalg.LinAlgError:
            pass
        x = np.full_like(rhs, np.nan)
        lowest = np.full(len(rhs), -np.inf)
        for b in range(len(rhs)):  # rare: isolate the singular postures
            try:
                out = self.blocks.solve(Kff[b : b + 1], rhs[b : b + 1], want_inertia)
            except np.linalg.LinAlgError:
                continue
            if want_inertia:
                x[b], lowest[b] = out[0][0], out[1][0]
            else:
                x[b] = out[0]
        return (x, lowest) if want_inertia else x

    # ---- Newton -----------------------------------------------------------------------------
    def _iterate(self, active, iteration):
        """Run ``iteration(todo) -> (converged, todo)`` (index arrays) on the postures in
        ``active`` until none is left or ``max_iterations``; returns (converged mask, count)."""
        converged = np.zeros(len(active), dtype=bool)
        iterations = 0
        todo = np.flatnonzero(active)
        for _ in range(self.max_iterations):
            if len(todo) == 0:
                break
            iterations += 1
            done, todo = iteration(todo)
            converged[done] = True
        return converged, iterations

    def _tolerance(self, F_ext, magnitude, relative=1.0):
        """Residual tolerance (B,), N: ``relative * tolerance`` of the largest member force or
        load, never below the round-off of the axial forces E A (l - l0)/l0 (about E A eps
        whatever the load). Residuals are judged against the member forces since near the
        singular posture the pin forces are thousands of times the external load."""
        load_scale = np.maximum(np.abs(F_ext[:, self.free]).max(axis=1), MIN_LOAD_SCALE)
        floor = AXIAL_ROUND_OFF * self.frame.axial_stiffness
        return np.maximum(relative * self.tolerance * np.maximum(magnitude, load_scale), floor)

    def _newton(self, X, u, F_ext, gap, active, bilateral=False):
        """Newton with backtracking from ``u`` for the postures in ``active`` (bool mask);
        ``gap`` (B, P), m, each posture's pins."""
        free = self.free

        def iteration(todo):
            Fa = F_ext[todo]
            F_int, K, energy0, magnitude = self.internal(
                X[todo], u[todo], gap[todo], bilateral=bilateral
            )
            residual = (F_int - Fa)[:, free]
            norm = np.abs(residual).max(axis=1)
            done = norm < self._tolerance(Fa, magnitude)
            keep = ~done
            converged = todo[done]
            if not np.any(keep):
                return converged, todo[:0]
            if not keep.all():  # (a full boolean index would copy K for nothing)
                todo, residual, K, norm = todo[keep], residual[keep], K[keep], norm[keep]
                magnitude, energy0, Fa = magnitude[keep], energy0[keep], Fa[keep]
            with np.errstate(all="ignore"):
                step = -self._solve(K, residual)
            step = np.where(np.isfinite(step), step, 0.0)
            # Backtracking on the total potential energy (the loads are conservative), Armijo's
            # test; a step that halves the residual is taken too, since near a contact switch
            # (the ring law is not convex) the energy test alone rejects good Newton steps.
            base_u = u[todo].copy()
            potential0 = energy0 - np.sum(Fa * base_u, axis=1)
            slope = np.sum(residual * step, axis=1)  # d(potential)/d(alpha) at alpha = 0
            alpha = np.ones(len(todo))
            accepted = np.zeros(len(todo), dtype=bool)
            for _ls in range(MAX_BACKTRACKS):
                trial = base_u.copy()
                trial[:, free] += alpha[:, None] * step
                F_trial, _, energy, _ = self.internal(X[todo], trial, gap[todo], False, bilateral)
                potential = energy - np.sum(Fa * trial, axis=1)
                tolerance = ENERGY_RELATIVE * np.abs(potential0) + ENERGY_ABSOLUTE
                armijo = (
                    potential
                    <= potential0 + ARMIJO_SLOPE * alpha * np.minimum(slope, 0) + tolerance
                )
                halved = np.abs((F_trial - Fa)[:, free]).max(axis=1) < SUFFICIENT_DECREASE * norm
                ok = (armijo | halved) & ~accepted
                u[todo[ok]] = trial[ok]
                accepted |= ok
                if accepted.all():
                    break
                alpha = np.where(accepted, alpha, BACKTRACK_FACTOR * alpha)
            stuck = ~accepted
            # no step lowers a residual already near round-off: that is convergence
            at_floor = stuck & (norm < self._tolerance(Fa, magnitude, FLOOR_FACTOR))
            stuck &= ~at_floor
            if np.any(stuck):
                # No step length lowers the energy: the tangent is far from the non-smooth
                # contact landscape (a pin just inside its gap). The full Newton step then
                # re-establishes the contacts; failure still shows as no convergence.
                trial = base_u[stuck].copy()
                trial[:, free] += step[stuck]
                u[todo[stuck]] = trial
            return np.r_[converged, todo[at_floor]], todo[~at_floor]

        return self._iterate(active, iteration)

    def gap_predictor(self, X, u, gap_old, gap_new) -> np.ndarray:
        """Displacement increment (B, 3N) that opens every pin's gap from ``gap_old`` to
        ``gap_new`` (each (B, P), m) along the pin's present load direction, from one
        tangent solve.

        Widening the ring law ``k/2 (|d| - g)^2`` by dg at fixed u leaves the residual
        ``-k dg B^T n`` (n the unit relative displacement of each pin, i.e. minus its load
        direction), so the Newton predictor is ``K du = k dg B^T n``. In a statically
        determinate frame this field is (to first order) stress-free: each loaded pin takes up
        its gap along its force, the kinematic field of the paper's eqs. (20)-(23), here in the
        deformed configuration.
        """
        _, K, _, _ = self.internal(X, u, gap_old, bilateral=True)
        _, _, d, _ = clearance_pin(u, self.frame, self.k_pin, gap_old, need_tangent=False)
        normal = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), TINY_LENGTH)
        B = len(u)
        n_el = 6 * len(self.frame.elements)
        widen = self.k_pin * (np.asarray(gap_new) - np.asarray(gap_old))[..., None]
        pin_vec = widen * np.concatenate([-normal, normal], axis=-1)
        vec = np.concatenate([np.zeros((B, n_el)), pin_vec.reshape(B, -1)], axis=1)
        rhs = self.frame.assemble_force.add(vec)
        free = self.free
        du = np.zeros_like(u)
        with np.errstate(all="ignore"):
            du[:, free] = self._solve(K, rhs[:, free])
        return np.where(np.isfinite(du), du, 0.0)

    # ---- the bearing-pin Newton (pin forces as unknowns) ------------------------------------
    def rigid_pin_forces(self, q1, q2, load, extra=None) -> np.ndarray:
        """The pins' forces of the rigid statics in this frame's pin order and sign (the
        resisting force at the forward node, minus the force on the forward link), (B, P, 2).

        The statics (eqs. 5-15) puts a crossing pin's part, and at C_n the payload, on link
        a_k; the frame shares them equally with b_k (:meth:`external`), whose pin then
        passes that much less. A tip moment (a third column of ``load``, :meth:`external`)
        adds the pin forces of the undeformed frame under it at Ga = 0, one linear solve (the
        frame is statically determinate: they are its rigid statics); so do ``extra`` nodal
        loads (B, 3N), N (:meth:`external`)."""
        load = np.asarray(load, dtype=float)
        force_xy = load[..., :2]
        st = solve_statics(self.design, q1, q2, force_xy)
        j, n = self.design.joints, self.design.n
        by_name = {"O1": st.reaction_O[:, 0], "O2": st.reaction_O[:, 1]}
        for k in range(n):
            by_name[f"D{k}"], by_name[f"E{k}"] = st.force_D[:, k], st.force_E[:, k]
            part = (j.mass_center if k + 1 < n else j.mass_tip) * GRAVITY
            share_b = 0.5 * np.array([0.0, -part])
            if k + 1 == n:
                share_b = share_b + 0.5 * force_xy
            by_name[f"C{k + 1}"] = st.force_C[:, k] - share_b
        force = -np.stack([by_name[name] for name in self.frame.pin_names], axis=1)
        if load.shape[-1] > 2 or extra is not None:
            X = self.frame.positions(q1, q2)
            u0 = np.zeros((len(q1), self.frame.n_dof))
            _, K, _, _ = self.internal(X, u0, 0.0)
            only = np.zeros((len(q1), 3))
            if load.shape[-1] > 2:
                only[:, 2] = load[..., 2]  # the moment alone: the statics above has the force
            moment = self.external(only, extra) - self.external(np.zeros((len(q1), 3)))
            du = np.zeros_like(u0)
            with np.errstate(all="ignore"):
                du[:, self.free] = self._solve(K, moment[:, self.free])
            f_pin, _, _, _ = clearance_pin(du, self.frame, self.k_pin, 0.0, need_tangent=False)
            force = force + f_pin[..., 2:]
        return force

    def bearing_residual(self, X, u, force, F_ext, gap):
        """Residuals and tangent of the frame whose pins all bear, with the pin forces ``force``
        (B, P, 2) as unknowns beside ``u`` (see :func:`bearing_pin_compliance`).

        Equilibrium ``r1 = F_beam(u) + A^T f - F_ext`` (B, M) on the free DOFs; compatibility
        ``r2 = A u - (gap + |f|/k) n`` (B, P, 2), m, ``gap`` (B, P). Eliminating
        ``df = H (r2 + A du)`` leaves ``K du = -r1 - A^T H r2`` with
        ``K = K_beam + A^T H A``, the same block tridiagonal shape as the displacement form.
        Returns ``(r1, r2, K, rhs, H, magnitude)``, magnitude the largest member force (B,), N.
        """
        batch = len(u)
        f_el, K_el, _ = corotational_beam(X, u, self.frame, True)
        n, H = bearing_pin_compliance(force, gap, self.k_pin)
        size = np.linalg.norm(force, axis=-1)
        r2 = pin_displacement(u, self.frame) - (gap + size / self.k_pin)[..., None] * n
        pin_vec = np.concatenate([-force, force], axis=-1).reshape(batch, -1)
        vec = np.concatenate([f_el.reshape(batch, -1), pin_vec], axis=1)
        r1 = self.frame.assemble_force.add(vec)[:, self.free] - F_ext[:, self.free]
        mat = np.concatenate([K_el.reshape(batch, -1), _pin_block(H).reshape(batch, -1)], axis=1)
        m = len(self.free)
        K = self._assemble_free.add(mat).reshape(batch, m, m)
        Hr2 = np.einsum("bpij,bpj->bpi", H, r2)
        hr_vec = np.concatenate(
            [
                np.zeros_like(f_el.reshape(batch, -1)),
                np.concatenate([-Hr2, Hr2], axis=-1).reshape(batch, -1),
            ],
            axis=1,
        )
        rhs = -r1 - self.frame.assemble_force.add(hr_vec)[:, self.free]
        return r1, r2, K, rhs, H, np.abs(vec).max(axis=1)

    def _newton_bearing(self, X, u, force, F_ext, gap, active):
        """Newton on ``(u, f)`` for the postures in ``active``; ``u`` and ``force`` are updated
        in place. Converged when both the force residual and the compatibility residual
        (as a force, k |r2|) are below the tolerance of :meth:`_newton`. No line search: the
        postures it would be needed for go down the displacement path (:meth:`solve`)."""

        def iteration(todo):
            with np.errstate(all="ignore"):
                r1, r2, K, rhs, H, magnitude = self.bearing_residual(
                    X[todo], u[todo], force[todo], F_ext[todo], gap[todo]
                )
            norm = np.maximum(np.abs(r1).max(axis=1), self.k_pin * np.abs(r2).max(axis=(1, 2)))
            done = norm < self._tolerance(F_ext[todo], magnitude)
            # a posture whose pin force vanished or whose iterates blew up leaves this path
            keep = ~done & np.isfinite(norm)
            converged, todo = todo[done], todo[keep]
            if len(todo):
                if not keep.all():  # (a full boolean index would copy K for nothing)
                    r2, K, rhs, H = r2[keep], K[keep], rhs[keep], H[keep]
                du = np.zeros((len(todo), self.frame.n_dof))
                with np.errstate(all="ignore"):
                    du[:, self.free] = self._solve(K, rhs)
                df = np.einsum("bpij,bpj->bpi", H, r2 + pin_displacement(du, self.frame))
                u[todo] += du
                force[todo] += df
            return converged, todo

        return self._iterate(active, iteration)

    # ---- the whole solution ---------------------------------------------------------------
    def solve(
        self,
        q1,
        q2,
        load,
        clearance,
        load_steps: int = LOAD_STEPS,
        gap_steps: int = GAP_STEPS,
        retry_steps: int = RETRY_STEPS,
        rescue: bool = True,
        retry: bool = True,
        extra: np.ndarray | None = None,
        initial: np.ndarray | None = None,
    ) -> FrameSolution:
        """Equilibria of a flat batch of postures.

        Without clearance the whole batch takes the displacement path (``load_steps`` load
        increments); with clearance it first takes the bearing-pin Newton
        (:meth:`_solve_bearing`), and the postures it cannot solve take the displacement path
        with ``retry_steps`` gap increments (``load_steps`` load increments at Ga = 0, then
        the gap opened step by step). Postures that fail in a load ramp are solved again from
        scratch with ``retry_steps`` increments of each, so that only a real fold ends as no
        equilibrium.

        Parameters
        ----------
        q1, q2 : numpy.ndarray, shape (B,)
            Base-link angles, rad.
        load : numpy.ndarray, shape (B, 2)
            Tip loads, N.
        clearance : float, mapping or array_like
            Ga of every pin, the per-joint mapping of :mod:`mera.deformation.clearance`, or
            the gaps in the frame's pin order, (P,) or (B, P), m (:meth:`pin_gaps`).
        load_steps : int, optional
            Load increments of the displacement path.
        gap_steps : int, optional
            The gap increments of the displacement path when the bearing pass is skipped
            (``retry_steps <= gap_steps``).
        retry_steps : int, optional
            Increments of the finer solve of failed postures.
        rescue : bool, optional
            Follow the clearance for the postures the stepping misses
            (:func:`~mera.deformation.continuation.equilibria_by_clearance`).
        retry : bool, optional
            With clearance and ``rescue``: False sends the postures the bearing pass cannot
            solve straight to the continuation (it decides the lock; the displacement path
            between the two costs most of the time of a posture that locks).
        extra : numpy.ndarray, shape (B, 3N), optional
            Nodal loads beside the weights and the tip load (:meth:`external`), N.
        initial : numpy.ndarray, shape (B, 3N), optional
            With clearance: the displacements of a nearby equilibrium of each posture (the
            same frame under a slightly different load), where the bearing-pin Newton starts
            instead of the rigid statics (:meth:`_warm_start`); a NaN row, or one with a pin
            that does not bear, starts from the rigid statics. The answer is the same
            equilibrium to the Newton tolerance, in fewer iterations.

        Returns
        -------
        FrameSolution
            The equilibria (NaN where none was found).
        """
        gap = self.pin_gaps(clearance, len(q1))
        if np.any(gap > 0) and retry_steps > gap_steps:
            result = self._solve_bearing(q1, q2, load, gap, extra, initial)
            if retry or not rescue:
                steps = (load_steps, retry_steps)
                result = self._retry(result, q1, q2, load, gap, steps, extra=extra)
            if rescue:
                result = self._rescue(result, q1, q2, load, gap, extra)
        else:
            result = self._solve_once(q1, q2, load, gap, load_steps, gap_steps, extra)
        if retry_steps <= max(load_steps, gap_steps):
            return result
        # Only a failure in the load ramp (load factor < 1) is worth a finer solve now: with
        # clearance the gap phase already had retry_steps increments, and without clearance a
        # failure at the full load would be solved again identically.
        failed = np.flatnonzero(~result.converged)
        in_load = failed[result.load_factor[failed] < 1]
        steps = (retry_steps, retry_steps)
        return self._retry(result, q1, q2, load, gap, steps, in_load, extra)

    def _retry(self, result: FrameSolution, q1, q2, load, gap, steps, subset=None, extra=None):
        """``result`` with the postures ``subset`` (default: those not converged) solved again
        along the displacement path with ``steps`` = (load steps, gap steps); ``gap`` (B, P)."""
        subset = np.flatnonzero(~result.converged) if subset is None else subset
        if len(subset) == 0:
            return result
        more = None if extra is None else extra[subset]
        load_steps, gap_steps = steps
        again = self._solve_once(
            q1[subset], q2[subset], load[subset], gap[subset], load_steps, gap_steps, more
        )
        return _merged(result, subset, again)

    def _rescue(self, result: FrameSolution, q1, q2, load, gap, extra=None) -> FrameSolution:
        """``result`` with the postures it has no equilibrium for followed instead along the
        clearance from Ga = 0 by pseudo-arc-length continuation
        (:func:`mera.deformation.continuation.equilibria_by_clearance`): a posture counts as
        locked only where the stable branch ends before the clearance -- the same answer as the
        critical clearance -- not where a fixed step schedule happened to fail."""
        from .continuation import equilibria_by_clearance

        failed = np.flatnonzero(~result.converged)
        if len(failed) == 0:
            return result
        more = None if extra is None else extra[failed]
        u, ok = equilibria_by_clearance(
            self, q1[failed], q2[failed], load[failed], gap[failed], extra=more
        )
        if not ok.any():
            return result
        idx = failed[ok]
        X = result.X[idx]
        u = u[ok]
        found = self._finish(
            X,
            u,
            self.external(load[idx], None if extra is None else extra[idx]),
            gap[idx],
            np.ones(len(idx), dtype=bool),
            np.ones(len(idx)),
            0,
        )
        return _merged(result, idx, found)

    def _warm_start(self, initial: np.ndarray, gap: np.ndarray):
        """The bearing-pin Newton's start from the displacements ``initial`` (B, 3N) of nearby
        equilibria: ``(rows, u (R, 3N), force (R, P, 2))`` for the rows where ``initial`` is
        finite and every pin bears; each pin's force is the one its bearing law gives at that
        displacement, ``f = k (|d| - Ga) d / |d|`` (:func:`bearing_pin_compliance`)."""
        u0 = np.asarray(initial, dtype=float)
        d = pin_displacement(np.nan_to_num(u0), self.frame)
        size = np.linalg.norm(d, axis=-1)
        bearing = (size > gap * (1 + BEARING_SLACK)).all(axis=-1)
        rows = np.flatnonzero(np.isfinite(u0).all(axis=1) & bearing)
        size = size[rows]
        force = (self.k_pin * (size - gap[rows]) / size)[..., None] * d[rows]
        return rows, u0[rows], force

    def _solve_bearing(
        self, q1, q2, load, gap: np.ndarray, extra=None, initial=None
    ) -> FrameSolution:
        """The fast path with clearance: the rigid statics gives every pin's force, then Newton
        on displacements and pin forces together opens all the gaps at once.

        Why: in the displacement form each bearing pin is a pendulum of length Ga, whose
        tangential stiffness |f|/Ga is tiny beside its radial k; a Newton step that rolls a
        pin round its ring by dt then leaves a radial error ``k dt^2 / (2 Ga)``, and Newton
        crawls (about 20 iterations near the contracted posture). With the pin force as an
        unknown the same nonlinearity is measured against |f|, and Newton converges in 5-8
        iterations for most postures (17 at worst on the prototype) without a line search. A
        posture this path cannot solve (a pin whose force vanishes, an iteration that does not
        settle, a fold) goes down the displacement path instead (:meth:`solve`).
        """
        X = self.frame.positions(q1, q2)
        B = len(q1)
        gap = self.pin_gaps(gap, B)
        F_full = self.external(load, extra)
        u = np.zeros((B, self.frame.n_dof))
        cold = np.ones(B, dtype=bool)
        warm = None
        if initial is not None:  # nearby equilibria: Newton starts there
            warm = self._warm_start(initial, gap)
            cold[warm[0]] = False
        # the start: the undeformed frame carrying the rigid statics' pin forces (eqs. 5-15);
        # the first Newton step is then the linear solution with every gap opened
        if warm is None or cold.all():
            force = self.rigid_pin_forces(q1, q2, load, extra)
        else:
            rows, u[rows], start = warm
            force = np.zeros((B,) + start.shape[1:])
            force[rows] = start
            if cold.any():
                more = None if extra is None else extra[cold]
                force[cold] = self.rigid_pin_forces(q1[cold], q2[cold], load[cold], more)
        alive = np.all(np.isfinite(force), axis=(1, 2))
        ok, iterations = self._newton_bearing(X, u, force, F_full, gap, alive)
        alive &= ok
        # Jumping to the full gap can land past a fold, on the snapped-through branch (a
        # segment beyond 180 deg). That is decided by following the gap open instead.
        nodes = X + u.reshape(B, -1, 3)[..., :2]
        alive &= ~(opening_angles(self.frame, nodes) >= np.pi).any(axis=1)
        return self._finish(X, u, F_full, gap, alive, np.zeros(B), iterations)

    def _solve_once(
        self, q1, q2, load, gap: np.ndarray, load_steps: int, gap_steps: int, extra=None
    ):
        """The displacement path: load increments at Ga = 0, then gap increments (``gap`` any
        form of :meth:`pin_gaps`, m)."""
        X = self.frame.positions(q1, q2)
        B = len(q1)
        gap = self.pin_gaps(gap, B)
        u = np.zeros((B, self.frame.n_dof))
        F_full = self.external(load, extra)
        alive = np.ones(B, dtype=bool)
        reached = np.zeros(B)
        iterations = 0
        factors = np.linspace(0, 1, load_steps + 1)[1:]
        for lam in factors:
            ok, it = self._newton(X, u, lam * F_full, np.zeros_like(gap), alive)
            iterations += it
            alive &= ok
            reached = np.where(alive, lam, reached)
        if np.any(gap > 0):
            previous = np.zeros_like(gap)
            for s in np.linspace(0, 1, gap_steps + 1)[1:]:
                idx = np.flatnonzero(alive)
                if len(idx):  # predictor: every pin stays in contact
                    u[idx] += self.gap_predictor(X[idx], u[idx], previous[idx], s * gap[idx])
                previous = s * gap
                ok, it = self._newton(X, u, F_full, s * gap, alive, bilateral=True)
                iterations += it
                alive &= ok
        return self._finish(X, u, F_full, gap, alive, reached, iterations)

    def _finish(self, X, u, F_full, gap, alive, reached, iterations) -> FrameSolution:
        """From equilibria of the working law to the physical result: the unilateral law, the
        stability test, the holding torques; postures not ``alive`` become NaN (``gap``
        (B, P), m)."""
        if np.any(gap > 0):
            # back to the physical (unilateral) law: where every pin bears this is already
            # converged; a pin that would need to pull is released and the rest re-balance
            d = pin_displacement(u, self.frame)
            bearing = (np.linalg.norm(d, axis=-1) >= gap * (1 - BEARING_SLACK)).all(axis=-1)
            polish = alive & ~bearing
            if np.any(polish):
                ok, it = self._newton(X, u, F_full, gap, polish)
                iterations += it
                alive &= ok | ~polish
        # stability: the converged equilibrium must be a minimum of the potential energy
        if np.any(alive):
            idx = np.flatnonzero(alive)
            _, K, _, _ = self.internal(X[idx], u[idx], gap[idx])
            free = self.free
            with np.errstate(all="ignore"):
                _, lowest = self._solve(K, np.zeros((len(idx), len(free))), want_inertia=True)
            unstable = ~(lowest > -STABILITY_ROUND_OFF)
            alive[idx[unstable]] = False
        F_int, _, _, _ = self.internal(X, u, gap, need_tangent=False)
        roots = self.frame.fixed_dofs
        torque = F_int[:, roots] - F_full[:, roots]
        d = pin_displacement(u, self.frame)
        u = np.where(alive[:, None], u, np.nan)
        torque = np.where(alive[:, None], torque, np.nan)
        return FrameSolution(
            X=X,
            u=u,
            holding_torque=torque,
            pin_displacement=d,
            converged=alive,
            load_factor=np.where(alive, 1.0, reached),
            iterations=iterations,
        )


def flat_postures(q1, q2, load):
    """Postures and tip loads broadcast together and flattened.

    Any orientation is valid (layer 2 of the arm hangs below its mount, q < 0): only the
    base angle must lie in (0, pi). (User input is checked by the CLI: ``check_postures``.)

    Parameters
    ----------
    q1, q2 : array_like, shape B
        Base-link angles, rad.
    load : array_like, shape B + (2,)
        Tip loads, N.

    Returns
    -------
    batch : tuple of int
        The broadcast batch shape B.
    q1 : numpy.ndarray, shape (prod(B),)
    q2 : numpy.ndarray, shape (prod(B),)
    load : numpy.ndarray, shape (prod(B), 2)

    Raises
    ------
    mera.errors.PostureError
        For non-finite angles or a base angle outside (0, pi).

    Examples
    --------
    >>> from mera.deformation.nonlinear import flat_postures
    >>> batch, q1, q2, load = flat_postures(0.1, [[1.0, 2.0]], (0.0, -1.0))
    >>> batch, q1.shape, load.shape
    ((1, 2), (2,), (2, 2))
    """
    q1, q2 = np.asarray(q1, dtype=float), np.asarray(q2, dtype=float)
    load = np.asarray(load, dtype=float)
    batch = np.broadcast_shapes(q1.shape, q2.shape, load.shape[:-1])
    q1f = np.broadcast_to(q1, batch).reshape(-1)
    q2f = np.broadcast_to(q2, batch).reshape(-1)
    loadf = np.broadcast_to(load, batch + (2,)).reshape(-1, 2)
    delta = q2f - q1f
    if not (
        np.all(np.isfinite(q1f))
        and np.all(np.isfinite(q2f))
        and np.all((delta > 0) & (delta < np.pi))
    ):
        raise PostureError("postures need finite angles with 0 < q2 - q1 < 180 deg")
    return batch, q1f, q2f, loadf


def deform_nonlinear(
    design: ScissorDesign,
    q1,
    q2,
    load=(0.0, 0.0),
    clearance=None,
    *,
    elements_per_half: int = 1,
    load_steps: int = LOAD_STEPS,
    gap_steps: int = GAP_STEPS,
    solver: FrameSolver | None = None,
    retry: bool = True,
    extra=None,
) -> DeformationResult:
    """Large-deflection deformation with clearance for a batch of postures (module notes).

    The paper's model (eqs. 16-23 [1]_) linearised; this one solves the frame's equilibrium
    on its deformed geometry, so it sees the snap-through that eq. (23)'s redraw cannot.

    Parameters
    ----------
    design : ScissorDesign
        The design.
    q1, q2 : array_like, shape B
        Base-link angles, rad (broadcast with ``load``).
    load : array_like, shape B + (2,), optional
        Tip load at C_n, N.
    clearance : float or mapping, optional
        Ga of every pin, m, or the per-joint mapping of :mod:`mera.deformation.clearance`
        (its arrays broadcast with the postures); default the design's.
    elements_per_half : int, optional
        Beam elements per link portion.
    load_steps, gap_steps : int, optional
        Increments of the displacement path (:meth:`FrameSolver.solve`).
    solver : FrameSolver, optional
        A solver of this design to reuse.
    retry : bool, optional
        False: a posture the bearing pass cannot solve goes straight to the continuation
        along its clearance (:meth:`FrameSolver.solve`).
    extra : array_like, shape B + (3N,), optional
        Nodal loads beside the weights and the tip load, in the frame's DOF order (the
        inertial loads of a motion, :mod:`mera.analysis.motion_lock`), N and N m.

    Returns
    -------
    mera.deformation.result.DeformationResult
        Same type as :func:`mera.deformation.deform_paper`; ``closed`` is False where no
        stable equilibrium was found or a segment reached 180 deg, and ``motor_torque`` is
        the holding torque of the deformed frame. C_k is the centre of the crossing pin
        (the midpoint of its two links' holes), D_k and E_k the back link's pin.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    Without clearance a symmetric posture sags straight down (tip x = 0 by symmetry); with
    1 kg and the prototype's 10 um clearance the contracted posture has no equilibrium
    (the frame snaps through):

    >>> from mera.design import resolve_design
    >>> from mera.deformation.nonlinear import deform_nonlinear
    >>> d = resolve_design("iros2019")
    >>> r = deform_nonlinear(d, *d.contracted_posture, clearance=0.0)
    >>> [round(float(v) * 1e3, 3) + 0.0 for v in r.tip_displacement]  # mm
    [0.0, -14.68]
    >>> locked = deform_nonlinear(d, *d.contracted_posture, load=(0.0, -9.8))
    >>> bool(locked.closed), int(locked.status)
    (False, 2)
    """
    from .clearance import frame_gaps, resolve_clearance

    n = design.n
    given = resolve_clearance(design, clearance)
    # per-joint gaps may carry batch axes of their own
    own = [np.shape(v)[:-1] for v in given.values()] if isinstance(given, Mapping) else [()]
    gaps = frame_gaps(given, n, np.broadcast_shapes(*own))
    load = np.asarray(load, dtype=float)
    posture_batch = np.broadcast_shapes(np.shape(q1), np.shape(q2), load.shape[:-1])
    full = np.broadcast_shapes(posture_batch, gaps.shape[:-1])
    batch, q1f, q2f, loadf = flat_postures(
        np.broadcast_to(q1, full), q2, np.broadcast_to(load, full + (2,))
    )
    gapf = np.broadcast_to(gaps, batch + gaps.shape[-1:]).reshape(-1, gaps.shape[-1])
    solver = solver or FrameSolver(design, elements_per_half)
    extraf = None
    if extra is not None:
        extra = np.asarray(extra, dtype=float)
        extraf = np.broadcast_to(extra, batch + extra.shape[-1:]).reshape(-1, extra.shape[-1])
    sol = solver.solve(
        q1f,
        q2f,
        loadf,
        gapf,
        load_steps=load_steps,
        gap_steps=gap_steps,
        retry=retry,
        extra=extraf,
    )
    frame = solver.frame
    nodes = sol.X + sol.u.reshape(len(q1f), -1, 3)[..., :2]
    D = np.stack([nodes[:, frame.joint_nodes[f"D{k}"]] for k in range(n)], axis=1)
    E = np.stack([nodes[:, frame.joint_nodes[f"E{k}"]] for k in range(n)], axis=1)
    # the crossing and tip pins at their centres (the two holes' midpoint): symmetric
    centres = frame.pin_centres(nodes, [f"C{k}" for k in range(1, n + 1)])
    C = np.concatenate([np.zeros((len(q1f), 1, 2)), centres], axis=1)
    angle = opening_angles(frame, nodes)
    past = angle >= np.pi  # a segment (tip links included) at or past the singular posture
    converged = sol.converged
    first_past = np.where(past.any(axis=1), past.argmax(axis=1) + 1, -1)
    failed = np.where(~converged, 0, first_past)
    closed = converged & (first_past < 0)
    rigid = solve_statics(design, q1f, q2f, loadf)

    def shape(a):  # the flat batch back to the caller's batch shape
        return a.reshape(batch + a.shape[1:])

    return DeformationResult(
        model="nonlinear",
        ideal=JointPositions(
            D=shape(rigid.positions.D), E=shape(rigid.positions.E), C=shape(rigid.positions.C)
        ),
        positions=JointPositions(D=shape(D), E=shape(E), C=shape(C)),
        opening_angle=shape(angle),
        motor_torque=shape(sol.holding_torque),
        rigid_motor_torque=shape(rigid.motor_torque),
        closed=shape(closed),
        failed_segment=shape(failed),
    )
