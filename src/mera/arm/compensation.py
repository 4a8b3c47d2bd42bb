"""The whole arm on deformed layers, and the compensated arm IK (issue 15; docs/arm.md).

Deformed FK (:func:`deformed_tool`), batch first, in the arm plane:

1. each layer's load is the one of the arm statics (:func:`mera.arm.statics.arm_statics`):
   layer 2 carries the tool load (end effector and payload) at its tip pin, layer 1 the total
   weight of what the bracket carries at its tip pin. As in the statics' singularity margins,
   the moments of those loads about the tip pins are not in the deformation models (they
   enter the holding torques only). For the ``mera`` arm reaching (1.2, 0, 1.81) m "down" the
   one on layer 1's tip pin is about -1.2 N m; as the same tilt moment from a force normal to
   layer 1's axis it would move the tool by about 0.5 mm, the size of what the compensation
   cannot correct (tests/test_compensation.py);
2. layer 1 deforms under that force (nonlinear frame, the design's clearance): its tip pin
   moves to C_n1', and the bracket, the carrier of the differential whose side gears are the
   two tip links (mera.arm.design), turns with the mean rotation of the two deformed tip
   links;
3. layer 2 stands on the moved and turned bracket (its base shaft O2' at the mount offset
   along the turned axis, its frame turned alike) and deforms under the tool load, at its
   absolute base-link angles; the end effector turns with the mean rotation of layer 2's tip
   links.

Compensated IK (:func:`compensate_joints`): from rigid IK solutions, Newton per solution on
three planar unknowns, layer 1's two motor angles and a common turn of layer 2's two motors
(its length stays the rigid solution's), so that the deformed tool lands on the rigid
solution's tool point with the rigid solution's approach angle. The table yaw is unchanged.
The Jacobian is a forward difference, all four variants of every solution in one batched
model call per layer. It stops at 1 µm and 1e-6 rad; the promise is 0.1 mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..calibration.compensation import TOLERANCE
from ..design import GRAVITY
from ..kinematics import unit
from .design import ArmDesign
from .kinematics import LIMIT_NAMES, limit_violations, planar_fk
from .statics import scissor_mass_points

_STEP = 1e-6  # rad, forward-difference step
_ANGLE_TOLERANCE = 1e-6  # rad


def _tip_turn(result, ideal_dirs) -> np.ndarray:
    """Mean rotation of the two tip links (deformed against rigid), rad, (B,)."""
    pos = result.positions
    n = pos.D.shape[-2]
    turns = []
    for back, rigid in zip((pos.D[:, n - 1], pos.E[:, n - 1]), ideal_dirs, strict=True):
        chord = pos.C[:, n] - back
        ang = np.arctan2(chord[:, 1], chord[:, 0]) - rigid
        turns.append((ang + np.pi) % (2 * np.pi) - np.pi)
    return 0.5 * (turns[0] + turns[1])


def _deform_layer(design, q1, q2, load, solver):
    from ..deformation.nonlinear import deform_nonlinear

    r = deform_nonlinear(design, q1, q2, load, solver=solver)
    ideal = r.ideal
    n = design.n
    dirs = [
        np.arctan2(*(ideal.C[:, n] - b).T[::-1]) for b in (ideal.D[:, n - 1], ideal.E[:, n - 1])
    ]
    return r, _tip_turn(r, dirs)


@dataclass(frozen=True)
class DeformedArm:
    """The planar tool point (B, 2), m, and approach angle (B,), rad, of the deformed arm;
    ``closed`` (B,): both layers found an equilibrium."""

    tool: np.ndarray
    approach: np.ndarray
    closed: np.ndarray


class _Solvers:
    def __init__(self, arm: ArmDesign):
        from ..deformation.nonlinear import FrameSolver

        self.layer1 = FrameSolver(arm.layer1.scissor)
        self.layer2 = FrameSolver(arm.layer2.scissor)


def deformed_tool(
    arm: ArmDesign, joints, payload: float | None = None, solvers=None
) -> DeformedArm:
    """Deformed FK of the tool in the arm plane for a flat batch of joints (B, 5) (module
    notes). ``payload``: kg at the tool point (default the design's)."""
    q = np.atleast_2d(np.asarray(joints, dtype=float))
    solvers = solvers or _Solvers(arm)
    pl = planar_fk(arm, q)
    d1, d2 = arm.layer1.scissor, arm.layer2.scissor
    m_tool = arm.end_effector.mass + (arm.payload.mass if payload is None else float(payload))
    w_tool = np.zeros((len(q), 2))
    w_tool[:, 1] = -m_tool * GRAVITY
    mass2, _ = scissor_mass_points(d2, pl.Q1, pl.Q2, pl.O2)
    force1 = np.zeros((len(q), 2))
    force1[:, 1] = -(mass2.sum() + arm.mount.mass + m_tool) * GRAVITY
    r1, turn1 = _deform_layer(d1, q[:, 1], q[:, 2], force1, solvers.layer1)
    phi1 = pl.phi1 + turn1
    o2 = r1.positions.tip + arm.mount.offset * unit(phi1)
    frame2 = phi1 + arm.mid_direction - np.pi / 2
    Q1, Q2 = q[:, 3] + frame2, q[:, 4] + frame2
    r2, turn2 = _deform_layer(d2, Q1, Q2, w_tool, solvers.layer2)
    axis = 0.5 * (Q1 + Q2) + turn2
    ee = arm.end_effector
    tool = (
        o2
        + r2.positions.tip
        + ee.offset_axial * unit(axis)
        + ee.offset_normal * unit(axis + np.pi / 2)
    )
    closed = np.asarray(r1.closed) & np.asarray(r2.closed)
    return DeformedArm(
        tool=np.where(closed[:, None], tool, np.nan),
        approach=np.where(closed, axis, np.nan),
        closed=closed,
    )


@dataclass(frozen=True)
class CompensatedArm:
    """Compensated joints (B, 5), rad, for rigid IK solutions ``rigid`` (B, 5).

    ``tool_error``: the deformed tool's distance from the target at the rigid joints (m, NaN
    where they lock); ``residual``: at the compensated ones; ``approach_error``: rad;
    ``status``: ok, locks, outside_limits or not_converged; ``violations``: the limits a
    compensated posture leaves."""

    rigid: np.ndarray
    joints: np.ndarray
    target: np.ndarray  # planar (B, 2)
    tool_error: np.ndarray
    residual: np.ndarray
    approach_error: np.ndarray
    status: np.ndarray
    violations: tuple[tuple[str, ...], ...]
    iterations: int

    def explain(self, i: int) -> str:
        s = self.status[i]
        if s == "outside_limits":
            return "the compensated posture leaves the joint limits: " + "; ".join(
                self.violations[i]
            )
        if s == "locks":
            return "the compensated posture locks: a layer's deformed frame has no equilibrium"
        if s == "not_converged":
            return (
                f"the compensated IK did not converge (tool still "
                f"{self.residual[i] * 1e3:.3g} mm off)"
            )
        return "ok"


def _unknowns_to_joints(base: np.ndarray, x: np.ndarray) -> np.ndarray:
    j = base.copy()
    j[:, 1], j[:, 2] = x[:, 0], x[:, 1]
    shift = x[:, 2] - 0.5 * (base[:, 3] + base[:, 4])
    j[:, 3], j[:, 4] = base[:, 3] + shift, base[:, 4] + shift
    return j


def compensate_joints(
    arm: ArmDesign,
    rigid_joints,
    payload: float | None = None,
    tolerance: float = TOLERANCE,
    max_iterations: int = 12,
) -> CompensatedArm:
    """Compensated joints for rigid IK solutions (B, 5) (module notes)."""
    base = np.atleast_2d(np.asarray(rigid_joints, dtype=float))
    B = len(base)
    solvers = _Solvers(arm)
    pl = planar_fk(arm, base)
    target, approach = pl.tool, pl.phi2
    x = np.stack([base[:, 1], base[:, 2], 0.5 * (base[:, 3] + base[:, 4])], axis=-1)

    def miss(rows, xs):
        """Deformed tool minus target, and approach error, (len(xs), 3); ``xs`` holds
        ``len(xs) // len(rows)`` variants of the solutions ``rows``, one model call."""
        reps = len(xs) // len(rows)
        d = deformed_tool(
            arm, _unknowns_to_joints(np.tile(base[rows], (reps, 1)), xs), payload, solvers
        )
        return np.concatenate(
            [
                d.tool - np.tile(target[rows], (reps, 1)),
                (d.approach - np.tile(approach[rows], reps))[:, None],
            ],
            axis=1,
        )

    def converged(g):
        return (np.linalg.norm(g[:, :2], axis=1) < tolerance) & (np.abs(g[:, 2]) < _ANGLE_TOLERANCE)

    everyone = np.arange(B)
    g = miss(everyone, x)
    rigid_error = np.linalg.norm(g[:, :2], axis=1)
    alive = np.isfinite(g).all(axis=1)
    done = alive & converged(g)
    iterations = 0
    for _ in range(max_iterations):
        idx = np.flatnonzero(alive & ~done)
        if len(idx) == 0:
            break
        iterations += 1
        k = len(idx)
        # the solution and its three forward-difference variants in one batched call
        gg = miss(idx, np.concatenate([x[idx]] + [x[idx] + _STEP * np.eye(3)[c] for c in range(3)]))
        g0, gk = gg[:k], gg[k:].reshape(3, k, 3)
        J = np.stack([(gk[c] - g0) / _STEP for c in range(3)], axis=-1)  # (k, 3, 3)
        ok = np.isfinite(J).all(axis=(1, 2)) & np.isfinite(g0).all(axis=1)
        with np.errstate(all="ignore"):
            step = -np.linalg.solve(
                np.where(ok[:, None, None], J, np.eye(3)), np.where(ok[:, None], g0, 0.0)[..., None]
            )[..., 0]
        step = np.clip(np.where(np.isfinite(step), step, 0.0), -0.1, 0.1)
        trial = x[idx] + step
        g_new = miss(idx, trial)
        good = ok & np.isfinite(g_new).all(axis=1)
        x[idx[good]], g[idx[good]] = trial[good], g_new[good]
        alive[idx[~good]] = False
        done |= alive & converged(g)
    joints = _unknowns_to_joints(base, x)
    flags = limit_violations(arm, joints)
    violations = tuple(
        tuple(n for n, bad in zip(LIMIT_NAMES, row, strict=True) if bad) for row in flags
    )
    status = np.where(done, "ok", np.where(alive, "not_converged", "locks")).astype(object)
    status[done & flags.any(axis=1)] = "outside_limits"
    residual = np.where(alive | done, np.linalg.norm(g[:, :2], axis=1), np.nan)
    return CompensatedArm(
        rigid=base,
        joints=joints,
        target=target,
        tool_error=rigid_error,
        residual=residual,
        approach_error=np.abs(g[:, 2]),
        status=status,
        violations=violations,
        iterations=iterations,
    )
