"""Independent reference routes for the arm tests: geometry and potential energy from the
closed forms of docs/conventions.md, written without mera.arm (uniform links only)."""

from __future__ import annotations

import math

import numpy as np

G = 9.80665


def u(a):
    return np.array([math.cos(a), math.sin(a)])


def scissor_points(n, half_length, q1, q2, origin):
    """D_k, E_k (k = 0..n-1), C_k (k = 0..n) of a uniform scissor, docs/conventions.md formulas."""
    u1, u2 = u(q1), u(q2)
    D = [origin + (k + 1) * half_length * u1 + k * half_length * u2 for k in range(n)]
    E = [origin + k * half_length * u1 + (k + 1) * half_length * u2 for k in range(n)]
    C = [origin + k * half_length * (u1 + u2) for k in range(n + 1)]
    return D, E, C


def planar(arm, q):
    """(layer-1 points, layer-2 points, O2, tip2, tool, phi2) in the arm plane, relative to O1."""
    d1, d2 = arm.layer1.scissor, arm.layer2.scissor
    n1, l1 = d1.n, float(d1.half_lengths[0])
    n2, l2 = d2.n, float(d2.half_lengths[0])
    phi1 = 0.5 * (q[1] + q[2])
    rho1 = 2 * n1 * l1 * math.cos(0.5 * (q[2] - q[1]))
    O2 = (rho1 + arm.mount.offset) * u(phi1)
    base2 = phi1 + math.radians(arm.mount.mid_direction_deg) - math.pi / 2
    Q1, Q2 = q[3] + base2, q[4] + base2
    p1 = scissor_points(n1, l1, q[1], q[2], np.zeros(2))
    p2 = scissor_points(n2, l2, Q1, Q2, O2)
    phi2 = 0.5 * (Q1 + Q2)
    tip2 = p2[2][-1]
    ee = arm.end_effector
    tool = tip2 + ee.offset_axial * u(phi2) + ee.offset_normal * u(phi2 + math.pi / 2)
    return p1, p2, O2, tip2, tool, phi2


def world(arm, q, p2d, pose=(0.0, 0.0, 0.0)):
    """A planar point (relative to O1) in the world for yaw q[0] and the vehicle pose."""
    x, y, heading = pose
    t = arm.table
    ax = x + math.cos(heading) * t.offset_x - math.sin(heading) * t.offset_y
    ay = y + math.sin(heading) * t.offset_x + math.cos(heading) * t.offset_y
    psi = heading + q[0]
    return np.array(
        [ax + p2d[0] * math.cos(psi), ay + p2d[0] * math.sin(psi), t.shaft_height + p2d[1]]
    )


def tool_and_approach(arm, q, pose=(0.0, 0.0, 0.0)):
    _, _, _, _, tool, phi2 = planar(arm, q)
    psi = pose[2] + q[0]
    a = np.array([math.cos(phi2) * math.cos(psi), math.cos(phi2) * math.sin(psi), math.sin(phi2)])
    return world(arm, q, tool, pose), a


def _scissor_energy(design, pts):
    """Potential energy (J, heights from O1) of one scissor: uniform links and joint parts."""
    D, E, C = pts
    n = design.n
    mpl = design.mass_per_length
    links = [(C[0], D[0]), (C[0], E[0])]
    for k in range(1, n + 1):
        links.append((D[k - 1], E[k] if k < n else C[n]))
        links.append((E[k - 1], D[k] if k < n else C[n]))
    pe = 0.0
    for a, b in links:
        pe += mpl * float(np.linalg.norm(b - a)) * G * 0.5 * (a[1] + b[1])
    j = design.joints
    pe += sum(j.mass_outer * G * p[1] for p in D + E)
    pe += sum(j.mass_center * G * p[1] for p in C[1:n])
    pe += j.mass_tip * G * C[n][1]
    return pe


def potential_energy(arm, q, payload=None):
    """Whole arm's potential energy (J) as a function of the joints (rad)."""
    p1, p2, O2, _, tool, _ = planar(arm, q)
    m_tool = arm.end_effector.mass + (arm.payload.mass if payload is None else payload)
    return (
        _scissor_energy(arm.layer1.scissor, p1)
        + _scissor_energy(arm.layer2.scissor, p2)
        + arm.mount.mass * G * O2[1]
        + m_tool * G * tool[1]
    )
