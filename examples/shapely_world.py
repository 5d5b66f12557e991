"""A world drawn with shapely, driven in with rawsafe, and handed back to shapely.

Obstacles as a user of shapely would make them -- a buffered point (a pillar), a polygon with a courtyard (a
hole), a union of boxes (an L), and a fence line (no area) -- become a rawsafe world: what a world cannot
hold is reported (the hole is taken as solid, the line is skipped).  The sound mode drives across it, and
the world goes back to shapely with the pillar as a polygon that contains the disc.

    python3 examples/shapely_world.py          (needs: python3 -m pip install ".[shapely]")
"""

import numpy as np

from rawsafe import PlannerConfig, Pose, run_episode
from rawsafe.world.shapely_io import world_from_shapely, world_to_shapely


def main() -> tuple[str, list[str], float]:
    from shapely.geometry import LineString, Point, box
    from shapely.ops import unary_union

    pillar = Point(6.0, 1.0).buffer(0.8)
    courtyard = box(10.0, -4.0, 14.0, 0.0).difference(box(11.0, -3.0, 13.0, -1.0))
    ell = unary_union([box(9.0, 3.0, 15.0, 4.0), box(14.0, 0.5, 15.0, 4.0)])
    fence = LineString([(2.0, -5.0), (2.0, -3.0)])
    world, skipped = world_from_shapely([pillar, courtyard, ell, fence], bounds=(-2.0, -6.0, 20.0, 7.0))
    result = run_episode(world, Pose(0.0, 1.0, 0.0), np.array([18.0, 1.5]), PlannerConfig(max_steps=40))
    area = sum(g.area for g in world_to_shapely(world))
    return str(result.status), skipped, area


if __name__ == "__main__":
    status, skipped, area = main()
    print(f"episode: {status}; obstacle area back in shapely: {area:.2f} m^2")
    for s in skipped:
        print(f"  skipped {s}")
