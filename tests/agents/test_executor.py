"""Units of work give the same results on every executor, resume from the store, and crash alone."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mavsoccer.agents.dispatch import EpisodeJob, clear_cache, evaluate_parallel, play_jobs
from mavsoccer.agents.evaluate import evaluate_agent
from mavsoccer.agents.executor import (
    Executor,
    Failure,
    ProcessExecutor,
    SerialExecutor,
    make_executor,
    normalise,
    run_guarded,
)
from mavsoccer.agents.leaderboard import TASKS, Entry, run_leaderboard
from mavsoccer.agents.results_store import ResultsStore, run_units, unit_key
from mavsoccer.agents.zoo import zoo_entries

GOTO = "mavsoccer/OmniGoTo-v0"
SEEDS = (1_000_000, 1_000_001, 1_000_002)


def _entries() -> list[Entry]:
    entries = [Entry("naive_goto", "baseline", "naive_goto"),
               Entry("odometry_goto", "baseline", "odometry_goto")]
    zoo = zoo_entries()
    if "ppo-OmniGoTo" in zoo:
        entries.append(Entry("ppo-OmniGoTo", "checkpoint", str(zoo["ppo-OmniGoTo"].checkpoint),
                             GOTO))
    return entries


def _jobs() -> list[EpisodeJob]:
    return [EpisodeJob(GOTO, entry, SEEDS) for entry in _entries()]


def test_normalise_makes_plain_floats_and_keeps_every_digit():
    value = {"a": np.float64(0.1) + np.float64(0.2), "b": np.int64(3), "c": np.arange(2),
             "d": float("nan")}
    plain = normalise(value)
    assert plain["a"] == 0.1 + 0.2 and type(plain["a"]) is float
    assert plain["b"] == 3 and type(plain["b"]) is int
    assert plain["c"] == [0, 1] and np.isnan(plain["d"])


def test_a_raising_unit_comes_back_as_a_failure():
    result = run_guarded(int, "not a number")
    assert isinstance(result, Failure) and result.error.startswith("ValueError")
    assert "Traceback" in result.traceback


def test_make_executor_picks_serial_for_one_worker_and_refuses_zero():
    assert isinstance(make_executor(1), SerialExecutor)
    assert isinstance(make_executor(2), ProcessExecutor)
    with pytest.raises(ValueError, match="workers"):
        make_executor(0)


def test_a_unit_played_on_a_reused_agent_equals_a_fresh_build():
    # the worker-side cache is exact only if an episode does not depend on the ones before it
    for job in _jobs():
        clear_cache()
        reused = play_jobs([job], SerialExecutor(), progress=False)[0].episodes
        fresh = []
        for seed in job.seeds:
            clear_cache()
            fresh += play_jobs([EpisodeJob(job.env_id, job.entry, (seed,))], SerialExecutor(),
                               progress=False)[0].episodes
        assert reused == fresh, job.entry.name
    clear_cache()


def test_units_match_a_serial_evaluate_and_local_processes_digit_for_digit():
    entry = _entries()[1]
    serial = evaluate_agent(GOTO, entry.factory(), entry.name, len(SEEDS), SEEDS[0],
                            progress=False)
    with ProcessExecutor(2) as pool:
        parallel = evaluate_parallel(GOTO, entry, len(SEEDS), SEEDS[0], executor=pool,
                                     progress=False)
    assert parallel["episodes"] == normalise(serial["episodes"])
    assert parallel["summary"] == normalise(serial["summary"])
    local = play_jobs(_jobs(), SerialExecutor(), progress=False)
    with ProcessExecutor(2) as pool:
        workers = play_jobs(_jobs(), pool, progress=False)
    assert [r.episodes for r in local] == [r.episodes for r in workers]


class _NoRun(Executor):
    def imap(self, function, units):
        if units:
            raise AssertionError(f"{len(units)} units were run again")
        return iter(())


def test_a_rerun_resumes_from_the_store_and_gives_the_same_results(tmp_path):
    path = tmp_path / "units.jsonl"
    first = play_jobs(_jobs()[:2], SerialExecutor(), ResultsStore(path), progress=False)
    lines = path.read_text().splitlines()
    assert len(lines) == 2 * len(SEEDS)  # one line per (entry, task, seed), written as it came
    with path.open("a") as file:
        file.write('{"key": "cut short')  # an interrupted write
    store = ResultsStore(path)
    again = play_jobs(_jobs()[:2], _NoRun(), store, progress=False)
    assert store.resumed == 2 * len(SEEDS)
    assert [r.episodes for r in again] == [r.episodes for r in first]
    assert ResultsStore(path, fresh=True).values == {}


def test_failed_units_are_stored_as_failures_and_run_again(tmp_path):
    path = tmp_path / "units.jsonl"
    keys = [unit_key("t", 1), unit_key("t", 2)]
    values = run_units(int, ["1", "x"], keys, store=ResultsStore(path), progress=False)
    assert values[0] == 1 and isinstance(values[1], Failure)
    record = json.loads(path.read_text().splitlines()[1])
    assert record["ok"] is False and "ValueError" in record["value"]["error"]
    store = ResultsStore(path)
    assert keys[0] in store and keys[1] not in store


def test_a_crashing_entry_is_reported_in_its_row_and_the_others_finish(tmp_path, monkeypatch):
    monkeypatch.setitem(TASKS, GOTO, TASKS[GOTO].__class__(
        GOTO, TASKS[GOTO].metrics, episodes=2, full_episodes=2))
    broken = Entry("broken", "checkpoint", str(tmp_path / "no-such-model.zip"), GOTO)
    report = run_leaderboard(tmp_path, [broken], tasks=[GOTO], workers=1, soccer=False,
                             progress=False)
    rows = {row["entry"]: row for row in report["tasks"][GOTO]["rows"]}
    assert "crashed on 2 of 2 episodes" in rows["broken"]["error"]
    assert np.isnan(rows["broken"]["metrics"]["final_error_m"]["estimate"])
    assert report["tasks"][GOTO]["rows"][-1]["entry"] == "broken"  # crashed rows go last
    finished = [row for name, row in rows.items() if name != "broken"]
    assert finished and all("error" not in row for row in finished)
    assert all(row["metrics"]["final_error_m"]["n"] == 2 for row in finished)
    assert "**crashed on 2 of 2 episodes" in (tmp_path / "leaderboard.md").read_text()


def _die_once(marker: str) -> int:
    # The first call kills its worker process outright (as the OOM killer would).
    if not os.path.exists(marker):
        Path(marker).write_text("died")
        os._exit(1)
    return os.getpid()


def test_a_local_pool_whose_worker_dies_is_rebuilt_and_finishes(tmp_path):
    marker = str(tmp_path / "marker")
    with ProcessExecutor(2) as pool:
        results = dict(pool.imap(_die_once, [marker] * 4))
    assert sorted(results) == [0, 1, 2, 3]
    assert all(isinstance(v, int) for v in results.values())


def test_importing_the_envs_and_agents_never_imports_ray():
    code = ("import sys, mavsoccer.envs, mavsoccer.agents, mavsoccer.agents.leaderboard, "
            "mavsoccer.agents.executor, mavsoccer.agents.dispatch, mavsoccer.agents.cli, "
            "mavsoccer.agents.sweep, mavsoccer.agents.tune, mavsoccer.agents.ray_vec_env; "
            "print('ray' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
