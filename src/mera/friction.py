"""Coulomb friction in the scissor's joints: the extra motor torque to move the arm.

The paper's statics (eqs. 5-15) holds the arm still. To move it, each motor must also overcome
the friction in every joint it turns. Model (the paper is silent; docs/model.md):

* every pin D_k, E_k, C_k, and each base link's bearing on the shaft at O, resists the
  relative rotation of the two bodies it joins with a Coulomb moment ``mu r |F|``: ``mu`` the
  joint's friction coefficient referred to the radius ``r`` (``[joints] friction_coefficient``
  and ``pin_radius``), ``|F|`` the magnitude of the force the joint carries;
* the joint forces are the rigid-body ones of :func:`mera.statics.solve_statics`. Friction
  moments at the pins would change those forces only at the order ``mu r / l`` (below 1% even
  for a plain bushing with mu = 0.15, r = 4 mm, l = 125 mm), which is neglected;
* motion is quasi-static: the motors turn at rates ``(w1, w2)``, and each joint's moment
  opposes the sign of its own relative rate.

Kinematics of the relative rates: in the scissor every link a_k is parallel to base link 2
(angle q2) and every b_k to base link 1 (angle q1) (:func:`mera.kinematics.joint_positions`),
so every pin D_k, E_k, C_k turns at ``|w2 - w1|``, the rate of the base angle, whatever the
segment lengths; base link i turns on the shaft at ``w_i``. By virtual power the friction
torques at the motors are therefore

    tau_f1 = -s S + sign(w1) mu r |R_O1|,   tau_f2 = +s S + sign(w2) mu r |R_O2|,

with ``S = mu r sum_pins |F|`` and ``s = sign(w2 - w1)`` (the motors *add* these to the holding
torque; their power ``tau_f . w`` is the power the joints dissipate).
"""

from __future__ import annotations

import numpy as np

from .design import ScissorDesign
from .statics import StaticsResult, solve_statics

#: Motor rates (w1, w2) of the extending motion: the base angle closes (Delta decreases).
EXTENDING = (1.0, -1.0)
#: ... and of the contracting motion.
CONTRACTING = (-1.0, 1.0)


def joint_force_magnitudes(statics: StaticsResult) -> tuple[np.ndarray, np.ndarray]:
    """Magnitudes of the joint forces of a statics result.

    Parameters
    ----------
    statics : mera.statics.StaticsResult
        Joint forces of a batch of postures (batch shape B).

    Returns
    -------
    pins : numpy.ndarray, shape B
        Sum of ``|F|`` over the pins D_k, E_k and C_k, N.
    bearings : numpy.ndarray, shape B + (2,)
        ``|R_O|`` of each base link on the shaft, N.

    Examples
    --------
    By symmetry both base links load the shaft alike at a vertical posture:

    >>> from mera.design import resolve_design
    >>> from mera.friction import joint_force_magnitudes
    >>> from mera.statics import solve_statics
    >>> d = resolve_design("iros2019")
    >>> pins, bearings = joint_force_magnitudes(solve_statics(d, *d.contracted_posture))
    >>> round(float(pins), 1), [round(float(b), 2) for b in bearings]
    (8221.5, [742.46, 742.46])
    """
    pins = (
        np.linalg.norm(statics.force_D, axis=-1).sum(axis=-1)
        + np.linalg.norm(statics.force_E, axis=-1).sum(axis=-1)
        + np.linalg.norm(statics.force_C, axis=-1).sum(axis=-1)
    )
    return pins, np.linalg.norm(statics.reaction_O, axis=-1)


def friction_torques(
    design: ScissorDesign,
    q1,
    q2,
    load=(0.0, 0.0),
    rates=EXTENDING,
    statics: StaticsResult | None = None,
) -> np.ndarray:
    """Coulomb friction torques that the motors add to the holding torque to move the arm.

    ``tau_f1 = -s S + sign(w1) mu r |R_O1|``, ``tau_f2 = +s S + sign(w2) mu r |R_O2|`` with
    ``S = mu r sum_pins |F|`` and ``s = sign(w2 - w1)`` (module notes; the paper's joints are
    frictionless, its statics eqs. 5-15 [1]_ give the joint forces).

    Parameters
    ----------
    design : ScissorDesign
        The design; ``[joints] friction_coefficient`` mu and ``pin_radius`` r, m.
    q1, q2 : array_like, shape B
        Base-link angles, rad.
    load : array_like, shape B + (2,), optional
        Tip load W at C_n, N.
    rates : array_like, shape B + (2,) or (2,), optional
        Motor rates (w1, w2); only their signs matter. Default :data:`EXTENDING`.
    statics : mera.statics.StaticsResult, optional
        The statics of these postures and loads, if already solved.

    Returns
    -------
    numpy.ndarray, shape B + (2,)
        Friction torques at the motors, N m. Zero when ``friction_coefficient`` is 0, or for
        a motor at rest on a joint's rate.

    References
    ----------
    .. [1] S. Teshigawara and H. H. Asada, "A Mobile Extendable Robot Arm: Singularity
       Analysis and Design", IROS 2019.

    Examples
    --------
    The prototype's frictionless joints need nothing more. With plain bushings (mu = 0.15
    at r = 4 mm) the contracted posture needs ``mu r (8221.5 + 742.5) N = 5.38 N m``
    more, against the motion either way:

    >>> from mera.design import resolve_design
    >>> from mera.friction import CONTRACTING, friction_torques
    >>> d = resolve_design("iros2019")
    >>> friction_torques(d, *d.contracted_posture).tolist()
    [0.0, 0.0]
    >>> rough = d.with_changes(joints={"friction_coefficient": 0.15})
    >>> [round(float(t), 2) for t in friction_torques(rough, *d.contracted_posture)]
    [5.38, -5.38]
    >>> [round(float(t), 2) for t in friction_torques(rough, *d.contracted_posture,
    ...                                               rates=CONTRACTING)]
    [-5.38, 5.38]
    """
    mu_r = design.joints.friction_coefficient * design.joints.pin_radius
    w = np.asarray(rates, dtype=float)
    if mu_r == 0:  # the paper's frictionless joints: no statics needed
        shape = np.broadcast_shapes(np.shape(q1), np.shape(q2), np.shape(load)[:-1], w.shape[:-1])
        return np.zeros(shape + (2,))
    statics = solve_statics(design, q1, q2, load) if statics is None else statics
    pins, bearings = joint_force_magnitudes(statics)
    w1, w2 = w[..., 0], w[..., 1]
    s = np.sign(w2 - w1)
    scissor = mu_r * pins * s
    tau1 = -scissor + np.sign(w1) * mu_r * bearings[..., 0]
    tau2 = scissor + np.sign(w2) * mu_r * bearings[..., 1]
    return np.stack(np.broadcast_arrays(tau1, tau2), axis=-1)
