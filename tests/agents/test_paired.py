"""The leaderboard's paired comparison: entry minus the best hand-built entry, seed by seed."""

from __future__ import annotations

import numpy as np

from mavsoccer.agents.leaderboard import MetricSpec, TaskSpec, summarise_task
from mavsoccer.agents.paired import paired_markdown, paired_rows, plot_paired

TASK = TaskSpec("mavsoccer/Example-v0", (MetricSpec("error_m", False, "mean"),
                                         MetricSpec("completed", True),
                                         MetricSpec("time_s", False, "mean", given="completed")),
                episodes=40, full_episodes=80)


def _episodes(values, completed=None, times=None, training_seed=None):
    n = len(values)
    completed = np.ones(n) if completed is None else completed
    times = np.full(n, 90.0) if times is None else times
    return [{"seed": 1000 + i, "error_m": float(v), "completed": float(c), "time_s": float(t),
             "training_seed": training_seed}
            for i, (v, c, t) in enumerate(zip(values, completed, times, strict=True))]


def _results(raw, origins):
    return [{"entry": name, "kind": "checkpoint" if origins[name] != "hand-built" else
             "baseline", "origin": origins[name], "built_on": "", "episodes": episodes}
            for name, episodes in raw.items()]


def test_a_small_consistent_gain_is_found_where_separate_intervals_overlap():
    rng = np.random.default_rng(0)
    spread = rng.uniform(2.0, 14.0, size=40)  # most of the variation is between seeds
    raw = {"hand": _episodes(spread), "learned": _episodes(spread - 0.3),
           "random": _episodes(spread + 30.0)}
    origins = {"hand": "hand-built", "learned": "hybrid", "random": "hand-built"}
    rows = summarise_task(TASK, _results(raw, origins))
    separate = {r["entry"]: r["metrics"]["error_m"] for r in rows}
    assert separate["learned"]["high"] > separate["hand"]["low"]  # they overlap
    (row,) = paired_rows(TASK, rows, raw)
    assert row["versus"] == "hand"  # the best hand-built, not random
    d = row["metrics"]["error_m"]
    assert abs(d["estimate"] + 0.3) < 1e-9
    assert d["high"] < 0 and d["verdict"] == "better"
    assert "✔" in paired_markdown(TASK, [row])


def test_a_conditional_metric_pairs_only_seeds_where_both_qualify():
    values = np.linspace(1, 5, 10)
    hand_done = np.array([1, 1, 1, 1, 1, 0, 1, 1, 1, 1])
    learned_done = np.array([1, 1, 0, 1, 1, 1, 1, 1, 1, 1])
    raw = {"hand": _episodes(values, hand_done, np.full(10, 100.0)),
           "learned": _episodes(values, learned_done, np.full(10, 110.0))}
    rows = summarise_task(TASK, _results(raw, {"hand": "hand-built", "learned": "learned"}))
    (row,) = paired_rows(TASK, rows, raw)
    assert row["metrics"]["time_s"]["n"] == 8
    assert row["metrics"]["time_s"]["verdict"] == "worse"
    assert row["metrics"]["completed"]["verdict"] == "level"


def test_training_seeds_each_pair_with_the_same_held_out_seed(tmp_path):
    values = np.linspace(3, 9, 12)
    raw = {"hand": _episodes(values),
           "learned": _episodes(values + 1.0, training_seed=0)
           + _episodes(values + 2.0, training_seed=1)}
    rows = summarise_task(TASK, _results(raw, {"hand": "hand-built", "learned": "learned"}))
    (row,) = paired_rows(TASK, rows, raw)
    d = row["metrics"]["error_m"]
    assert d["n"] == 24 and abs(d["estimate"] - 1.5) < 1e-9 and d["verdict"] == "worse"
    png = plot_paired([TASK], {TASK.env_id: [row]}, tmp_path / "paired.png")
    assert png.is_file() and png.stat().st_size > 1000


def test_a_tie_on_the_primary_metric_goes_to_the_next_metric():
    values = np.linspace(1, 5, 10)
    raw = {"first": _episodes(values + 1.0), "better": _episodes(values),
           "learned": _episodes(values + 0.5)}
    task = TaskSpec("mavsoccer/Example-v0", (MetricSpec("completed", True),
                                             MetricSpec("error_m", False, "mean")),
                    episodes=10, full_episodes=10)
    origins = {"first": "hand-built", "better": "hand-built", "learned": "learned"}
    rows = summarise_task(task, _results(raw, origins))
    (row,) = paired_rows(task, rows, raw)
    assert row["versus"] == "better"
