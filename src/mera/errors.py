"""Exceptions that carry a user-facing message.

Anything raised as :class:`MeraError` is a user mistake (bad file, impossible target,
out-of-range value): the CLI prints ``error: <message>`` on one line and exits with status 2.
Any other exception is a bug in ``mera``.
"""

from __future__ import annotations


class MeraError(ValueError):
    """A problem with the user's input, reported as one line."""


class DesignError(MeraError):
    """An invalid scissor design (file, preset or keyword values)."""


class PostureError(MeraError):
    """A posture that cannot be evaluated (q1 >= q2, NaN, outside (0, pi))."""


class ReachError(MeraError):
    """A target outside the reachable set or the design's angle limits."""


class Interrupted(BaseException):
    """SIGINT or SIGTERM arrived (raised by the CLI's signal handler, so that every
    ``finally`` runs and removes its scratch files). A BaseException, like KeyboardInterrupt,
    so that no ``except Exception`` swallows it; not a KeyboardInterrupt, which typer turns
    into a silent exit. ``signum`` is the signal's number."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum
