"""Time the structured back-end on one large cloud, compiled and numpy iterations, in one run.

    python3 examples/large_cloud_timing.py [--points 100000] [--repeats 3]

Prints the median of ``repeats`` certified filter calls per iteration kind (the first call, which loads
or compiles the compiled iteration, is not timed).
"""

import argparse
import time

import numpy as np

import rawsafe.filter.structured as structured
from rawsafe.experiments.scenes import random_scene
from rawsafe.filter import safety_filter

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    scene = random_scene(np.random.default_rng(9), args.points)
    safety_filter(scene)
    kinds = [True, False] if structured.compiled_iteration_available() else [False]
    for compiled in kinds:
        structured.COMPILED = compiled
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            res = safety_filter(scene)
            times.append(time.perf_counter() - t0)
        print(f"{len(scene.obstacles)} points, {'compiled' if compiled else 'numpy'} iteration: "
              f"median {np.median(times) * 1e3:.1f} ms, certified {res.verdict.safe}")
