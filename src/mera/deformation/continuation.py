"""Path-following of the frame's equilibrium in one parameter, with fold detection.

The large-deflection frame (:mod:`mera.deformation.nonlinear`) is followed along one parameter
``p`` from a stable start, for a batch of independent problems at once (one posture, load and
clearance each; all problems iterate together, each with its own step size):

* ``clearance``: the pins' radial gap Ga, m, from Ga = 0 (the load held);
* ``payload``: a multiplier lambda on the tip load W, from lambda = 0 (self-weight and the
  clearance held);
* ``angle``: the base-link angle Delta = q2 - q1, rad, at a fixed tilt (load and clearance
  held).

Method: pseudo-arc-length continuation (Keller). The state is ``x = (u / u_ref, p / p_ref)``
(displacements on the free DOFs scaled by the size of the start's tangent, so that the first
step goes at 45 degrees between them; the parameter by its natural scale). Each step predicts
along the unit tangent, ``x + h t``, and corrects by Newton on the equilibrium ``R(u, p) = 0``
together with the hyperplane ``t . (x - x_pred) = 0``, solved by bordering: two solves with
the block-tridiagonal tangent K per iteration. The tangent of the next step solves
``K du/dp = -dR/dp``; its sign is kept along the branch (``t_new . t_old > 0``), so the path
passes a limit point, where ``dp/ds`` changes sign, without stopping there.

Events, checked between consecutive accepted points, the first along the path deciding:

* ``fold``: ``dp/ds`` turns negative, a true limit point (the parameter turns back);
* ``bifurcation``: the tangent K loses positive definiteness (Sylvester's inertia, from the
  block factorisation) while ``dp/ds`` keeps its sign;
* ``singular``: a segment's opening angle reaches 180 deg;
* ``torque``: (only if a torque limit is given) the largest holding torque reaches it;
* ``contact``: the ring law stops being the physics: a pin unloads (its force changes sign,
  and a fresh solve that re-seats every pin finds no stable equilibrium), or K turns
  indefinite while a pin carries under 1 % of the largest pin force. The real pin may leave
  its ring there, which this path does not follow: the position is reported, no limit.

Each event is then located on the arc between the two points by a safeguarded secant
(Illinois) on its test function (``dp/ds``, the inertia's lowest scaled eigenvalue,
``pi - max opening``, ``limit - |tau|``), each trial a corrector onto the hyperplane of the
bracket's start, its Newton started from the bracket's nearer known end (a trial that still
fails keeps the bracket; the next goes halfway from the lower end), until the parameter moves
by less than the problem's tolerance. At a fold ``p(s)`` is flat: two trials close in p may
straddle it well below the top, so a fold also needs the rise of p from the nearer end to the
top (dp/ds linear between the ends) below the tolerance, and reports that top.

Assumption (the pin law): the path follows the bilateral ring law ``k/2 (|d| - Ga)^2`` with
every pin bearing, the regime of the paper's eqs. (20)-(21) and of every loaded pin of the
statically determinate scissor; whether each pin still bears (its force pushes outwards) at
the critical state is reported (``all_pins_bear``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design import GRAVITY
from .nonlinear import (
    FLOOR_FACTOR,
    LOAD_STEPS,
    RETRY_STEPS,
    SUFFICIENT_DECREASE,
    TINY_LENGTH,
    FrameSolver,
    opening_angles,
    pin_displacement,
)

PARAMETERS = ("clearance", "payload", "angle")
# natural scale of each parameter (p_ref): 1 um of clearance, the load itself, 1 deg
PARAMETER_SCALE = {"clearance": 1e-6, "payload": 1.0, "angle": np.radians(1.0)}
# located-event tolerance on the parameter, in its own units (tighter than issue 11 asks:
# 0.005 um, 0.1 % and 0.01 deg)
PARAMETER_TOLERANCE = {"clearance": 1e-9, "payload": 2e-4, "angle": np.radians(0.002)}

# The step control, in scaled arc length (dimensionless; the state is scaled, module notes):
FIRST_STEP = 0.5  # the first step of every problem
MAX_STEP = 1e3  # the longest step
MAX_STEPS = 400  # passes of the stepping loop (count); a problem still open after: stalled
MIN_STEP = 1e-7  # below it a problem stops (``stalled``)
MAX_CORRECTOR_ITERATIONS = 10
GROWTH_ITERATIONS = 4  # a corrector that converges in this many iterations lets h grow
STEP_GROWTH, STEP_SHRINK = 1.6, 0.4  # factors on h after an easy step / a failed or sharp one
MAX_TURN_COS = np.cos(np.radians(25.0))  # a step whose tangent turns more is retaken shorter
# The corrector: the hyperplane constraint passes below HYPERPLANE_TOLERANCE times
# max(1, h) (scaled arc length); the force residual as FrameSolver's Newton (its tolerance,
# and FLOOR_FACTOR / SUFFICIENT_DECREASE for a residual stalled at round-off).
HYPERPLANE_TOLERANCE = 1e-8
MIN_TANGENT_SIZE = 1e-12  # floor of |du/dp~| (m or rad per p_ref): the scale u_ref of the state
FD_STEP = 1e-6  # relative finite-difference step of dR/dp (in units of p_ref)
# Events:
CONTACT_RATIO = 1e-2  # a pin below this share of the largest pin force is all but unloaded
CROSS_TRIES = 12  # parameter steps of dp, 2 dp, 4 dp ... tried past the zero of a pin's force
CROSS_REACH = 0.01  # the farthest such step, a share of the parameter's scale (p_ref)
# a fold outranks another test crossing at the same point: its estimated crossing is moved
# this share of the arc step earlier (dimensionless)
FOLD_PRECEDENCE = 1e-9
# Locating an event (Illinois secant on the arc between two points):
LOCATE_ITERATIONS = 30
SECANT_SAFEGUARD = 0.01  # a trial keeps this share of the bracket from either end
ILLINOIS_FACTOR = 0.5  # the end kept twice in a row has its test value scaled by this
MIN_BRACKET = 1e-12  # scaled arc length: a bracket this narrow is located
MIN_MULTIPLIER = 1e-12  # floor of |lambda| in the payload's relative tolerance (dimensionless)
# A pin bears at the reported state when |d| >= (1 - BEARS_SLACK) Ga (dimensionless): a pin
# at its ring to the accuracy of a located state (round-off) still counts as bearing
BEARS_SLACK = 1e-6
MODE_PROBE = 1e-6  # m (or rad): the largest DOF change of the probe along a critical mode
LANDED_RTOL = 1e-12  # relative: a landed parameter equal to the bound to round-off reached it


@dataclass(frozen=True)
class PathEvent:
    """Where each problem's branch stops (batch B), SI units.

    ``kind``: "fold", "bifurcation", "singular", "torque", "bound" (the parameter reached
    ``p_max`` with nothing found), "unstable_start" (no stable start state) or "stalled" (the
    step fell below its floor: no answer). ``parameter``: the located critical value (the
    bound for "bound", the start for "unstable_start", NaN for "stalled"). ``u``: the state
    there (B, 3N); ``mode``: the critical mode (B, 3N), unit norm, the branch tangent's
    displacement part at a fold, the lowest eigenvector of K at a bifurcation, else zeros.
    ``torque``: holding torques there (B, 2), N m. ``steps``: accepted continuation steps.
    ``opening``: (B, n) rad, every segment's opening angle there; ``all_pins_bear``: whether
    every pin still bears there (the ring law is then the physics); ``switches``: pins
    re-seated on the other side of their clearance; ``history_parameter`` and
    ``history_torque``: per problem, the accepted parameters and holding torques (k, 2).

    Examples
    --------
    See :class:`Continuation`, whose :meth:`~Continuation.run` returns one.
    """

    kind: np.ndarray  # (B,) object
    parameter: np.ndarray  # (B,)
    u: np.ndarray  # (B, 3N)
    mode: np.ndarray  # (B, 3N)
    torque: np.ndarray  # (B, 2)
    opening: np.ndarray  # (B, n) rad, every segment (tip links included)
    all_pins_bear: np.ndarray  # (B,) bool
    steps: np.ndarray  # (B,) int
    switches: np.ndarray  # (B,) int, pins re-seated on the other side of their clearance
    history_parameter: list  # per problem, the accepted parameters (for plots and tests)
    history_torque: list  # per problem, the accepted holding torques (k, 2)


class ParameterPath:
    """The equilibrium problem ``R(u, p) = F_int(X(p), u; Ga(p)) - F_ext(p)`` of a batch.

    ``kind`` one of :data:`PARAMETERS`; ``q1``, ``q2`` (B,) rad, the posture (for ``angle`` only
    its tilt (q1 + q2)/2 is used); ``load`` (B, 2) N at the tip; ``clearance`` the fixed
    clearance of ``payload`` and ``angle`` (each row's one Ga (B,), or every pin's (B, P), m).
    For ``clearance`` the pins' gaps are ``p * pattern``: ``gap_pattern`` (B, P) (default
    every pin alike) scaled so that its largest gap is 1, so that p is the largest pin's
    clearance (the one Ga of a uniform clearance).

    Parameters
    ----------
    solver : FrameSolver
        The frame solver of the design.
    kind : str
        One of :data:`PARAMETERS`.
    q1, q2 : array_like, shape (B,)
        Postures, rad.
    load : array_like, shape (B, 2)
        Tip loads, N (for ``payload``, the load the multiplier scales).
    clearance : array_like, shape (B,) or (B, P)
        Clearances, m (unused for ``clearance``, the parameter itself).
    friction : bool, optional
        Add the joints' Coulomb friction while extending to the judged torque.
    gap_pattern : array_like, shape (P,) or (B, P), optional
        For ``clearance``: the relative gap of each pin (default all equal).
    extra : array_like, shape (B, 3N), optional
        Nodal loads beside the weights and the tip load, held (the inertial loads of a
        motion: :meth:`FrameSolver.external`), N.
    field : array_like, shape (B, 3N), optional
        For ``payload``: the nodal load field that the multiplier scales instead of the tip
        load (which is then held with the weights and ``extra``), N.

    Raises
    ------
    ValueError
        For an unknown ``kind``.

    Examples
    --------
    For ``angle`` the parameter is the base angle at the posture's tilt:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.continuation import ParameterPath
    >>> from mera.deformation.nonlinear import FrameSolver
    >>> d = resolve_design("iros2019")
    >>> path = ParameterPath(FrameSolver(d), "angle", [np.radians(5.0)], [np.radians(175.0)],
    ...                      np.zeros((1, 2)), [10e-6])
    >>> q1, q2 = path.posture(np.array([0]), np.radians(160.0))
    >>> round(float(np.degrees(q1[0])), 6), round(float(np.degrees(q2[0])), 6)
    (10.0, 170.0)
    """

    def __init__(
        self,
        solver: FrameSolver,
        kind: str,
        q1,
        q2,
        load,
        clearance,
        friction: bool = False,
        gap_pattern=None,
        extra=None,
        field=None,
    ):
        if kind not in PARAMETERS:
            raise ValueError(f"unknown continuation parameter {kind!r}")
        self.solver, self.kind = solver, kind
        self.q1 = np.asarray(q1, dtype=float)
        self.q2 = np.asarray(q2, dtype=float)
        self.load = np.asarray(load, dtype=float)
        B = len(self.q1)
        self.clearance = row_gaps(solver, clearance, B)  # (B, P), m
        pattern = row_gaps(solver, 1.0 if gap_pattern is None else gap_pattern, B, rows_1d=False)
        top = pattern.max(axis=1, keepdims=True)
        self.pattern = np.where(top > 0, pattern / np.where(top > 0, top, 1.0), 1.0)
        self.tilt = 0.5 * (self.q1 + self.q2)
        self.extra = None if extra is None else np.asarray(extra, dtype=float)
        self.field = None if field is None else np.asarray(field, dtype=float)
        if kind == "payload" and self.field is not None:
            size = float(np.abs(self.field).max()) if self.field.size else 0.0
            self.scale = solver.design.total_mass * GRAVITY / size if size > 0 else 1.0
        self.scale = PARAMETER_SCALE[kind]
        if kind == "payload":
            # a step of the order of the frame's own weight, whatever the size of the load
            # (the multiplier's scale would otherwise follow the units of --load)
            size = float(np.abs(self.load).max()) if self.load.size else 0.0
            weight = solver.design.total_mass * GRAVITY
            self.scale = weight / size if size > 0 else 1.0
        # add the joints' Coulomb friction while extending to the judged torque
        self.friction = friction and solver.design.joints.friction_coefficient > 0

    # the three ingredients of R at parameter values p (rows idx of the batch)
    def geometry(self, idx, p):
        """Undeformed nodes (b, N, 2) of the rows ``idx`` at parameter values ``p``."""
        return self.solver.frame.positions(*self.posture(idx, p))

    def gap(self, idx, p):
        """Every pin's clearance (b, P) of the rows ``idx`` at ``p``, m: ``p`` times the
        pattern for ``clearance``."""
        if self.kind == "clearance":
            return np.asarray(p, dtype=float)[:, None] * self.pattern[idx]
        return self.clearance[idx]

    def external(self, idx, p):
        """Nodal load vector (b, 3N), N, of the rows ``idx`` at ``p``."""
        extra = None if self.extra is None else self.extra[idx]
        if self.kind == "payload" and self.field is not None:
            return self.solver.external(self.load[idx], extra) + p[:, None] * self.field[idx]
        if self.kind == "payload":
            return self.solver.external(p[:, None] * self.load[idx], extra)
        return self.solver.external(self.load[idx], extra)

    def _internal(self, idx, u, p, need_tangent):
        """Internal forces (b, 3N), free tangent (b, M, M) and largest member force (b,), each
        problem at its own clearance (the bilateral ring law, module notes)."""
        F, K, _, magnitude = self.solver.internal(
            self.geometry(idx, p), u, self.gap(idx, p), need_tangent, bilateral=True
        )
        return F, K, magnitude

    def residual(self, idx, u, p, need_tangent=True):
        """``(R, K, F_ext, magnitude)``: R on the free DOFs (b, M), N."""
        F, K, magnitude = self._internal(idx, u, p, need_tangent)
        F_ext = self.external(idx, p)
        return (F - F_ext)[:, self.solver.free], K, F_ext, magnitude

    def dR_dp(self, idx, u, p):
        """dR/dp on the free DOFs times p_ref (b, M): exact for the payload, central
        differences of the internal forces otherwise (no tangent needed)."""
        free = self.solver.free
        if self.kind == "payload" and self.field is not None:
            return -self.field[idx][:, free] * self.scale
        if self.kind == "payload":
            tip = self.solver.external(self.load[idx]) - self.solver.external(0 * self.load[idx])
            return -tip[:, free] * self.scale
        if self.kind == "clearance":
            # only the pins feel the gap: the ring law's force k (|d| - g) n moves by -k n dg,
            # dg = pattern dp for each pin
            d = pin_displacement(u, self.solver.frame)
            n = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), TINY_LENGTH)
            kn = self.solver.k_pin * self.pattern[idx][..., None] * n
            pins = np.concatenate([kn, -kn], axis=-1).reshape(len(u), -1)
            beams = np.zeros((len(u), 6 * len(self.solver.frame.elements)))
            vec = np.concatenate([beams, pins], axis=1)
            return self.solver.frame.assemble_force.add(vec)[:, free] * self.scale
        eps = FD_STEP * self.scale
        plus, _, _ = self._internal(idx, u, p + eps, False)
        minus, _, _ = self._internal(idx, u, p - eps, False)
        return (plus - minus)[:, free] / (2 * FD_STEP)

    def torque(self, idx, u, p):
        """Holding torques (b, 2), N m: reaction moments at the clamped base rotations."""
        F, _, _ = self._internal(idx, u, p, False)
        roots = self.solver.frame.fixed_dofs
        torque = F[:, roots] - self.external(idx, p)[:, roots]
        if self.friction:
            from ..friction import EXTENDING, friction_torques

            q1, q2 = self.posture(idx, p)
            lam = p if self.kind == "payload" else 1.0
            torque = torque + friction_torques(
                self.solver.design, q1, q2, np.asarray(lam)[..., None] * self.load[idx], EXTENDING
            )
        return torque

    def fresh(self, idx, p):
        """Equilibria (b, 3N) at parameter values p by the frame solver itself (its bearing
        pass seats every pin along its rigid-statics force), without its own rescue; NaN
        where it finds none."""
        q1, q2 = self.posture(idx, p)
        extra = None if self.extra is None else self.extra[idx]
        if self.field is not None:  # the field scaled, the tip load held
            load = self.load[idx]
            extra = p[:, None] * self.field[idx] + (0.0 if extra is None else extra)
        else:
            load = self.load[idx] * (p[:, None] if self.kind == "payload" else 1.0)
        sol = self.solver.solve(
            np.broadcast_to(q1, (len(idx),)).copy(),
            np.broadcast_to(q2, (len(idx),)).copy(),
            load,
            self.gap(idx, p),
            load_steps=LOAD_STEPS,
            retry_steps=RETRY_STEPS,
            rescue=False,
            extra=extra,
        )
        return sol.u

    def posture(self, idx, p):
        """(q1, q2) of the rows at parameter p, rad."""
        if self.kind == "angle":
            return self.tilt[idx] - 0.5 * p, self.tilt[idx] + 0.5 * p
        return self.q1[idx], self.q2[idx]

    def opening(self, idx, u, p):
        """Opening angles (b, n), rad, of every segment at the states ``u`` and ``p``."""
        X = self.geometry(idx, p)
        nodes = X + u.reshape(len(u), -1, 3)[..., :2]
        return opening_angles(self.solver.frame, nodes)


def row_gaps(solver: FrameSolver, clearance, batch: int, rows_1d: bool = True) -> np.ndarray:
    """Every pin's gap (batch, P), m, from one Ga, one per row (batch,) (with ``rows_1d``;
    else a 1-D array is a per-pin vector (P,)), every pin's (batch, P), or a per-joint mapping
    (:mod:`mera.deformation.clearance`).

    Examples
    --------
    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.continuation import row_gaps
    >>> from mera.deformation.nonlinear import FrameSolver
    >>> solver = FrameSolver(resolve_design("iros2019"))
    >>> row_gaps(solver, np.array([1e-6, 2e-6]), 2).shape
    (2, 26)
    """
    gaps = np.asarray(clearance, dtype=float) if not hasattr(clearance, "keys") else clearance
    if rows_1d and hasattr(gaps, "ndim") and gaps.ndim == 1:
        gaps = gaps[:, None]  # one Ga per row
    if hasattr(gaps, "ndim") and gaps.ndim == 2 and gaps.shape[1] == 1:
        return np.array(np.broadcast_to(gaps, (batch, len(solver.frame.pins))), dtype=float)
    return solver.pin_gaps(gaps, batch)


def _unit_tangent(b, t_prev, u_ref):
    """Unit tangent (b, M + 1) in scaled variables from du/dp~ = ``b`` (b, M), oriented along
    ``t_prev`` (None: the parameter increasing)."""
    t = np.concatenate([b / u_ref[:, None], np.ones((len(b), 1))], axis=1)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    if t_prev is not None:
        t *= np.where(np.sum(t * t_prev, axis=1) < 0, -1.0, 1.0)[:, None]
    return t


class Continuation:
    """Batched pseudo-arc-length continuation of a :class:`ParameterPath` (module notes).

    Parameters
    ----------
    path : ParameterPath
        The equilibrium problems.
    p_start : array_like, shape (B,)
        Start parameter of each problem.
    u_start : array_like, shape (B, 3N)
        A stable equilibrium at ``p_start``.
    p_max : float or array_like, shape (B,)
        Bound of the parameter: reaching it with nothing found is the event ``bound``.
    torque_limit : float or array_like, shape (B,), optional
        N m: the event ``torque`` where the largest holding torque reaches it.
    first_step, max_step : float, optional
        Initial and largest arc step, scaled units.
    max_steps : int, optional
        Accepted steps per problem.
    land_on_bound : bool, optional
        Land exactly on ``p_max`` (the state there is wanted, not only "stable up to it").
    locate : bool, optional
        False: report where each event was bracketed, unlocated.
    cross : bool, optional
        False: a loss of stability with a pin all but unloaded ends the branch as "contact",
        without crossing the pin's zero.

    Examples
    --------
    Follow the clearance of the prototype at its contracted posture carrying 1 kg: the
    branch folds at a clearance below the 10 um of its bearings (the lock that
    :func:`~mera.deformation.nonlinear.deform_nonlinear` reports as no equilibrium):

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.continuation import Continuation, ParameterPath
    >>> from mera.deformation.nonlinear import FrameSolver
    >>> d = resolve_design("iros2019")
    >>> solver = FrameSolver(d)
    >>> q1, q2 = (np.array([q]) for q in d.contracted_posture)
    >>> load = np.array([[0.0, -9.8]])
    >>> start = solver.solve(q1, q2, load, 0.0)
    >>> path = ParameterPath(solver, "clearance", q1, q2, load, np.zeros(1))
    >>> event = Continuation(path, np.zeros(1), start.u, 100e-6).run()
    >>> str(event.kind[0]), round(float(event.parameter[0]) * 1e6, 2)  # um
    ('fold', 1.94)
    """

    def __init__(
        self,
        path: ParameterPath,
        p_start,
        u_start,
        p_max,
        torque_limit=None,
        first_step: float = FIRST_STEP,
        max_step: float = MAX_STEP,
        max_steps: int = MAX_STEPS,
        land_on_bound: bool = False,
        locate: bool = True,
        cross: bool = True,
    ):
        self.path = path
        self.solver = path.solver
        self.p_start = np.asarray(p_start, dtype=float)
        self.u_start = np.asarray(u_start, dtype=float)
        self.p_max = np.broadcast_to(np.asarray(p_max, dtype=float), self.p_start.shape)
        # per problem, N m (inf: none); judged on holding torque plus the path's friction
        self.torque_limit = (
            None
            if torque_limit is None
            else np.broadcast_to(np.asarray(torque_limit, float), self.p_start.shape)
        )
        self.first_step, self.max_step, self.max_steps = first_step, max_step, max_steps
        # land exactly on p_max (the state there is wanted, not only "stable up to it")
        self.land_on_bound = land_on_bound
        self.locate = locate  # False: report where each event was bracketed, unlocated
        # False: a loss of stability with a pin all but unloaded ends the branch ("contact")
        # without trying to cross the pin's zero (for callers to whom that is no limit anyway)
        self.cross = cross
        self.tol_p = PARAMETER_TOLERANCE[path.kind] / path.scale  # in scaled units

    # ---- one corrector from (u0, p0) along t0 by an arc step h (all rows in idx) ---------------
    def correct(self, idx, u0, p0, t0, h, u_ref, near=None):
        """One corrector: Newton on R = 0 and the hyperplane through the predictor.

        ``near``: optionally ``(u, p, t)`` of a point of the branch closer to the hyperplane
        than ``(u0, p0)`` (in a bracket, its end before the event): Newton then starts from
        where that point's tangent meets the hyperplane, not from the predictor, which near a
        fold lies far off the curved branch (a long bracket's trials there failed to converge,
        and were taken for points past the fold).

        Returns ``(u, p, ok, iterations)``: u (b, 3N), p (b,) in the parameter's units, ok
        (b,) bool, iterations (b,) int.
        """
        free = self.solver.free
        scale = self.path.scale
        M = len(free)
        u = u0.copy()
        u[:, free] += h[:, None] * t0[:, :M] * u_ref[:, None]
        pt = p0 / scale + h * t0[:, M]
        target_v = u[:, free] / u_ref[:, None]
        target_p = pt.copy()
        if near is not None:
            un, pn, tn = near
            gap = np.sum(t0[:, :M] * (target_v - un[:, free] / u_ref[:, None]), axis=1) + t0[
                :, M
            ] * (target_p - pn / scale)
            along = gap / np.sum(t0 * tn, axis=1)
            u = un.copy()
            u[:, free] += along[:, None] * tn[:, :M] * u_ref[:, None]
            pt = pn / scale + along * tn[:, M]
        ok = np.zeros(len(idx), dtype=bool)
        iterations = np.zeros(len(idx), dtype=int)
        todo = np.arange(len(idx))
        previous = np.full(len(idx), np.inf)  # the last residual norm of each row
        for it in range(MAX_CORRECTOR_ITERATIONS):
            if len(todo) == 0:
                break
            rows = idx[todo]
            with np.errstate(all="ignore"):
                R, K, F_ext, magnitude = self.path.residual(rows, u[todo], pt[todo] * scale)
                g = np.sum(
                    t0[todo, :M] * (u[todo][:, free] / u_ref[todo, None] - target_v[todo]), axis=1
                ) + t0[todo, M] * (pt[todo] - target_p[todo])
            norm = np.abs(R).max(axis=1)
            tol = self.solver._tolerance(F_ext, magnitude)
            # converged; or stalled at round-off (a residual within FLOOR_FACTOR of the
            # tolerance that no longer halves: as FrameSolver._newton accepts it)
            at_floor = (norm < FLOOR_FACTOR * tol) & (norm > SUFFICIENT_DECREASE * previous[todo])
            done = ((norm < tol) | at_floor) & (
                np.abs(g) < HYPERPLANE_TOLERANCE * np.maximum(1.0, np.abs(h[todo]))
            )
            previous[todo] = norm
            ok[todo[done]] = True
            iterations[todo[done]] = it
            keep = ~done & np.isfinite(norm)
            todo = todo[keep]
            if len(todo) == 0:
                break
            if not keep.all():  # (the tangents are large: no copy while every row goes on)
                R, K, g = R[keep], K[keep], g[keep]
            rows = idx[todo]
            Rp = self.path.dR_dp(rows, u[todo], pt[todo] * scale)
            with np.errstate(all="ignore"):
                # both right-hand sides in one elimination of the tangent
                ab = self.solver._solve(K, -np.stack([R, Rp], axis=-1))
                a, b = ab[..., 0], ab[..., 1]
                tv = t0[todo, :M] / u_ref[todo, None]
                dp = (-g - np.sum(tv * a, axis=1)) / (np.sum(tv * b, axis=1) + t0[todo, M])
                du = a + b * dp[:, None]
            bad = ~(np.all(np.isfinite(du), axis=1) & np.isfinite(dp))
            du[bad], dp[bad] = 0.0, 0.0
            uu = u[todo]
            uu[:, free] += du
            u[todo] = uu
            pt[todo] += dp
            todo = todo[~bad]
        return u, pt * scale, ok, iterations

    def point_data(self, idx, u, p, t_prev, u_ref, inertia=True):
        """At converged points: unit tangent, inertia's lowest value, opening angles, torque.
        Without ``inertia`` the lowest value is not computed (+inf): the pivots' eigenvalues
        cost twice the solve, and only the bifurcation test reads them."""
        _, K, _, _ = self.path.residual(idx, u, p)
        Rp = self.path.dR_dp(idx, u, p)
        with np.errstate(all="ignore"):
            if inertia:
                b, lowest = self.solver._solve(K, -Rp, want_inertia=True)
            else:
                b, lowest = self.solver._solve(K, -Rp), np.full(len(idx), np.inf)
        t = _unit_tangent(np.where(np.isfinite(b), b, 0.0), t_prev, u_ref)
        return t, lowest, self.path.opening(idx, u, p), self.path.torque(idx, u, p)

    def _tests(self, idx, u, p, t, lowest, opening, torque):
        """The event test functions (b, 5), each positive on the safe side: dp/ds, the
        inertia, the margin to 180 deg, the torque margin, and the smallest pin's ring force
        relative to the largest (negative: a pin would pull)."""
        M = len(self.solver.free)
        margin = np.pi - np.nan_to_num(opening, nan=2 * np.pi).max(axis=1)
        if self.torque_limit is None:
            tq = np.ones(len(t))
        else:
            tq = self.torque_limit[idx] - np.abs(torque).max(axis=1)
        return np.stack([t[:, M], lowest, margin, tq, self._pin_force_ratio(idx, u, p)], axis=1)

    def _pin_force_ratio(self, idx, u, p):
        """min over pins of the ring force k (|d| - Ga), over the largest |force| (b,), at the
        states ``u`` (b, 3N) and parameters ``p`` (b,) of the rows ``idx``."""
        d = np.linalg.norm(pin_displacement(u, self.solver.frame), axis=-1)
        force = d - self.path.gap(idx, p)
        return force.min(axis=1) / np.maximum(np.abs(force).max(axis=1), TINY_LENGTH)

    # ---- the whole run ------------------------------------------------------------------------
    def run(self) -> PathEvent:
        """Follow every problem's branch to its first event (module notes).

        Returns
        -------
        PathEvent
            Where and why each branch stops.
        """
        path, solver = self.path, self.solver
        B = len(self.p_start)
        idx_all = np.arange(B)
        u = self.u_start.copy()
        p = self.p_start.copy()
        kind = np.full(B, None, dtype=object)
        steps = np.zeros(B, dtype=int)
        hist_p = [[float(v)] for v in p]
        hist_t: list[list[np.ndarray]] = [[] for _ in range(B)]
        start_ok = np.all(np.isfinite(u), axis=1)
        u = np.where(start_ok[:, None], u, 0.0)
        # the start's tangent and stability
        Rp = path.dR_dp(idx_all, u, p)
        _, K, _, _ = path.residual(idx_all, u, p)
        with np.errstate(all="ignore"):
            b, lowest = solver._solve(K, -Rp, want_inertia=True)
        b = np.where(np.isfinite(b), b, 0.0)
        u_ref = np.maximum(np.linalg.norm(b, axis=1), MIN_TANGENT_SIZE)
        t = _unit_tangent(b, None, u_ref)
        opening = path.opening(idx_all, u, p)
        torque = path.torque(idx_all, u, p)
        tests = self._tests(idx_all, u, p, t, lowest, opening, torque)
        for k in range(B):
            hist_t[k].append(torque[k].copy())
        unstable = ~start_ok | ~(lowest > 0) | (tests[:, 2] <= 0) | (tests[:, 3] <= 0)
        kind[unstable] = "unstable_start"
        h = np.full(B, self.first_step)
        switches = np.zeros(B, dtype=int)  # pins re-seated after unloading (contact switches)
        active = np.flatnonzero(kind == None)  # noqa: E711
        event_at = {}  # problem -> (u0, p0, t0, tests0, h, event column)
        for _ in range(self.max_steps):
            if len(active) == 0:
                break
            hh = np.minimum(h[active], self.max_step)
            un, pn, ok, its = self.correct(
                active, u[active], p[active], t[active], hh, u_ref[active]
            )
            if np.any(ok):
                a = active[ok]
                tn, low_n, op_n, tq_n = self.point_data(a, un[ok], pn[ok], t[a], u_ref[a])
                tests_n = self._tests(a, un[ok], pn[ok], tn, low_n, op_n, tq_n)
                turn = np.sum(tn * t[a], axis=1)
                sharp = (turn < MAX_TURN_COS) & (tests_n[:, 0] > 0)  # not a fold: too long
                crossed = tests_n[:, :4] <= 0
                unloads = tests_n[:, 4] < 0  # a pin's ring force changes sign
                hh_ok, un_ok, pn_ok, its_ok = hh[ok], un[ok], pn[ok], its[ok]
                for j, k in enumerate(a):
                    if self.land_on_bound and pn_ok[j] >= self.p_max[k]:
                        # land first: an event past the bound is not on the way to it
                        landed = self._land(k, u, p, u_ref, t)
                        if landed is None:
                            h[k] *= STEP_SHRINK  # closer first, then land again
                            continue
                        kind[k] = "bound"
                        steps[k] += 1
                        hist_p[k].append(float(p[k]))
                        hist_t[k].append(landed)
                        continue
                    if unloads[j] and hh_ok[j] > self.tol_p:
                        # The corrector landed where a pin would have to pull: not an
                        # equilibrium of the physical law, so no event can be judged there. A
                        # pin whose force passes close to zero swings round its ring over a
                        # short stretch of the parameter; the step must be short enough to
                        # follow the swing: retake it shorter.
                        h[k] *= STEP_SHRINK
                        continue
                    if sharp[j] and not crossed[j].any():
                        h[k] *= STEP_SHRINK
                        continue
                    if crossed[j].any():
                        # the first test to cross along the arc decides (linear estimate of
                        # where each crosses); a fold outranks a loss of stability in the same
                        # step: at a fold K turns singular too, and K's lowest eigenvalue,
                        # small on both sides, places its own crossing by interpolation badly
                        cols = np.flatnonzero(crossed[j])
                        if crossed[j, 0]:
                            cols = cols[cols != 1]
                        f0, f1 = tests[k, cols], tests_n[j, cols]
                        where = np.where(f0 > f1, f0 / np.where(f0 > f1, f0 - f1, 1.0), 0.0)
                        where = np.where(cols == 0, where - FOLD_PRECEDENCE, where)
                        col = int(cols[np.argmin(where)])
                        event_at[k] = (
                            u[k].copy(),
                            p[k],
                            t[k].copy(),
                            tests[k].copy(),
                            float(hh_ok[j]),
                            col,
                        )
                        kind[k] = ("fold", "bifurcation", "singular", "torque")[col]
                        if col == 1 and min(tests[k, 4], tests_n[j, 4]) < CONTACT_RATIO:
                            # K turns indefinite while a pin is all but unloaded: the ring law
                            # holds that pin on its ring, where the real one leaves it and
                            # crosses its clearance as its force passes through zero (a click of
                            # at most 2 Ga, not a lock). Take the branch up past that zero, the
                            # pin re-seated on the other side; if no stable state is found
                            # there, this is the edge of the law's validity, not a limit.
                            event_at.pop(k)
                            if self.cross and self._cross(k, u, p, t, tests, u_ref, hh_ok[j]):
                                kind[k] = None
                                switches[k] += 1
                                steps[k] += 1
                                hist_p[k].append(float(p[k]))
                                hist_t[k].append(
                                    path.torque(np.array([k]), u[k : k + 1], p[k : k + 1])[0]
                                )
                            else:
                                kind[k] = "contact"
                        continue
                    if unloads[j]:
                        # A pin's force passes through zero within the parameter's
                        # tolerance: in the physical (unilateral) law the pin floats across its
                        # clearance and seats on the other side, which the ring law cannot
                        # follow. Re-seat it there (an active-set step) and go on.
                        if not self._reseat(k, un_ok[j], pn_ok[j], u, p, t, tests, u_ref):
                            kind[k] = "contact"
                            event_at.pop(k, None)
                        else:
                            switches[k] += 1
                            steps[k] += 1
                            hist_p[k].append(float(p[k]))
                            hist_t[k].append(
                                path.torque(np.array([k]), u[k : k + 1], p[k : k + 1])[0]
                            )
                        continue
                    u[k], p[k], t[k], tests[k] = un_ok[j], pn_ok[j], tn[j], tests_n[j]
                    steps[k] += 1
                    hist_p[k].append(float(p[k]))
                    hist_t[k].append(tq_n[j].copy())
                    if its_ok[j] <= GROWTH_ITERATIONS:
                        h[k] = min(h[k] * STEP_GROWTH, self.max_step)
                    if p[k] >= self.p_max[k]:
                        kind[k] = "bound"
            h[active[~ok]] *= STEP_SHRINK
            kind[active[(h[active] < MIN_STEP) & (kind[active] == None)]] = "stalled"  # noqa: E711
            active = np.flatnonzero(kind == None)  # noqa: E711
        kind[kind == None] = "stalled"  # noqa: E711  (max_steps exhausted)
        mode = np.zeros_like(u)
        parameter = np.where(kind == "bound", np.minimum(p, self.p_max), p)
        parameter = np.where(kind == "unstable_start", self.p_start, parameter)
        parameter = np.where(kind == "stalled", np.nan, parameter)
        if event_at and self.locate:
            self._locate(event_at, kind, u, parameter, mode, u_ref, hist_p, hist_t)
        torque = path.torque(idx_all, u, np.nan_to_num(parameter))
        opening = path.opening(idx_all, u, np.nan_to_num(parameter))
        d = _pin_gap_ratio(path, idx_all, u, np.nan_to_num(parameter))
        return PathEvent(
            kind=kind,
            parameter=parameter,
            u=u,
            mode=mode,
            torque=torque,
            opening=opening,
            all_pins_bear=d,
            steps=steps,
            switches=switches,
            history_parameter=hist_p,
            history_torque=hist_t,
        )

    def _land(self, k, u, p, u_ref, t):
        """Correct problem k from its last accepted point onto p = p_max exactly (a corrector
        whose hyperplane fixes the parameter). On success, if no event lies between (the
        landed state is stable, below 180 deg and the torque limit, every pin bearing),
        updates ``u``, ``p`` and returns the torques there; else None."""
        M = len(self.solver.free)
        along_p = np.zeros((1, M + 1))
        along_p[0, M] = 1.0
        rows = np.array([k])
        h = np.array([(self.p_max[k] - p[k]) / self.path.scale])
        ul, pl, okl, _ = self.correct(rows, u[rows], p[rows], along_p, h, u_ref[rows])
        if not okl[0]:
            return None
        pl = np.array([self.p_max[k]])
        tl, low, op, tq = self.point_data(rows, ul, pl, t[rows], u_ref[rows])
        tests = self._tests(rows, ul, pl, tl, low, op, tq)[0]
        if np.any(tests[1:4] <= 0) or tests[4] < 0 or tl[0, M] * t[k, M] < 0:
            return None
        u[k], p[k] = ul[0], self.p_max[k]
        return tq[0]

    def _reseat(self, k, u_new, p_new, u, p, t, tests, u_ref) -> bool:
        """Problem k past a pin whose force passes through zero: the pin floats across its
        clearance and seats on the other side (the unilateral law's active-set step).

        Tried in turn, each from ``u_new`` (the corrected state at ``p_new``, where the pins
        that unload would pull on the ring law): (1) flip those pins to the opposite side of
        their ring (one tangent solve that moves their seat by twice the gap, then Newton on
        the ring law); (2) Newton on the physical, unilateral law, whose energy line search
        lets the free pin float to its new seat; (3) a fresh solve that seats every pin along
        its rigid-statics force. The first stable equilibrium in which every pin bears
        updates the state, tangent and tests of problem k; False if none is found."""
        rows = np.array([k])
        pn = np.array([p_new])
        path, solver = self.path, self.solver
        X, F_ext, gap = path.geometry(rows, pn), path.external(rows, pn), path.gap(rows, pn)
        d = pin_displacement(u_new[None], solver.frame)
        pulls = np.linalg.norm(d, axis=-1) < gap  # the ring force k (|d| - Ga) < 0
        candidates = []
        if pulls.any():
            flipped = np.where(pulls, -gap, gap)  # move those seats by -2 Ga along d
            flip = u_new[None] + solver.gap_predictor(X, u_new[None], gap, flipped)
            candidates.append((flip, True))
        candidates.append((u_new[None].copy(), False))
        for start, bilateral in candidates:
            ok, _ = solver._newton(X, start, F_ext, gap, np.ones(1, dtype=bool), bilateral)
            if ok[0] and self._accept(k, start[0], p_new, u, p, t, tests, u_ref):
                return True
        fresh = path.fresh(rows, pn)
        return bool(np.all(np.isfinite(fresh))) and self._accept(
            k, fresh[0], p_new, u, p, t, tests, u_ref
        )

    def _cross(self, k, u, p, t, tests, u_ref, h) -> bool:
        """Problem k past the zero of a pin's force that the ring law cannot follow (the pins
        below :data:`CONTACT_RATIO` of the largest force at the last point).

        The parameter is stepped on from the last point by the step's own parameter change,
        then twice that, and so on (:data:`CROSS_TRIES` times, never more than
        :data:`CROSS_REACH` of the parameter's scale: far too short to pass over a fold's
        snap-through, which the state found would not be near). At each, those pins are
        flipped to the other side of their ring (their force has turned round) and Newton
        runs on the ring law, or else a fresh solve seats every pin along its rigid-statics
        force; the first stable state in which every pin bears is taken (:meth:`_accept`)."""
        M = len(self.solver.free)
        rows = np.array([k])
        scale = self.path.scale
        d = np.linalg.norm(pin_displacement(u[k][None], self.solver.frame), axis=-1)
        force = d - self.path.gap(rows, p[rows])
        weak = force < CONTACT_RATIO * np.abs(force).max()
        if not weak.any():
            return False
        step = max(h * abs(t[k, M]), self.tol_p) * scale
        for attempt in range(CROSS_TRIES):
            dp = step * 2.0**attempt
            if dp > CROSS_REACH * scale:
                break
            pn = np.array([p[k] + dp])
            along = dp / max(abs(t[k, M]) * scale, MIN_TANGENT_SIZE)  # the arc to get there
            guess = u[k][None].copy()
            guess[:, self.solver.free] += along * t[k, :M] * u_ref[k]
            X = self.path.geometry(rows, pn)
            gap = self.path.gap(rows, pn)
            with np.errstate(all="ignore"):
                guess += self.solver.gap_predictor(X, guess, gap, np.where(weak, -gap, gap))
                F_ext = self.path.external(rows, pn)
                ok, _ = self.solver._newton(X, guess, F_ext, gap, np.ones(1, dtype=bool), True)
            if ok[0] and self._accept(k, guess[0], pn[0], u, p, t, tests, u_ref):
                return True
            fresh = self.path.fresh(rows, pn)
            if np.all(np.isfinite(fresh)):
                if self._accept(k, fresh[0], pn[0], u, p, t, tests, u_ref):
                    return True
        return False

    def _accept(self, k, u_new, p_new, u, p, t, tests, u_ref) -> bool:
        """Take ``u_new`` at ``p_new`` as problem k's state if it is a stable equilibrium below
        180 deg and the torque limit with every pin bearing; False (nothing changed) if not."""
        rows = np.array([k])
        un, pn = u_new[None], np.array([p_new])
        tn, low, op, tq = self.point_data(rows, un, pn, t[rows], u_ref[rows])
        tn_tests = self._tests(rows, un, pn, tn, low, op, tq)[0]
        if np.any(tn_tests[1:4] <= 0) or tn_tests[4] < 0:
            return False
        u[k], p[k], t[k], tests[k] = u_new, p_new, tn[0], tn_tests
        return True

    def _locate(self, event_at, kind, u, parameter, mode, u_ref, hist_p, hist_t):
        """Locate each bracketed event on its arc (Illinois secant on the test function), all
        such problems together; writes the located state into ``u``, ``parameter``, ``mode``."""
        keys = np.array(sorted(event_at))
        M = len(self.solver.free)
        u0 = np.stack([event_at[k][0] for k in keys])
        p0 = np.array([event_at[k][1] for k in keys])
        t0 = np.stack([event_at[k][2] for k in keys])
        col = np.array([event_at[k][5] for k in keys])
        f_lo = np.array([event_at[k][3][event_at[k][5]] for k in keys])
        s_lo = np.zeros(len(keys))
        s_hi = np.array([event_at[k][4] for k in keys])
        f_hi = np.full(len(keys), np.nan)
        ref = u_ref[keys]
        # the far end's test values (the state there was not kept: recompute by correction)
        best_u, best_p, best_t = u0.copy(), p0.copy(), t0.copy()
        uh, ph, okh, _ = self.correct(keys, u0, p0, t0, s_hi, ref)
        th, lowh, oph, tqh = self.point_data(keys, uh, ph, t0, ref, bool(np.any(col == 1)))
        f_hi = self._tests(keys, uh, ph, th, lowh, oph, tqh)[np.arange(len(keys)), col]
        side = np.zeros(len(keys), dtype=int)  # Illinois: halve the end kept twice
        last_p = p0.copy()
        # a far end whose corrector failed is no reason to stop: its test value is unknown,
        # so the bracket is bisected until a trial lands past the event (a fold would
        # otherwise be reported at the last accepted point, short of it by up to a step:
        # 1 % of Ga* for some non-uniform clearance patterns)
        f_hi = np.where(okh, f_hi, np.nan)
        # the bracket's far end, where its state is known (trials may start from it)
        high_u, high_p, high_t, high_known = uh.copy(), ph.copy(), th.copy(), okh.copy()
        # a trial whose corrector fails past a known far end says nothing of the event: the
        # bracket is kept, and the next trials stay below it (halfway from the lower end)
        # until one converges
        cap = s_hi.copy()
        # the ends' test values before the Illinois scaling (a fold's rise to its top)
        true_lo, true_hi = f_lo.copy(), f_hi.copy()
        done = np.zeros(len(keys), dtype=bool)
        for _ in range(LOCATE_ITERATIONS):
            todo = np.flatnonzero(~done)
            if len(todo) == 0:
                break
            denom = f_lo[todo] - f_hi[todo]
            secant = np.isfinite(denom) & (denom != 0)
            s = np.where(
                secant,
                s_lo[todo] + f_lo[todo] * (s_hi[todo] - s_lo[todo]) / np.where(secant, denom, 1.0),
                0.5 * (s_lo[todo] + s_hi[todo]),
            )
            s = np.clip(
                s,
                s_lo[todo] + SECANT_SAFEGUARD * (s_hi[todo] - s_lo[todo]),
                s_hi[todo] - SECANT_SAFEGUARD * (s_hi[todo] - s_lo[todo]),
            )
            capped = cap[todo] < s_hi[todo]
            s = np.where(capped, np.minimum(s, 0.5 * (s_lo[todo] + cap[todo])), s)
            # Newton starts from the bracket's nearer end whose state is known
            upper = high_known[todo] & (s - s_lo[todo] > s_hi[todo] - s)
            pick = upper[:, None]
            near = (
                np.where(pick, high_u[todo], best_u[todo]),
                np.where(upper, high_p[todo], best_p[todo]),
                np.where(pick, high_t[todo], best_t[todo]),
            )
            us, ps, oks, _ = self.correct(
                keys[todo], u0[todo], p0[todo], t0[todo], s, ref[todo], near
            )
            # only a bifurcation's test reads the inertia
            ts, lows, ops, tqs = self.point_data(
                keys[todo], us, ps, t0[todo], ref[todo], inertia=bool(np.any(col[todo] == 1))
            )
            fs = self._tests(keys[todo], us, ps, ts, lows, ops, tqs)[
                np.arange(len(todo)), col[todo]
            ]
            for j, i in enumerate(todo):
                if not oks[j] or not np.isfinite(fs[j]):
                    if np.isfinite(f_hi[i]):
                        cap[i] = s[j]  # keep the bracket; try nearer the lower end
                    else:  # the far end unknown: shorten the bracket from above
                        s_hi[i] = cap[i] = s[j]
                        high_known[i] = False
                    continue
                if fs[j] > 0:
                    s_lo[i], f_lo[i], true_lo[i] = s[j], fs[j], fs[j]
                    best_u[i], best_p[i], best_t[i] = us[j], ps[j], ts[j]
                    if side[i] == 1:
                        f_hi[i] *= ILLINOIS_FACTOR
                    side[i] = 1
                else:
                    s_hi[i], f_hi[i], true_hi[i] = s[j], fs[j], fs[j]
                    high_u[i], high_p[i], high_t[i], high_known[i] = us[j], ps[j], ts[j], True
                    if side[i] == -1:
                        f_lo[i] *= ILLINOIS_FACTOR
                    side[i] = -1
                cap[i] = s_hi[i]
                moved = abs(ps[j] - last_p[i]) / self.path.scale
                last_p[i] = ps[j]
                # the payload's tolerance is relative (0.02 % of the multiplier)
                tolerance = (
                    PARAMETER_TOLERANCE["payload"]
                    * max(abs(ps[j]), MIN_MULTIPLIER)
                    / self.path.scale
                    if self.path.kind == "payload"
                    else self.tol_p
                )
                if col[i] == 0:
                    # a fold: p(s) is flat at its top, so two trials close in p may still
                    # straddle it well below; done when an end is within the tolerance of
                    # the top, by the rise of p that a linear dp/ds between the ends gives
                    rise = _fold_rise(s_lo[i], s_hi[i], true_lo[i], true_hi[i])
                    near_top = moved < tolerance and min(rise) < tolerance
                    if near_top or (s_hi[i] - s_lo[i]) < MIN_BRACKET:
                        done[i] = True
                        if rise[1] < rise[0]:  # the end past the top is nearer it
                            best_u[i], best_p[i], best_t[i] = high_u[i], high_p[i], high_t[i]
                        if np.isfinite(min(rise)):
                            # the top itself, to second order in the bracket (the state is
                            # the nearer end's, within the tolerance of it)
                            best_p[i] += min(rise) * self.path.scale
                elif moved < tolerance or (s_hi[i] - s_lo[i]) < MIN_BRACKET:
                    done[i] = True
        for j, k in enumerate(keys):
            u[k], parameter[k] = best_u[j], best_p[j]
            hist_p[k].append(float(best_p[j]))
            vec = np.zeros(u.shape[1])
            if kind[k] == "fold":
                vec[self.solver.free] = best_t[j, :M] * ref[j]
            elif kind[k] in ("bifurcation", "contact"):
                _, K, _, _ = self.path.residual(np.array([k]), best_u[j : j + 1], best_p[j : j + 1])
                w, V = np.linalg.eigh(0.5 * (K[0] + K[0].T))
                vec[self.solver.free] = V[:, 0]
            norm = np.linalg.norm(vec)
            mode[k] = vec / norm if norm > 0 else vec
        torque = self.path.torque(keys, best_u, best_p)
        for j, k in enumerate(keys):
            hist_t[k].append(torque[j])


def _fold_rise(s_lo, s_hi, f_lo, f_hi) -> tuple[float, float]:
    """How far p (scaled) rises from each end of a fold's bracket to the top, with dp/ds
    linear between the ends' values ``f_lo`` > 0 > ``f_hi`` (inf where an end is unknown)."""
    if not (np.isfinite(f_lo) and np.isfinite(f_hi) and f_lo > 0 > f_hi):
        return np.inf, np.inf
    top = s_lo + f_lo * (s_hi - s_lo) / (f_lo - f_hi)
    return 0.5 * f_lo * (top - s_lo), -0.5 * f_hi * (s_hi - top)


def pins_bear(frame, u, gap) -> np.ndarray:
    """Whether every pin bears at the states ``u`` (B, 3N) with the gaps ``gap`` (B, P), m:
    |d| >= Ga within round-off (:data:`BEARS_SLACK`), (B,) bool."""
    d = np.linalg.norm(pin_displacement(u, frame), axis=-1)
    return np.all((d >= gap * (1 - BEARS_SLACK)) | (gap <= 0), axis=1)


def _pin_gap_ratio(path: ParameterPath, idx, u, p) -> np.ndarray:
    """Whether every pin bears at the state (:func:`pins_bear`) (B,) bool."""
    return pins_bear(path.solver.frame, u, path.gap(idx, p))


def mode_segment(solver: FrameSolver, path: ParameterPath, idx, u, p, mode) -> np.ndarray:
    """The segment that leads the snap: the one whose opening angle moves most along the mode.

    Parameters
    ----------
    solver : FrameSolver
        The frame solver.
    path : ParameterPath
        The problems.
    idx : numpy.ndarray of int, shape (B,)
        Rows of the path.
    u : numpy.ndarray, shape (B, 3N)
        States at the critical points.
    p : numpy.ndarray, shape (B,)
        Parameters there.
    mode : numpy.ndarray, shape (B, 3N)
        Critical modes (:class:`PathEvent`).

    Returns
    -------
    numpy.ndarray of int, shape (B,)
        Segment, 1-based (tip links = n); 0 where there is no mode.

    Examples
    --------
    At the 1 kg clearance fold of the prototype the top segment leads (docs/model.md):

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.continuation import Continuation, ParameterPath, mode_segment
    >>> from mera.deformation.nonlinear import FrameSolver
    >>> d = resolve_design("iros2019")
    >>> solver = FrameSolver(d)
    >>> q1, q2 = (np.array([q]) for q in d.contracted_posture)
    >>> load = np.array([[0.0, -9.8]])
    >>> path = ParameterPath(solver, "clearance", q1, q2, load, np.zeros(1))
    >>> start = solver.solve(q1, q2, load, 0.0)
    >>> e = Continuation(path, np.zeros(1), start.u, 100e-6).run()
    >>> int(mode_segment(solver, path, np.array([0]), e.u, e.parameter, e.mode)[0])
    8
    """
    eps = MODE_PROBE / np.maximum(np.abs(mode).max(axis=1), TINY_LENGTH)
    a0 = path.opening(idx, u, p)
    a1 = path.opening(idx, u + eps[:, None] * mode, p)
    change = np.abs(np.angle(np.exp(1j * (a1 - a0))))
    has = np.abs(mode).max(axis=1) > 0
    return np.where(has, change.argmax(axis=1) + 1, 0)


def equilibria_by_clearance(solver: FrameSolver, q1, q2, load, clearance, extra=None):
    """The bilateral-law equilibrium at a clearance, reached by following it from Ga = 0.

    The rescue of :meth:`FrameSolver.solve` for postures its load and gap stepping misses.

    Parameters
    ----------
    solver : FrameSolver
        The frame solver.
    q1, q2 : numpy.ndarray, shape (B,)
        Postures, rad.
    load : numpy.ndarray, shape (B, 2)
        Tip loads, N.
    clearance : float or array_like, shape (P,) or (B, P)
        Ga of every pin, or each pin's gap (the frame's pin order), m: followed as a scale of
        the whole vector from 0.
    extra : numpy.ndarray, shape (B, 3N), optional
        Nodal loads beside the weights and the tip load (:meth:`FrameSolver.external`), N.

    Returns
    -------
    u : numpy.ndarray, shape (B, 3N)
        Displacements.
    ok : numpy.ndarray of bool, shape (B,)
        Whether the stable branch reaches the clearance (False: it folds, bifurcates or
        reaches 180 deg before, or has no stable start).

    Examples
    --------
    Without payload the prototype's contracted posture holds at its 10 um clearance:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.continuation import equilibria_by_clearance
    >>> from mera.deformation.nonlinear import FrameSolver
    >>> d = resolve_design("iros2019")
    >>> q1, q2 = (np.array([q]) for q in d.contracted_posture)
    >>> u, ok = equilibria_by_clearance(FrameSolver(d), q1, q2, np.zeros((1, 2)), 10e-6)
    >>> bool(ok[0])
    True
    """
    B = len(q1)
    gaps = row_gaps(solver, clearance, B, rows_1d=False)
    top = gaps.max(axis=1)  # the path's parameter: the largest pin's gap
    start = solver.solve(
        q1, q2, load, 0.0, load_steps=LOAD_STEPS, retry_steps=RETRY_STEPS, extra=extra
    )
    path = ParameterPath(
        solver, "clearance", q1, q2, load, np.zeros(B), gap_pattern=gaps, extra=extra
    )
    event = Continuation(path, np.zeros(B), start.u, top, land_on_bound=True, locate=False).run()
    ok = (event.kind == "bound") & np.isclose(event.parameter, top, rtol=LANDED_RTOL, atol=0)
    return event.u, ok
