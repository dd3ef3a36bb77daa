"""The replication check and the training-seed strata of the round robin and the tables."""

from __future__ import annotations

import numpy as np
import pytest

from mavsoccer.agents.leaderboard import TASKS, summarise_task
from mavsoccer.agents.ratings import MatchResult
from mavsoccer.agents.round_robin import (
    RoundRobinConfig,
    TeamEntry,
    coverage_check,
    cross_table,
    round_robin_jobs,
)

GOTO = "mavsoccer/OmniGoTo-v0"


def test_coverage_reruns_on_other_seeds_and_counts_covered_pairings(tmp_path, monkeypatch):
    import mavsoccer.agents.round_robin as rr

    monkeypatch.setattr(rr, "team_entries", lambda checkpoints=(): [
        TeamEntry("idle", "baseline", "idle"), TeamEntry("random", "baseline", "random")])
    report = coverage_check(tmp_path, matches=1, progress=False,
                            config=RoundRobinConfig(match_seconds=2.0))
    assert report["seed_bases"] == [1_000_000, 2_000_000]
    assert report["pairings"] == 1 and report["covered"] in (0, 1)
    cell = report["cells"][0]
    assert cell["covered"] == (cell["first"]["low"] <= cell["second"]["estimate"]
                               <= cell["first"]["high"])
    assert (tmp_path / "coverage.json").is_file()


def test_a_team_with_several_checkpoints_shares_the_seeds_and_is_stratified_by_seed():
    teams = [TeamEntry("a", "checkpoint", "a0.zip", 0), TeamEntry("a", "checkpoint", "a1.zip", 1),
             TeamEntry("b", "baseline", "b")]
    jobs = round_robin_jobs(teams, 4, {})
    assert len(jobs) == 4 * 2  # the pairing's cost does not grow with the checkpoints
    played = [(row.training_seed, side, seed) for row, _, side, seed, _ in jobs]
    # each seed from both sides by one checkpoint, the checkpoints taking turns
    assert played == [(k % 2, side, 1_000_000 + k) for k in range(4) for side in ("blue", "yellow")]
    # seed 0 of "a" always wins by 2, seed 1 always loses by 2: stratified, every resample
    # keeps two of each, so the interval collapses on the mean 0
    results = [MatchResult("a", "b", 2, 0), MatchResult("a", "b", 0, 2)] * 4
    seeds = [(0, None), (1, None)] * 4
    table = cross_table(["a", "b"], results, seeds)
    assert table["a"]["b"]["estimate"] == pytest.approx(0.0)
    assert table["a"]["b"]["low"] == pytest.approx(0.0) == table["a"]["b"]["high"]
    pooled = cross_table(["a", "b"], results)
    assert pooled["a"]["b"]["high"] > 0.5  # without strata it resamples the seeds' shares


def test_task_rows_stratify_episodes_by_training_seed_and_name_the_seeds():
    base = {"return": 0.0, "length": 1, "overshoot_m": 0.0, "settle_time_s": 1.0}
    episodes = ([{**base, "seed": i, "final_error_m": 0.0, "training_seed": 0} for i in range(4)]
                + [{**base, "seed": i, "final_error_m": 1.0, "training_seed": 1}
                   for i in range(4)])
    row = summarise_task(TASKS[GOTO], [{"entry": "e", "kind": "checkpoint",
                                        "episodes": episodes}])[0]
    assert row["training_seeds"] == [0, 1]
    final = row["metrics"]["final_error_m"]
    # IQM of four 0s and four 1s is 0.5, and every stratified resample has the same values
    assert final["estimate"] == pytest.approx(0.5)
    assert final["low"] == pytest.approx(0.5) and final["high"] == pytest.approx(0.5)
    assert np.isfinite(final["n"])


def test_a_zoo_entry_holds_several_training_seeds(tmp_path):
    import json

    from mavsoccer.agents.zoo import zoo_entries

    folder = tmp_path / "ppo-X"
    (folder / "seeds" / "1").mkdir(parents=True)
    (folder / "seeds" / "2").mkdir()
    (folder / "meta.json").write_text(json.dumps({"env_id": GOTO, "seed": 0}))
    (folder / "model.zip").write_bytes(b"zip")
    (folder / "seeds" / "1" / "meta.json").write_text(json.dumps({"env_id": GOTO, "seed": 1}))
    (folder / "seeds" / "1" / "model.zip").write_bytes(b"zip")
    (folder / "seeds" / "2" / "meta.json").write_text(json.dumps({"env_id": GOTO, "seed": 2}))
    entry = zoo_entries(tmp_path)["ppo-X"]
    assert [(seed, path.parent.name) for seed, path in entry.checkpoints()] == [
        (0, "ppo-X"), (1, "1")]  # seeds/2 has no model.zip: not a seed of this entry
