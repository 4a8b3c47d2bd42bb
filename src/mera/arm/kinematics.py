"""Kinematics of the whole arm, batch first: vehicle, rotation table, layer 1, bracket, layer 2.

Joint vector (last axis, rad): ``[yaw, l1q1, l1q2, l2q1, l2q2]`` (:data:`JOINT_NAMES`).

* ``yaw``: the rotation table's angle relative to the vehicle heading (about world Z).
* ``l1q1``, ``l1q2``: layer 1's base-link angles, absolute in the arm plane (from the radial
  horizontal r, counter-clockwise towards up), as in mera.kinematics.
* ``l2q1``, ``l2q2``: layer 2's base-link angles relative to the bracket (what its motors
  read): in layer 2's own scissor frame, whose x-axis is at ``phi1 + mid_direction - 90 deg``
  in the arm plane (mera.arm.design).

Each layer reuses the scissor layer's closed forms (:func:`mera.kinematics.tilt_and_length`,
:func:`~mera.kinematics.joint_positions`, paper eqs. 1-4). Layer 2's joints are obtained by
evaluating the scissor with its *absolute* base-link angles ``Q = q + theta_frame2``: the
scissor's geometry is covariant under a rotation of its base.

Vehicle pose ``(x, y, heading)`` (m, m, rad) in the world frame (X, Y horizontal, Z up).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MeraError
from ..kinematics import JointPositions, joint_positions, tilt_and_length, unit
from .design import ArmDesign

JOINT_NAMES = ("yaw", "l1q1", "l1q2", "l2q1", "l2q2")


def as_joints(joints) -> np.ndarray:
    """Joints as a float array of shape batch + (5,); refuse NaN or a wrong shape."""
    q = np.asarray(joints, dtype=float)
    if q.shape[-1:] != (5,):
        raise MeraError(f"joints need 5 values {JOINT_NAMES}, got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise MeraError("joint angles must be finite")
    return q


def as_pose(pose) -> np.ndarray:
    """Vehicle pose (x m, y m, heading rad) as an array broadcastable to batch + (3,)."""
    p = np.asarray((0.0, 0.0, 0.0) if pose is None else pose, dtype=float)
    if p.shape[-1:] != (3,):
        raise MeraError("vehicle pose needs (x, y, heading)")
    return p


@dataclass(frozen=True)
class PlanarState:
    """Everything in the arm plane, relative to O1 (m, rad), batch shape B.

    ``phi1, rho1``: layer 1's tilt and length; ``tip1``: C_n of layer 1; ``O2``: layer 2's base
    shaft; ``frame2``: angle of layer 2's x-axis; ``Q1, Q2``: layer 2's absolute base-link
    angles; ``phi2, rho2``: layer 2's absolute tilt (= its axis, the approach direction) and
    length; ``tip2``: C_n of layer 2; ``tool``: the end-effector point.
    """

    phi1: np.ndarray
    rho1: np.ndarray
    tip1: np.ndarray
    O2: np.ndarray
    frame2: np.ndarray
    Q1: np.ndarray
    Q2: np.ndarray
    phi2: np.ndarray
    rho2: np.ndarray
    tip2: np.ndarray
    tool: np.ndarray

    @property
    def approach(self) -> np.ndarray:
        """Unit vector of layer 2's axis in the plane, B + (2,)."""
        return unit(self.phi2)


def planar_fk(arm: ArmDesign, joints) -> PlanarState:
    """Planar forward kinematics of the two layers (yaw ignored), batch first."""
    q = np.asarray(joints, dtype=float)
    L1 = arm.layer1.scissor.total_length
    L2 = arm.layer2.scissor.total_length
    phi1, rho1 = tilt_and_length(L1, q[..., 1], q[..., 2])
    axis1 = unit(phi1)
    tip1 = rho1[..., None] * axis1
    O2 = (rho1 + arm.mount.offset)[..., None] * axis1
    frame2 = phi1 + arm.mid_direction - np.pi / 2
    Q1, Q2 = q[..., 3] + frame2, q[..., 4] + frame2
    phi2, rho2 = tilt_and_length(L2, Q1, Q2)
    axis2 = unit(phi2)
    tip2 = O2 + rho2[..., None] * axis2
    ee = arm.end_effector
    tool = tip2 + ee.offset_axial * axis2 + ee.offset_normal * unit(phi2 + np.pi / 2)
    return PlanarState(
        phi1=phi1,
        rho1=rho1,
        tip1=tip1,
        O2=O2,
        frame2=frame2,
        Q1=Q1,
        Q2=Q2,
        phi2=phi2,
        rho2=rho2,
        tip2=tip2,
        tool=tool,
    )


@dataclass(frozen=True)
class PlaneFrame:
    """The arm plane in the world: origin O1 and unit axes, batch + (3,) each.

    ``r`` radial horizontal, ``z`` world up, ``n = r x z`` (the scissor frames' +z, out of
    the plane). A planar point (a, b) is at ``origin + a r + b z``.
    """

    origin: np.ndarray
    r: np.ndarray
    z: np.ndarray
    n: np.ndarray

    def to_world(self, planar: np.ndarray) -> np.ndarray:
        """Planar points (..., 2) -> world (..., 3); extra point axes broadcast."""
        planar = np.asarray(planar, dtype=float)
        extra = planar.ndim - 1 - self.origin.ndim + 1
        shape = self.origin.shape[:-1] + (1,) * max(extra, 0) + (3,)
        o, r, z = (v.reshape(shape) for v in (self.origin, self.r, self.z))
        return o + planar[..., :1] * r + planar[..., 1:2] * z


def table_axis(arm: ArmDesign, pose) -> np.ndarray:
    """World (x, y) of the rotation table's axis, batch + (2,)."""
    p = as_pose(pose)
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    ox, oy = arm.table.offset_x, arm.table.offset_y
    return np.stack([p[..., 0] + c * ox - s * oy, p[..., 1] + s * ox + c * oy], axis=-1)


def plane_frame(arm: ArmDesign, joints, pose=None) -> PlaneFrame:
    """The arm plane for a batch of yaws and vehicle poses."""
    q = np.asarray(joints, dtype=float)
    p = as_pose(pose)
    azimuth = p[..., 2] + q[..., 0]
    axis = table_axis(arm, p)
    shape = np.broadcast_shapes(azimuth.shape, axis.shape[:-1])
    azimuth = np.broadcast_to(azimuth, shape)
    axis = np.broadcast_to(axis, shape + (2,))
    zero, one = np.zeros(shape), np.ones(shape)
    origin = np.stack([axis[..., 0], axis[..., 1], np.full(shape, arm.table.shaft_height)], -1)
    r = np.stack([np.cos(azimuth), np.sin(azimuth), zero], -1)
    z = np.stack([zero, zero, one], -1)
    n = np.stack([np.sin(azimuth), -np.cos(azimuth), zero], -1)
    return PlaneFrame(origin=origin, r=r, z=z, n=n)


@dataclass(frozen=True)
class ArmState:
    """World positions (m) of the whole arm for a batch of joints, batch shape B."""

    joints: np.ndarray  # B + (5,), rad
    planar: PlanarState
    frame: PlaneFrame
    layer1: JointPositions  # planar, relative to O1 (scissor frame of layer 1)
    layer2: JointPositions  # planar, relative to O1, absolute angles (already placed at O2)

    @property
    def tool(self) -> np.ndarray:
        """The end-effector point in the world, B + (3,)."""
        return self.frame.to_world(self.planar.tool)

    @property
    def approach(self) -> np.ndarray:
        """Unit vector of layer 2's axis in the world, B + (3,)."""
        a = self.planar.approach
        return a[..., :1] * self.frame.r + a[..., 1:] * self.frame.z

    def world(self, layer: int) -> JointPositions:
        """Every joint of layer 1 or 2 in the world (D, E: B + (n, 3); C: B + (n + 1, 3))."""
        jp = self.layer1 if layer == 1 else self.layer2
        return JointPositions(
            D=self.frame.to_world(jp.D), E=self.frame.to_world(jp.E), C=self.frame.to_world(jp.C)
        )


def arm_fk(arm: ArmDesign, joints, pose=None) -> ArmState:
    """Forward kinematics of every joint of both layers, the table and the tool (batch)."""
    q = np.asarray(joints, dtype=float)
    pl = planar_fk(arm, q)
    frame = plane_frame(arm, q, pose)
    j1 = joint_positions(arm.layer1.scissor, q[..., 1], q[..., 2])
    j2 = joint_positions(arm.layer2.scissor, pl.Q1, pl.Q2)
    shift = pl.O2[..., None, :]
    j2 = JointPositions(D=j2.D + shift, E=j2.E + shift, C=j2.C + shift)
    return ArmState(joints=q, planar=pl, frame=frame, layer1=j1, layer2=j2)


# ---- limits ---------------------------------------------------------------------------------
LIMIT_NAMES = (
    "table yaw below yaw_min_deg",
    "table yaw above yaw_max_deg",
    "layer 1: q1 <= 0 (base link below its mount)",
    "layer 1: q2 >= 180 deg (base link below its mount)",
    "layer 1: base angle above max_base_angle_deg",
    "layer 1: base angle below min_base_angle_deg",
    "layer 1: tilt outside min/max_tilt_deg",
    "layer 2: q1 <= 0 (base link into the bracket)",
    "layer 2: q2 >= 180 deg (base link into the bracket)",
    "layer 2: base angle above max_base_angle_deg",
    "layer 2: base angle below min_base_angle_deg",
    "layer 2: tilt outside min/max_tilt_deg",
)


def limit_violations(arm: ArmDesign, joints) -> np.ndarray:
    """Flags for joints outside their limits, batch + (12,) bool (columns: LIMIT_NAMES).

    Per layer: the base links stay inside their mount's half plane (0 < q1, q2 < 180 deg, in
    the layer's own frame) and within the design's base-angle and tilt limits.
    """
    q = np.asarray(joints, dtype=float)
    eps = 1e-9
    t = arm.table
    cols = [
        q[..., 0] < np.radians(t.yaw_min_deg) - eps,
        q[..., 0] > np.radians(t.yaw_max_deg) + eps,
    ]
    for k, layer in enumerate(arm.layers):
        a, b = q[..., 1 + 2 * k], q[..., 2 + 2 * k]
        lim = layer.scissor.limits
        delta = b - a
        tilt = 0.5 * (a + b)
        cols += [
            a <= 0,
            b >= np.pi,
            delta > np.radians(lim.max_base_angle_deg) + eps,
            delta < np.radians(lim.min_base_angle_deg) - eps,
            (tilt < np.radians(lim.min_tilt_deg) - eps)
            | (tilt > np.radians(lim.max_tilt_deg) + eps),
        ]
    return np.stack(cols, axis=-1)


def within_limits(arm: ArmDesign, joints) -> np.ndarray:
    """True where every joint is within its limits, batch shape."""
    return ~limit_violations(arm, joints).any(axis=-1)


def describe_violations(arm: ArmDesign, joints) -> list[str]:
    flags = np.asarray(limit_violations(arm, joints)).reshape(-1, len(LIMIT_NAMES)).any(axis=0)
    return [n for n, bad in zip(LIMIT_NAMES, flags, strict=True) if bad]


def joint_bounds(arm: ArmDesign) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds of the joint vector (rad), for samplers: (low, high), each (5,)."""
    low, high = [np.radians(arm.table.yaw_min_deg)], [np.radians(arm.table.yaw_max_deg)]
    for layer in arm.layers:
        lim = layer.scissor.limits
        low += [1e-6, np.radians(lim.min_base_angle_deg)]
        high += [np.pi - np.radians(lim.min_base_angle_deg), np.pi - 1e-6]
    return np.array(low), np.array(high)
