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
    """Unit vectors (cos a, sin a), shape angle.shape + (2,)."""
    angle = np.asarray(angle)
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def check_postures(q1, q2) -> tuple[np.ndarray, np.ndarray]:
    """Broadcast (q1, q2) and refuse what no model can evaluate: NaN, q1 >= q2, outside (0, pi).

    A posture outside the design's *limits* is not refused here: see :func:`limit_violations`.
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
    """Tip position C_n, paper eqs. (1)-(2).

    ``x_n = (L/2)(cos q1 + cos q2)``, ``y_n = (L/2)(sin q1 + sin q2)``.

    Parameters: ``total_length`` L = 2 sum(l_i), m; ``q1``, ``q2`` base-link angles, rad.
    Returns the tip (x, y), m, shape batch + (2,).
    """
    return 0.5 * total_length * (unit(q1) + unit(q2))


def inverse_kinematics(total_length: float, x, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Base-link angles for a tip position, paper eqs. (3)-(4).

    ``q1 = atan2(y, x) - acos(sqrt(x^2 + y^2) / L)``, ``q2 = atan2(y, x) + acos(...)``.
    The extracted text loses the argument of acos; ``sqrt(x^2+y^2)/L`` is the value for which
    eqs. (1)-(2) are inverted exactly (|C_n| = L cos(Delta/2)).

    Returns ``(q1, q2, reachable)``; where ``reachable`` is False (the target is at the base
    shaft or beyond L) q1 and q2 are NaN. :func:`solve_ik` raises instead.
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
    """Tilt ``phi = (q1 + q2)/2`` (rad) and length ``rho = L cos((q2 - q1)/2)`` (m)."""
    q1, q2 = np.asarray(q1, dtype=float), np.asarray(q2, dtype=float)
    return 0.5 * (q1 + q2), total_length * np.cos(0.5 * (q2 - q1))


def angles_from_tilt_length(total_length: float, tilt, length) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`tilt_and_length`: (q1, q2), rad, for tilt (rad) and length (m)."""
    half = np.arccos(np.asarray(length, dtype=float) / total_length)
    tilt = np.asarray(tilt, dtype=float)
    return tilt - half, tilt + half


def tip_jacobian(total_length: float, q1, q2) -> np.ndarray:
    """``J = d(x_n, y_n)/d(q1, q2)`` of eqs. (1)-(2), shape batch + (2, 2), m/rad.

    ``det J = (L/2)^2 sin(q2 - q1)``: singular when the base links are aligned (Delta = 0 or
    180 deg), the second one being the posture the paper studies.
    """
    q1, q2 = np.broadcast_arrays(np.asarray(q1), np.asarray(q2))
    s1, c1 = np.sin(q1), np.cos(q1)
    s2, c2 = np.sin(q2), np.cos(q2)
    half = 0.5 * total_length
    return half * np.stack([np.stack([-s1, -s2], -1), np.stack([c1, c2], -1)], -2)


@dataclass(frozen=True)
class JointPositions:
    """Positions of every joint, m. Batch shape ``B``.

    ``D``, ``E``: shape B + (n, 2), hinges D_0..D_{n-1}, E_0..E_{n-1};
    ``C``: shape B + (n + 1, 2), ``C[..., 0]`` is O and ``C[..., n]`` the tip pin C_n.
    """

    D: np.ndarray
    E: np.ndarray
    C: np.ndarray

    @property
    def tip(self) -> np.ndarray:
        return self.C[..., -1, :]

    def named(self, index: tuple[int, ...] = ()) -> dict[str, np.ndarray]:
        """{joint name: position} for one posture of the batch (``index`` into B)."""
        return named_joints(self.D[index], self.E[index], self.C[index])


def named_joints(D: np.ndarray, E: np.ndarray, C: np.ndarray) -> dict[str, np.ndarray]:
    """{name: value} in the order O, D0, E0, C1, D1, E1, ..., C_n for per-joint arrays."""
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
    """Polylines of every link of one posture (``index`` into the batch), for drawing: the two
    base links O-D0, O-E0, then for k = 1..n link a_k (D_{k-1}-C_k-E_k) and b_k
    (E_{k-1}-C_k-D_k), the tip links ending at C_n. ``pos`` has ``D``, ``E``, ``C`` arrays of
    any point dimension (2D scissor frame or 3D world)."""
    D, E, C = pos.D[index], pos.E[index], pos.C[index]
    n = D.shape[0]
    lines = [np.array([C[0], D[0]]), np.array([C[0], E[0]])]
    for k in range(1, n + 1):
        lines.append(np.array([D[k - 1], C[k], E[k] if k < n else C[n]]))
        lines.append(np.array([E[k - 1], C[k], D[k] if k < n else C[n]]))
    return lines


def joint_positions(design: ScissorDesign, q1, q2) -> JointPositions:
    """Ideal (rigid) positions of every joint for a batch of postures."""
    lengths = design.half_lengths
    u1, u2 = unit(q1)[..., None, :], unit(q2)[..., None, :]
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])  # l_1 + ... + l_k, k = 0..n
    C = cumulative[:, None] * (u1 + u2)
    D = C[..., :-1, :] + lengths[:, None] * u1
    E = C[..., :-1, :] + lengths[:, None] * u2
    return JointPositions(D=D, E=E, C=C)


# ---- the coupled drive (paper section II) ----------------------------------------------------
def coupled_drive_rates(motor_rate_1, motor_rate_2, base_angle, total_length: float):
    """Tilt rate and extension rate from the two motor rates (paper section II).

    ``d phi/dt = (w1 + w2)/2``; the base angle opens at ``d Delta/dt = w2 - w1`` (turning the
    motors apart at w each opens it at 2w: "the relative rotation speed is double one motor's"),
    and the length changes at ``d rho/dt = -(L/2) sin(Delta/2) d Delta/dt``.

    Rates in rad/s, ``base_angle`` Delta in rad, L in m. Returns
    ``(tilt_rate rad/s, base_angle_rate rad/s, extension_rate m/s)``.
    """
    w1, w2 = np.asarray(motor_rate_1, dtype=float), np.asarray(motor_rate_2, dtype=float)
    delta_rate = w2 - w1
    extension_rate = -0.5 * total_length * np.sin(0.5 * np.asarray(base_angle)) * delta_rate
    return 0.5 * (w1 + w2), delta_rate, extension_rate


def motor_rates_for(tilt_rate, extension_rate, base_angle, total_length: float):
    """Inverse of :func:`coupled_drive_rates`: motor rates (w1, w2), rad/s."""
    delta_rate = -np.asarray(extension_rate, dtype=float) / (
        0.5 * total_length * np.sin(0.5 * np.asarray(base_angle))
    )
    tilt_rate = np.asarray(tilt_rate, dtype=float)
    return tilt_rate - 0.5 * delta_rate, tilt_rate + 0.5 * delta_rate


def coupled_drive_loads(motor_torque_1, motor_torque_2, base_angle, total_length: float):
    """Tilt moment and extension force that the two motor torques deliver (virtual work).

    With ``tau_1 dq1 + tau_2 dq2 = M d phi + F d rho``: the tilt moment is ``M = tau_1 + tau_2``
    (both motors turning the same way: "the rotation torque is double the torque of one
    motor") and the extension force along the arm's axis is
    ``F = (tau_1 - tau_2) / (L sin(Delta/2))``.

    Torques N m, ``base_angle`` rad, L m. Returns ``(M N m, F N)``.
    """
    t1, t2 = np.asarray(motor_torque_1, dtype=float), np.asarray(motor_torque_2, dtype=float)
    force = (t1 - t2) / (total_length * np.sin(0.5 * np.asarray(base_angle)))
    return t1 + t2, force


# ---- limits ---------------------------------------------------------------------------------
def limit_violations(design: ScissorDesign, q1, q2) -> np.ndarray:
    """Flags (not errors) for postures outside the design's limits, shape batch + (4,) bool.

    Columns: base angle above max (more contracted than the stopper), base angle below min,
    tilt below min, tilt above max.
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
    """Human-readable list of the limits one posture violates (empty when inside)."""
    flags = limit_violations(design, q1, q2)
    return [name for name, bad in zip(LIMIT_NAMES, np.atleast_1d(flags).ravel(), strict=True) if bad]


def solve_ik(design: ScissorDesign, x, y) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (3)-(4) with checks: raise :class:`ReachError` naming what excludes a target."""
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
        names = [n for n, bad in zip(LIMIT_NAMES, np.any(flags.reshape(-1, 4), axis=0), strict=True) if bad]
        raise ReachError("target is outside the design's limits: " + "; ".join(names))
    return q1, q2
