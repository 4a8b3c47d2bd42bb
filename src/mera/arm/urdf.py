"""URDF export: a serial equivalent of the arm for ROS tools.

Chain (joint names in the file):

    vehicle --fixed--> table_base --table_yaw (revolute, z)--> table
      --l1_tilt (revolute about -y: counter-clockwise in the arm plane, from r towards up)--> l1_axis
      --l1_extend (prismatic, x)--> l1_tip            (layer 1's tip pin C_n)
      --mount (fixed: the bracket offset along x, then layer 2's frame turned by
               mid_direction - 90 deg)--> l2_base     (layer 2's base shaft O2, bracket frame)
      --l2_tilt (revolute about -y)--> l2_axis
      --l2_extend (prismatic, x)--> l2_tip            (layer 2's tip pin C_n)
      --tool (fixed: end-effector offsets)--> tool    (x-axis: the approach direction)

Joint values from the arm's joints (:func:`serial_values`): ``table_yaw = yaw``, each layer's
tilt ``(q1 + q2)/2`` (layer 2's relative to the bracket) and extension ``L cos((q2 - q1)/2)``.
The vehicle link's frame is the vehicle origin on the floor (x along the heading).

Limits: tilt within the layer's tilt limits and the base links' half plane; extension between
the fully contracted and fully extended lengths; efforts from the coupled drive (tilt moment
2 tau; extension force 2 tau / (L sin(Delta_min/2)), the largest over the range); velocities
w (tilt) and L w (extension; both motors at w).
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import numpy as np

from ..output import write_text_atomic
from .design import ArmDesign

SERIAL_JOINTS = ("table_yaw", "l1_tilt", "l1_extend", "l2_tilt", "l2_extend")


def serial_values(arm: ArmDesign, joints) -> np.ndarray:
    """URDF joint values (rad, m, rad, rad, m) for arm joints batch + (5,)."""
    q = np.asarray(joints, dtype=float)
    out = [q[..., 0]]
    for k, layer in enumerate(arm.layers):
        a, b = q[..., 1 + 2 * k], q[..., 2 + 2 * k]
        out += [0.5 * (a + b), layer.scissor.total_length * np.cos(0.5 * (b - a))]
    return np.stack(out, axis=-1)


def _origin(xyz=(0.0, 0.0, 0.0), pitch: float = 0.0) -> str:
    x, y, z = (f"{v:.12g}" for v in xyz)
    return f'<origin xyz="{x} {y} {z}" rpy="0 {pitch:.12g} 0"/>'


def _visual(geometry: str, xyz=(0.0, 0.0, 0.0), color: str = "grey", rgba="0.6 0.6 0.6 1") -> str:
    return (f"<visual>{_origin(xyz)}<geometry>{geometry}</geometry>"
            f'<material name="{color}"><color rgba="{rgba}"/></material></visual>')


def _link(name: str, *parts: str) -> str:
    return f'  <link name="{name}">' + "".join(parts) + "</link>"


def _joint(name, kind, parent, child, origin, axis=None, limit=None) -> str:
    s = f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>{origin}'
    if axis is not None:
        s += f'<axis xyz="{axis[0]:g} {axis[1]:g} {axis[2]:g}"/>'
    if limit is not None:
        lo, hi, effort, vel = limit
        s += f'<limit lower="{lo:.12g}" upper="{hi:.12g}" effort="{effort:.6g}" velocity="{vel:.6g}"/>'
    return s + "</joint>"


def arm_urdf(arm: ArmDesign) -> str:
    """The URDF text of the arm's serial equivalent (module notes)."""
    v, t = arm.vehicle, arm.table
    lines = ['<?xml version="1.0"?>', f"<robot name={quoteattr(arm.name)}>"]
    lines.append(_link("vehicle", _visual(f'<box size="{v.length:g} {v.width:g} {v.height:g}"/>',
                                          (0, 0, v.height / 2))))
    lines.append(_link("table_base"))
    lines.append(_joint("table_base_fixed", "fixed", "vehicle", "table_base",
                        _origin((t.offset_x, t.offset_y, t.shaft_height))))
    table_z = v.height + 0.5 * t.thickness - t.shaft_height
    lines.append(_link("table", _visual(f'<cylinder radius="{t.radius:g}" length="{t.thickness:g}"/>',
                                        (0, 0, table_z), "dark", "0.3 0.3 0.3 1")))
    yaw_speed = t.max_speed_rpm * 2 * math.pi / 60
    lines.append(_joint("table_yaw", "revolute", "table_base", "table", _origin(), (0, 0, 1),
                        (math.radians(t.yaw_min_deg), math.radians(t.yaw_max_deg),
                         t.continuous_torque, yaw_speed)))
    parent = "table"
    for k, layer in enumerate(arm.layers, start=1):
        d = layer.scissor
        lim = d.limits
        L = d.total_length
        dmin, dmax = math.radians(lim.min_base_angle_deg), math.radians(lim.max_base_angle_deg)
        tilt_lo = max(math.radians(lim.min_tilt_deg), 0.5 * dmin)
        tilt_hi = min(math.radians(lim.max_tilt_deg), math.pi - 0.5 * dmin)
        tau, w = layer.torque_limit, layer.max_speed
        if k == 2:
            pitch = -(arm.mid_direction - math.pi / 2)
            lines.append(_link("l2_base"))
            lines.append(_joint("mount", "fixed", parent, "l2_base",
                                _origin((arm.mount.offset, 0, 0), pitch)))
            parent = "l2_base"
        lines.append(_link(f"l{k}_axis"))
        lines.append(_joint(f"l{k}_tilt", "revolute", parent, f"l{k}_axis", _origin(), (0, -1, 0),
                            (tilt_lo, tilt_hi, 2 * tau, w)))
        color = ("blue", "0.1 0.4 0.8 1") if k == 1 else ("orange", "1.0 0.5 0.1 1")
        lines.append(_link(f"l{k}_tip", _visual(f'<sphere radius="{0.5 * layer.link_depth + 0.01:g}"/>',
                                                 (0, 0, 0), *color)))
        lines.append(_joint(f"l{k}_extend", "prismatic", f"l{k}_axis", f"l{k}_tip", _origin(),
                            (1, 0, 0), (L * math.cos(0.5 * dmax), L * math.cos(0.5 * dmin),
                                        2 * tau / (L * math.sin(0.5 * dmin)), L * w)))
        parent = f"l{k}_tip"
    ee = arm.end_effector
    lines.append(_link("tool", _visual('<sphere radius="0.015"/>', (0, 0, 0), "red", "0.9 0.1 0.1 1")))
    lines.append(_joint("tool_fixed", "fixed", "l2_tip", "tool",
                        _origin((ee.offset_axial, 0, ee.offset_normal))))
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def write_urdf(arm: ArmDesign, path) -> None:
    write_text_atomic(path, arm_urdf(arm))
