"""The whole arm as one deformable structure (issue 24, item 1; docs/arm.md).

Both layers, the bracket with its differential, the tool and the payload in one equilibrium,
on top of the scissor frames of :mod:`mera.deformation.nonlinear` (one
:class:`~mera.deformation.nonlinear.FrameSolver` per layer, each with its own clearance):

* the bracket is a rigid body on layer 1's tip pin C_n, the carrier of a differential whose
  side gears are layer 1's two tip links (mera.arm.design): it turns at the mean of the two tip
  links' rotations *at C_n* (their nodes' rotation there: a tip link that bends under the
  moment turns its gear with its end, not its chord), and it hands layer 1 the weight F of
  everything it carries through the pin and their moment M about the deformed C_n through the
  differential, M/2 to each tip link (the third column of the frame's tip load,
  :meth:`FrameSolver.external`);
* layer 2 stands on the bracket: its shaft O2 at ``mount.offset`` along the turned bracket, its
  frame turned alike, its motors held; it carries the tool load at its tip pin and its moment
  about its deformed tip pin through the tool's differential, the same way;
* the coupling is solved by fixed-point iteration: layer 1 under (F, M), then layer 2 on the
  bracket that layer 1's deformation placed, then M again from the deformed positions of every
  mass it carries (layer 2's nodes, the bracket's mass at O2, the tool point), until M and the
  tool moment change by less than :data:`MOMENT_TOLERANCE` (a few rounds: a millimetre of
  sag moves M by millinewton-metres). At the fixed point every part is in equilibrium under
  the loads the others put on it: the equilibrium of the whole arm.

Each layer's margin to the lock is 180 deg minus the largest opening angle of its deformed
frame, every segment counted (the tip links too); a layer without a stable equilibrium, or
with a segment at 180 deg, locks (margin 0, the arm not closed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design import GRAVITY
from ..kinematics import unit
from ..vectors import cross2
from .design import ArmDesign
from .kinematics import planar_fk

#: The iteration stops when the moments on both tip pins change by less than this, N m.
MOMENT_TOLERANCE = 1e-9
#: At most this many rounds of the fixed point (it settles in 3-5).
MAX_ROUNDS = 12
#: The time step of the Taylor steps that take the rigid arm's accelerations, s.
TAYLOR_STEP = 1e-3


class ArmSolvers:
    """One frame solver per layer (set-up data only: shareable, reusable across calls)."""

    def __init__(self, arm: ArmDesign, elements_per_half: int = 1):
        from ..deformation.nonlinear import FrameSolver

        self.layer1 = FrameSolver(arm.layer1.scissor, elements_per_half)
        self.layer2 = FrameSolver(arm.layer2.scissor, elements_per_half)


@dataclass(frozen=True)
class ArmEquilibrium:
    """The deformed arm for a flat batch of joints (B), in the arm plane relative to O1.

    Attributes
    ----------
    tool : numpy.ndarray, shape (B, 2)
        The deformed tool point, m (NaN where the arm is not closed).
    approach : numpy.ndarray, shape (B,)
        The deformed approach angle (the tool carrier's), rad.
    tip1, o2 : numpy.ndarray, shape (B, 2)
        Layer 1's deformed tip pin and layer 2's shaft, m.
    bracket_turn, tool_turn : numpy.ndarray, shape (B,)
        The two differentials' carriers turned from the rigid posture, rad.
    force1 : numpy.ndarray, shape (B, 2)
        The bracket's force on layer 1's tip pin, N.
    moment1, moment2 : numpy.ndarray, shape (B,)
        The moments about layer 1's and layer 2's tip pins carried by the differentials, N m.
    margin : numpy.ndarray, shape (B, 2)
        Each layer's margin to the lock, rad (module notes; 0 where it locks).
    holding_torque : numpy.ndarray, shape (B, 4)
        The four scissor motors' torques on the deformed frames, N m.
    closed : numpy.ndarray of bool, shape (B,)
        Both layers found a stable equilibrium short of 180 deg.
    nodes1, nodes2 : numpy.ndarray, shape (B, N_k, 2)
        Every node of each layer's deformed frame, m, relative to O1.
    rounds : int
        Rounds of the fixed point.
    solution1, solution2 : mera.deformation.nonlinear.FrameSolution
        Each layer's frame solution (layer 2's in its own frame at its deformed absolute
        angles, relative to O2).
    """

    tool: np.ndarray
    approach: np.ndarray
    tip1: np.ndarray
    o2: np.ndarray
    bracket_turn: np.ndarray
    tool_turn: np.ndarray
    force1: np.ndarray
    moment1: np.ndarray
    moment2: np.ndarray
    margin: np.ndarray
    holding_torque: np.ndarray
    closed: np.ndarray
    nodes1: np.ndarray
    nodes2: np.ndarray
    rounds: int
    solution1: object = None
    solution2: object = None


def _nodal(solver, forces: np.ndarray) -> np.ndarray:
    """Nodal forces (B, N, 2) as the frame's load vector (B, 3N), no moments, N."""
    out = np.zeros(forces.shape[:2] + (3,))
    out[..., :2] = forces
    return out.reshape(len(forces), -1)


def _moment_about(centre, nodes, node_force, mount, mount_force, tool, tool_force):
    """The moment about ``centre`` (B, 2) of the forces layer 2's nodes, the bracket's mass
    and the tool point carry, N m (CCW positive)."""
    return (
        cross2(nodes - centre[:, None, :], node_force).sum(axis=-1)
        + cross2(mount - centre, mount_force)
        + cross2(tool - centre, tool_force)
    )


def _layer_state(solver, sol):
    """(nodes (B, N, 2), tip pin (B, 2), carrier turn (B,), margin (B,), closed (B,)) of a
    layer's frame solution."""
    from ..deformation.nonlinear import opening_angles

    frame = solver.frame
    B = len(sol.u)
    U = sol.u.reshape(B, -1, 3)
    nodes = sol.X + U[..., :2]
    tip_nodes = frame.pins[frame.pin_names.index(f"C{solver.design.n}")]
    turn = 0.5 * (U[:, tip_nodes[0], 2] + U[:, tip_nodes[1], 2])
    with np.errstate(invalid="ignore"):
        opening = opening_angles(frame, nodes).max(axis=1)
    closed = sol.converged & (opening < np.pi)
    margin = np.where(closed, np.pi - opening, 0.0)
    # the tip pin's centre: the midpoint of the two tip links' holes (docs/conventions.md)
    tip = 0.5 * (nodes[:, frame.tip_nodes[0]] + nodes[:, frame.tip_nodes[1]])
    return nodes, tip, turn, margin, closed


def _placed(state, rigid_tip):
    """Layer 1's tip pin and bracket turn; where layer 1 has no equilibrium, the rigid ones
    (so that layer 2 is still placed, and its own margin found, on the rigid bracket)."""
    _, tip, turn, _, closed = state
    return np.where(closed[:, None], tip, rigid_tip), np.where(closed, turn, 0.0)


@dataclass(frozen=True)
class ArmInertia:
    """The rigid arm's accelerations along a motion, for the d'Alembert loads of
    :func:`arm_equilibrium` (batch B, the arm plane, m/s^2).

    ``nodes1`` (B, N1, 2) and ``nodes2`` (B, N2, 2): every node of each layer's frame;
    ``mount`` (B, 2): the bracket's mass at O2; ``tool`` (B, 2): the tool point. The yaw turns
    the arm plane about the vertical: its out-of-plane inertia has no place in the planar
    frames, and its centripetal part is left out too (an assumption, docs/dynamics.md).
    """

    nodes1: np.ndarray
    nodes2: np.ndarray
    mount: np.ndarray
    tool: np.ndarray


def _rigid_points(arm: ArmDesign, q, solvers: ArmSolvers):
    """Every moving mass point of the rigid arm in its plane, relative to O1, m: (layer 1's
    nodes (B, N1, 2), layer 2's (B, N2, 2), O2 (B, 2), the tool point (B, 2))."""
    pl = planar_fk(arm, q)
    n1 = solvers.layer1.frame.positions(q[:, 1], q[:, 2])
    n2 = pl.O2[:, None, :] + solvers.layer2.frame.positions(pl.Q1, pl.Q2)
    return n1, n2, pl.O2, pl.tool


def arm_inertia(
    arm: ArmDesign, joints, rates, accelerations, solvers: ArmSolvers | None = None
) -> ArmInertia:
    """The rigid arm's point accelerations at joints q with rates q' and accelerations q''.

    Each point x(q) accelerates as ``J q'' + q'^T H q'``. That is taken without a Jacobian,
    by the symmetric Taylor steps ``d = +-q' h + q'' h^2 / 2`` of the joints:
    ``(x(q + d+) + x(q + d-) - 2 x(q)) / h^2``, exact to O(h^2) (``h`` = 1 ms: a joint at
    2 rad/s moves 2 mrad, the error is of order 1e-6 of the acceleration).

    Parameters
    ----------
    arm : ArmDesign
        The arm.
    joints, rates, accelerations : array_like, shape (B, 5)
        rad, rad/s, rad/s^2.
    solvers : ArmSolvers, optional
        The layers' frame solvers (their node layout).

    Returns
    -------
    ArmInertia

    Examples
    --------
    At rest with no joint acceleration nothing accelerates:

    >>> import numpy as np
    >>> from mera.arm.design import resolve_arm
    >>> from mera.arm.structure import arm_inertia
    >>> arm = resolve_arm("mera")
    >>> q = [[arm.stowed_joints[k] for k in ("yaw", "l1q1", "l1q2", "l2q1", "l2q2")]]
    >>> float(np.abs(arm_inertia(arm, q, np.zeros((1, 5)), np.zeros((1, 5))).tool).max())
    0.0
    """
    solvers = solvers or ArmSolvers(arm)
    q = np.atleast_2d(np.asarray(joints, dtype=float))
    v = np.atleast_2d(np.asarray(rates, dtype=float))
    a = np.atleast_2d(np.asarray(accelerations, dtype=float))
    h = TAYLOR_STEP
    plus = _rigid_points(arm, q + v * h + 0.5 * a * h * h, solvers)
    minus = _rigid_points(arm, q - v * h + 0.5 * a * h * h, solvers)
    here = _rigid_points(arm, q, solvers)
    acc = [(p + m - 2 * x) / (h * h) for p, m, x in zip(plus, minus, here, strict=True)]
    return ArmInertia(nodes1=acc[0], nodes2=acc[1], mount=acc[2], tool=acc[3])


def arm_equilibrium(
    arm: ArmDesign,
    joints,
    payload: float | None = None,
    solvers: ArmSolvers | None = None,
    inertia: ArmInertia | None = None,
) -> ArmEquilibrium:
    """The whole arm's deformed equilibrium for a flat batch of joints (B, 5) (module notes).

    Parameters
    ----------
    arm : ArmDesign
        The arm.
    joints : array_like, shape (B, 5) or (5,)
        Joints, rad.
    payload : float, optional
        kg at the tool point (default the arm's).
    solvers : ArmSolvers, optional
        The layers' frame solvers to reuse.
    inertia : ArmInertia, optional
        The rigid arm's accelerations along a motion (:func:`arm_inertia`): every mass then
        carries its d'Alembert load ``-m a`` beside its weight (each layer's nodes in its
        frame, the bracket, the tool and payload through the tip pins), quasi-statically.

    Returns
    -------
    ArmEquilibrium

    Examples
    --------
    The stowed posture: layer 1 carries 9.27 N and the moment of what hangs off its axis:

    >>> import numpy as np
    >>> from mera.arm.design import resolve_arm
    >>> from mera.arm.structure import arm_equilibrium
    >>> arm = resolve_arm("mera")
    >>> stowed = [arm.stowed_joints[k] for k in ("yaw", "l1q1", "l1q2", "l2q1", "l2q2")]
    >>> eq = arm_equilibrium(arm, stowed)
    >>> bool(eq.closed[0]), round(float(-eq.force1[0, 1]), 2), eq.rounds <= 6
    (True, 9.27, True)
    """
    from .statics import scissor_mass_points

    q = np.atleast_2d(np.asarray(joints, dtype=float))
    B = len(q)
    solvers = solvers or ArmSolvers(arm)
    s1, s2 = solvers.layer1, solvers.layer2
    d1, d2 = arm.layer1.scissor, arm.layer2.scissor
    pl = planar_fk(arm, q)
    ee = arm.end_effector
    m_tool = ee.mass + (arm.payload.mass if payload is None else float(payload))
    mass2, _ = scissor_mass_points(d2, pl.Q1, pl.Q2, pl.O2)
    carried = float(mass2.sum()) + arm.mount.mass + m_tool
    force1 = np.zeros((B, 2))
    force1[:, 1] = -carried * GRAVITY
    w_tool = np.zeros((B, 2))
    w_tool[:, 1] = -m_tool * GRAVITY
    weights2 = s2.frame.weights  # (N2,) N, layer 2's nodes (links and joint parts)
    # every carried mass's force beside its weight: its d'Alembert load -m a (none at rest)
    node_force2 = np.zeros((B, len(weights2), 2))
    node_force2[..., 1] = -weights2
    mount_force = np.zeros((B, 2))
    mount_force[:, 1] = -arm.mount.mass * GRAVITY
    extra1 = extra2 = None
    if inertia is not None:
        masses2 = weights2 / GRAVITY
        node_force2 -= masses2[None, :, None] * inertia.nodes2
        mount_force = mount_force - arm.mount.mass * inertia.mount
        w_tool = w_tool - m_tool * inertia.tool
        force1 = node_force2.sum(axis=1) + mount_force + w_tool
        extra1 = _nodal(s1, -(s1.frame.weights / GRAVITY)[None, :, None] * inertia.nodes1)
        extra2 = _nodal(s2, -masses2[None, :, None] * inertia.nodes2)

    def tool_point(tip2, axis):
        return tip2 + ee.offset_axial * unit(axis) + ee.offset_normal * unit(axis + np.pi / 2)

    # the rigid arm's moments to start from (mera.arm.statics)
    moment2 = cross2(pl.tool - pl.tip2, w_tool)
    moment1 = np.zeros(B)
    rounds = 0
    state1 = state2 = sol1 = sol2 = None
    for rounds in range(1, MAX_ROUNDS + 1):
        load1 = np.concatenate([force1, moment1[:, None]], axis=1)
        if rounds == 1 and inertia is None:  # the rigid moment about C_n1 of all it carries
            _, pos2 = scissor_mass_points(d2, pl.Q1, pl.Q2, pl.O2)
            dx = pos2[..., 0] - pl.tip1[:, None, 0]
            moment1 = -GRAVITY * (
                (mass2 * dx).sum(axis=-1)
                + arm.mount.mass * (pl.O2[:, 0] - pl.tip1[:, 0])
                + m_tool * (pl.tool[:, 0] - pl.tip1[:, 0])
            )
            load1[:, 2] = moment1
        elif rounds == 1:  # the same, of every carried force (weights and inertia)
            rigid2 = pl.O2[:, None, :] + s2.frame.positions(pl.Q1, pl.Q2)
            moment1 = _moment_about(
                pl.tip1, rigid2, node_force2, pl.O2, mount_force, pl.tool, w_tool
            )
            load1[:, 2] = moment1
        # from the second round on each layer starts from its last equilibrium: the loads
        # changed by millinewton-metres, so Newton needs a step or two, not the 5-8 from
        # the rigid statics (the same equilibrium to the Newton tolerance)
        start1 = None if sol1 is None else sol1.u
        sol1 = s1.solve(q[:, 1], q[:, 2], load1, d1.joints.clearance, extra=extra1, initial=start1)
        state1 = _layer_state(s1, sol1)
        tip1, turn1 = _placed(state1, pl.tip1)
        phi1 = pl.phi1 + turn1
        o2 = tip1 + arm.mount.offset * unit(phi1)
        frame2 = phi1 + arm.mid_direction - np.pi / 2
        Q1, Q2 = q[:, 3] + frame2, q[:, 4] + frame2
        load2 = np.concatenate([w_tool, moment2[:, None]], axis=1)
        start2 = None if sol2 is None else sol2.u
        sol2 = s2.solve(Q1, Q2, load2, d2.joints.clearance, extra=extra2, initial=start2)
        state2 = _layer_state(s2, sol2)
        nodes2, tip2, turn2, _, _ = state2
        axis2 = 0.5 * (Q1 + Q2) + turn2
        tool = tool_point(o2 + tip2, axis2)
        new2 = cross2(tool - (o2 + tip2), w_tool)
        if inertia is None:
            x2 = o2[:, None, 0] + nodes2[..., 0]
            new1 = -(
                (weights2 * (x2 - tip1[:, None, 0])).sum(axis=-1)
                + arm.mount.mass * GRAVITY * (o2[:, 0] - tip1[:, 0])
                + m_tool * GRAVITY * (tool[:, 0] - tip1[:, 0])
            )
        else:
            new1 = _moment_about(
                tip1, o2[:, None, :] + nodes2, node_force2, o2, mount_force, tool, w_tool
            )
        # a row without an equilibrium keeps its moments (its layers are reported locked)
        new1 = np.where(np.isfinite(new1), new1, moment1)
        new2 = np.where(np.isfinite(new2), new2, moment2)
        change = np.maximum(np.abs(new1 - moment1), np.abs(new2 - moment2))
        moment1, moment2 = new1, new2
        if not np.any(change > MOMENT_TOLERANCE):
            break
    assert state1 is not None and state2 is not None and sol1 is not None and sol2 is not None
    nodes1, _, _, margin1, closed1 = state1
    tip1, turn1 = _placed(state1, pl.tip1)
    nodes2, tip2, turn2, margin2, closed2 = state2
    closed = closed1 & closed2
    phi1 = pl.phi1 + turn1
    o2 = tip1 + arm.mount.offset * unit(phi1)
    frame2 = phi1 + arm.mid_direction - np.pi / 2
    axis2 = 0.5 * (q[:, 3] + q[:, 4]) + frame2 + turn2
    tool = tool_point(o2 + tip2, axis2)
    return ArmEquilibrium(
        tool=np.where(closed[:, None], tool, np.nan),
        approach=np.where(closed, axis2, np.nan),
        tip1=tip1,
        o2=o2,
        bracket_turn=turn1,
        tool_turn=turn2,
        force1=force1,
        moment1=moment1,
        moment2=moment2,
        margin=np.stack([margin1, margin2], axis=1),
        holding_torque=np.concatenate([sol1.holding_torque, sol2.holding_torque], axis=1),
        closed=closed,
        nodes1=nodes1,
        nodes2=o2[:, None, :] + nodes2,
        rounds=rounds,
        solution1=sol1,
        solution2=sol2,
    )
