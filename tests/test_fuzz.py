"""The campaign runner: reproducible chunks, saved and replayed counterexamples, kill safety, Dask."""

import json

import pytest

from rawsafe.cli import main
from rawsafe.errors import InvalidArgument
from rawsafe.testing import fuzz
from rawsafe.testing.fuzz import Campaign, run_campaign


def test_campaign_is_reproducible_and_logged(tmp_path):
    runs = [run_campaign(Campaign("filter", examples=6, chunk=3, seed=5, out=str(tmp_path / f"r{k}")),
                         progress=False) for k in range(2)]
    assert runs[0].examples == runs[1].examples == 6 and runs[0].counterexamples == ()
    log = (tmp_path / "r0" / "campaign.jsonl").read_text().splitlines()
    assert sorted(json.loads(line)["chunk"] for line in log) == [0, 1]
    assert json.loads((tmp_path / "r0" / "summary-filter-sound.json").read_text())["examples"] == 6


def planted(scene, backend="structured"):
    """A property that fails on every scene with more than three obstacle points."""
    return ["planted: more than three points"] if len(scene.obstacles) > 3 else []


def test_violation_is_shrunk_saved_replayable_and_tried_first(tmp_path, monkeypatch):
    monkeypatch.setattr(fuzz, "filter_property", planted)
    c = Campaign("filter", examples=20, chunk=20, seed=1, out=str(tmp_path))
    first = run_campaign(c, progress=False)
    assert first.failing_chunks == 1 and len(first.counterexamples) == 1
    doc = json.loads((tmp_path / "counterexamples" / first.counterexamples[0]).read_text())
    assert len(doc["obstacles"]) == 4                     # shrunk to the smallest failing size
    assert "planted" in doc["description"]
    assert not list((tmp_path / "counterexamples").glob(".latest-*"))
    assert main(["filter", str(tmp_path / "counterexamples" / first.counterexamples[0]), "--out",
                 str(tmp_path / "replay")]) == 0         # the saved scene replays with rawsafe filter
    assert any((tmp_path / "hypothesis-db").rglob("*"))
    again = run_campaign(c, progress=False)               # the database's example comes first
    assert again.counterexamples == first.counterexamples
    assert json.loads((tmp_path / "campaign.jsonl").read_text().splitlines()[-1])["generated"] == 1


def test_a_killed_campaign_keeps_what_it_found(tmp_path, monkeypatch):
    calls = {"failed": 0}

    def fail_then_die(scene, backend="structured"):
        if calls["failed"]:
            raise KeyboardInterrupt  # the campaign is killed while hypothesis shrinks
        if len(scene.obstacles) > 3:
            calls["failed"] += 1
            return ["planted"]
        return []

    monkeypatch.setattr(fuzz, "filter_property", fail_then_die)
    with pytest.raises(KeyboardInterrupt):
        run_campaign(Campaign("filter", examples=30, chunk=30, seed=2, out=str(tmp_path)), progress=False)
    (latest,) = (tmp_path / "counterexamples").glob(".latest-*.json")
    assert len(json.loads(latest.read_text())["obstacles"]) > 3


def test_bad_campaigns_are_refused():
    with pytest.raises(InvalidArgument, match="property"):
        Campaign("motion")
    with pytest.raises(InvalidArgument, match="mode"):
        Campaign("step", "awgs")
    with pytest.raises(InvalidArgument, match="examples"):
        Campaign("episode", examples=0)


def test_campaign_on_a_local_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    c = Campaign("filter", examples=4, chunk=2, seed=9, out=str(tmp_path / "dask"))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        remote = run_campaign(c, scheduler=lc.scheduler_address, progress=False)
    local = run_campaign(Campaign("filter", examples=4, chunk=2, seed=9, out=str(tmp_path / "local")),
                         progress=False)
    assert remote.examples == local.examples == 4
    assert remote.counterexamples == local.counterexamples == ()
    assert len((tmp_path / "dask" / "campaign.jsonl").read_text().splitlines()) == 2
