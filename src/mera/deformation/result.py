"""The result of any deformation model (paper or nonlinear): one shape for the CLI and plots."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics import JointPositions, named_joints


@dataclass(frozen=True)
class DeformationResult:
    """Deformed joints of a batch of postures (batch shape B), SI units.

    ``positions`` are the deformed pin centres (D_k, E_k on their back link, C_k midway
    between its two links' holes, docs/conventions.md); ``ideal`` the rigid ones.
    ``opening_angle``: B + (n,), rad, segments 1..n: the crossing segments 1..n-1 (direction
    of chord D_{k-1}->E_k minus that of E_{k-1}->D_k) and the tip links as segment n
    (direction of D_{n-1}->C_n minus that of E_{n-1}->C_n), each chord between its own link's
    two ends; 180 deg is singular. ``closed`` is False where the frame cannot be closed
    (a segment is driven to or past 180 deg, or no equilibrium was found); ``failed_segment``
    is then the first such segment k (else -1) and the positions from there on are NaN.
    ``motor_torque`` is the holding torque of the model: rigid-body for the paper model, on
    the deformed frame for the nonlinear one; ``rigid_motor_torque`` is always rigid-body.

    Attributes
    ----------
    model : str
        The model's name (``"rigid"``, ``"paper"``, ``"nonlinear"``).
    ideal, positions : mera.kinematics.JointPositions
        Rigid and deformed joints, m.
    opening_angle : numpy.ndarray, shape B + (n,)
        rad, segments 1..n (n: the tip links).
    motor_torque, rigid_motor_torque : numpy.ndarray, shape B + (2,)
        N m.
    closed : numpy.ndarray of bool, shape B
    failed_segment : numpy.ndarray of int, shape B

    Examples
    --------
    >>> from mera.design import resolve_design
    >>> from mera.deformation import deform_paper
    >>> d = resolve_design("iros2019")
    >>> r = deform_paper(d, *d.contracted_posture)
    >>> r.model, r.opening_angle.shape, r.tip_displacement.shape, int(r.failed_segment)
    ('paper', (8,), (2,), -1)
    """

    model: str
    ideal: JointPositions
    positions: JointPositions
    opening_angle: np.ndarray
    motor_torque: np.ndarray
    rigid_motor_torque: np.ndarray
    closed: np.ndarray
    failed_segment: np.ndarray

    def __repr__(self) -> str:
        from ..reprs import short_repr

        closed = np.asarray(self.closed)
        if closed.ndim == 0:
            return short_repr(
                "DeformationResult",
                model=self.model,
                closed=bool(closed),
                tip_displacement=self.tip_displacement,
                motor_torque=self.motor_torque,
            )
        return short_repr(
            "DeformationResult",
            model=self.model,
            batch=closed.shape,
            closed=int(closed.sum()),
        )

    @property
    def status(self) -> np.ndarray:
        """:class:`mera.deformation.models.Status` code of every posture (int array)."""
        from .models import status_of

        return status_of(self.closed, self.failed_segment)

    @property
    def margin(self) -> np.ndarray:
        """Margin of each segment (1..n, n the tip links) to 180 deg, rad, B + (n,).

        ``pi - opening_angle``; NaN where the posture has no stable equilibrium (a margin
        belongs to an equilibrium only).
        """
        solved = np.isfinite(self.motor_torque).all(axis=-1)
        return np.where(solved[..., None], np.pi - self.opening_angle, np.nan)

    def select(self, index) -> DeformationResult:
        """The result for part of the batch (``index`` into the leading batch axes)."""

        def pick(p: JointPositions) -> JointPositions:
            return JointPositions(D=p.D[index], E=p.E[index], C=p.C[index])

        return DeformationResult(
            model=self.model,
            ideal=pick(self.ideal),
            positions=pick(self.positions),
            opening_angle=self.opening_angle[index],
            motor_torque=self.motor_torque[index],
            rigid_motor_torque=self.rigid_motor_torque[index],
            closed=self.closed[index],
            failed_segment=self.failed_segment[index],
        )

    @property
    def tip_displacement(self) -> np.ndarray:
        """Displacement of the tip pin C_n, m, B + (2,)."""
        return self.positions.tip - self.ideal.tip

    def displacements(self) -> JointPositions:
        """Displacement of every joint, m (deformed minus ideal)."""
        return JointPositions(
            D=self.positions.D - self.ideal.D,
            E=self.positions.E - self.ideal.E,
            C=self.positions.C - self.ideal.C,
        )

    def named_displacements(self, index: tuple[int, ...] = ()) -> dict[str, np.ndarray]:
        """``{joint name: displacement}`` (m, (2,)) of one posture (``index`` into B), in the
        order of :func:`mera.kinematics.named_joints`."""
        disp = self.displacements()
        return named_joints(disp.D[index], disp.E[index], disp.C[index])
