"""Real episode logs, mutated: none may verify.  Raw mutations (the chain left as written) of every kind,
and resealed ones (every hash recomputed) of the kinds that change what the log claims -- the checks
themselves must catch those (episode_mutations.py).  ``python3 property_tests/episode_mutation_campaign.py``
runs the same at scale and counts per kind."""

from __future__ import annotations

import functools

from hypothesis import assume, given
from hypothesis import strategies as st

try:
    from . import episode_mutations as em
except ImportError:
    import episode_mutations as em


@functools.cache
def logs() -> dict[str, list[dict]]:  # records (em.records), as read back from the lines
    """Short real logs: sound and paper mode on the default world (two starts each, for splicing), and a
    sound episode that stops (its last step not executed)."""
    from rawsafe import Pose
    from rawsafe.io import default_scenario_path, load_scenario
    from rawsafe.io.scenario import scenario_bounds
    from rawsafe.planning import PlannerConfig, run_episode
    from rawsafe.planning.simulated_error import SimulatedError
    from rawsafe.world import Polygon, World

    sc = load_scenario(default_scenario_path())
    out = {}
    for mode, policy in (("sound", "memory"), ("paper", "paper")):
        for tag, start in (("a", sc.start), ("b", Pose(sc.start.x + 1.0, sc.start.y + 2.0, 0.3))):
            lines: list[bytes] = []
            cfg = PlannerConfig.from_scenario(sc, mode, policy)
            run_episode(sc.world, start, sc.goal, type(cfg)(**{**cfg.__dict__, "max_steps": 5}), log=lines.append)
            out[f"{mode}-{tag}"] = em.records(lines)
    h, t = 1.3, 0.2           # a closed 2.6 m box: the paper's agent finds no certified motion after two
    walls = ([[5 - h - t, 5 - h - t], [5 + h + t, 5 - h - t], [5 + h + t, 5 - h], [5 - h - t, 5 - h]],
             [[5 - h - t, 5 + h], [5 + h + t, 5 + h], [5 + h + t, 5 + h + t], [5 - h - t, 5 + h + t]],
             [[5 - h - t, 5 - h], [5 - h, 5 - h], [5 - h, 5 + h], [5 - h - t, 5 + h]],
             [[5 + h, 5 - h], [5 + h + t, 5 - h], [5 + h + t, 5 + h], [5 + h, 5 + h]])
    lines = []
    run_episode(World((0, 0, 10, 10), tuple(Polygon(v) for v in walls)), Pose(5, 5, 0.3), [9, 9],
                PlannerConfig(max_steps=12, policy="paper", initial_free_radius=h - 0.05), log=lines.append)
    out["sound-stops"] = em.records(lines)
    lines = []                           # a sound episode certified on a drifting odometry
    cfg = PlannerConfig.from_scenario(sc, "sound", "memory")
    bounds = scenario_bounds({"range_m": 0.03, "tracking_m": 0.02, "odometry": [0.01, 0.02, 0.5, 1.0]})
    run_episode(sc.world, sc.start, sc.goal, type(cfg)(**{**cfg.__dict__, "max_steps": 5, "bounds": bounds}),
                log=lines.append, error=SimulatedError(range_m=0.03, tracking_m=0.02, drift_m=0.01, drift_per_m=0.02,
                                                       drift_rad=0.0087, drift_rad_per_m=0.0174, seed=1))
    out["sound-drift"] = em.records(lines)
    return out


def test_the_unmutated_logs_verify():
    assert {k: em.outcome(v) for k, v in logs().items()} == {k: "accepted" for k in logs()}
    assert not logs()["sound-stops"][-2]["executed"]        # a rejected last step is not a violation


def _cases(kinds):
    return st.tuples(st.sampled_from(["sound-a", "paper-a", "sound-stops"]), st.sampled_from(kinds),
                     st.integers(0, 10**6), st.sampled_from([1e-15, 1e-9, 1e-3, 1.0, -1e-6]))


def _mutated(name, kind, pick, how):
    """A real log mutated (with another log of its mode to splice from), never a no-op."""
    log = logs()[name]
    mutated = em.mutate(log, logs()["sound-b" if name.startswith("sound") else "paper-b"], kind, pick, how)
    assume(mutated is not None and not em.is_noop(mutated, log))
    return mutated


def _refused(kind: str) -> tuple[str, ...]:
    """What a harmful mutation may get: rejected, malformed, or -- a later scan blanked, nothing driven after it --
    certified only up to that scan, which the verdict names as where the world contradicted the map."""
    return ("rejected", "malformed") + (("flagged",) if kind == "blank_later_scan" else ())


@given(_cases(em.KINDS))
def test_no_raw_mutation_verifies(case):
    assert em.outcome(_mutated(*case)) in ("rejected", "malformed"), case


@given(_cases(em.HARMFUL))
def test_no_resealed_harmful_mutation_verifies(case):
    assert em.outcome(em.reseal(_mutated(*case))) in _refused(case[1]), case


@given(st.sampled_from(em.DRIFT_HARMFUL), st.integers(0, 10**6), st.sampled_from([1e-9, 1.0]))
def test_no_resealed_harmful_mutation_of_an_odometry_log_verifies(kind, pick, how):
    assert em.outcome(em.reseal(_mutated("sound-drift", kind, pick, how))) in _refused(kind), \
        (kind, pick, how)


@given(st.sampled_from(["sound-a", "paper-a", "sound-stops"]), st.sampled_from(em.BYTE_KINDS), st.integers(0, 10**6))
def test_every_byte_level_attack_is_malformed(name, kind, pick):
    data = em.byte_mutation(em.as_lines(logs()[name]), kind, pick)
    assume(data is not None)
    assert em.outcome(data) == "malformed", (name, kind, pick)


def test_a_replayed_episode_is_rejected():
    for name in ("sound-a", "paper-a"):
        for kind in em.FILE_KINDS:
            assert em.file_outcome(em.file_mutation(em.as_lines(logs()[name]), kind)) == "rejected", (name, kind)


def test_honest_encodings_still_verify():
    for name in ("sound-a", "paper-a"):
        for kind in em.HONEST_ENCODINGS:
            assert em.outcome(em.honest_encoding(em.as_lines(logs()[name]), kind)) == "accepted", (name, kind)
