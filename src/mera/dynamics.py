"""Rigid-body dynamics of the 2-DOF scissor, batch first.

Equation of motion of the two base-link angles ``q = (q1, q2)`` (rad), Lagrange's equations of
the kinetic energy of every link, joint part, payload and motor rotor:

    tau = M(q) qdd + h(q, qd) + G(q) - J(q)^T W + tau_friction

* Every point of the scissor is ``p = alpha u1 + beta u2`` with constants (alpha, beta) of the
  design (mera.kinematics: ``C_k = c_k (u1 + u2)``, ``D_k = C_k + l_{k+1} u1``, ``E_k = C_k +
  l_{k+1} u2``, ``c_k = l_1 + ... + l_k``; link b_k and base link 1 are parallel to u1, so
  along them alpha varies and beta is fixed; link a_k and base link 2 the other way round).
  Its velocity is ``alpha qd1 u1' + beta qd2 u2'`` and ``u1' . u2' = cos(q2 - q1)``, so the
  kinetic energy ``T = 1/2 qd^T M qd`` has

      M = [[m11, m12 cos D], [m12 cos D, m22]],   D = q2 - q1,

  with the design constants ``m11 = sum m alpha^2 (+ rho I_sec l over the u1 links + J_rotor)``,
  ``m22 = sum m beta^2 (+ ... over the u2 links + J_rotor)``, ``m12 = sum m alpha beta``
  (a sum over point masses, an integral along each uniform link). ``rho I_sec l`` is a tube's
  rotary inertia about its own axis beyond the thin-bar value (its section's second moment
  ``I_sec``, the in-plane one of the bending stiffness).
* Velocity terms (Christoffel symbols of M): ``h = m12 sin D (-qd2^2, +qd1^2)``.
* Gravity: ``V = g sum m (alpha sin q1 + beta sin q2)``, so
  ``G = g (s1 cos q1, s2 cos q2)`` with ``s1 = sum m alpha``, ``s2 = sum m beta``: the
  statics' holding torques (eqs. 5-15, :func:`mera.statics.motor_torques`) of the same masses.
* ``W``: a tip force at C_n (N, no inertia; a carried mass is ``payload``, kg, at C_n, with
  its weight and its inertia); ``J``: the tip Jacobian (eqs. 1-2).
* ``tau_friction``: the joints' Coulomb friction (:mod:`mera.friction`, zero by default) from
  the *static* joint forces, against the sign of each joint's rate (an approximation: the
  inertial forces also load the pins; docs/dynamics.md).

Assumptions where the paper is silent: rigid links (no deflection, no clearance), joint parts
and the payload as point masses, the links' out-of-plane offsets irrelevant (planar motion),
motor rotor inertia reflected to the output (``[motors] rotor_inertia``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import GRAVITY, ScissorDesign
from .kinematics import forward_kinematics, tip_jacobian


@dataclass(frozen=True)
class InertiaConstants:
    """The design constants of the kinetic and potential energy (module notes).

    Attributes
    ----------
    m11, m22, m12 : float
        Entries of ``M(q) = [[m11, m12 cos D], [m12 cos D, m22]]``, kg m^2.
    s1, s2 : float
        First moments of the masses along u1 and u2, kg m: ``G = g (s1 cos q1, s2 cos q2)``.
    mass : float
        Total moving mass, kg (payload included).

    Examples
    --------
    The prototype is symmetric: its two base links see the same inertia:

    >>> from mera.design import resolve_design
    >>> from mera.dynamics import inertia_constants
    >>> k = inertia_constants(resolve_design("iros2019"))
    >>> round(float(k.m11), 6) == round(float(k.m22), 6), round(float(k.s1), 5)
    (True, 0.94272)
    """

    m11: float
    m22: float
    m12: float
    s1: float
    s2: float
    mass: float


def _bodies(design: ScissorDesign, payload: float):
    """Every body as (mass kg, alpha range, beta range, rotary term kg m^2, axis 1 or 2).

    A uniform link has alpha (or beta) spanning an interval and the other fixed; a point mass
    has both fixed. The rotary term is the tube section's ``rho I_sec`` times the length.
    """
    lengths = np.append(design.half_lengths, 0.0)  # l_1..l_n, l_{n+1} = 0
    c = np.concatenate([[0.0], np.cumsum(design.half_lengths)])  # c_0..c_n
    mu = design.mass_per_length
    spin = design.material.density * design.section.in_plane_second_moment  # kg m per m
    j = design.joints
    n = design.n
    out = []
    # base links: O-D0 along u1 (beta = 0), O-E0 along u2 (alpha = 0)
    l1 = lengths[0]
    out.append((mu * l1, (0.0, l1), (0.0, 0.0), spin * l1, 1))
    out.append((mu * l1, (0.0, 0.0), (0.0, l1), spin * l1, 2))
    for k in range(1, n + 1):
        span = (c[k - 1], c[k] + lengths[k])  # from the lower hinge to the upper one (or C_n)
        size = span[1] - span[0]
        out.append((mu * size, span, (c[k], c[k]), spin * size, 1))  # b_k, parallel to u1
        out.append((mu * size, (c[k], c[k]), span, spin * size, 2))  # a_k, parallel to u2
    for k in range(n):  # joint parts at D_k and E_k
        out.append((j.mass_outer, (c[k] + lengths[k],) * 2, (c[k],) * 2, 0.0, 0))
        out.append((j.mass_outer, (c[k],) * 2, (c[k] + lengths[k],) * 2, 0.0, 0))
    for k in range(1, n):  # crossing pins C_1..C_{n-1}
        out.append((j.mass_center, (c[k],) * 2, (c[k],) * 2, 0.0, 0))
    out.append((j.mass_tip + payload, (c[n],) * 2, (c[n],) * 2, 0.0, 0))  # C_n
    return out


def inertia_constants(design: ScissorDesign, payload: float = 0.0) -> InertiaConstants:
    """The constants of the mass matrix M and the gravity torques G of a design.

    Motor rotors (``[motors] rotor_inertia``, reflected) are added to m11 and m22.

    Parameters
    ----------
    design : ScissorDesign
        The design.
    payload : float, optional
        Carried mass at C_n, kg.

    Returns
    -------
    InertiaConstants
        m11, m22, m12 (kg m^2), s1, s2 (kg m), mass (kg).

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    The moving mass is the design's total mass plus the payload, and ``G`` is the statics'
    holding torque of the same masses (eq. 15 [1]_):

    >>> from mera.design import resolve_design
    >>> from mera.dynamics import inertia_constants
    >>> d = resolve_design("iros2019")
    >>> k = inertia_constants(d, payload=1.0)
    >>> round(float(k.mass), 4), round(d.total_mass + 1.0, 4)
    (2.8854, 2.8854)
    """
    m11 = m22 = m12 = s1 = s2 = mass = 0.0
    for m, (a0, a1), (b0, b1), spin, axis in _bodies(design, float(payload)):
        if m == 0.0:
            continue
        if a0 != a1:  # uniform along alpha, beta fixed
            lam = m / (a1 - a0)
            ia2, ia = lam * (a1**3 - a0**3) / 3, lam * (a1**2 - a0**2) / 2
            ib2, ib, iab = m * b0**2, m * b0, b0 * ia
        elif b0 != b1:  # uniform along beta, alpha fixed
            lam = m / (b1 - b0)
            ib2, ib = lam * (b1**3 - b0**3) / 3, lam * (b1**2 - b0**2) / 2
            ia2, ia, iab = m * a0**2, m * a0, a0 * ib
        else:  # a point mass
            ia2, ia, ib2, ib, iab = m * a0**2, m * a0, m * b0**2, m * b0, m * a0 * b0
        m11 += ia2 + (spin if axis == 1 else 0.0)
        m22 += ib2 + (spin if axis == 2 else 0.0)
        m12 += iab
        s1 += ia
        s2 += ib
        mass += m
    rotor = design.motors.rotor_inertia or 0.0
    return InertiaConstants(m11=m11 + rotor, m22=m22 + rotor, m12=m12, s1=s1, s2=s2, mass=mass)


def _angles(q) -> tuple[np.ndarray, np.ndarray]:
    q = np.asarray(q, dtype=float)
    return q[..., 0], q[..., 1]


def mass_matrix(k: InertiaConstants, q) -> np.ndarray:
    """Mass matrix ``M(q) = [[m11, m12 cos D], [m12 cos D, m22]]``, D = q2 - q1.

    Parameters
    ----------
    k : InertiaConstants
        The design's constants (:func:`inertia_constants`).
    q : array_like, shape B + (2,)
        Joints (q1, q2), rad.

    Returns
    -------
    numpy.ndarray, shape B + (2, 2)
        M, kg m^2 (symmetric).

    Examples
    --------
    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.dynamics import inertia_constants, mass_matrix
    >>> k = inertia_constants(resolve_design("iros2019"))
    >>> M = mass_matrix(k, [np.radians(60), np.radians(150)])  # D = 90 deg: diagonal
    >>> round(float(M[0, 1]), 6) + 0.0, round(float(M[0, 0]), 4) == round(float(k.m11), 4)
    (0.0, True)
    """
    q1, q2 = _angles(q)
    off = k.m12 * np.cos(q2 - q1)
    diag1, diag2 = np.full_like(off, k.m11), np.full_like(off, k.m22)
    return np.stack([np.stack([diag1, off], -1), np.stack([off, diag2], -1)], -2)


def velocity_terms(k: InertiaConstants, q, qd) -> np.ndarray:
    """Velocity terms ``h(q, qd) = C(q, qd) qd = m12 sin(q2 - q1) (-qd2^2, qd1^2)``.

    Parameters
    ----------
    k : InertiaConstants
        The design's constants.
    q : array_like, shape B + (2,)
        Joints, rad.
    qd : array_like, shape B + (2,)
        Joint rates, rad/s.

    Returns
    -------
    numpy.ndarray, shape B + (2,)
        h, N m.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.dynamics import inertia_constants, velocity_terms
    >>> k = inertia_constants(resolve_design("iros2019"))
    >>> h = velocity_terms(k, [0.0, np.pi / 2], [1.0, 0.0])  # m12 sin 90 deg (0, 1)
    >>> float(h[0]) + 0.0, round(float(h[1]), 6) == round(float(k.m12), 6)
    (0.0, True)
    """
    q1, q2 = _angles(q)
    w1, w2 = _angles(qd)
    s = k.m12 * np.sin(q2 - q1)
    return np.stack([-s * w2**2, s * w1**2], axis=-1)


def gravity_torques(k: InertiaConstants, q) -> np.ndarray:
    """Gravity torques ``G(q) = dV/dq = g (s1 cos q1, s2 cos q2)``.

    They are the statics' holding torques of the same masses (eqs. 5-15 [1]_).

    Parameters
    ----------
    k : InertiaConstants
        The design's constants.
    q : array_like, shape B + (2,)
        Joints, rad.

    Returns
    -------
    numpy.ndarray, shape B + (2,)
        G, N m.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    Equal to :func:`mera.statics.motor_torques` without load (9.21 N m at the prototype's
    contracted posture, the paper's 9.2 N m):

    >>> from mera.design import resolve_design
    >>> from mera.dynamics import gravity_torques, inertia_constants
    >>> d = resolve_design("iros2019")
    >>> [round(float(t), 2) for t in gravity_torques(inertia_constants(d), d.contracted_posture)]
    [9.21, -9.21]
    """
    q1, q2 = _angles(q)
    return GRAVITY * np.stack([k.s1 * np.cos(q1), k.s2 * np.cos(q2)], axis=-1)


def load_torques(design: ScissorDesign, q, load) -> np.ndarray:
    """Motor torques ``-J^T W`` that hold a tip force W (J of eqs. 1-2 [1]_).

    Parameters
    ----------
    design : ScissorDesign
        The design (its total length).
    q : array_like, shape B + (2,)
        Joints, rad.
    load : array_like, shape B + (2,)
        Tip force W at C_n, N.

    Returns
    -------
    numpy.ndarray, shape B + (2,)
        Torques, N m.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    A 2 N force pushing the tip outwards along the arm's axis at Delta = 60 deg: by virtual
    work each motor holds ``F (L/2) sin(Delta/2) = 1 N m``, closing the base angle against
    it (motor 1 clockwise, motor 2 counter-clockwise; :func:`mera.kinematics.coupled_drive_loads`
    gives the force back):

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.dynamics import load_torques
    >>> d = resolve_design("iros2019")  # L = 2 m
    >>> tau = load_torques(d, [np.radians(60), np.radians(120)], [0.0, 2.0])
    >>> [round(float(t), 4) for t in tau]
    [-1.0, 1.0]
    """
    q1, q2 = _angles(q)
    jac = tip_jacobian(design.total_length, q1, q2)
    return -np.einsum("...ij,...i->...j", jac, np.asarray(load, dtype=float))


@dataclass(frozen=True)
class ScissorDynamics:
    """The dynamics of one design carrying one payload and one constant tip force.

    Built once (``ScissorDynamics.of(design, payload, load)``); every method takes batches
    of joints ``q`` (rad), rates ``qd`` (rad/s) and accelerations ``qdd`` (rad/s^2), each
    of shape B + (2,).

    Attributes
    ----------
    design : ScissorDesign
        The design.
    constants : InertiaConstants
        Its constants with the payload.
    payload : float
        Mass at C_n, kg (weight and inertia).
    load : numpy.ndarray, shape (2,)
        A tip force without inertia, N.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    At rest the motors hold the statics' torques (with 1 kg: the paper's 19 N m [1]_):

    >>> from mera.design import resolve_design
    >>> from mera.dynamics import ScissorDynamics
    >>> d = resolve_design("iros2019")
    >>> dyn = ScissorDynamics.of(d, payload=1.0)
    >>> tau = dyn.inverse_dynamics(d.contracted_posture, [0.0, 0.0], [0.0, 0.0])
    >>> [round(float(t), 2) for t in tau]
    [18.98, -18.98]
    """

    design: ScissorDesign
    constants: InertiaConstants
    payload: float  # kg at C_n (weight and inertia)
    load: np.ndarray  # (2,), N, a tip force without inertia

    @classmethod
    def of(cls, design: ScissorDesign, payload: float = 0.0, load=(0.0, 0.0)) -> ScissorDynamics:
        """The dynamics of ``design`` with ``payload`` (kg at C_n) and a tip force ``load``
        (N, (2,))."""
        w = np.asarray(load, dtype=float).reshape(2)
        return cls(
            design=design,
            constants=inertia_constants(design, payload),
            payload=float(payload),
            load=w,
        )

    @property
    def static_load(self) -> np.ndarray:
        """The tip force the statics sees: the load plus the payload's weight, N."""
        return self.load + np.array([0.0, -self.payload * GRAVITY])

    def mass_matrix(self, q) -> np.ndarray:
        """M(q), kg m^2, B + (2, 2): :func:`mass_matrix` of these constants."""
        return mass_matrix(self.constants, q)

    def holding_torques(self, q) -> np.ndarray:
        """G(q) - J^T W: the static torques, N m (equal to :func:`mera.statics.motor_torques`)."""
        return gravity_torques(self.constants, q) + load_torques(self.design, q, self.load)

    def friction_torques(self, q, qd) -> np.ndarray:
        """The joints' Coulomb friction at the motors, N m (module notes), batch + (2,)."""
        from .friction import friction_torques

        q1, q2 = _angles(q)
        return friction_torques(self.design, q1, q2, self.static_load, rates=qd)

    def inverse_dynamics(self, q, qd, qdd, friction: bool = True) -> np.ndarray:
        """Motor torques for joints, rates and accelerations.

        ``tau = M(q) qdd + h(q, qd) + G(q) - J(q)^T W + tau_friction`` (module notes).

        Parameters
        ----------
        q : array_like, shape B + (2,)
            Joints, rad.
        qd : array_like, shape B + (2,)
            Joint rates, rad/s.
        qdd : array_like, shape B + (2,)
            Joint accelerations, rad/s^2.
        friction : bool, optional
            False leaves out the joints' friction (the conservative part only).

        Returns
        -------
        numpy.ndarray, shape B + (2,)
            Motor torques tau, N m.
        """
        k = self.constants
        qdd = np.asarray(qdd, dtype=float)
        tau = (
            np.einsum("...ij,...j->...i", mass_matrix(k, q), qdd)
            + velocity_terms(k, q, qd)
            + self.holding_torques(q)
        )
        if friction and self.design.joints.friction_coefficient > 0:
            tau = tau + self.friction_torques(q, qd)
        return tau

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """Joint accelerations under given motor torques (no friction).

        Parameters
        ----------
        q : array_like, shape B + (2,)
            Joints, rad.
        qd : array_like, shape B + (2,)
            Joint rates, rad/s.
        tau : array_like, shape B + (2,)
            Motor torques, N m.

        Returns
        -------
        numpy.ndarray, shape B + (2,)
            qdd, rad/s^2.

        Examples
        --------
        The motors' holding torques leave the arm at rest:

        >>> from mera.design import resolve_design
        >>> from mera.dynamics import ScissorDynamics
        >>> d = resolve_design("iros2019")
        >>> dyn = ScissorDynamics.of(d)
        >>> q = d.contracted_posture
        >>> qdd = dyn.forward_dynamics(q, [0.0, 0.0], dyn.holding_torques(q))
        >>> [round(float(a), 9) + 0.0 for a in qdd]
        [0.0, 0.0]
        """
        rhs = (
            np.asarray(tau, dtype=float)
            - velocity_terms(self.constants, q, qd)
            - self.holding_torques(q)
        )
        return np.linalg.solve(mass_matrix(self.constants, q), rhs[..., None])[..., 0]

    def kinetic_energy(self, q, qd) -> np.ndarray:
        """T = 1/2 qd^T M qd, J, batch shape (motor rotors included)."""
        qd = np.asarray(qd, dtype=float)
        return 0.5 * np.einsum("...i,...ij,...j->...", qd, mass_matrix(self.constants, q), qd)

    def potential_energy(self, q) -> np.ndarray:
        """V = g (s1 sin q1 + s2 sin q2) - W . p_tip, J, batch shape (zero at q = 0)."""
        q1, q2 = _angles(q)
        k = self.constants
        tip = forward_kinematics(self.design.total_length, q1, q2)
        return GRAVITY * (k.s1 * np.sin(q1) + k.s2 * np.sin(q2)) - tip @ self.load
