"""Exception tree of rawsafe.

Every error derives from :class:`RawsafeError`; argument errors also derive from
the matching builtin so that ``except ValueError`` keeps working.  Monitors
*return* unsafe verdicts; they raise only on misuse (bad input).
"""

from __future__ import annotations


class RawsafeError(Exception):
    """Root of every exception raised by rawsafe."""


class InvalidArgument(RawsafeError, ValueError):
    """An argument is malformed: wrong shape, NaN/inf, out of range, degenerate.

    The message names the argument (``field``) and the offending value.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class InfeasibleScene(RawsafeError):
    """No ellipse separates the footprint from the obstacle points.

    Raised by the safety filter, e.g. when an obstacle point lies inside the body
    (then every convex f with f <= -1 on the corners has f <= -1 there too).
    """


class SolverFailed(RawsafeError):
    """Every back-end of the fallback chain failed or returned an answer the monitor rejected.

    ``attempts`` holds one :class:`rawsafe.sdp.SolveAttempt` per try.
    """

    def __init__(self, message: str, attempts: tuple = ()) -> None:
        self.attempts = attempts
        super().__init__(message)


class MissingExtra(RawsafeError, ImportError):
    """An optional dependency is not installed; the message names the extra that installs it."""
