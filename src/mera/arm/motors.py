"""The arm's five motors along a trajectory: torques by the dynamics (:mod:`mera.arm.dynamics`),
the motor checks of :mod:`mera.motors` per motor group, and the time-optimal timing of a planned
path (toppra, one rest-to-rest segment per waypoint pair).

Motor data per group: the table's motor has the arm's ``table.continuous_torque`` and
``max_speed_rpm``; each layer's two motors have the ``[motors]`` of the layer's design, with the
layer's ``continuous_torque`` (if it gives one) and ``max_speed_rpm`` in place of the design's.
Joint accelerations stay within the trajectory's limits (``accel_time_s``,
:func:`mera.arm.trajectory.motor_limits`) in the optimal timing too.
"""

from __future__ import annotations

import numpy as np

from ..design import Motors
from ..motors import MotorRun, check_motors, torque_bounds
from .design import ArmDesign
from .dynamics import ArmDynamics
from .trajectory import Trajectory, motor_limits

#: (group name, its columns of the joint vector)
GROUPS = (("table", (0,)), ("layer1", (1, 2)), ("layer2", (3, 4)))


def motor_groups(arm: ArmDesign) -> dict[str, Motors]:
    """The motor data of each group (module notes)."""
    speed, _ = motor_limits(arm)
    out = {
        "table": Motors(continuous_torque=arm.table.continuous_torque, max_speed=float(speed[0]))
    }
    for k, layer in enumerate(arm.layers, start=1):
        out[f"layer{k}"] = layer.scissor.motors.model_copy(
            update={"continuous_torque": layer.torque_limit, "max_speed": layer.max_speed}
        )
    return out


def _travel(rates: np.ndarray) -> np.ndarray:
    """Each motor's way of travel: its rate, or at rest the last rate it had (a stop at a
    waypoint ends the segment it brakes)."""
    moving = rates != 0
    index = np.where(moving, np.arange(len(rates))[:, None], 0)
    last = np.maximum.accumulate(index, axis=0)
    return np.take_along_axis(rates, last, axis=0)


def arm_motor_runs(
    arm: ArmDesign, traj: Trajectory, payload: float | None = None
) -> dict[str, MotorRun]:
    """The motors of each group along a trajectory (torques by the arm's dynamics)."""
    dyn = ArmDynamics.of(arm, payload)
    torque = dyn.inverse_dynamics(traj.joints, traj.rates, traj.accelerations)
    travel = _travel(traj.rates)
    groups = motor_groups(arm)
    return {
        name: check_motors(
            traj.time,
            traj.joints[:, cols],
            torque[:, cols],
            traj.rates[:, cols],
            groups[name],
            travel=travel[:, cols],
        )
        for name, cols in GROUPS
    }


def dynamics_summary(runs: dict[str, MotorRun]) -> dict:
    """JSON of ``mera arm plan --dynamics``: each group's summary and the overall verdict (the
    first limit crossed in time, naming its group)."""
    first = None
    for name, run in runs.items():
        if run.exceedances and (first is None or run.exceedances[0].time < first[1].time):
            first = (name, run.exceedances[0])
    return {
        "groups": {name: run.to_dict() for name, run in runs.items()},
        "verdict": (
            "within every limit checked" if first is None else f"{first[0]}: {first[1].describe()}"
        ),
        "exceeded": [f"{name}.{key}" for name, run in runs.items() for key in run.exceeded],
    }


def arm_path_dynamics(arm: ArmDesign, payload: float | None = None):
    """The arm's dynamics and motor limits in the form :func:`mera.analysis.timing.time_optimal`
    takes."""
    from ..analysis.timing import PathDynamics

    dyn = ArmDynamics.of(arm, payload)
    groups = motor_groups(arm)
    speed, accel = motor_limits(arm)

    def bounds(qs):
        lower, upper = np.empty(qs.shape), np.empty(qs.shape)
        for name, cols in GROUPS:
            lower[:, cols], upper[:, cols] = torque_bounds(groups[name], qs[:, cols])
        return lower, upper

    return PathDynamics(
        mass_matrix=dyn.mass_matrix,
        bias=dyn.bias,
        static=lambda q, qs: dyn.gravity(q),
        torque_bounds=bounds,
        max_speed=speed,
        acceleration_limit=accel,
    )


def optimal_trajectory(
    arm: ArmDesign, waypoints, payload: float | None = None, gridpoints: int = 200
) -> Trajectory:
    """The fastest motion through the waypoints, stopping at each (as the trapezoids do):
    toppra on every straight segment under the torque, current, speed and acceleration
    limits."""
    from ..analysis.timing import time_optimal

    W = np.asarray(waypoints, dtype=float)
    dyn = arm_path_dynamics(arm, payload)
    times, qs, rates, accels, seg_T = (
        [np.zeros(1)],
        [W[:1]],
        [np.zeros((1, 5))],
        [np.zeros((1, 5))],
        [],
    )
    t0 = 0.0
    for p, q in zip(W[:-1], W[1:], strict=True):
        if np.abs(q - p).max() < 1e-15:
            seg_T.append(0.0)
            continue
        m = time_optimal(dyn, p, q, gridpoints)
        times.append(t0 + m.time[1:])
        qs.append(m.joints[1:])
        rates.append(m.rates[1:])
        accels.append(m.accelerations[1:])
        seg_T.append(m.duration)
        t0 += m.duration
    seg = np.array(seg_T)
    speed, accel = motor_limits(arm)
    return Trajectory(
        time=np.concatenate(times),
        joints=np.concatenate(qs),
        rates=np.concatenate(rates),
        segment_times=seg,
        waypoint_times=np.concatenate([[0.0], np.cumsum(seg)]),
        speed_limit=speed,
        accel_limit=accel,
        accelerations=np.concatenate(accels),
    )
