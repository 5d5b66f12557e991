"""The monitor in your planner, in ten lines: point cloud -> certified ellipse -> certified motion.

    python3 examples/point_cloud_to_certified_motion.py
"""

import numpy as np

from rawsafe import ArcMotion, Footprint, LocalScene, Pose, certificate, safe_duration, safety_filter

body = Footprint.from_nav2("[[0.6, 0.4], [0.6, -0.4], [-0.6, -0.4], [-0.6, 0.4]]")   # or robot_radius=0.5
cloud = np.array([[3.0, 1.0], [3.2, -0.5], [4.0, 2.0], [2.5, -2.0]])    # obstacle points, robot frame (m)
result = safety_filter(LocalScene.build(cloud, goal=[10.0, 0.0], footprint=body))  # certified, or it raises
psi = result.ellipse                        # body at f <= -1, every point at f >= 1, P >= I: decided exactly
plan = [ArcMotion(start=Pose(0.0, 0.0, 0.0), length=3.0, gear=1, steer=1, turning_radius=2.0)]
T, verdict = safe_duration(psi, body, plan, t_max=4.0, speed=0.5)     # seconds at 0.5 m/s inside {f <= 0}
cert = certificate(verdict)                 # JSON; `rawsafe verify` re-checks it without rawsafe's solver

if __name__ == "__main__":
    print(f"ellipse: semi-axes {psi.semi_axes().round(2).tolist()} m, monitor {result.verdict.safe}")
    print(f"may drive {T:.3f} s of the {plan[0].length / 0.5:.1f} s arc: {'SAFE' if verdict.safe else 'STOP'}")
    print(f"certificate: {cert['kind']}, {len(cert['checks'])} checks")
