"""The two base-link motors along a motion: torque, speed, current, power and the checks.

Motor model (``[motors]`` of the design; every key optional, the check of a missing one is
skipped and named in ``not_checked``):

* torque and speed are at the gearbox's output (the base link): ``tau`` N m, ``omega`` rad/s;
* current ``i = tau / (k_t N eta)`` while the motor drives (``tau omega >= 0``, holding
  included) and ``i = tau eta / (k_t N)`` while the load drives it back (braking: the gear's
  losses then help), ``k_t`` the torque constant at the motor shaft, ``N`` the gear ratio
  (1 if absent: ``k_t`` is then at the output), ``eta`` the gear efficiency (1 if absent);
* the drive's ``current_limit`` bounds ``|i|``; ``peak_torque`` bounds ``|tau|`` at every
  instant; ``continuous_torque`` bounds the RMS torque over the motion; ``max_speed`` bounds
  ``|omega|``;
* energy: what the motors put into their gearboxes, ``sum_i int max(tau_i omega_i, 0) / eta``
  (no regeneration while braking); ``work_j`` is the net work at the outputs.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .design import Motors

#: The checks in the order the report lists them: (key, what is bounded, unit).
LIMITS = (
    ("peak_torque", "torque", "N·m"),
    ("max_speed", "speed", "rad/s"),
    ("current_limit", "current", "A"),
    ("continuous_torque", "RMS torque", "N·m"),
)


def gear(motors: Motors) -> tuple[float, float]:
    """Gear ratio and efficiency of the motors, 1 for each one the design does not give.

    Parameters
    ----------
    motors : mera.design.Motors
        The design's ``[motors]`` table.

    Returns
    -------
    ratio : float
        N, motor turns per output turn (the torque multiplier).
    efficiency : float
        eta, 0 < eta <= 1.

    Examples
    --------
    >>> from mera.design import Motors
    >>> from mera.motors import gear
    >>> gear(Motors(gear_ratio=100.0)), gear(Motors())
    ((100.0, 1.0), (1.0, 1.0))
    """
    return (motors.gear_ratio or 1.0), (motors.efficiency or 1.0)


def motor_current(motors: Motors, torque, direction) -> np.ndarray | None:
    """Signed motor current for output torques, or None without a torque constant.

    ``i = tau / (k_t N eta)`` while the motor drives (``tau direction >= 0``) and
    ``i = tau eta / (k_t N)`` while it brakes (module notes).

    Parameters
    ----------
    motors : mera.design.Motors
        The design's ``[motors]`` table.
    torque : array_like, shape (...)
        Output torque tau, N m.
    direction : array_like, shape (...)
        The way each motor turns: its speed, or the way it is about to turn where it is at
        rest.

    Returns
    -------
    numpy.ndarray or None
        Current, A, shape of the broadcast inputs; None when ``torque_constant`` is missing.

    Examples
    --------
    The prototype's assumed drive (k_t = 0.04 N m/A, 100:1, eta = 0.75) at its rated 22 N m:
    22 / (0.04 x 100 x 0.75) = 7.33 A driving, 22 x 0.75 / 4 = 4.125 A braking:

    >>> from mera.design import resolve_design
    >>> from mera.motors import motor_current
    >>> m = resolve_design("iros2019").motors
    >>> round(float(motor_current(m, 22.0, 1.0)), 4), round(float(motor_current(m, 22.0, -1.0)), 4)
    (7.3333, 4.125)
    """
    if motors.torque_constant is None:
        return None
    ratio, eta = gear(motors)
    tau = np.asarray(torque, dtype=float)
    at_shaft = tau / (motors.torque_constant * ratio)
    driving = tau * np.asarray(direction, dtype=float) >= 0
    return np.where(driving, at_shaft / eta, at_shaft * eta)


def torque_bounds(motors: Motors, direction) -> tuple[np.ndarray, np.ndarray]:
    """The output torque range allowed by ``peak_torque`` and ``current_limit``.

    Parameters
    ----------
    motors : mera.design.Motors
        The design's ``[motors]`` table.
    direction : array_like, shape (...)
        The way each motor turns (its sign matters; 0 for a motor at rest, which gets the
        driving bound both ways).

    Returns
    -------
    lower : numpy.ndarray, shape (...)
        Lowest output torque, N m; -inf where no limit is given.
    upper : numpy.ndarray, shape (...)
        Highest output torque, N m; +inf where no limit is given.

    Examples
    --------
    Turning forwards, the current limit (7.33 A x 0.04 x 100 x 0.75 = 21.99 N m) bounds the
    driving torque, the peak torque (44 N m) the braking one only through the current
    (7.33 x 4 / 0.75 = 39.09 N m):

    >>> from mera.design import resolve_design
    >>> from mera.motors import torque_bounds
    >>> lower, upper = torque_bounds(resolve_design("iros2019").motors, 1.0)
    >>> round(float(lower), 2), round(float(upper), 2)
    (-39.09, 21.99)
    """
    d = np.sign(np.asarray(direction, dtype=float))
    upper = np.full(d.shape, np.inf)
    lower = np.full(d.shape, -np.inf)
    if motors.current_limit is not None and motors.torque_constant is not None:
        ratio, eta = gear(motors)
        at_output = motors.current_limit * motors.torque_constant * ratio
        driving, braking = at_output * eta, at_output / eta
        upper = np.where(d < 0, braking, driving)
        lower = np.where(d > 0, -braking, -driving)
    if motors.peak_torque is not None:
        upper = np.minimum(upper, motors.peak_torque)
        lower = np.maximum(lower, -motors.peak_torque)
    return lower, upper


def missing_checks(motors: Motors) -> list[str]:
    """One sentence per check the motor data cannot support.

    Parameters
    ----------
    motors : mera.design.Motors
        The design's ``[motors]`` table.

    Returns
    -------
    list of str
        Empty when every check is possible.

    Examples
    --------
    >>> from mera.design import Motors
    >>> from mera.motors import missing_checks
    >>> missing_checks(Motors(peak_torque=10.0, max_speed=1.0, continuous_torque=5.0))
    ['no torque_constant: current not checked']
    """
    out = []
    if motors.peak_torque is None:
        out.append("no peak_torque: instantaneous torque not checked")
    if motors.max_speed is None:
        out.append("no max_speed: speed not checked")
    if motors.torque_constant is None:
        out.append("no torque_constant: current not checked")
    elif motors.current_limit is None:
        out.append("no current_limit: current not checked")
    if motors.continuous_torque is None:
        out.append("no continuous_torque: RMS torque not checked")
    if motors.gear_ratio is None and motors.torque_constant is not None:
        out.append("no gear_ratio: torque_constant taken at the output")
    if motors.efficiency is None and motors.torque_constant is not None:
        out.append("no efficiency: a lossless gear assumed")
    return out


def _integral(values: np.ndarray, time: np.ndarray) -> np.ndarray:
    """Trapezoidal integral over the first axis."""
    if len(time) < 2:
        return np.zeros(values.shape[1:])
    dt = np.diff(time)
    return np.tensordot(dt, 0.5 * (values[1:] + values[:-1]), axes=(0, 0))


@dataclass(frozen=True)
class Exceedance:
    """The first instant a motor limit is crossed.

    Attributes
    ----------
    limit : str
        The ``[motors]`` key (one of :data:`LIMITS`).
    motor : int
        1 or 2.
    time : float
        s from the start of the motion.
    value, bound : float
        The value reached and the limit, in the limit's unit.

    Examples
    --------
    >>> from mera.motors import Exceedance
    >>> print(Exceedance("peak_torque", 1, 0.5, 50.0, 44.0).describe())
    peak_torque exceeded: motor 1 torque 50 N·m > 44 N·m at t = 0.500 s
    """

    limit: str
    motor: int
    time: float
    value: float
    bound: float

    def describe(self) -> str:
        """One line: the limit, the motor, value and bound with units, and the time."""
        what, unit = next((w, u) for k, w, u in LIMITS if k == self.limit)
        return (
            f"{self.limit} exceeded: motor {self.motor} {what} {self.value:.4g} {unit} > "
            f"{self.bound:.4g} {unit} at t = {self.time:.3f} s"
        )


@dataclass(frozen=True)
class MotorRun:
    """The two motors along a sampled motion (N samples), SI units, and the checks.

    Built by :func:`check_motors`. Attributes are arrays over the samples: ``time`` (N,) s;
    ``joints`` (N, 2) rad; ``torque`` (N, 2) N m and ``speed`` (N, 2) rad/s at the output;
    ``current`` (N, 2) A (None without a torque constant); ``power`` (N, 2) W;
    ``direction`` (N, 2), the way each motor turns. ``exceedances`` lists the limits crossed in
    time order, ``not_checked`` the checks the data cannot support, and ``fine`` is the same
    motion sampled finely for the integrals (or None).

    Examples
    --------
    A constant torque's RMS is that torque:

    >>> import numpy as np
    >>> from mera.design import Motors
    >>> from mera.motors import check_motors
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> run = check_motors(t, np.zeros((11, 2)), np.full((11, 2), 3.0), np.ones((11, 2)),
    ...                    Motors())
    >>> run.duration, [round(float(r), 6) for r in run.rms_torque], round(run.work, 6)
    (1.0, [3.0, 3.0], 6.0)
    """

    time: np.ndarray  # (N,), s
    joints: np.ndarray  # (N, 2), rad
    torque: np.ndarray  # (N, 2), N m at the output
    speed: np.ndarray  # (N, 2), rad/s at the output
    current: np.ndarray | None  # (N, 2), A, None without a torque constant
    power: np.ndarray  # (N, 2), W at the output (tau omega)
    direction: np.ndarray  # (N, 2): the way each motor turns (decides driving or braking)
    motors: Motors
    exceedances: tuple[Exceedance, ...] = field(default=())  # in time order
    not_checked: tuple[str, ...] = field(default=())
    #: the same motion sampled finely, for the integrals (RMS torque, energy, work), where
    #: these samples are coarse (toppra's gridpoints); None: these samples serve for all
    fine: MotorRun | None = None

    @property
    def duration(self) -> float:
        """Length of the motion, s."""
        return float(self.time[-1] - self.time[0])

    @property
    def peak_torque(self) -> np.ndarray:
        """Largest ``|tau|`` of each motor, N m, shape (2,)."""
        return np.abs(self.torque).max(axis=0)

    @property
    def rms_torque(self) -> np.ndarray:
        """RMS torque of each motor over the motion (trapezoidal), N m, shape (2,)."""
        if self.fine is not None:
            return self.fine.rms_torque
        if self.duration <= 0:
            return self.peak_torque
        return np.sqrt(_integral(self.torque**2, self.time) / self.duration)

    @property
    def peak_speed(self) -> np.ndarray:
        """Largest ``|omega|`` of each motor, rad/s, shape (2,)."""
        return np.abs(self.speed).max(axis=0)

    @property
    def peak_current(self) -> np.ndarray | None:
        """Largest ``|i|`` of each motor, A, shape (2,), or None without a torque constant."""
        return None if self.current is None else np.abs(self.current).max(axis=0)

    @property
    def energy(self) -> float:
        """J the motors put into their gearboxes (module notes)."""
        if self.fine is not None:
            return self.fine.energy
        _, eta = gear(self.motors)
        return float(_integral(np.maximum(self.power, 0.0) / eta, self.time).sum())

    @property
    def work(self) -> float:
        """Net work at the outputs, J."""
        if self.fine is not None:
            return self.fine.work
        return float(_integral(self.power, self.time).sum())

    @property
    def exceeded(self) -> list[str]:
        """The limits crossed, in the order of :data:`LIMITS`."""
        crossed = {e.limit for e in self.exceedances}
        return [k for k, _, _ in LIMITS if k in crossed]

    @property
    def verdict(self) -> str:
        """One line: the first limit exceeded, or what was (or could not be) checked."""
        if self.exceedances:
            return self.exceedances[0].describe()
        m = self.motors
        if (
            m.peak_torque is None
            and m.max_speed is None
            and m.continuous_torque is None
            and (m.current_limit is None or m.torque_constant is None)
        ):
            return (
                "nothing checked: [motors] gives no peak_torque, max_speed, "
                "continuous_torque or current_limit with torque_constant"
            )
        return "within every limit checked"

    def to_dict(self) -> dict:
        """The JSON summary (docs/dynamics.md lists the keys)."""
        m = self.motors
        return {
            "duration_s": self.duration,
            "peak_torque": self.peak_torque,
            "rms_torque": self.rms_torque,
            "peak_speed": self.peak_speed,
            "peak_current": self.peak_current,
            "peak_power": np.abs(self.power).max(axis=0),
            "energy_j": self.energy,
            "work_j": self.work,
            "verdict": self.verdict,
            "exceeded": self.exceeded,
            "first_exceeded": None
            if not self.exceedances
            else {
                "limit": self.exceedances[0].limit,
                "motor": self.exceedances[0].motor,
                "time_s": self.exceedances[0].time,
                "value": self.exceedances[0].value,
                "bound": self.exceedances[0].bound,
            },
            "not_checked": list(self.not_checked),
            "limits": {
                "peak_torque": m.peak_torque,
                "continuous_torque": m.continuous_torque,
                "max_speed": m.max_speed,
                "current_limit": m.current_limit,
            },
        }


#: Relative slack of a limit check: a time-optimal motion rides its limits to round-off.
TOLERANCE = 1e-6


def _first_crossing(key: str, values: np.ndarray, bound: float, time) -> Exceedance | None:
    over = np.abs(values) > bound * (1 + TOLERANCE)
    if not over.any():
        return None
    i, motor = np.argwhere(over)[0]  # earliest sample (row-major: time first)
    return Exceedance(key, int(motor) + 1, float(time[i]), float(abs(values[i, motor])), bound)


def check_motors(time, joints, torque, speed, motors: Motors, travel=None, fine=None) -> MotorRun:
    """Currents, power and every check of a sampled motion.

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times, s.
    joints : array_like, shape (N, 2)
        Base-link angles, rad.
    torque : array_like, shape (N, 2)
        Motor torques at the output, N m.
    speed : array_like, shape (N, 2)
        Motor speeds at the output, rad/s.
    motors : mera.design.Motors
        The design's ``[motors]`` table.
    travel : array_like, shape (2,) or (N, 2), optional
        The way each motor travels, which decides driving or braking where its speed is zero
        (at the ends of a rest-to-rest motion); default: the speed alone.
    fine : tuple, optional
        ``(time, joints, torque, speed)`` of the same motion sampled finely: the RMS torque,
        energy and work are integrated over those, the peaks checked at these samples.

    Returns
    -------
    MotorRun
        The samples, currents, power and the limits crossed.

    Examples
    --------
    Holding 30 N m for 2 s is within the 44 N m peak, but it draws
    30 / (0.04 x 100 x 0.75) = 10 A, above the 7.33 A limit, and exceeds the 22 N m
    continuous rating:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.motors import check_motors
    >>> m = resolve_design("iros2019").motors
    >>> t = np.linspace(0.0, 2.0, 5)
    >>> run = check_motors(t, np.zeros((5, 2)), np.full((5, 2), [30.0, -30.0]),
    ...                    np.zeros((5, 2)), m)
    >>> run.exceeded
    ['current_limit', 'continuous_torque']
    >>> [round(float(i), 4) for i in run.peak_current]
    [10.0, 10.0]
    """
    if fine is not None:
        fine = check_motors(*fine, motors, travel=travel)
    time = np.asarray(time, dtype=float)
    torque, speed = np.asarray(torque, dtype=float), np.asarray(speed, dtype=float)
    direction = speed
    if travel is not None:  # at rest (to round-off of the motion's speeds): the travel's way
        rest = np.abs(speed) <= 1e-9 * max(float(np.abs(speed).max(initial=0.0)), 1e-300)
        direction = np.where(rest, np.broadcast_to(travel, speed.shape), speed)
    current = motor_current(motors, torque, direction)
    run = MotorRun(
        time=time,
        joints=np.asarray(joints, dtype=float),
        torque=torque,
        speed=speed,
        current=current,
        power=torque * speed,
        direction=np.sign(direction),
        motors=motors,
        not_checked=tuple(missing_checks(motors)),
        fine=fine,
    )
    found = []
    for key, values in (("peak_torque", torque), ("max_speed", speed), ("current_limit", current)):
        bound = getattr(motors, key)
        if bound is not None and values is not None:
            found.append(_first_crossing(key, values, bound, time))
    if motors.continuous_torque is not None:  # an average: crossed at the end of the motion
        rms = run.rms_torque
        worst = int(np.argmax(rms))
        if rms[worst] > motors.continuous_torque * (1 + TOLERANCE):
            found.append(
                Exceedance(
                    "continuous_torque",
                    worst + 1,
                    float(time[-1]),
                    float(rms[worst]),
                    motors.continuous_torque,
                )
            )
    found = sorted((e for e in found if e is not None), key=lambda e: e.time)
    return replace(run, exceedances=tuple(found))
