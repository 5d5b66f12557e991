"""The planner modes: which safety argument an episode's certificates carry (one source of truth)."""

from __future__ import annotations

from enum import StrEnum

from .errors import InvalidArgument


class Mode(StrEnum):
    """``sound``: the ellipse is kept in space sensed free (:mod:`rawsafe.core.known_free`), the default;
    ``paper``: the paper-faithful RAW (its guarantee is conditional on every obstacle inside the ellipse
    having been sensed); ``awgs``: no filter, the paper's unsafe baseline.  ``raw`` is accepted for
    ``paper``."""

    SOUND = "sound"
    PAPER = "paper"
    AWGS = "awgs"

    @classmethod
    def _missing_(cls, value: object) -> Mode | None:
        return cls.PAPER if value == "raw" else None

    @classmethod
    def parse(cls, value: object, field: str = "mode") -> Mode:
        """``value`` as a Mode, or InvalidArgument naming ``field`` and the accepted names."""
        try:
            return cls(value)
        except ValueError:
            raise InvalidArgument(field, f"must be one of {CHOICES}, got {value!r}") from None


#: Every name the command line and the scenario files accept.
CHOICES = (*(m.value for m in Mode), "raw")
