"""Kinematics of the 2-DOF scissor (paper section III, eqs. 1-4), batch first.

Every function takes arrays of postures that broadcast together (a single posture is a batch
of one) and returns arrays with the batch shape in front. Angles are radians, lengths metres.

Frame and names (docs/conventions.md): origin at the base shaft O, x horizontal, y up. ``q1`` is
the angle of base link 1 (O-D0), ``q2`` of base link 2 (O-E0), ``0 < q1 < q2 < pi``.
With half-link lengths ``l_1..l_n`` (``l_{n+1} = 0``), the crossing pins are
``C_k = (l_1 + ... + l_k)(u1 + u2)`` (``C_0 = O``), the outer hinges
``D_k = C_k + l_{k+1} u1`` and ``E_k = C_k + l_{k+1} u2`` (k = 0..n-1); for uniform links this
is ``D_k = (k+1) l u1 + k l u2``, ``E_k = k l u1 + (k+1) l u2``, ``C_k = k l (u1 + u2)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .design import ScissorDesign
from .errors import PostureError, ReachError


def unit(angle: np.ndarray) -> np.ndarray:
    """Unit vectors ``(cos a, sin a)`` of a batch of angles.

    Parameters
    ----------
    angle : array_like, shape (...)
        Angles, rad.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        The unit vectors, batch shape in front.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.kinematics import unit
    >>> [round(float(v), 4) + 0.0 for v in unit(np.pi / 2)]
    [0.0, 1.0]
    """
    angle = np.asarray(angle)
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def check_postures(q1, q2) -> tuple[np.ndarray, np.ndarray]:
    """Broadcast ``(q1, q2)`` and refuse what no model can evaluate.

    Refused: non-finite angles, ``q1 >= q2``, and angles outside ``(0, pi)``. A posture outside
    the design's *limits* is not refused here: see :func:`limit_violations`.

    Parameters
    ----------
    q1, q2 : array_like, shape (...)
        Base-link angles, rad (broadcast together).

    Returns
    -------
    q1 : numpy.ndarray, shape (...)
        The broadcast angles as float arrays.
    q2 : numpy.ndarray, shape (...)
        The broadcast angles as float arrays.

    Raises
    ------
    mera.errors.PostureError
        For a posture no model can evaluate (the message says which rule it breaks).

    Examples
    --------
    >>> from mera.kinematics import check_postures
    >>> q1, q2 = check_postures(0.5, [1.0, 2.0])
    >>> q1.shape
    (2,)
    >>> check_postures(2.0, 1.0)
    Traceback (most recent call last):
    ...
    mera.errors.PostureError: q1 must be smaller than q2 (base link 1 is the lower one)
    """
    q1, q2 = np.broadcast_arrays(np.asarray(q1, dtype=float), np.asarray(q2, dtype=float))
    if not (np.all(np.isfinite(q1)) and np.all(np.isfinite(q2))):
        raise PostureError("posture angles must be finite numbers")
    if np.any(q1 >= q2):
        raise PostureError("q1 must be smaller than q2 (base link 1 is the lower one)")
    if np.any(q1 <= 0) or np.any(q2 >= np.pi):
        raise PostureError("postures need 0 < q1 < q2 < 180 deg")
    return q1, q2


def forward_kinematics(total_length: float, q1, q2) -> np.ndarray:
    """Tip position C_n of the rigid scissor, paper eqs. (1)-(2) [1]_.

    ``x_n = (L/2)(cos q1 + cos q2)``, ``y_n = (L/2)(sin q1 + sin q2)``.

    Parameters
    ----------
    total_length : float
        L = 2 sum(l_i), m (:attr:`mera.design.ScissorDesign.total_length`).
    q1, q2 : array_like, shape (...)
        Base-link angles, rad (broadcast together).

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        The tip (x, y), m.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    A symmetric posture puts the tip on the y axis, at ``L cos(Delta/2)``:

    >>> import numpy as np
    >>> from mera.kinematics import forward_kinematics
    >>> x, y = forward_kinematics(2.0, np.radians(60), np.radians(120))
    >>> round(float(x), 4) + 0.0, round(float(y), 4)
    (0.0, 1.7321)
    """
    return 0.5 * total_length * (unit(q1) + unit(q2))


def inverse_kinematics(total_length: float, x, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Base-link angles for a tip position, paper eqs. (3)-(4) [1]_.

    ``q1 = atan2(y, x) - acos(sqrt(x^2 + y^2) / L)``, ``q2 = atan2(y, x) + acos(...)``.
    The extracted text loses the argument of acos; ``sqrt(x^2+y^2)/L`` is the value for which
    eqs. (1)-(2) are inverted exactly (|C_n| = L cos(Delta/2)).

    Parameters
    ----------
    total_length : float
        L = 2 sum(l_i), m.
    x, y : array_like, shape (...)
        Tip target, m (broadcast together).

    Returns
    -------
    q1 : numpy.ndarray, shape (...)
        Base-link angles, rad; NaN where the target is not reachable.
    q2 : numpy.ndarray, shape (...)
        Base-link angles, rad; NaN where the target is not reachable.
    reachable : numpy.ndarray of bool, shape (...)
        False where the target is at the base shaft or at or beyond L. :func:`solve_ik`
        raises instead.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    The tip at (0, L cos 30 deg) is the symmetric posture of base angle 60 deg:

    >>> import numpy as np
    >>> from mera.kinematics import inverse_kinematics
    >>> q1, q2, ok = inverse_kinematics(2.0, 0.0, 2.0 * np.cos(np.radians(30)))
    >>> round(float(np.degrees(q1)), 4), round(float(np.degrees(q2)), 4), bool(ok)
    (60.0, 120.0, True)
    """
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    radius = np.hypot(x, y)
    ratio = radius / total_length
    reachable = (ratio > 0) & (ratio < 1) & np.isfinite(ratio)
    half = np.arccos(np.where(reachable, ratio, 0.5))
    heading = np.arctan2(y, x)
    q1 = np.where(reachable, heading - half, np.nan)
    q2 = np.where(reachable, heading + half, np.nan)
    return q1, q2, reachable


def tilt_and_length(total_length: float, q1, q2) -> tuple[np.ndarray, np.ndarray]:
    """Tilt and length of the scissor, the polar form of eqs. (1)-(2) [1]_.

    ``phi = (q1 + q2)/2`` and ``rho = L cos((q2 - q1)/2) = |C_n|``.

    Parameters
    ----------
    total_length : float
        L = 2 sum(l_i), m.
    q1, q2 : array_like, shape (...)
        Base-link angles, rad.

    Returns
    -------
    tilt : numpy.ndarray, shape (...)
        phi, rad, from the x axis.
    length : numpy.ndarray, shape (...)
        rho, m, the distance from the base shaft O to the tip.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.kinematics import tilt_and_length
    >>> tilt, length = tilt_and_length(2.0, np.radians(60), np.radians(120))
    >>> round(float(np.degrees(tilt)), 4), round(float(length), 4)
    (90.0, 1.7321)
    """
    q1, q2 = np.asarray(q1, dtype=float), np.asarray(q2, dtype=float)
    return 0.5 * (q1 + q2), total_length * np.cos(0.5 * (q2 - q1))


def angles_from_tilt_length(total_length: float, tilt, length) -> tuple[np.ndarray, np.ndarray]:
    """Base-link angles for a tilt and a length: the inverse of :func:`tilt_and_length`.

    Parameters
    ----------
    total_length : float
        L = 2 sum(l_i), m.
    tilt : array_like, shape (...)
        phi, rad.
    length : array_like, shape (...)
        rho, m, with ``0 <= rho <= L`` (NaN angles outside).

    Returns
    -------
    q1 : numpy.ndarray, shape (...)
        Base-link 1 angle, rad: ``phi - acos(rho / L)``.
    q2 : numpy.ndarray, shape (...)
        Base-link 2 angle, rad: ``phi + acos(rho / L)``.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.kinematics import angles_from_tilt_length
    >>> q1, q2 = angles_from_tilt_length(2.0, np.pi / 2, 1.0)
    >>> round(float(np.degrees(q1)), 4), round(float(np.degrees(q2)), 4)
    (30.0, 150.0)
    """
    half = np.arccos(np.asarray(length, dtype=float) / total_length)
    tilt = np.asarray(tilt, dtype=float)
    return tilt - half, tilt + half


def tip_jacobian(total_length: float, q1, q2) -> np.ndarray:
    """Jacobian of the tip position, ``J = d(x_n, y_n)/d(q1, q2)`` of eqs. (1)-(2) [1]_.

    ``det J = (L/2)^2 sin(q2 - q1)``: singular when the base links are aligned (Delta = 0 or
    180 deg), the second one being the posture the paper studies.

    Parameters
    ----------
    total_length : float
        L = 2 sum(l_i), m.
    q1, q2 : array_like, shape (...)
        Base-link angles, rad.

    Returns
    -------
    numpy.ndarray, shape (..., 2, 2)
        ``J[..., i, j] = d tip_i / d q_j``, m/rad.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.kinematics import tip_jacobian
    >>> J = tip_jacobian(2.0, np.radians(60), np.radians(120))
    >>> round(float(np.linalg.det(J)), 4)  # (L/2)^2 sin 60 deg
    0.866
    """
    q1, q2 = np.broadcast_arrays(np.asarray(q1), np.asarray(q2))
    s1, c1 = np.sin(q1), np.cos(q1)
    s2, c2 = np.sin(q2), np.cos(q2)
    half = 0.5 * total_length
    return half * np.stack([np.stack([-s1, -s2], -1), np.stack([c1, c2], -1)], -2)


@dataclass(frozen=True)
class JointPositions:
    """Positions of every joint of a batch of postures (batch shape ``B``), m.

    Joint names are those of docs/conventions.md.

    Attributes
    ----------
    D : numpy.ndarray, shape B + (n, 2)
        Outer hinges D_0 .. D_{n-1}.
    E : numpy.ndarray, shape B + (n, 2)
        Outer hinges E_0 .. E_{n-1}.
    C : numpy.ndarray, shape B + (n + 1, 2)
        Crossing pins: ``C[..., 0, :]`` is the base shaft O and ``C[..., n, :]`` the tip
        pin C_n.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.kinematics import joint_positions
    >>> d = resolve_design("iros2019")
    >>> pos = joint_positions(d, np.radians(60), np.radians(120))
    >>> pos.D.shape, pos.C.shape
    ((8, 2), (9, 2))
    """

    D: np.ndarray
    E: np.ndarray
    C: np.ndarray

    @property
    def tip(self) -> np.ndarray:
        """The tip pin C_n, m, shape B + (2,)."""
        return self.C[..., -1, :]

    def named(self, index: tuple[int, ...] = ()) -> dict[str, np.ndarray]:
        """``{joint name: position}`` for one posture of the batch.

        Parameters
        ----------
        index : tuple of int, optional
            Index into the batch shape B (``()`` for an unbatched posture).

        Returns
        -------
        dict of str to numpy.ndarray
            Positions, m, shape (2,), in the order of :func:`named_joints`.
        """
        return named_joints(self.D[index], self.E[index], self.C[index])


def named_joints(D: np.ndarray, E: np.ndarray, C: np.ndarray) -> dict[str, np.ndarray]:
    """Per-joint arrays keyed by joint name, in the order O, D0, E0, C1, D1, E1, ..., C_n.

    Parameters
    ----------
    D, E : numpy.ndarray, shape (..., n, k)
        Values at D_0 .. D_{n-1} and E_0 .. E_{n-1} (positions, displacements, ...).
    C : numpy.ndarray, shape (..., n + 1, k)
        Values at O = C_0 .. C_n.

    Returns
    -------
    dict of str to numpy.ndarray
        ``{name: value[..., :]}``, 3n + 1 entries.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.kinematics import named_joints
    >>> list(named_joints(np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((3, 2))))
    ['O', 'D0', 'E0', 'C1', 'D1', 'E1', 'C2']
    """
    n = D.shape[-2]
    out = {"O": C[..., 0, :]}
    for k in range(n):
        if k > 0:
            out[f"C{k}"] = C[..., k, :]
        out[f"D{k}"] = D[..., k, :]
        out[f"E{k}"] = E[..., k, :]
    out[f"C{n}"] = C[..., n, :]
    return out


def link_polylines(pos, index=()) -> list[np.ndarray]:
    """Polylines of every link of one posture, for drawing.

    The two base links O-D0, O-E0, then for k = 1..n link a_k (D_{k-1}-C_k-E_k) and b_k
    (E_{k-1}-C_k-D_k), the tip links ending at C_n.

    Parameters
    ----------
    pos : JointPositions or similar
        Anything with ``D``, ``E``, ``C`` arrays of any point dimension k (2D scissor frame or
        3D world).
    index : tuple of int, optional
        Index of the posture into the batch.

    Returns
    -------
    list of numpy.ndarray
        2n + 2 polylines: two of shape (2, k), then 2n of shape (3, k).

    Examples
    --------
    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.kinematics import joint_positions, link_polylines
    >>> d = resolve_design("iros2019")
    >>> lines = link_polylines(joint_positions(d, np.radians(60), np.radians(120)))
    >>> len(lines), lines[0].shape, lines[2].shape
    (18, (2, 2), (3, 2))
    """
    D, E, C = pos.D[index], pos.E[index], pos.C[index]
    n = D.shape[0]
    lines = [np.array([C[0], D[0]]), np.array([C[0], E[0]])]
    for k in range(1, n + 1):
        lines.append(np.array([D[k - 1], C[k], E[k] if k < n else C[n]]))
        lines.append(np.array([E[k - 1], C[k], D[k] if k < n else C[n]]))
    return lines


def joint_positions(design: ScissorDesign, q1, q2) -> JointPositions:
    """Ideal (rigid) positions of every joint for a batch of postures.

    ``C_k = (l_1 + ... + l_k)(u1 + u2)``, ``D_k = C_k + l_{k+1} u1``,
    ``E_k = C_k + l_{k+1} u2`` (module notes), the geometry behind eqs. (1)-(2) [1]_.

    Parameters
    ----------
    design : ScissorDesign
        The design (its half-link lengths).
    q1, q2 : array_like, shape B
        Base-link angles, rad (broadcast together).

    Returns
    -------
    JointPositions
        D, E of shape B + (n, 2) and C of shape B + (n + 1, 2), m.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    The tip pin is the tip of :func:`forward_kinematics`; a symmetric posture has D_0 and
    E_0 mirrored about the y axis:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.kinematics import joint_positions
    >>> d = resolve_design("iros2019")
    >>> pos = joint_positions(d, np.radians(60), np.radians(120))
    >>> [round(float(v), 4) + 0.0 for v in pos.tip]
    [0.0, 1.7321]
    >>> [round(float(v), 4) for v in pos.D[0]], [round(float(v), 4) for v in pos.E[0]]
    ([0.0625, 0.1083], [-0.0625, 0.1083])
    """
    lengths = design.half_lengths
    u1, u2 = unit(q1)[..., None, :], unit(q2)[..., None, :]
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])  # l_1 + ... + l_k, k = 0..n
    C = cumulative[:, None] * (u1 + u2)
    D = C[..., :-1, :] + lengths[:, None] * u1
    E = C[..., :-1, :] + lengths[:, None] * u2
    return JointPositions(D=D, E=E, C=C)


# ---- the coupled drive (paper section II) ----------------------------------------------------
def coupled_drive_rates(motor_rate_1, motor_rate_2, base_angle, total_length: float):
    """Tilt rate and extension rate from the two motor rates (paper section II [1]_).

    ``d phi/dt = (w1 + w2)/2``; the base angle opens at ``d Delta/dt = w2 - w1`` (turning the
    motors apart at w each opens it at 2w: "the relative rotation speed is double one motor's"),
    and the length changes at ``d rho/dt = -(L/2) sin(Delta/2) d Delta/dt``.

    Parameters
    ----------
    motor_rate_1, motor_rate_2 : array_like, shape (...)
        Motor (base-link) rates w1, w2, rad/s.
    base_angle : array_like, shape (...)
        Delta = q2 - q1, rad.
    total_length : float
        L, m.

    Returns
    -------
    tilt_rate : numpy.ndarray
        d phi/dt, rad/s.
    base_angle_rate : numpy.ndarray
        d Delta/dt, rad/s.
    extension_rate : numpy.ndarray
        d rho/dt, m/s.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    Turning the motors towards each other at 1 rad/s closes Delta at 2 rad/s; at
    Delta = 60 deg the arm extends at (L/2) sin 30 deg x 2 = L/2 per second:

    >>> import numpy as np
    >>> from mera.kinematics import coupled_drive_rates
    >>> tilt, opening, extension = coupled_drive_rates(1.0, -1.0, np.radians(60), 2.0)
    >>> float(tilt), float(opening), round(float(extension), 4)
    (0.0, -2.0, 1.0)
    """
    w1, w2 = np.asarray(motor_rate_1, dtype=float), np.asarray(motor_rate_2, dtype=float)
    delta_rate = w2 - w1
    extension_rate = -0.5 * total_length * np.sin(0.5 * np.asarray(base_angle)) * delta_rate
    return 0.5 * (w1 + w2), delta_rate, extension_rate


def motor_rates_for(tilt_rate, extension_rate, base_angle, total_length: float):
    """Motor rates for a tilt rate and an extension rate: inverse of :func:`coupled_drive_rates`.

    Parameters
    ----------
    tilt_rate : array_like, shape (...)
        d phi/dt, rad/s.
    extension_rate : array_like, shape (...)
        d rho/dt, m/s.
    base_angle : array_like, shape (...)
        Delta, rad (0 < Delta < 2 pi: at Delta = 0 no rate extends the arm).
    total_length : float
        L, m.

    Returns
    -------
    w1 : numpy.ndarray
        Rate of motor 1, rad/s.
    w2 : numpy.ndarray
        Rate of motor 2, rad/s.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.kinematics import motor_rates_for
    >>> w1, w2 = motor_rates_for(0.0, 1.0, np.radians(60), 2.0)
    >>> round(float(w1), 4), round(float(w2), 4)
    (1.0, -1.0)
    """
    delta_rate = -np.asarray(extension_rate, dtype=float) / (
        0.5 * total_length * np.sin(0.5 * np.asarray(base_angle))
    )
    tilt_rate = np.asarray(tilt_rate, dtype=float)
    return tilt_rate - 0.5 * delta_rate, tilt_rate + 0.5 * delta_rate


def coupled_drive_loads(motor_torque_1, motor_torque_2, base_angle, total_length: float):
    """Tilt moment and extension force that the two motor torques deliver (virtual work).

    With ``tau_1 dq1 + tau_2 dq2 = M d phi + F d rho``: the tilt moment is ``M = tau_1 + tau_2``
    (both motors turning the same way: "the rotation torque is double the torque of one
    motor", paper section II [1]_) and the extension force along the arm's axis is
    ``F = (tau_1 - tau_2) / (L sin(Delta/2))``.

    Parameters
    ----------
    motor_torque_1, motor_torque_2 : array_like, shape (...)
        Motor torques tau_1, tau_2, N m (counter-clockwise positive).
    base_angle : array_like, shape (...)
        Delta, rad.
    total_length : float
        L, m.

    Returns
    -------
    moment : numpy.ndarray
        M, N m, about the base shaft.
    force : numpy.ndarray
        F, N, along the arm's axis (positive extends).

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    Equal and opposite torques of 1 N m at Delta = 60 deg push with
    2 / (L sin 30 deg) = 2 N when L = 2 m, and tilt nothing:

    >>> import numpy as np
    >>> from mera.kinematics import coupled_drive_loads
    >>> moment, force = coupled_drive_loads(1.0, -1.0, np.radians(60), 2.0)
    >>> float(moment), round(float(force), 4)
    (0.0, 2.0)
    """
    t1, t2 = np.asarray(motor_torque_1, dtype=float), np.asarray(motor_torque_2, dtype=float)
    force = (t1 - t2) / (total_length * np.sin(0.5 * np.asarray(base_angle)))
    return t1 + t2, force


# ---- limits ---------------------------------------------------------------------------------
def limit_violations(design: ScissorDesign, q1, q2) -> np.ndarray:
    """Flags (not errors) for postures outside the design's ``[limits]``.

    Parameters
    ----------
    design : ScissorDesign
        The design (its ``limits`` table, degrees).
    q1, q2 : array_like, shape B
        Base-link angles, rad.

    Returns
    -------
    numpy.ndarray of bool, shape B + (4,)
        Columns, named by :data:`LIMIT_NAMES`: base angle above max (more contracted than the
        stopper), base angle below min, tilt below min, tilt above max. The contracted
        posture itself is inside (a 1e-9 deg tolerance).

    Examples
    --------
    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.kinematics import limit_violations
    >>> d = resolve_design("iros2019")  # 20 deg <= Delta <= 170 deg
    >>> limit_violations(d, np.radians(2), np.radians(178)).tolist()
    [True, False, False, False]
    """
    lim = design.limits
    delta = np.degrees(np.asarray(q2) - np.asarray(q1))
    tilt = np.degrees(0.5 * (np.asarray(q1) + np.asarray(q2)))
    eps = 1e-9  # the contracted posture itself is inside the limits
    return np.stack(
        [
            delta > lim.max_base_angle_deg + eps,
            delta < lim.min_base_angle_deg - eps,
            tilt < lim.min_tilt_deg - eps,
            tilt > lim.max_tilt_deg + eps,
        ],
        axis=-1,
    )


LIMIT_NAMES = (
    "base angle above max_base_angle_deg",
    "base angle below min_base_angle_deg",
    "tilt below min_tilt_deg",
    "tilt above max_tilt_deg",
)


def describe_limit_violations(design: ScissorDesign, q1: float, q2: float) -> list[str]:
    """Human-readable list of the limits one posture violates.

    Parameters
    ----------
    design : ScissorDesign
        The design.
    q1, q2 : float
        Base-link angles, rad.

    Returns
    -------
    list of str
        Entries of :data:`LIMIT_NAMES`; empty when the posture is inside the limits.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.kinematics import describe_limit_violations
    >>> d = resolve_design("iros2019")
    >>> describe_limit_violations(d, np.radians(2), np.radians(178))
    ['base angle above max_base_angle_deg']
    >>> describe_limit_violations(d, *d.contracted_posture)
    []
    """
    flags = limit_violations(design, q1, q2)
    return [
        name for name, bad in zip(LIMIT_NAMES, np.atleast_1d(flags).ravel(), strict=True) if bad
    ]


def solve_ik(design: ScissorDesign, x, y) -> tuple[np.ndarray, np.ndarray]:
    """Base-link angles for tip targets, eqs. (3)-(4) [1]_ with checks.

    Parameters
    ----------
    design : ScissorDesign
        The design (its total length L and ``[limits]``).
    x, y : array_like, shape (...)
        Tip targets, m.

    Returns
    -------
    q1 : numpy.ndarray, shape (...)
        Base-link angles, rad.
    q2 : numpy.ndarray, shape (...)
        Base-link angles, rad.

    Raises
    ------
    mera.errors.ReachError
        Naming what excludes a target: outside ``0 < r < L``, below the base shaft, or
        outside the design's limits.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.kinematics import solve_ik
    >>> d = resolve_design("iros2019")  # L = 2 m
    >>> q1, q2 = solve_ik(d, 0.0, 1.0)  # |C_n| = L cos(Delta/2): Delta = 120 deg
    >>> round(float(np.degrees(q1)), 4), round(float(np.degrees(q2)), 4)
    (30.0, 150.0)
    >>> solve_ik(d, 0.0, 2.5)
    Traceback (most recent call last):
    ...
    mera.errors.ReachError: target at distance 2.5 m is outside the reachable set (0 < r < L = 2 m)
    """
    q1, q2, reachable = inverse_kinematics(design.total_length, x, y)
    if not np.all(reachable):
        radius = float(np.max(np.hypot(x, y)))
        raise ReachError(
            f"target at distance {radius:.4g} m is outside the reachable set "
            f"(0 < r < L = {design.total_length:.4g} m)"
        )
    if np.any(q1 <= 0) or np.any(q2 >= np.pi):
        raise ReachError("target needs a base link outside 0..180 deg (below the base shaft)")
    flags = limit_violations(design, q1, q2)
    if np.any(flags):
        names = [
            n
            for n, bad in zip(LIMIT_NAMES, np.any(flags.reshape(-1, 4), axis=0), strict=True)
            if bad
        ]
        raise ReachError("target is outside the design's limits: " + "; ".join(names))
    return q1, q2
