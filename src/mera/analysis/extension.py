"""The symmetric extension path of paper Fig. 13 and the torque curve along it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design import ScissorDesign
from ..kinematics import tilt_and_length
from ..statics import motor_torques


def extension_path(design: ScissorDesign, points: int = 101, tilt: float = np.pi / 2,
                   cluster: bool = False):
    """Postures from the contracted (Delta = max base angle) to the fully extended one
    (Delta = min base angle) at a fixed tilt (rad, default vertical).

    ``cluster=True`` spaces the postures quadratically, densest at the contracted end where
    the deformed frame changes fastest. Returns ``(q1, q2)``, rad, shape (points,).
    """
    if points < 2:
        raise ValueError("an extension path needs at least 2 points")
    lim = design.limits
    t = np.linspace(0.0, 1.0, points)
    if cluster:
        t = t**2
    delta = np.radians(lim.max_base_angle_deg + t * (lim.min_base_angle_deg - lim.max_base_angle_deg))
    return tilt - 0.5 * delta, tilt + 0.5 * delta


@dataclass(frozen=True)
class TorqueCurve:
    """Motor torques along the extension for several loads (K loads x P postures)."""

    q1: np.ndarray  # (P,), rad
    q2: np.ndarray  # (P,), rad
    length: np.ndarray  # (P,), m, rho = L cos(Delta/2)
    loads: np.ndarray  # (K, 2), N
    torque: np.ndarray  # (K, P, 2), N m

    @property
    def base_angle(self) -> np.ndarray:
        return self.q2 - self.q1

    @property
    def peak(self) -> np.ndarray:
        """Largest |tau| over the path and both motors, per load, N m, shape (K,)."""
        return np.max(np.abs(self.torque), axis=(1, 2))


def torque_curve(design: ScissorDesign, loads=((0.0, 0.0),), points: int = 101) -> TorqueCurve:
    """Both motor torques along the symmetric extension for several tip loads at once (Fig. 13)."""
    loads = np.atleast_2d(np.asarray(loads, dtype=float))
    q1, q2 = extension_path(design, points)
    torque = motor_torques(design, q1[None, :], q2[None, :], loads[:, None, :])
    _, length = tilt_and_length(design.total_length, q1, q2)
    return TorqueCurve(q1=q1, q2=q2, length=length, loads=loads, torque=torque)
