"""The paper's §V experiments and the benchmarks: seeded worlds, optimum bounds, OMPL baselines, ``rawsafe
reproduce``, ``rawsafe bench``, the back-end agreement corpus."""
