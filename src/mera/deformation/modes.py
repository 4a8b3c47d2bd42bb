"""Natural frequencies and mode shapes of the scissor frame about its deformed equilibrium.

The frame of :mod:`mera.deformation.nonlinear` is linearised about its equilibrium under the
dead load (self-weight, joint parts, the tip load and a carried payload), with the motors held
(the two base-link rotations are the frame's fixed DOFs):

* **stiffness**: the free tangent ``K`` of :meth:`FrameSolver.internal` at the equilibrium
  ``(X, u, clearance)``: the corotational beams' material and geometric stiffness (the axial
  forces and end moments of the dead load), and each pin's tangent (a bearing pin's radial
  contact and its tangential ``|f| / (Ga + |f|/k)``, the pendulum of its load round its ring;
  a pin unloaded inside its gap is nearly free). The loads keep their direction, so they add
  no load stiffness of their own;
* **mass**: the consistent mass of every beam element (Euler-Bernoulli: ``rho A l / 6
  [[2, 1], [1, 2]]`` axially, the Hermite cubics' ``rho A l / 420 [...]`` transversely, on the
  deformed chord; the section's rotary inertia is left out, ``I / (A l^2)`` = 0.2 % for the
  prototype's portions), the joint parts as point masses at the nodes that carry their weight,
  and the payload at the tip pin C_n, split between the two tip links' nodes there (the pin
  joins them in translation, so the split does not matter);
* the generalized eigenproblem ``K phi = omega^2 M phi`` on the free DOFs (Cholesky of M, then
  a symmetric eigenproblem; batched over postures): frequencies ``f = omega / 2 pi`` (Hz) and
  mass-normalised mode shapes.

Near the lock the equilibrium's stiffness vanishes along the critical mode
(:mod:`mera.deformation.continuation`), so the first frequency falls towards zero: an early
warning. A posture without a stable equilibrium has no modes (NaN).

Damping is not in the model: for a modal damping ratio zeta (``[joints] damping_ratio``, an
assumption), a free vibration of amplitude A0 decays as ``A0 exp(-zeta omega t)``
(:func:`settle_time`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..design import GRAVITY, ScissorDesign
from .frame import Frame
from .nonlinear import FrameSolver, flat_postures

#: Frequencies reported by default (the lowest).
DEFAULT_COUNT = 6


def element_mass(X: np.ndarray, u: np.ndarray, frame: Frame, mass_per_length: float):
    """Consistent mass of every beam element in global axes, on its deformed chord.

    Parameters
    ----------
    X : numpy.ndarray, shape (B, N, 2)
        Undeformed nodes, m.
    u : numpy.ndarray, shape (B, 3N)
        Displacements and rotations.
    frame : Frame
        The topology.
    mass_per_length : float
        rho A, kg/m.

    Returns
    -------
    numpy.ndarray, shape (B, E, 6, 6)
        kg (translations) and kg m^2 (rotations), on (x_i, y_i, theta_i, x_j, y_j, theta_j).

    Examples
    --------
    A rigid translation of any element moves its whole mass rho A l:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.frame import build_frame
    >>> from mera.deformation.modes import element_mass
    >>> d = resolve_design("iros2019")
    >>> frame = build_frame(d)
    >>> X = frame.positions(np.radians([60.0]), np.radians([120.0]))
    >>> M = element_mass(X, np.zeros((1, frame.n_dof)), frame, d.mass_per_length)
    >>> shift = np.array([1.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    >>> l0 = np.linalg.norm(np.diff(X[0][frame.elements], axis=1)[:, 0], axis=-1)
    >>> bool(np.allclose(shift @ M[0] @ shift, d.mass_per_length * l0))
    True
    """
    i, j = frame.elements[:, 0], frame.elements[:, 1]
    U = u.reshape(u.shape[:-1] + (-1, 3))
    d = X[..., j, :] + U[..., j, :2] - X[..., i, :] - U[..., i, :2]
    length = np.linalg.norm(d, axis=-1)
    c, s = d[..., 0] / length, d[..., 1] / length
    # the rest length carries the mass (the chord's stretch is of the order of 1e-6)
    l0 = np.linalg.norm(X[..., j, :] - X[..., i, :], axis=-1)
    m = mass_per_length * l0
    local = np.zeros(l0.shape + (6, 6))
    axial = (m / 6)[..., None, None] * np.array([[2.0, 1.0], [1.0, 2.0]])
    local[..., [[0], [3]], [0, 3]] = axial
    L = l0[..., None, None]
    bend = (m / 420)[..., None, None] * np.stack(
        [
            np.broadcast_to(row, l0.shape + (4,))
            for row in (
                [156.0, 22.0, 54.0, -13.0],
                [22.0, 4.0, 13.0, -3.0],
                [54.0, 13.0, 156.0, -22.0],
                [-13.0, -3.0, -22.0, 4.0],
            )
        ],
        axis=-2,
    )
    # powers of l of the Hermite mass: (v, theta) rows and columns scale by 1 and l
    scale = np.concatenate(
        [np.ones(l0.shape + (1,)), L[..., 0], np.ones(l0.shape + (1,)), L[..., 0]], axis=-1
    )
    bend = bend * scale[..., :, None] * scale[..., None, :]
    idx = [1, 2, 4, 5]
    local[..., np.ix_(idx, idx)[0], np.ix_(idx, idx)[1]] = bend
    R = np.zeros(l0.shape + (6, 6))
    for k in (0, 3):  # local (axial, transverse, rotation) from global (x, y, rotation)
        R[..., k, k], R[..., k, k + 1] = c, s
        R[..., k + 1, k], R[..., k + 1, k + 1] = -s, c
        R[..., k + 2, k + 2] = 1.0
    return np.swapaxes(R, -1, -2) @ local @ R


def node_masses(frame: Frame, design: ScissorDesign, tip_mass: float = 0.0) -> np.ndarray:
    """The point masses at the nodes, kg (N,): the joint parts at the nodes that carry their
    weight, and ``tip_mass`` split between the two tip links' nodes at C_n.

    The frame's node weights hold the links' self-weight (half of each element at either end)
    and the joint parts; the parts are what remains once the links' share is taken away.

    Parameters
    ----------
    frame : Frame
        The topology.
    design : ScissorDesign
        The design (its links' mass per length).
    tip_mass : float, optional
        A carried payload at C_n, kg.

    Returns
    -------
    numpy.ndarray, shape (N,)

    Examples
    --------
    The prototype's 16 joint parts of 21 g:

    >>> from mera.design import resolve_design
    >>> from mera.deformation.frame import build_frame
    >>> from mera.deformation.modes import node_masses
    >>> d = resolve_design("iros2019")
    >>> round(float(node_masses(build_frame(d), d, tip_mass=1.0).sum()), 9)  # 0.336 + 1
    1.336
    """
    coeffs = frame.coeffs
    # element rest lengths are posture independent: take any posture
    X = frame.positions(0.3, 2.0)
    l0 = np.linalg.norm(X[frame.elements[:, 1]] - X[frame.elements[:, 0]], axis=-1)
    links = np.zeros(len(coeffs))
    np.add.at(links, frame.elements[:, 0], 0.5 * design.mass_per_length * l0)
    np.add.at(links, frame.elements[:, 1], 0.5 * design.mass_per_length * l0)
    parts = frame.weights / GRAVITY - links
    parts = np.where(np.abs(parts) < 1e-12 * max(float(frame.weights.max()), 1e-300), 0.0, parts)
    tip_pin = frame.pins[frame.pin_names.index(f"C{design.n}")]
    parts[tip_pin] += 0.5 * tip_mass
    return parts


def assembled_mass(solver: FrameSolver, X: np.ndarray, u: np.ndarray, tip_mass: float = 0.0):
    """The frame's mass matrix on its free DOFs (B, M, M), kg and kg m^2 (module notes)."""
    frame = solver.frame
    B = len(u)
    M_el = element_mass(X, u, frame, solver.design.mass_per_length)
    n_pin = len(frame.pins)
    mat = np.concatenate([M_el.reshape(B, -1), np.zeros((B, n_pin * 16))], axis=1)
    full = frame.assemble_tangent.add(mat).reshape(B, frame.n_dof, frame.n_dof)
    points = node_masses(frame, solver.design, tip_mass)
    translation = np.stack([3 * np.arange(frame.n_nodes), 3 * np.arange(frame.n_nodes) + 1])
    full[:, translation[0], translation[0]] += points
    full[:, translation[1], translation[1]] += points
    free = solver.free
    return full[:, free[:, None], free[None, :]]


def generalized_eigen(K: np.ndarray, M: np.ndarray, count: int):
    """The lowest ``count`` eigenpairs of ``K phi = lambda M phi`` for a batch (B, m, m).

    Returns ``(lambda (B, count), phi (B, m, count))`` with ``phi^T M phi = I``.

    Examples
    --------
    Two unit masses on springs 1 and 4 (uncoupled): omega^2 = 1 and 4:

    >>> import numpy as np
    >>> from mera.deformation.modes import generalized_eigen
    >>> lam, phi = generalized_eigen(np.diag([4.0, 1.0])[None], np.eye(2)[None], 2)
    >>> lam.round(12).tolist()
    [[1.0, 4.0]]
    """
    L = np.linalg.cholesky(M)
    Y = np.linalg.solve(L, K)
    A = np.linalg.solve(L, np.swapaxes(Y, -1, -2))
    A = 0.5 * (A + np.swapaxes(A, -1, -2))
    lam, V = np.linalg.eigh(A)
    phi = np.linalg.solve(np.swapaxes(L, -1, -2), V[..., :count])
    return lam[..., :count], phi


@dataclass(frozen=True)
class Modes:
    """Natural frequencies and mode shapes of a batch of postures (flat batch B).

    Attributes
    ----------
    frequencies_hz : numpy.ndarray, shape (B, k)
        The lowest k natural frequencies, Hz, ascending (NaN without a stable equilibrium).
    shapes : numpy.ndarray, shape (B, k, 3N)
        Mass-normalised mode shapes on every DOF (0 on the held base rotations).
    nodes : numpy.ndarray, shape (B, N, 2)
        The deformed equilibrium, m.
    converged : numpy.ndarray of bool, shape (B,)
        A stable equilibrium was found.
    frame : Frame
        The topology (joint names of the nodes: ``frame.joint_nodes``).
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    nodes: np.ndarray
    converged: np.ndarray
    frame: Frame

    def __repr__(self) -> str:
        from ..reprs import short_repr

        f = np.asarray(self.frequencies_hz)
        return short_repr(
            "Modes",
            postures=f.shape[0],
            converged=int(np.asarray(self.converged).sum()),
            first_hz=f[:, 0] if f.shape[1] else None,
        )

    def joint_shapes(self) -> dict[str, np.ndarray]:
        """Each mode's displacement of every joint (D_k, E_k, C_k), scaled so that the largest
        joint translation of the mode is 1 and the tip moves up or right: name ->
        (B, k, 2)."""
        names = [name for name in self.frame.joint_nodes if name != "O"]
        nodes = np.array([self.frame.joint_nodes[name] for name in names])
        sh = self.shapes.reshape(self.shapes.shape[:-1] + (-1, 3))[..., nodes, :2]  # (B,k,J,2)
        size = np.linalg.norm(sh, axis=-1).max(axis=-1)  # (B, k)
        tip = sh[..., names.index(f"C{len(self.frame.segment_chords)}"), :]
        sign = np.where(np.abs(tip[..., 1]) >= np.abs(tip[..., 0]), tip[..., 1], tip[..., 0])
        scale = np.where(sign < 0, -1.0, 1.0) / np.where(size > 0, size, np.nan)
        sh = sh * scale[..., None, None]
        return {name: sh[..., i, :] for i, name in enumerate(names)}


def equilibrium_modes(
    solver: FrameSolver,
    X: np.ndarray,
    u: np.ndarray,
    clearance: float,
    tip_mass: float = 0.0,
    count: int = DEFAULT_COUNT,
    extra_mass: np.ndarray | None = None,
    extra_stiffness: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The lowest frequencies (B, count), Hz, and mode shapes (B, count, 3N) of converged
    equilibria ``(X, u)`` (module notes); ``extra_mass`` and ``extra_stiffness`` (B, M, M)
    are added on the free DOFs (a body the frame carries, mera.arm.modes)."""
    _, K, _, _ = solver.internal(X, u, clearance)
    M = assembled_mass(solver, X, u, tip_mass)
    if extra_mass is not None:
        M = M + extra_mass
    if extra_stiffness is not None:
        K = K + extra_stiffness
    count = int(min(count, len(solver.free)))
    lam, phi = generalized_eigen(K, M, count)
    full = np.zeros((len(u), solver.frame.n_dof, count))
    full[:, solver.free, :] = phi
    return np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi), np.swapaxes(full, -1, -2)


def natural_frequencies(
    design: ScissorDesign,
    q1,
    q2,
    load=(0.0, 0.0),
    clearance=None,
    payload: float = 0.0,
    count: int = DEFAULT_COUNT,
    solver: FrameSolver | None = None,
) -> Modes:
    """Natural frequencies and mode shapes about the deformed equilibrium (module notes).

    Parameters
    ----------
    design : ScissorDesign
        The design.
    q1, q2 : array_like, shape B
        Base-link angles, rad (the motors hold them).
    load : array_like, shape B + (2,), optional
        A tip force at C_n without inertia, N.
    clearance : float, optional
        Ga, m (default the design's), passed to the frame solver unchanged.
    payload : float, optional
        A mass carried at C_n, kg: its weight (0, -payload g) joins ``load`` and its inertia
        the mass matrix.
    count : int, optional
        How many of the lowest frequencies.
    solver : FrameSolver, optional
        A solver of this design to reuse.

    Returns
    -------
    Modes
        Flat batch (the postures broadcast and flattened).

    Examples
    --------
    The prototype upright and half extended, self-weight only at its 10 um clearance:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.modes import natural_frequencies
    >>> d = resolve_design("iros2019")
    >>> m = natural_frequencies(d, np.radians(40.0), np.radians(140.0), count=3)
    >>> bool(m.converged[0]), bool(np.all(np.diff(m.frequencies_hz[0]) > 0))
    (True, True)
    """
    ga = design.joints.clearance if clearance is None else float(clearance)
    weight = np.array([0.0, -float(payload) * GRAVITY])
    _, q1f, q2f, loadf = flat_postures(q1, q2, np.asarray(load, dtype=float) + weight)
    solver = solver or FrameSolver(design)
    sol = solver.solve(q1f, q2f, loadf, ga)
    ok = sol.converged
    B, n_free = len(q1f), len(solver.free)
    count = int(min(count, n_free))
    freq = np.full((B, count), np.nan)
    shapes = np.zeros((B, count, solver.frame.n_dof))
    if ok.any():
        idx = np.flatnonzero(ok)
        freq[idx], shapes[idx] = equilibrium_modes(
            solver, sol.X[idx], sol.u[idx], ga, float(payload), count
        )
    U = np.where(ok[:, None], sol.u, 0.0).reshape(B, -1, 3)
    nodes = np.where(ok[:, None, None], sol.X + U[..., :2], np.nan)
    return Modes(frequencies_hz=freq, shapes=shapes, nodes=nodes, converged=ok, frame=solver.frame)


def settle_time(frequency_hz, damping_ratio: float, initial, within) -> np.ndarray:
    """Time for a damped free vibration to decay from ``initial`` to ``within``, s.

    The envelope of a mode of natural frequency f and damping ratio zeta is
    ``A0 exp(-zeta 2 pi f t)``, so ``t = ln(A0 / A) / (zeta 2 pi f)`` (0 when A0 <= A).

    Parameters
    ----------
    frequency_hz : array_like
        f, Hz.
    damping_ratio : float
        zeta, (0, 1).
    initial, within : array_like
        A0 and A, the same unit (m).

    Returns
    -------
    numpy.ndarray
        s.

    Examples
    --------
    A 2 Hz mode at 2 % damping decays by e in 1/(0.02 x 2 pi x 2) = 3.98 s:

    >>> import math
    >>> from mera.deformation.modes import settle_time
    >>> round(float(settle_time(2.0, 0.02, math.e, 1.0)), 2)
    3.98
    """
    f = np.asarray(frequency_hz, dtype=float)
    ratio = np.asarray(initial, dtype=float) / np.asarray(within, dtype=float)
    with np.errstate(divide="ignore"):
        decay = np.log(np.maximum(ratio, 1.0))
    return decay / (damping_ratio * 2 * math.pi * f)


def along_extension(
    design: ScissorDesign,
    load=(0.0, 0.0),
    clearance=None,
    payload: float = 0.0,
    points: int = 25,
    solver: FrameSolver | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The first natural frequency along the upright extension (tilt 90 deg), from the
    contracted base angle (``[limits] max_base_angle_deg``) to the extended one.

    Parameters
    ----------
    design : ScissorDesign
        The design.
    load, clearance, payload
        As :func:`natural_frequencies`.
    points : int, optional
        Postures, equally spaced in the base angle.
    solver : FrameSolver, optional
        A solver of this design to reuse.

    Returns
    -------
    delta : numpy.ndarray, shape (points,)
        Base angles, rad, contracted first.
    first : numpy.ndarray, shape (points,)
        Hz (NaN where the frame has no stable equilibrium: it locks).

    Examples
    --------
    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.modes import along_extension
    >>> delta, first = along_extension(resolve_design("iros2019"), points=3)
    >>> np.degrees(delta).round(6).tolist(), bool(np.all(first > 0))
    ([170.0, 95.0, 20.0], True)
    """
    lim = design.limits
    delta = np.radians(np.linspace(lim.max_base_angle_deg, lim.min_base_angle_deg, points))
    m = natural_frequencies(
        design, np.pi / 2 - delta / 2, np.pi / 2 + delta / 2, load, clearance, payload, 1, solver
    )
    return delta, m.frequencies_hz[:, 0]
