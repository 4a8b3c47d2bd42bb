"""A frame solver that remembers the equilibria it has found, posture by posture.

The verdict solves an extension path, then its strength checks ask the frame for the member
forces of the same postures, and the report asks again for the strength along the path; each
used to solve the frame once more. :class:`MemoFrameSolver` answers a posture it has already
solved (the same angles, tip load, pin gaps and solver options, equal to the bit) from its
memory and solves only the others, as one batch.

Why this is exact: :meth:`FrameSolver.solve` treats the postures of a batch independently
(every Newton iteration, retry and continuation is masked per posture), so the equilibrium of a
posture does not depend on the batch it was solved in, and a remembered one is the one a fresh
solve gives. Only the batch's total ``iterations`` differs: it counts the postures solved now.
"""

from __future__ import annotations

import inspect
from collections import OrderedDict
from typing import Any

import numpy as np

from .nonlinear import FrameSolution, FrameSolver

#: Postures a memo keeps (the oldest are forgotten first): about 3 kB each for the prototype.
MEMO_CAPACITY = 20_000

_SOLVE = inspect.signature(FrameSolver.solve)


class MemoFrameSolver(FrameSolver):
    """A :class:`~mera.deformation.nonlinear.FrameSolver` that remembers its equilibria.

    Parameters
    ----------
    design : ScissorDesign
        The design.
    elements_per_half : int, optional
        Beam elements per link portion.
    capacity : int, optional
        Postures remembered at most (:data:`MEMO_CAPACITY`).

    Notes
    -----
    The memory is the one mutable part of the solver. Two threads that solve the same posture
    at once both solve it and store equal results; nothing else is shared between calls.
    A call with an option the memo does not know (one a later solver adds) is solved afresh.

    Examples
    --------
    The second solve of the same postures is answered from the memory, with the same result:

    >>> import numpy as np
    >>> from mera.design import resolve_design
    >>> from mera.deformation.memo import MemoFrameSolver
    >>> d = resolve_design("iros2019")
    >>> solver = MemoFrameSolver(d)
    >>> q1, q2 = np.radians([5.0, 30.0]), np.radians([175.0, 150.0])
    >>> load = np.zeros((2, 2))
    >>> first = solver.solve(q1, q2, load, 1e-5)
    >>> again = solver.solve(q1[::-1], q2[::-1], load, 1e-5)
    >>> bool(np.array_equal(first.u[::-1], again.u)), again.iterations, solver.remembered
    (True, 0, 2)
    """

    def __init__(self, design, elements_per_half: int = 1, capacity: int = MEMO_CAPACITY):
        # set before the base class freezes its attributes; only the dict's content changes
        self._memo: OrderedDict[bytes, tuple] = OrderedDict()
        self._capacity = int(capacity)
        super().__init__(design, elements_per_half)

    @property
    def remembered(self) -> int:
        """How many postures the memory holds."""
        return len(self._memo)

    def solve(self, q1, q2, load, clearance, *args, **options) -> FrameSolution:
        """:meth:`FrameSolver.solve`, answering remembered postures from the memory."""
        try:
            bound = _SOLVE.bind(self, q1, q2, load, clearance, *args, **options)
        except TypeError:
            return super().solve(q1, q2, load, clearance, *args, **options)
        bound.apply_defaults()
        chosen = {k: v for k, v in bound.arguments.items() if k not in _POSITIONAL}
        if len(q1) == 0 or any(
            v is not None and not isinstance(v, (bool, int, float)) for v in chosen.values()
        ):
            # nothing to remember, or an option that is an array (a later solver's extra
            # loads): solved afresh
            return super().solve(q1, q2, load, clearance, *args, **options)
        q1 = np.asarray(q1, dtype=float)
        q2 = np.asarray(q2, dtype=float)
        load = np.asarray(load, dtype=float)
        B = len(q1)
        gaps = self.pin_gaps(clearance, B)
        rows = _row_keys(q1, q2, load, gaps, repr(sorted(chosen.items())))
        known: list[Any] = [self._memo.get(key) for key in rows]  # one dict look-up a posture
        missing = np.array([k is None for k in known], dtype=bool)
        fresh = None
        if missing.any():
            idx = np.flatnonzero(missing)
            fresh = super().solve(q1[idx], q2[idx], load[idx], gaps[idx], **chosen)
            for j, i in enumerate(idx):
                entry = tuple(np.array(getattr(fresh, name)[j]) for name in _FIELDS)
                known[i] = entry
                self._remember(rows[i], entry)
        for key in (rows[i] for i in np.flatnonzero(~missing)):
            self._memo.move_to_end(key)
        stacked: dict[str, Any] = {
            name: np.stack([entry[f] for entry in known]) for f, name in enumerate(_FIELDS)
        }
        return FrameSolution(iterations=0 if fresh is None else fresh.iterations, **stacked)

    def solve_past_branch_end(self, q1, q2, load, clearance) -> FrameSolution:
        """Solve postures known to lie past the end of their stable branch in clearance, and
        remember them as :meth:`solve` with its default options would answer them.

        For a posture whose clearance exceeds its critical clearance (the fold, bifurcation or
        180° located by :func:`mera.analysis.critical.critical_clearance`, or a start without
        a stable equilibrium), the default solve's rescue, which follows the same branch from
        Ga = 0 (:func:`mera.deformation.continuation.equilibria_by_clearance`), cannot reach
        the clearance and leaves the result as it was: the solve without it gives the same
        answer, for a fraction of the time. The caller vouches for the critical clearance.
        ``clearance`` is any form :meth:`pin_gaps` takes, a (B, P) array of each posture's
        gaps included, so that postures of several clearances share one batch: a posture that
        locks takes every Newton to its iteration limit, a cost that hardly depends on how
        many postures share the batch.
        """
        q1 = np.asarray(q1, dtype=float)
        q2 = np.asarray(q2, dtype=float)
        load = np.asarray(load, dtype=float)
        gaps = self.pin_gaps(clearance, len(q1))
        if len(q1) == 0:
            return super().solve(q1, q2, load, gaps)
        bound = _SOLVE.bind(self, q1, q2, load, gaps)
        bound.apply_defaults()
        defaults = {k: v for k, v in bound.arguments.items() if k not in _POSITIONAL}
        result = super().solve(q1, q2, load, gaps, **{**defaults, "rescue": False})
        rows = _row_keys(q1, q2, load, gaps, repr(sorted(defaults.items())))
        for j, key in enumerate(rows):
            self._remember(key, tuple(np.array(getattr(result, name)[j]) for name in _FIELDS))
        return result

    def _remember(self, key: bytes, entry: tuple) -> None:
        self._memo[key] = entry
        if len(self._memo) > self._capacity:
            self._memo.popitem(last=False)


_POSITIONAL = ("self", "q1", "q2", "load", "clearance")
_FIELDS = ("X", "u", "holding_torque", "pin_displacement", "converged", "load_factor")


def _row_keys(q1, q2, load, gaps, options: str) -> list[bytes]:
    """One key a posture: its angles, load and gaps as bytes, and the solver's options."""
    data = np.ascontiguousarray(
        np.concatenate([q1[:, None], q2[:, None], load.reshape(len(q1), -1), gaps], axis=1)
    )
    tail = options.encode()
    return [row.tobytes() + tail for row in data]


#: The design values a frame solver does not use: designs that differ in these alone share one
#: (a stopper changes the limits, preloaded bearings the clearance, which every solve is given).
_NOT_IN_THE_FRAME = ("name", "limits", "motors", "payload")
_CLEARANCE_KEYS = (
    "clearance",
    "clearance_base",
    "clearance_outer",
    "clearance_crossing",
    "clearance_tip",
)


def frame_key(design) -> str:
    """What a frame solver of ``design`` depends on, as text: the design without its name,
    limits, motors, payload and clearances.

    Examples
    --------
    >>> from mera.design import resolve_design
    >>> from mera.deformation.memo import frame_key
    >>> d = resolve_design("iros2019")
    >>> stopped = d.with_changes(limits={"max_base_angle_deg": 160.0})
    >>> stiffer = d.with_changes(material={"youngs_modulus": 7e10})
    >>> frame_key(stopped) == frame_key(d), frame_key(stiffer) == frame_key(d)
    (True, False)
    """
    import json

    data = design.to_dict()
    for name in _NOT_IN_THE_FRAME:
        data.pop(name, None)
    for name in _CLEARANCE_KEYS:
        data.get("joints", {}).pop(name, None)
    return json.dumps(data, sort_keys=True)


class SolverPool:
    """One :class:`MemoFrameSolver` per frame, shared by every analysis of a run (the report,
    the solutions): a posture solved for one of them is not solved again for another.

    Examples
    --------
    >>> from mera.design import resolve_design
    >>> from mera.deformation.memo import SolverPool
    >>> d = resolve_design("iros2019")
    >>> pool = SolverPool()
    >>> pool.solver(d) is pool.solver(d.with_changes(joints={"clearance": 1e-6}))
    True
    """

    def __init__(self) -> None:
        self._solvers: dict[str, MemoFrameSolver] = {}

    def solver(self, design) -> MemoFrameSolver:
        """The pool's solver of ``design``'s frame."""
        key = frame_key(design)
        found = self._solvers.get(key)
        if found is None:
            found = self._solvers[key] = MemoFrameSolver(design)
        return found
