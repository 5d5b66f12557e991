"""Moving obstacles: passive safety with a stated obstacle speed, and the test that the world contradicts the map.

**The model** (``ErrorBounds.obstacle_speed`` V, stated by the user): every obstacle point moves at most V m/s
(people, other robots; a wall is an obstacle that happens not to move).  The sensor assumption S and the error
bounds hold at every scan as before.

**Evidence ages with time** (proofs/passive_safety.py).  A scan at time t (odometer s) that shows a cell c free
grown by mu (c + B(mu) free, in its odometry frame) says: at t no obstacle point lies within mu of c.  A point
that is in c at a time T >= t was within V (T - t) of c at t, so if

    reach = drift(s' - s, lever) + V (T - t) <= mu,

(drift the odometry's margin, rawsafe.core.drift; 0 without odometry) no obstacle point is in c at any time in
[t, T], wherever the motion from odometer s' places it.  :class:`rawsafe.core.drift.EvidenceStamps` keeps, per
band mu, the latest scan's reading and time; :func:`rawsafe.core.drift.evidence_reach` is the sum.

**Passive safety** (Mitsch, Ghorbal, Vogelbacher & Platzer, IJRR 2017: no collision while the robot moves).  A
command decided at the scan time t is certified when every cell its motions and its braking sweep is usable at
the time T the robot is at rest at the latest (:func:`rest_by`): the scan period and the latency it drives the
last command, its own duration, and speed / decel of braking.  Until T every swept point is free of anything
moving at <= V, so a contact can only happen once the robot stands still.

**The world contradicts the map** (:meth:`rawsafe.core.known_free.KnownFree.free_returns`): a return lying in a
cell the map holds free now -- by more than the range error, the drift and V times the evidence's age explain --
proves the static world (V = 0) or the stated speed false.  The shield and the planner stop in that cycle; the
verifier certifies the episode up to that step and says where the assumption broke.  numpy and the standard
library only.
"""

from __future__ import annotations

from .drift import OdometryDrift, _up, geometric_bands

#: default bands for moving obstacles: from V times this (s: a fast cycle) ...
FRESHEST_S = 0.05
#: ... to V times this (s), plus the drift's margins over the odometry bands' range
OLDEST_S = 1.0


def moving_bands(speed: float, drift: OdometryDrift | None, near: float, lever: float) -> tuple[float, ...]:
    """Default evidence margins (m) when anything moves at ``speed`` (m/s): geometric from the reach of evidence
    FRESHEST_S old beside the body (``near`` m) to that of evidence OLDEST_S old at ``lever`` m (with the
    odometry's margins over its own bands' range, when ``drift`` is given)."""
    first, last = speed * FRESHEST_S, speed * OLDEST_S
    if drift is not None:
        odo = drift.bands(near, lever)
        first, last = first + odo[0], last + odo[-1]
    return geometric_bands(first, last)


def rest_by(time: float, period: float, latency: float, rest: float, dt: float = 0.0) -> float:
    """The time (s) by which a robot whose command is decided at ``time`` is at rest if no later command comes:
    the ``latency`` it drives before the command takes effect, the command held for ``period``, ``rest`` s of
    braking, and ``dt`` more (one more period when a latency carries a command into the next cycle, whose stop
    then brakes from it)."""
    return float(_up(time + latency + period + rest + dt))
