"""The symmetric extension path of paper Fig. 13 and the torque curve along it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design import ScissorDesign
from ..kinematics import tilt_and_length
from ..statics import motor_torques


def extension_path(
    design: ScissorDesign, points: int = 101, tilt: float = np.pi / 2, cluster: bool = False
):
    """Postures of the symmetric extension, from fully contracted to fully extended.

    The base-link angle Δ = q2 − q1 runs from the design's contracted limit
    (``limits.max_base_angle_deg``) to its extended limit (``limits.min_base_angle_deg``) at a
    fixed tilt φ = (q1 + q2)/2: the path along which the paper traces the torques of Fig. 13
    (section V).

    Parameters
    ----------
    design : ScissorDesign
        The scissor; only its angle limits are used.
    points : int, default 101
        Number of postures, at least 2 (both ends included).
    tilt : float, default π/2
        Tilt φ of the whole path, rad (π/2: vertical).
    cluster : bool, default False
        Space the postures quadratically in the path parameter, densest at the contracted end,
        where the deformed frame changes fastest.

    Returns
    -------
    q1, q2 : ndarray, shape (points,)
        Base-link angles, rad, contracted first.

    Raises
    ------
    ValueError
        If ``points < 2``.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V and Fig. 13.

    Examples
    --------
    The prototype runs from q1 = 5°, q2 = 175° (Δ = 170°, the paper's fully contracted
    posture) to Δ = 20°:

    >>> import numpy as np
    >>> from mera import resolve_design
    >>> from mera.analysis.extension import extension_path
    >>> q1, q2 = extension_path(resolve_design("iros2019"), points=5)
    >>> print(np.round(np.degrees(q1), 2), np.round(np.degrees(q2), 2))
    [ 5.   23.75 42.5  61.25 80.  ] [175.   156.25 137.5  118.75 100.  ]
    """
    if points < 2:
        raise ValueError("an extension path needs at least 2 points")
    lim = design.limits
    t = np.linspace(0.0, 1.0, points)
    if cluster:
        t = t**2
    delta = np.radians(
        lim.max_base_angle_deg + t * (lim.min_base_angle_deg - lim.max_base_angle_deg)
    )
    return tilt - 0.5 * delta, tilt + 0.5 * delta


@dataclass(frozen=True)
class TorqueCurve:
    """Motor torques along the symmetric extension, for K tip loads at P postures.

    What :func:`torque_curve` returns (paper Fig. 13), SI units.

    Attributes
    ----------
    q1, q2 : ndarray, shape (P,)
        Base-link angles of the path, rad, contracted first.
    length : ndarray, shape (P,)
        Length ρ = L cos(Δ/2) of the arm at each posture, m (paper eqs. 1–4).
    loads : ndarray, shape (K, 2)
        Tip loads W = (Wx, Wy) at C_n, N.
    torque : ndarray, shape (K, P, 2)
        Holding torques (τ1, τ2) of the rigid statics, N·m, counter-clockwise positive.

    Examples
    --------
    >>> import numpy as np
    >>> from mera import resolve_design
    >>> from mera.analysis.extension import torque_curve
    >>> curve = torque_curve(resolve_design("iros2019"), points=3)
    >>> print(np.degrees(curve.base_angle).round(1))
    [170.  95.  20.]

    The self-weight holding torques are equal and opposite (τ1 = −τ2 on the vertical path,
    by symmetry):

    >>> print(curve.torque[0, 0].round(3))
    [ 9.21 -9.21]
    """

    q1: np.ndarray  # (P,), rad
    q2: np.ndarray  # (P,), rad
    length: np.ndarray  # (P,), m, rho = L cos(Delta/2)
    loads: np.ndarray  # (K, 2), N
    torque: np.ndarray  # (K, P, 2), N m

    def __repr__(self) -> str:
        from ..reprs import short_repr

        return short_repr(
            "TorqueCurve",
            loads=len(self.loads),
            postures=len(self.q1),
            peak_torque=float(np.abs(self.torque).max()),
        )

    @property
    def base_angle(self) -> np.ndarray:
        """Base-link angle Δ = q2 − q1 of each posture, rad, shape (P,)."""
        return self.q2 - self.q1

    @property
    def peak(self) -> np.ndarray:
        """Largest |tau| over the path and both motors, per load, N m, shape (K,)."""
        return np.max(np.abs(self.torque), axis=(1, 2))


def torque_curve(design: ScissorDesign, loads=((0.0, 0.0),), points: int = 101) -> TorqueCurve:
    """Both motor torques along the symmetric extension for several tip loads at once.

    The rigid statics (paper eqs. 5–15, :func:`mera.statics.motor_torques`) at every posture
    of :func:`extension_path` (vertical tilt), all K loads x P postures as one batch: the
    curves of the paper's Fig. 13.

    Parameters
    ----------
    design : ScissorDesign
        The scissor.
    loads : array_like, shape (2,) or (K, 2), default ((0, 0),)
        Tip loads W = (Wx, Wy) at C_n, N. A payload of 1 kg is (0, −9.8) N, as in the paper.
    points : int, default 101
        Number of postures along the path, at least 2.

    Returns
    -------
    TorqueCurve
        Postures, lengths, loads and torques, shape (K, P, 2), N·m.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IEEE/RSJ IROS 2019, pp. 5131–5136, section V and Fig. 13.

    Examples
    --------
    Fully contracted, the prototype needs 9.2 N·m with no payload and 19 N·m with 9.8 N
    (the paper's Fig. 13 and section V); both are the largest torque along the path:

    >>> from mera import resolve_design
    >>> from mera.analysis.extension import torque_curve
    >>> curve = torque_curve(resolve_design("iros2019"), [(0.0, 0.0), (0.0, -9.8)], points=5)
    >>> curve.torque.shape
    (2, 5, 2)
    >>> print(curve.torque[:, 0, 0].round(2), curve.peak.round(2))
    [ 9.21 18.97] [ 9.21 18.97]

    The length runs from L cos 85° to L cos 10° with L = 2 m:

    >>> print(curve.length[[0, -1]].round(4))
    [0.1743 1.9696]
    """
    loads = np.atleast_2d(np.asarray(loads, dtype=float))
    q1, q2 = extension_path(design, points)
    torque = motor_torques(design, q1[None, :], q2[None, :], loads[:, None, :])
    _, length = tilt_and_length(design.total_length, q1, q2)
    return TorqueCurve(q1=q1, q2=q2, length=length, loads=loads, torque=torque)
