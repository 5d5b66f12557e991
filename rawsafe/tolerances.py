"""The numerical constants shared across layers: value, unit, and which way each errs.

Safety decisions in the monitor do not use tolerances: they are decided exactly
(float filter with a proven error bound, rational fallback).  The constants here
bound *inputs* and steer *untrusted* numerics; none of them can turn an unsafe
configuration into a "safe" verdict.  Constants used by one module only are named
at the top of that module (the trusted core's with the reasoning that bounds them).
"""

from __future__ import annotations

#: Largest accepted absolute coordinate, in metres, of any point given to rawsafe
#: (robot-frame or world-frame).  Rejects garbage such as 1e6 early; also keeps
#: every float product far from overflow, which the error bounds in
#: :mod:`rawsafe._exact` rely on.  Errs towards rejecting input.
MAX_COORDINATE_M = 1.0e4

#: Largest accepted absolute value of an ellipse coefficient (P, q, r).  Same purpose.
MAX_COEFFICIENT = 1.0e12

#: Lower bound on r = f(0) added to the SDP, in units of f.  The paper's program
#: is unbounded below whenever a quadric strictly separates the body and every
#: grid point and the goal from the obstacles (an empty cloud, say): scaling
#: (P, q, r) by t > 1 keeps every constraint and drives -log det P to -inf.
#: The bound makes the program well posed; where it is inactive the optimum is
#: the paper's (a convex program's local optimum off an extra constraint is
#: global).  Reports say when it is active.  Affects optimality only, not safety.
R_LOWER_BOUND = 100.0

#: Relative back-off applied when the filter scales a solver answer (P, q, r) by
#: t >= 1 so that the hard constraints hold strictly despite solver round-off.
#: Scaling makes corners more negative and obstacles more positive, so it can
#: only help safety; it perturbs the objective by O(t - 1).
SCALE_BACKOFF = 1.0e-9

#: Relative shrink of a float root before it is certified exactly (motion checks).
ROOT_SHRINK = 1.0e-9

#: Smallest accepted turning radius of an arc, in metres.  Refuses degenerate input (a radius of
#: 1e-320 m makes L / rho overflow); any arc of a full turn or more is checked as the whole circle.
MIN_TURNING_RADIUS_M = 1.0e-3
