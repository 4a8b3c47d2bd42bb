"""MJCF export of the scissor for MuJoCo: the closed chain as a tree plus one equality
constraint per crossing pin, every link's mass and inertia, the motors as actuators.

The tree (every body's frame at its lower hinge, x along the link, hinges about z; the
scissor plane is MuJoCo's x-y plane with gravity along -y):

* base link 1 (hinge q1 at O), then a_1 at D_0, b_2 at E_1, a_3 at D_2, ...;
* base link 2 (hinge q2 at O), then b_1 at E_0, a_2 at D_1, b_3 at E_2, ...

so every outer hinge D_k, E_k is a tree joint, and the crossing pins C_1..C_n (C_n the tip pin)
are ``connect`` equality constraints between a_k and b_k. The model is compiled at a reference
posture (``reference``, default the contracted one), where every hinge reads 0:
:func:`tree_map` gives the tree's joint angles of a posture. Joint parts, the tip part and a
payload are welded point bodies at their pins; motor rotors are the base hinges' ``armature``.
The motors' ``forcerange`` is the torque they can give in every state, both ways: the driving
bound ``current_limit k_t N eta`` (or ``peak_torque`` if lower). Braking, the current limit
allows ``current_limit k_t N / eta`` (docs/dynamics.md), but the bound then depends on the
sign of the motor's speed, which a MuJoCo ``forcerange`` cannot follow: the export keeps the
lower, always-available bound (a simulation brakes no harder than the motors surely can), and
says the braking bound in a comment. A controller that knows the way of travel clips its
``ctrl`` to :func:`mera.motors.torque_bounds` and may widen ``actuator_forcerange``.
"""

from __future__ import annotations

import math
from xml.dom import minidom
from xml.sax.saxutils import quoteattr

import numpy as np

from ..design import GRAVITY, ScissorDesign
from ..motors import torque_bounds

#: The inertia MuJoCo is given for a point body (kg m^2), far below every link's.
POINT_INERTIA = 1e-9
#: The pins' constraint stiffness (MuJoCo's solref: time constant s, damping ratio): stiffer
#: than MuJoCo's default 0.02 s, so a pin opens less under load; the time constant stays 8x
#: the time step, as MuJoCo advises.
SOLREF = "0.004 1"


def _links(design: ScissorDesign):
    """(name, parent, angle index 0/1 for u1/u2, length, position in the parent) of the tree,
    parents before children."""
    lengths = np.append(design.half_lengths, 0.0)
    link = design.link_lengths
    out = [("base1", None, 0, lengths[0], 0.0), ("base2", None, 1, lengths[0], 0.0)]
    for k in range(1, design.n + 1):
        # a_k: lower hinge D_{k-1}, on base1 (k = 1) or b_{k-1}; parallel to u2
        parent_a = "base1" if k == 1 else f"b{k - 1}"
        parent_b = "base2" if k == 1 else f"a{k - 1}"
        span = lengths[0] if k == 1 else link[k - 2]
        out.append((f"a{k}", parent_a, 1, link[k - 1], span))
        out.append((f"b{k}", parent_b, 0, link[k - 1], span))
    return out


def _tree_order(design: ScissorDesign) -> list[str]:
    """The links depth first, as the MJCF nests them (MuJoCo's joint order)."""
    links = _links(design)
    children: dict[str | None, list[str]] = {}
    for name, parent, *_ in links:
        children.setdefault(parent, []).append(name)

    def walk(name):
        return [name] + [n for c in children.get(name, []) for n in walk(c)]

    return [n for root in children[None] for n in walk(root)]


def tree_map(design: ScissorDesign) -> np.ndarray:
    """G, (2n + 2, 2): the tree's hinge angles (MuJoCo's qpos, in its joint order) are
    ``G (q - q_ref)``, and so are their rates and accelerations ``G qd``, ``G qdd``."""
    rows_of = {name: (parent, axis) for name, parent, axis, _, _ in _links(design)}
    rows = []
    for name in _tree_order(design):
        parent, axis = rows_of[name]
        row = np.zeros(2)
        row[axis] += 1.0
        if parent is not None:
            row[rows_of[parent][1]] -= 1.0
        rows.append(row)
    return np.array(rows)


def _f(x: float) -> str:
    return repr(float(x))  # the shortest text that reads back to the same float


def point_body(name: str, pos: tuple[float, float], mass: float) -> str:
    """A joint part as a point mass at ``pos`` (x, y) of its parent body, m (none if
    massless)."""
    if mass <= 0:
        return ""
    p = POINT_INERTIA
    return (
        f'<body name="{name}" pos="{_f(pos[0])} {_f(pos[1])} 0"><inertial pos="0 0 0" '
        f'mass="{_f(mass)}" diaginertia="{p} {p} {p}"/></body>'
    )


def layer_bodies(
    design: ScissorDesign,
    q_ref: np.ndarray,
    link_inertia,
    prefix: str = "",
    tip_mass: float = 0.0,
    tip_child: str = "",
) -> tuple[str, str]:
    """One scissor's bodies (its two base links with their subtrees) and the ``connect``
    constraints that close its chains: the one tree of :func:`mjcf_text` and of each layer
    of :func:`mera.arm.mjcf.arm_mjcf_text`.

    ``link_inertia(m, length)`` gives a link's principal moments (x along the link), kg m²;
    ``prefix`` goes before every name; ``tip_mass`` (kg) is carried at C_n with the tip's
    joint part, and ``tip_child`` is placed inside a_n there."""
    j = design.joints
    n = design.n
    lengths = np.append(design.half_lengths, 0.0)
    children: dict[str | None, list[str]] = {}
    rows = {}
    for row in _links(design):
        rows[row[0]] = row
        children.setdefault(row[1], []).append(row[0])
    rotor = design.motors.rotor_inertia or 0.0

    def body(name: str) -> str:
        _, parent, axis, length, at = rows[name]
        angle = q_ref[axis] - (0.0 if parent is None else q_ref[rows[parent][2]])
        m = design.mass_per_length * length
        ixx, iyy, izz = link_inertia(m, length)
        parts = [
            f'<body name="{prefix}{name}" pos="{_f(at)} 0 0" axisangle="0 0 1 {_f(angle)}">',
            f'<joint name="{prefix}{name}_hinge" type="hinge" axis="0 0 1"'
            + (f' armature="{_f(rotor)}"' if parent is None else "")
            + "/>",
            f'<inertial pos="{_f(length / 2)} 0 0" mass="{_f(m)}" '
            f'diaginertia="{_f(ixx)} {_f(iyy)} {_f(izz)}"/>',
        ]
        k = 0 if parent is None else int(name[1:])
        # the joint part at this link's upper outer hinge (D_k on b_k / base1, E_k on a_k /
        # base2), the crossing pin's part on a_k, the tip's part and the payload on a_n
        if name in ("base1", "base2") or k < n:
            parts.append(point_body(f"{prefix}{name}_outer", (length, 0.0), j.mass_outer))
        if name.startswith("a") and k < n:
            parts.append(point_body(f"{prefix}{name}_center", (lengths[k - 1], 0.0), j.mass_center))
        if name == f"a{n}":
            parts.append(point_body(f"{prefix}{name}_tip", (length, 0.0), j.mass_tip + tip_mass))
            parts.append(tip_child)
        parts += [body(c) for c in children.get(name, [])]
        parts.append("</body>")
        return "".join(parts)

    # the first outer hinges D_0, E_0 carry the base links' parts; tree parts at D_k for
    # k >= 1 sit on b_k, at E_k on a_k: every outer hinge once
    connects = "".join(
        f'<connect body1="{prefix}a{k}" body2="{prefix}b{k}" anchor="{_f(lengths[k - 1])} 0 0" '
        f'solref="{SOLREF}"/>'
        for k in range(1, n + 1)
    )
    return body("base1") + body("base2"), connects


def mjcf_text(design: ScissorDesign, payload: float = 0.0, reference=None) -> str:
    """The MJCF document of a design (module notes)."""
    q_ref = np.asarray(design.contracted_posture if reference is None else reference, float)
    rho_i = design.material.density * design.section.in_plane_second_moment

    def link_inertia(m: float, length: float) -> tuple[float, float, float]:
        # the in-plane section's polar share about the link's axis, the bar about its normals
        izz = m * length**2 / 12 + rho_i * length
        return 2 * rho_i * length, izz, izz

    bodies, connects = layer_bodies(design, q_ref, link_inertia, tip_mass=payload)
    lower, upper = torque_bounds(design.motors, np.array([1.0]))  # driving up, braking down
    limit, braking = sorted([abs(float(lower[0])), abs(float(upper[0]))])  # driving first
    force = (
        f' forcelimited="true" forcerange="{_f(-limit)} {_f(limit)}"'
        if math.isfinite(limit)
        else ""
    )
    note = (
        f"<!-- motor forcerange: the driving bound {limit:.4g} N·m both ways; braking, "
        f"the current limit allows {braking:.4g} N·m, which a forcerange cannot follow "
        "(it depends on the way the motor turns) -->"
        if math.isfinite(limit) and braking > limit
        else ""
    )
    actuators = "".join(
        f'<motor name="motor{i}" joint="base{i}_hinge" gear="1"{force}/>' for i in (1, 2)
    )
    text = (
        f"<mujoco model={quoteattr(design.name)}>"
        f'<compiler angle="radian" autolimits="true"/>'
        f'<option gravity="0 {_f(-GRAVITY)} 0" timestep="0.0005"/>'
        f"<worldbody>{bodies}</worldbody>"
        f"<equality>{connects}</equality><actuator>{note}{actuators}</actuator></mujoco>"
    )
    return minidom.parseString(text).toprettyxml(indent="  ")
