"""The experiment pipeline of paper §V: suites, the fast ground truth, the optimum bounds, the runner."""

import json
import math

import numpy as np
import pytest

from rawsafe.core import Footprint, Pose
from rawsafe.errors import InvalidArgument
from rawsafe.experiments.suites import SUITES, build_suite
from rawsafe.experiments.visibility import VisibilityGraph
from rawsafe.io import is_suite_file, load_suite
from rawsafe.world import ClearanceMap, Polygon, World

EXAMPLES = __import__("pathlib").Path(__file__).parent.parent / "examples"


@pytest.mark.parametrize("name", SUITES)
def test_shipped_suite_files_are_the_seeded_suites(name):
    path = EXAMPLES / f"paper_{name}.json"
    assert is_suite_file(path)
    assert json.loads(path.read_text()) == json.loads(json.dumps(build_suite(name).to_dict()))


@pytest.mark.parametrize("name", SUITES)
def test_suites_match_the_paper_counts_and_feasible_starts(name):
    suite = load_suite(EXAMPLES / f"paper_{name}.json")
    assert len(suite.pairs) == {"convex": 15, "arbitrary": 15, "corridors": 50, "circles": 50}[name]
    if name == "circles":
        assert len(suite.world.obstacles) == 48 and suite.world.bounds == (0, 0, 105, 105)
    if name == "convex":
        assert len(suite.world.obstacles) == 7
    fp = Footprint.square(1.0)
    for start, goal in suite.pairs:
        assert not suite.world.collides(fp, start) and suite.world.point_is_free(goal)


def test_suite_pair_out_of_range_names_the_field():
    with pytest.raises(InvalidArgument, match="pair"):
        build_suite("convex").scenario(15)
    with pytest.raises(InvalidArgument, match="suite"):
        build_suite("mazes")


@pytest.mark.parametrize("name", SUITES)
def test_clearance_map_gives_the_ground_truth_answer(name):
    world = build_suite(name).world
    fp = Footprint.square(1.0)
    cm = ClearanceMap(world, fp)
    rng = np.random.default_rng(4)
    x0, y0, x1, y1 = world.bounds
    poses = np.column_stack([rng.uniform(x0 - 1, x1 + 1, 4000), rng.uniform(y0 - 1, y1 + 1, 4000),
                             rng.uniform(-math.pi, math.pi, 4000)])
    fast = [cm.collides(*p) for p in poses]
    exact = [world.collides(fp, Pose(*p)) for p in poses]
    assert fast == exact
    assert 0 < cm.exact_calls < len(poses) / 2     # the fast path decides most poses, and not all
    assert 0 < sum(exact) < len(poses)


def test_visibility_bound_around_a_square_matches_the_geometry():
    # Reference point from (2, 10) to (18, 10) past a 4 x 4 m square grown by 0.5 m: over its top
    # edge, tangent to the rounded corners; the 16-gon lies inside the disc, so the bound is below.
    world = World((0, 0, 20, 20), (Polygon([[8, 8], [12, 8], [12, 12], [8, 12]]),))
    d = math.hypot(6, 2)   # start to the corner (8, 12), the centre of the rounding
    exact_disc = 2 * math.sqrt(d**2 - 0.5**2) + 4 + 2 * 0.5 * (math.atan2(2, 6) + math.asin(0.5 / d))
    lower = VisibilityGraph(world, 0.5).shortest([2, 10], [18, 10])
    assert exact_disc * 0.999 < lower <= exact_disc
    assert VisibilityGraph(world, 0.5).shortest([2, 2], [18, 2]) == pytest.approx(16.0)


def test_visibility_bound_is_infinite_when_the_goal_is_walled_in():
    walls = tuple(Polygon(v) for v in ([[10, 10], [16, 10], [16, 11], [10, 11]], [[10, 15], [16, 15], [16, 16],
                                                                                  [10, 16]],
                                       [[10, 11], [11, 11], [11, 15], [10, 15]], [[15, 11], [16, 11], [16, 15],
                                                                                  [15, 15]]))
    assert VisibilityGraph(World((0, 0, 30, 30), walls), 0.5).shortest([2, 2], [13, 13]) == math.inf


@pytest.mark.slow
def test_ompl_paths_are_verified_and_bracket_the_optimum():
    from rawsafe.experiments.baselines import optimum_upper_bound, rrt_runs, set_seed

    set_seed(3)
    suite = build_suite("convex")
    start, goal = suite.pairs[1]
    fp = Footprint.square(1.0)
    lower = VisibilityGraph(suite.world, 0.5).shortest(start.position, goal) - 0.5
    runs = rrt_runs(suite.world, fp, start, goal, runs=3, iterations=3000)
    upper = optimum_upper_bound(suite.world, fp, start, goal, iterations=300)
    solved = [r for r in runs if r.solved]
    assert solved and upper.solved and all(r.verified for r in solved)
    assert lower <= upper.length
    assert all(r.length >= lower for r in solved)


@pytest.mark.slow
def test_reproduce_quick_writes_tables_and_resumes_without_recomputing(tmp_path):
    from rawsafe.cli import main
    from rawsafe.experiments.reproduce import load

    out = tmp_path / "rep"
    quick = ["reproduce", "convex", "--quick", "--quiet", "--out", str(out)]
    assert main(quick + ["--modes", "sound"]) == 0
    rows = load(out / "results.jsonl")
    assert {r["task"] for r in rows} == {"episode", "ompl", "bound"}
    assert {(r["mode"], r["policy"]) for r in rows if r["task"] == "episode"} == {("sound", "memory")}
    for name in ("convex.csv", "results.md", "convex_lengths.png", "convex_trajectories.png"):
        assert (out / name).stat().st_size > 0
    header, line = (out / "convex.csv").read_text().splitlines()[:2]
    assert "optimum_lower" in header and "rrt_min" in header
    assert "sound (memory policy)" in (out / "results.md").read_text()
    # A kill mid-write leaves a cut line: it is ignored, and the finished tasks are not recomputed.
    with (out / "results.jsonl").open("a") as f:
        f.write('{"suite": "convex", "pair": 0, "ta')
    assert main(quick + ["--modes", "sound"]) == 0
    assert load(out / "results.jsonl") == rows
    # another planner adds its episodes only
    assert main(quick + ["--modes", "awgs", "--policy", "paper"]) == 0
    added = load(out / "results.jsonl")[len(rows):]
    assert [(r["task"], r["mode"], r["policy"]) for r in added] == [("episode", "awgs", "paper")]
    # a full run would take quick results for finished ones: refused, naming the folder
    assert main(["reproduce", "convex", "--quiet", "--out", str(out)]) == 2
    assert main(quick + ["--modes", "sound,astar"]) == 2
