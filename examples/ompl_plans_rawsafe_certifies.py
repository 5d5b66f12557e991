"""OMPL plans, rawsafe certifies: RRT over Reeds–Shepp paths inside what one 360 deg scan has shown free.

The robot scans once at its start in a world with a wall ahead; the cells the scan shows free (sensor
assumption S, rawsafe.core.known_free) are the region.  OMPL's RRT plans to a goal past the wall's end
with rawsafe's exact checks as its validity checker and motion validator; the plan is turned into
rawsafe's Reeds–Shepp motions and certified in one check.

    python3 examples/ompl_plans_rawsafe_certifies.py       (needs: python3 -m pip install ".[experiments]")
"""

import math

import numpy as np

from rawsafe import FieldOfView, Footprint, KnownFree, Polygon, Pose, World
from rawsafe.ompl import KnownFreeRegion, certified_space_information, certify_plan, plan, plan_motions
from rawsafe.planning.sensing import RangeSensor


def main(seconds: float = 10.0, seed: int = 3) -> tuple[bool, float]:
    import ompl.util as ou

    ou.setLogLevel(ou.LogLevel.LOG_ERROR)
    ou.RNG.setSeed(seed)
    world = World((-10, -10, 10, 10), (Polygon([[2.0, -3.0], [2.6, -3.0], [2.6, 1.5], [2.0, 1.5]]),))
    body, start, goal = Footprint.square(0.6), Pose(0.0, 0.0, 0.0), (3.5, 4.0, 0.0)
    sensor = RangeSensor(FieldOfView.from_degrees(radius=8.0, half_angle_deg=180.0), math.radians(0.25))
    scan = sensor.read(world, start, 0.0)
    known = KnownFree((-9.0, -9.0, 9.0, 9.0), 0.1)
    known.add_disc(start.position, 0.6)
    known.add_scan(start.position, start.theta, scan.angles, scan.ranges, sensor.fov.radius, full_circle=True)
    region = KnownFreeRegion(known)
    si = certified_space_information(region, body, (-9, -9, 9, 9), turning_radius=1.0)
    exact, path = plan(si, start, Pose(*goal), seconds=seconds)
    if not exact:
        return False, math.nan
    motions = plan_motions(path.getStates())
    return certify_plan(region, body, motions), float(np.sum([m.length for m in motions]))


if __name__ == "__main__":
    certified, length = main()
    print(f"RRT plan of {length:.2f} m past the wall's end, certified by the monitor: {certified}")
