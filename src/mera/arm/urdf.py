"""URDF export: every scissor link as its own URDF link, placed exactly by mimic joints.

A scissor layer is a closed chain; a URDF is a tree. The tree below places every link of the
chain exactly (the E-side pins close the loops and are not joints of the tree). Per layer k,
in its scissor frame (``lK_frame``: x along the layer's base x-axis, y in the arm plane, z out
of it; rotations about z counter-clockwise as in docs/conventions.md):

* ``lK_q1`` (actuated, revolute z): base link 1 ``lK_base1`` (O-D0) at angle q1;
* ``lK_delta`` (actuated, revolute z): link ``lK_a1`` on base link 1 at D0, turned by Delta =
  q2 - q1 (it is parallel to u2);
* base link 2 ``lK_base2`` (O-E0) on base link 1 at O (joint ``lK_o_pin``), turned by +Delta
  (``<mimic joint="lK_delta" multiplier="1"/>``);
* for k = 1..n: link ``lK_a{k}`` (D_{k-1}-C_k-E_k, parallel to u2) on the previous u1 link (base
  link 1 or ``lK_b{k-1}``) at D_{k-1}, turned by +Delta (a mimic, but for a_1), and link ``lK_b{k}``
  (E_{k-1}-C_k-D_k, parallel to u1) on ``lK_a{k}`` at C_k, turned by -Delta (multiplier -1).
  ``lK_a{n}``, ``lK_b{n}`` are the tip links, both ending at C_n;
* the carrier of the tip differential (mera.arm.design): on ``lK_b{n}`` at C_n, turned by
  Delta/2 (multiplier 0.5), so its x-axis is the layer's axis (tilt (q1 + q2)/2).

Each link's frame is at the pin that joins it to its parent, its x-axis along the link: base
links and ``a`` links span x in [0, length], ``b`` links x in [-l_k, l_{k+1}] (their pin C_k
at 0). The carrier of layer 1 is the ``bracket`` (to O2, where ``l2_frame`` turns by
``mid_direction - 90 deg``); the carrier of layer 2 is ``l2_tip``, which carries the
``tool`` link at the end-effector offsets (x-axis: the approach direction).

Actuated joints: ``table_yaw`` = yaw, ``l1_q1``, ``l1_delta``, ``l2_q1``, ``l2_delta``
(:func:`urdf_joint_values`); every other movable joint mimics a ``_delta``. The coupled
limits, which a URDF's per-joint limits cannot state, are in the file's comments: 0 < q1 <
q1 + Delta < 180 deg, Delta within the design's base-angle limits, the tilt q1 + Delta/2
within its tilt limits. The box limits alone (q1 in (0, 180 - Delta_min), Delta in the
base-angle range) admit postures that these exclude.

Geometry: every scissor link is a box of its tube's section (``outer_height`` in the arm plane,
``outer_width`` out of it), the two families side by side (``a`` links at +outer_width/2 out of
the plane, ``b`` links and base link 1 at -outer_width/2), for visual and collision alike. The
vehicle (box), the table (cylinder), the bracket (cylinder, half layer 2's depth) and the tool
(the arm file's ``[tool]``; a capsule as a cylinder and two spheres) likewise.

Inertia: each scissor link's ``<inertial>`` is its tube (a hollow box of the section, the
link's mass per length) plus half of each joint part at its two or three pins (every pin joins
two links), about their common centre of mass, in the arm plane: the masses and their positions
are those of :func:`mera.arm.statics.scissor_mass_points`, so gravity in the URDF is mera's. The
bracket's mass (with layer 2's motors) is at O2 and the end effector's with the payload at the
tool point (as in mera.arm.statics), each with the inertia of a solid ball of the body's radius;
the vehicle's and the table's masses are their optional ``mass`` keys (default 0). The sum of
every link's mass is :func:`arm_mass`.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import numpy as np

from ..present.output import write_text_atomic
from .design import ArmDesign

URDF_JOINTS = ("table_yaw", "l1_q1", "l1_delta", "l2_q1", "l2_delta")


def urdf_joint_values(arm: ArmDesign, joints) -> np.ndarray:
    """The URDF's actuated joint values (rad) for arm joints batch + (5,): yaw, and per layer
    q1 and Delta = q2 - q1 (layer 2's relative to the bracket)."""
    q = np.asarray(joints, dtype=float)
    return np.stack(
        [q[..., 0], q[..., 1], q[..., 2] - q[..., 1], q[..., 3], q[..., 4] - q[..., 3]], -1
    )


def arm_mass(arm: ArmDesign) -> float:
    """Everything the URDF weighs, kg: vehicle, table, both layers (links and joint parts), the
    bracket with layer 2's motors, the end effector and the payload."""
    return (
        arm.vehicle.mass
        + arm.table.mass
        + arm.layer1.scissor.total_mass
        + arm.layer2.scissor.total_mass
        + arm.mount.mass
        + arm.end_effector.mass
        + arm.payload.mass
    )


# ---- XML pieces ---------------------------------------------------------------------------------
def _f(v: float) -> str:
    return f"{float(v):.12g}"


def _origin(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> str:
    return f'<origin xyz="{" ".join(map(_f, xyz))}" rpy="{" ".join(map(_f, rpy))}"/>'


def _shape(geometry: str, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0), material: str = "") -> str:
    """The same geometry as <visual> and <collision>."""
    body = f"{_origin(xyz, rpy)}<geometry>{geometry}</geometry>"
    return f"<visual>{body}{material}</visual><collision>{body}</collision>"


def _material(name: str, rgba: str) -> str:
    return f'<material name="{name}"><color rgba="{rgba}"/></material>'


def _inertial(mass: float, com=(0.0, 0.0, 0.0), inertia=None) -> str:
    """``inertia`` is the (3, 3) tensor about the COM (kg m^2); None is a point mass."""
    J = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
    return (
        f'<inertial>{_origin(com)}<mass value="{_f(mass)}"/>'
        f'<inertia ixx="{_f(J[0, 0])}" ixy="{_f(J[0, 1])}" ixz="{_f(J[0, 2])}" '
        f'iyy="{_f(J[1, 1])}" iyz="{_f(J[1, 2])}" izz="{_f(J[2, 2])}"/></inertial>'
    )


def _link(name: str, *parts: str) -> str:
    return f'  <link name="{name}">' + "".join(parts) + "</link>"


def _joint(name, kind, parent, child, origin, axis=None, limit=None, mimic=None) -> str:
    s = (
        f'  <joint name="{name}" type="{kind}">'
        f'<parent link="{parent}"/><child link="{child}"/>{origin}'
    )
    if axis is not None:
        s += f'<axis xyz="{axis[0]:g} {axis[1]:g} {axis[2]:g}"/>'
    if limit is not None:
        lo, hi, effort, vel = limit
        s += (
            f'<limit lower="{_f(lo)}" upper="{_f(hi)}" effort="{effort:.6g}" velocity="{vel:.6g}"/>'
        )
    if mimic is not None:
        s += f'<mimic joint="{mimic[0]}" multiplier="{_f(mimic[1])}" offset="0"/>'
    return s + "</joint>"


def _ball_inertia(mass: float, radius: float) -> np.ndarray:
    return np.eye(3) * 0.4 * mass * radius**2


# ---- one scissor link -----------------------------------------------------------------------
def _tube_inertia(design, length: float) -> np.ndarray:
    """Inertia (kg m^2, about its centre; x along the link, y in the plane, z out of it) of a
    link's tube: a hollow box of the section whose mass is ``mass_per_length * length``."""
    s = design.section
    h, w = s.outer_height, s.outer_width
    hi, wi = (s.inner_height or 0.0), (s.inner_width or 0.0)
    mass = design.mass_per_length * length

    def box(b, c):  # a full-length box of section b x c, per unit density-length-area
        a = b * c
        return a * np.diag(
            [(b * b + c * c) / 12, (length**2 + c * c) / 12, (length**2 + b * b) / 12]
        )

    shape = box(h, w) - box(hi, wi)
    area = h * w - hi * wi
    return shape * (mass / area if area > 0 else 0.0)


def _link_inertial(design, x0: float, x1: float, pins) -> tuple[float, float, np.ndarray]:
    """(mass, centre of mass x, inertia about it) of a link spanning x0..x1 on its x-axis with
    point masses ``pins`` [(x, m)], in the arm plane."""
    length = x1 - x0
    m_t = design.mass_per_length * length
    masses = [m_t] + [m for _, m in pins]
    xs = [0.5 * (x0 + x1)] + [x for x, _ in pins]
    mass = float(sum(masses))
    com = float(np.dot(masses, xs) / mass) if mass > 0 else 0.5 * (x0 + x1)
    inertia = _tube_inertia(design, length)
    d_tube = xs[0] - com
    inertia = inertia + m_t * d_tube**2 * np.diag([0.0, 1.0, 1.0])
    for x, m in pins:
        inertia = inertia + m * (x - com) ** 2 * np.diag([0.0, 1.0, 1.0])
    return mass, com, inertia


def _layer(arm: ArmDesign, k: int, parent: str, rgba: str) -> tuple[list[str], str, str]:
    """URDF lines of layer k's links and joints below ``parent`` (its scissor frame); returns
    (lines, the link at C_n along u1, the name of the delta joint)."""
    layer = arm.layers[k - 1]
    d = layer.scissor
    lim = d.limits
    n, half_lengths = d.n, d.half_lengths
    j = d.joints
    h, w = d.section.outer_height, d.section.outer_width
    dmin, dmax = math.radians(lim.min_base_angle_deg), math.radians(lim.max_base_angle_deg)
    tau, speed = layer.torque_limit, layer.max_speed
    p = f"l{k}_"
    mat = _material(f"layer{k}", rgba)
    lines = [
        f"  <!-- layer {k} ({d.name}): actuated {p}q1 = q1 and {p}delta = q2 - q1; coupled "
        f"limits 0 < q1 < q1 + delta < pi, {_f(dmin)} <= delta <= {_f(dmax)} rad, "
        f"{_f(math.radians(lim.min_tilt_deg))} <= q1 + delta/2 <= "
        f"{_f(math.radians(lim.max_tilt_deg))} rad (tilt). Every other movable joint of "
        f"the layer mimics {p}delta. -->"
    ]

    def link(name, x0, x1, side, pins):
        mass, com, inertia = _link_inertial(d, x0, x1, pins)
        box = f'<box size="{_f(x1 - x0)} {_f(h)} {_f(w)}"/>'
        return _link(
            name,
            _inertial(mass, (com, 0, 0), inertia),
            _shape(box, (0.5 * (x0 + x1), 0, side * 0.5 * w), material=mat),
        )

    delta = f"{p}delta"
    half_o, half_c, half_t = 0.5 * j.mass_outer, 0.5 * j.mass_center, 0.5 * j.mass_tip
    # base links: base 1 (O-D0) carries half of D0's part, base 2 half of E0's
    lines.append(link(f"{p}base1", 0.0, half_lengths[0], -1, [(half_lengths[0], half_o)]))
    lines.append(
        _joint(
            f"{p}q1",
            "revolute",
            parent,
            f"{p}base1",
            _origin(),
            (0, 0, 1),
            (0.0, math.pi - dmin, 2 * tau, speed),
        )
    )
    prev, prev_x = f"{p}base1", half_lengths[0]  # the u1 link before a_k and where D_{k-1} is on it
    for i in range(1, n + 1):
        tip = i == n
        lk, lk1 = half_lengths[i - 1], (half_lengths[i] if not tip else 0.0)
        mid = half_t if tip else half_c
        # a_k: D_{k-1} (half) at 0, C_k (half) at l_k, E_k (half) at l_k + l_{k+1}
        pins_a = [(0.0, half_o), (lk, mid)] + ([] if tip else [(lk + lk1, half_o)])
        pins_b = [(-lk, half_o), (0.0, mid)] + ([] if tip else [(lk1, half_o)])
        lines.append(link(f"{p}a{i}", 0.0, lk + lk1, +1, pins_a))
        lines.append(link(f"{p}b{i}", -lk, lk1, -1, pins_b))
        if i == 1:  # a_1 turns by Delta from base link 1 at D0: the actuated joint
            lines.append(
                _joint(
                    delta,
                    "revolute",
                    prev,
                    f"{p}a1",
                    _origin((prev_x, 0, 0)),
                    (0, 0, 1),
                    (dmin, dmax, tau, 2 * speed),
                )
            )
        else:
            lines.append(
                _joint(
                    f"{p}a{i}_pin",
                    "revolute",
                    prev,
                    f"{p}a{i}",
                    _origin((prev_x, 0, 0)),
                    (0, 0, 1),
                    (-math.pi, math.pi, 0, 0),
                    (delta, 1.0),
                )
            )
        lines.append(
            _joint(
                f"{p}b{i}_pin",
                "revolute",
                f"{p}a{i}",
                f"{p}b{i}",
                _origin((lk, 0, 0)),
                (0, 0, 1),
                (-math.pi, math.pi, 0, 0),
                (delta, -1.0),
            )
        )
        prev, prev_x = f"{p}b{i}", lk1
    # base link 2 on base link 1 at O, turned by Delta. Pinocchio reads a link's children in
    # the order of their joints' names and needs a mimicked joint first: "lK_o_pin" sorts
    # after "lK_delta"
    lines.append(link(f"{p}base2", 0.0, half_lengths[0], +1, [(half_lengths[0], half_o)]))
    lines.append(
        _joint(
            f"{p}o_pin",
            "revolute",
            f"{p}base1",
            f"{p}base2",
            _origin(),
            (0, 0, 1),
            (-math.pi, math.pi, 0, 0),
            (delta, 1.0),
        )
    )
    return lines, prev, delta


def _tool_shapes(arm: ArmDesign, ea: float, en: float) -> str:
    """The tool's body in the tool link's frame (at the tool point, x the approach): from the
    tip pin (-ea, -en) to the tool point (mera.arm.scene.tool_body)."""
    t = arm.tool
    length = math.hypot(ea, en)
    theta = math.atan2(en, ea) if length > 1e-12 else 0.0
    u = np.array([math.cos(theta), math.sin(theta), 0.0])
    a = -np.array([ea, en, 0.0])
    mat = _material("tool", "0.9 0.1 0.1 1")
    along_z = (0.0, math.pi / 2, theta)  # a URDF cylinder's axis is its z: turn it onto u
    if t.shape == "box":
        return _shape(
            f'<box size="{_f(length)} {_f(t.size[0])} {_f(t.size[1])}"/>',
            a + 0.5 * length * u,
            (0, 0, theta),
            mat,
        )
    r = t.body_radius
    if t.shape == "cylinder":
        return _shape(
            f'<cylinder radius="{_f(r)}" length="{_f(length)}"/>',
            a + 0.5 * length * u,
            along_z,
            mat,
        )
    seg = max(length - r, 0.0)
    parts = [_shape(f'<sphere radius="{_f(r)}"/>', a, material=mat)]
    if seg > 1e-12:
        parts.append(
            _shape(
                f'<cylinder radius="{_f(r)}" length="{_f(seg)}"/>', a + 0.5 * seg * u, along_z, mat
            )
        )
        parts.append(_shape(f'<sphere radius="{_f(r)}"/>', a + seg * u, material=mat))
    return "".join(parts)


def arm_urdf(arm: ArmDesign) -> str:
    """The URDF text of the arm with every scissor link (module notes)."""
    v, t = arm.vehicle, arm.table
    out = [
        '<?xml version="1.0"?>',
        f"<robot name={quoteattr(arm.name)}>",
        "  <!-- written by mera (mera.arm.urdf). Actuated joints: "
        + ", ".join(URDF_JOINTS)
        + "; every other movable joint is a mimic. -->",
    ]
    box = np.diag([v.width**2 + v.height**2, v.length**2 + v.height**2, v.length**2 + v.width**2])
    out.append(
        _link(
            "vehicle",
            _inertial(v.mass, (0, 0, v.height / 2), v.mass * box / 12),
            _shape(
                f'<box size="{_f(v.length)} {_f(v.width)} {_f(v.height)}"/>',
                (0, 0, v.height / 2),
                material=_material("vehicle", "0.6 0.6 0.6 1"),
            ),
        )
    )
    out.append(_link("table_base", _inertial(0.0)))
    out.append(
        _joint(
            "table_base_fixed",
            "fixed",
            "vehicle",
            "table_base",
            _origin((t.offset_x, t.offset_y, t.shaft_height)),
        )
    )
    table_z = v.height + 0.5 * t.thickness - t.shaft_height
    disc = t.mass * np.diag([3 * t.radius**2 + t.thickness**2] * 2 + [6 * t.radius**2]) / 12
    out.append(
        _link(
            "table",
            _inertial(t.mass, (0, 0, table_z), disc),
            _shape(
                f'<cylinder radius="{_f(t.radius)}" length="{_f(t.thickness)}"/>',
                (0, 0, table_z),
                material=_material("table", "0.3 0.3 0.3 1"),
            ),
        )
    )
    out.append(
        _joint(
            "table_yaw",
            "revolute",
            "table_base",
            "table",
            _origin(),
            (0, 0, 1),
            (
                math.radians(t.yaw_min_deg),
                math.radians(t.yaw_max_deg),
                t.continuous_torque,
                t.max_speed_rpm * 2 * math.pi / 60,
            ),
        )
    )
    # layer 1's scissor frame: x radial, y up, z = x cross y (out of the arm plane)
    out.append(_link("l1_frame", _inertial(0.0)))
    out.append(
        _joint("l1_frame_fixed", "fixed", "table", "l1_frame", _origin(rpy=(math.pi / 2, 0, 0)))
    )
    lines, tip1, delta1 = _layer(arm, 1, "l1_frame", "0.1 0.4 0.8 1")
    out += lines
    r2 = 0.5 * arm.layer2.depth
    off = arm.mount.offset
    bracket = [_inertial(arm.mount.mass, (off, 0, 0), _ball_inertia(arm.mount.mass, r2))]
    if off > 1e-12:
        bracket.append(
            _shape(
                f'<cylinder radius="{_f(r2)}" length="{_f(off)}"/>',
                (off / 2, 0, 0),
                (0, math.pi / 2, 0),
                _material("bracket", "0.1 0.1 0.1 1"),
            )
        )
    out.append(_link("bracket", *bracket))
    out.append(
        _joint(
            "bracket_differential",
            "revolute",
            tip1,
            "bracket",
            _origin(),
            (0, 0, 1),
            (-math.pi, math.pi, 0, 0),
            (delta1, 0.5),
        )
    )
    out.append(_link("l2_frame", _inertial(0.0)))
    out.append(
        _joint(
            "mount",
            "fixed",
            "bracket",
            "l2_frame",
            _origin((off, 0, 0), (0, 0, arm.mid_direction - math.pi / 2)),
        )
    )
    lines, tip2, delta2 = _layer(arm, 2, "l2_frame", "1.0 0.5 0.1 1")
    out += lines
    out.append(_link("l2_tip", _inertial(0.0)))
    out.append(
        _joint(
            "tool_differential",
            "revolute",
            tip2,
            "l2_tip",
            _origin(),
            (0, 0, 1),
            (-math.pi, math.pi, 0, 0),
            (delta2, 0.5),
        )
    )
    ee = arm.end_effector
    m_tool = ee.mass + arm.payload.mass
    out.append(
        _link(
            "tool",
            _inertial(m_tool, inertia=_ball_inertia(m_tool, arm.tool.body_radius)),
            _tool_shapes(arm, ee.offset_axial, ee.offset_normal),
        )
    )
    out.append(
        _joint(
            "tool_fixed", "fixed", "l2_tip", "tool", _origin((ee.offset_axial, ee.offset_normal, 0))
        )
    )
    out.append("</robot>")
    return "\n".join(out) + "\n"


def link_pins(arm: ArmDesign) -> dict[str, tuple[float, float]]:
    """Each scissor link's two end pins on its frame's x-axis (m), {URDF link name: (x0, x1)}:
    base links O..D0 / O..E0; a_k D_{k-1}..E_k (C_n for the tip link); b_k E_{k-1}..D_k."""
    out = {}
    for k, layer in enumerate(arm.layers, start=1):
        half_lengths = layer.scissor.half_lengths
        n = len(half_lengths)
        out[f"l{k}_base1"] = out[f"l{k}_base2"] = (0.0, float(half_lengths[0]))
        for i in range(1, n + 1):
            nxt = float(half_lengths[i]) if i < n else 0.0
            out[f"l{k}_a{i}"] = (0.0, float(half_lengths[i - 1]) + nxt)
            out[f"l{k}_b{i}"] = (-float(half_lengths[i - 1]), nxt)
    return out


def write_urdf(arm: ArmDesign, path) -> None:
    write_text_atomic(path, arm_urdf(arm))
