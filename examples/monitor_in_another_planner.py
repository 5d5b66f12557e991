"""Use rawsafe's trusted monitor inside another planner (no solver needed).

A toy planner proposes to drive straight ahead or on an arc; the monitor decides,
exactly, whether the motion keeps the body inside a given safe ellipse, and how
long it may drive.  Run: python examples/monitor_in_another_planner.py
"""

import json
import math

from rawsafe import ArcMotion, Ellipse, Footprint, LineMotion, Pose, certificate, check_step, safe_duration

# A safe region from anywhere (here: a disc of radius 3 m about (1, 0)), and a 1.2 x 0.8 m body.
ellipse = Ellipse(P=[[1.0, 0.0], [0.0, 1.0]], q=[-2.0, 0.0], r=-8.0)
body = Footprint.rectangle(1.2, 0.8, rear_overhang=0.3)
pose = Pose(0.0, 0.0, 0.0)
obstacles = [[4.2, 0.0], [1.0, 3.3]]

step = check_step(ellipse, body, pose, obstacles)
print(step)

for proposal in (LineMotion(pose, 5.0), ArcMotion(pose, 2 * math.pi, 1, 1, 1.0), LineMotion(pose, 2.0, -1)):
    T, verdict = safe_duration(ellipse, body, [proposal], t_max=4.0)
    print(f"{type(proposal).__name__:<10} gear {proposal.gear:+d}: may drive {T:.4f} s -> "
          f"{'SAFE' if verdict.safe else 'STOP'}")

print("certificate bytes:", len(json.dumps(certificate(step))))
