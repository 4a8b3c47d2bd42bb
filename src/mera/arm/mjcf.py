"""MJCF export of the whole arm for MuJoCo (``mera arm mjcf --out F.xml``, issue 24).

The model of :mod:`mera.arm.dynamics`, as a MuJoCo tree with the closed chains as equality
constraints:

* the vehicle (a fixed box), the table (hinge ``table_yaw`` about the vertical at the table
  axis; ``[table] inertia`` its armature), and in it the arm plane: x radial, y up, z its normal
  (a fixed turn of 90 deg about the radial axis), gravity along -y there;
* each layer as :mod:`mera.present.mjcf` builds a scissor (every link a body with its hinge at
  its lower pin, the outer hinges D_k, E_k tree joints, every crossing pin C_k a ``connect``
  constraint between a_k and b_k, the motors' rotors the base hinges' armature), with every
  link's full section inertia as :mod:`mera.arm.dynamics` has it (``rho (I_y + I_z) l`` about
  its axis, ``m l^2 / 12 + rho I_y l`` and ``m l^2 / 12 + rho I_z l`` across it) and every
  body in the plane (mera's dynamics neglect the links' side-by-side offsets);
* the bracket: a body on layer 1's tip link a_n at C_n with its hinge ``bracket_differential``,
  held by a ``joint`` equality at minus half of layer 1's Delta hinge (the tree's ``l1_a1``
  hinge at D_0 reads Delta): the carrier of the differential, which turns at the mean of the
  two tip links' angles, layer 1's tilt (mera.arm.design). On it the bracket's mass (``[mount]
  mass``) at O2, and layer 2's frame, turned by ``mid_direction - 90 deg``;
* the tool: the same differential on layer 2's tip (``tool_differential``), with the end
  effector and the payload at the tool point.

Every hinge reads 0 at the reference posture (yaw 0, each layer contracted upright in its own
frame); :func:`arm_tree_map` gives MuJoCo's joint angles of a posture. Actuators: the five
motors, each limited both ways to the torque it can always give (the driving bound of
``[motors]``, :mod:`mera.present.mjcf`), the table's unlimited without a current limit.
"""

from __future__ import annotations

import math
from xml.dom import minidom
from xml.sax.saxutils import quoteattr

import numpy as np

from ..design import GRAVITY, ScissorDesign
from ..motors import torque_bounds
from ..present.mjcf import POINT_INERTIA, SOLREF, _tree_order, layer_bodies, point_body
from ..present.mjcf import tree_map
from .design import ArmDesign
from .dynamics import section_ratio
from .kinematics import JOINT_NAMES


def _f(x: float) -> str:
    return repr(float(x))


def reference_joints(arm: ArmDesign) -> np.ndarray:
    """The posture at which every hinge of the export reads 0, rad (5,): yaw 0, each layer
    contracted at tilt 90 deg in its own frame (``contracted_posture``)."""
    return np.array(
        [0.0, *arm.layer1.scissor.contracted_posture, *arm.layer2.scissor.contracted_posture]
    )


def _layer(
    design: ScissorDesign, prefix: str, q_ref: np.ndarray, tip_child: str
) -> tuple[str, str]:
    """A layer's bodies (its two base links with their subtrees, ``tip_child`` inside a_n at
    C_n) and its ``connect`` constraints (:func:`mera.present.mjcf.layer_bodies`), each link
    with its tube's full section inertia (:func:`mera.arm.dynamics.section_ratio`)."""
    rho_i = design.material.density * design.section.in_plane_second_moment
    ratio = section_ratio(design)

    def link_inertia(m: float, length: float) -> tuple[float, float, float]:
        spin = rho_i * length
        bar = m * length**2 / 12
        return spin * (1 + ratio), bar + ratio * spin, bar + spin

    return layer_bodies(design, q_ref, link_inertia, prefix=prefix, tip_child=tip_child)


def _differential(name: str, design: ScissorDesign, q_ref: np.ndarray, inside: str) -> str:
    """The carrier of a tip differential: a body at C_n on a_n (x along a_n), turned to the
    layer's axis, with its hinge."""
    length = float(design.link_lengths[-1])
    turn = -(q_ref[1] - q_ref[0]) / 2  # a_n is along u2; the axis is the mean of u1, u2
    p = POINT_INERTIA
    return (
        f'<body name="{name}" pos="{_f(length)} 0 0" axisangle="0 0 1 {_f(turn)}">'
        f'<joint name="{name}_differential" type="hinge" axis="0 0 1"/>'
        f'<inertial pos="0 0 0" mass="{p}" diaginertia="{p} {p} {p}"/>{inside}</body>'
    )


def _motor(name: str, joint: str, motors) -> str:
    lower, upper = torque_bounds(motors, np.array([1.0]))
    limit = min(abs(float(lower[0])), abs(float(upper[0])))
    force = (
        f' forcelimited="true" forcerange="{_f(-limit)} {_f(limit)}"'
        if math.isfinite(limit)
        else ""
    )
    return f'<motor name="{name}" joint="{joint}" gear="1"{force}/>'


def arm_mjcf_text(arm: ArmDesign, payload: float | None = None) -> str:
    """The MJCF document of the arm (module notes); ``payload`` kg at the tool point (default
    the arm's).

    Examples
    --------
    >>> from mera.arm.design import resolve_arm
    >>> from mera.arm.mjcf import arm_mjcf_text
    >>> text = arm_mjcf_text(resolve_arm("mera"))
    >>> text.count("<connect"), text.count('polycoef="0 -0.5')
    (13, 2)
    """
    from .motors import motor_groups

    d1, d2 = arm.layer1.scissor, arm.layer2.scissor
    ref = reference_joints(arm)
    ee = arm.end_effector
    tool_mass = ee.mass + (arm.payload.mass if payload is None else float(payload))
    tool_point = point_body("tool_point", (ee.offset_axial, ee.offset_normal), tool_mass)
    tool = _differential("tool", d2, ref[3:5], tool_point)
    layer2, connects2 = _layer(d2, "l2_", ref[3:5], tool)
    frame2 = arm.mid_direction - math.pi / 2
    offset = arm.mount.offset
    bracket_inside = (
        point_body("mount", (offset, 0.0), arm.mount.mass)
        + f'<body name="l2_frame" pos="{_f(offset)} 0 0" axisangle="0 0 1 {_f(frame2)}">'
        + layer2
        + "</body>"
    )
    bracket = _differential("bracket", d1, ref[1:3], bracket_inside)
    layer1, connects1 = _layer(d1, "l1_", ref[1:3], bracket)
    v, t = arm.vehicle, arm.table
    p = POINT_INERTIA
    differentials = "".join(
        f'<joint joint1="{name}_differential" joint2="{layer}_a1_hinge" '
        f'polycoef="0 -0.5 0 0 0" solref="{SOLREF}"/>'
        for name, layer in (("bracket", "l1"), ("tool", "l2"))
    )
    groups = motor_groups(arm)
    actuators = _motor("table", "table_yaw", groups["table"]) + "".join(
        _motor(f"{lk}m{i}", f"{lk}_base{i}_hinge", groups[f"layer{k}"])
        for k, lk in ((1, "l1"), (2, "l2"))
        for i in (1, 2)
    )
    text = (
        f"<mujoco model={quoteattr(arm.name)}>"
        '<compiler angle="radian" autolimits="true"/>'
        f'<option gravity="0 0 {_f(-GRAVITY)}" timestep="0.0005"/>'
        '<default><geom contype="0" conaffinity="0"/></default>'
        "<worldbody>"
        f'<body name="vehicle" pos="0 0 {_f(v.height / 2)}"><geom type="box" size="'
        f'{_f(v.length / 2)} {_f(v.width / 2)} {_f(v.height / 2)}"/></body>'
        f'<body name="table" pos="{_f(t.offset_x)} {_f(t.offset_y)} {_f(t.shaft_height)}">'
        f'<joint name="table_yaw" type="hinge" axis="0 0 1" armature="{_f(t.inertia)}"/>'
        f'<inertial pos="0 0 0" mass="{p}" diaginertia="{p} {p} {p}"/>'
        '<body name="l1_frame" quat="0.7071067811865476 0.7071067811865476 0 0">'
        f"{layer1}</body></body></worldbody>"
        f"<equality>{connects1}{connects2}{differentials}</equality>"
        f"<actuator>{actuators}</actuator></mujoco>"
    )
    return minidom.parseString(text).toprettyxml(indent="  ")


def arm_tree_map(arm: ArmDesign) -> dict[str, np.ndarray]:
    """Each hinge of the export -> its row of G (5,): the hinge's angle is ``G (q - q_ref)``
    (q the arm's joints, ``q_ref`` :func:`reference_joints`), and so are its rate and
    acceleration ``G qd``, ``G qdd``.

    Examples
    --------
    >>> from mera.arm.design import resolve_arm
    >>> from mera.arm.mjcf import arm_tree_map
    >>> rows = arm_tree_map(resolve_arm("mera"))
    >>> rows["table_yaw"].tolist(), rows["bracket_differential"].tolist()
    ([1.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.5, -0.5, 0.0, 0.0])
    """
    out = {"table_yaw": np.eye(5)[0]}
    for k, design in ((1, arm.layer1.scissor), (2, arm.layer2.scissor)):
        cols = [2 * k - 1, 2 * k]
        G = tree_map(design)
        for name, row in zip(_tree_order(design), G, strict=True):
            full = np.zeros(5)
            full[cols] = row
            out[f"l{k}_{name}_hinge"] = full
        carrier = np.zeros(5)
        carrier[cols] = [0.5, -0.5]  # minus half of Delta = q2 - q1
        out["bracket_differential" if k == 1 else "tool_differential"] = carrier
    return out


#: The arm's joints, in the order of :func:`arm_tree_map`'s columns.
MAP_COLUMNS = JOINT_NAMES
