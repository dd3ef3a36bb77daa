"""The same units on a local Ray (2 CPUs, started and stopped here) give the same tables, even
when a Ray worker is killed mid-run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

ray = pytest.importorskip("ray")
psutil = pytest.importorskip("psutil")

from mavsoccer.agents.dispatch import EpisodeJob, play_jobs  # noqa: E402
from mavsoccer.agents.executor import ProcessExecutor, RayExecutor, SerialExecutor  # noqa: E402
from mavsoccer.agents.leaderboard import TASKS, Entry, run_leaderboard  # noqa: E402
from mavsoccer.agents.round_robin import TeamEntry, play_round_robin, round_robin_jobs  # noqa: E402

GOTO = "mavsoccer/OmniGoTo-v0"
MAV = "mavsoccer/MAVWaypoint-v0"


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    executor = RayExecutor()  # uses the Ray started above
    yield executor
    ray.shutdown()


def _strip(report):
    return {task: {"rows": value["rows"], "raw": value["raw"]}
            for task, value in report["tasks"].items()}


def test_serial_local_processes_and_ray_write_the_same_table(tmp_path, monkeypatch, local_ray):
    monkeypatch.setitem(TASKS, GOTO, TASKS[GOTO].__class__(
        GOTO, TASKS[GOTO].metrics, episodes=3, full_episodes=3))
    reports = {}
    for name, executor in (("serial", SerialExecutor()), ("workers", ProcessExecutor(2)),
                           ("ray", local_ray)):
        reports[name] = run_leaderboard(tmp_path / name, tasks=[GOTO], soccer=False,
                                        progress=False, executor=executor)
    assert _strip(reports["serial"]) == _strip(reports["workers"]) == _strip(reports["ray"])
    teams = [TeamEntry("idle", "baseline", "idle"), TeamEntry("random", "baseline", "random"),
             TeamEntry("scripted_team", "baseline", "scripted_team")]
    jobs = round_robin_jobs(teams, 1, {"match_seconds": 3.0})
    matches = [play_round_robin(jobs, executor, progress=False)[0]
               for executor in (SerialExecutor(), ProcessExecutor(2), local_ray)]
    assert matches[0] == matches[1] == matches[2] and len(matches[0]) == 6


def _ray_task_workers() -> list:
    """Worker processes of the Ray started by this test that are running one of our units."""
    node = ray._private.worker._global_node
    raylet = node.all_processes["raylet"][0].process.pid
    found = []
    for child in psutil.Process(raylet).children(recursive=True):
        try:
            if "run_guarded" in " ".join(child.cmdline()):
                found.append(child)
        except psutil.Error:
            continue
    return found


def test_a_killed_ray_worker_is_retried_and_the_table_is_the_same(local_ray):
    entry = Entry("guidance", "baseline", "guidance")
    job = EpisodeJob(MAV, entry, tuple(range(1_000_000, 1_000_006)), {"time_limit_s": 20.0})
    # The serial reference comes from a fresh interpreter: in the full suite this worker process
    # has run other tests first, and a MAV episode played here after them was seen to differ in
    # the 11th digit from one played in any fresh process (state left behind by some test).
    code = ("import json; from mavsoccer.agents.dispatch import EpisodeJob, play_jobs; "
            "from mavsoccer.agents.leaderboard import Entry; "
            "job = EpisodeJob('mavsoccer/MAVWaypoint-v0', Entry('guidance', 'baseline', "
            "'guidance'), tuple(range(1_000_000, 1_000_006)), {'time_limit_s': 20.0}); "
            "print(json.dumps(play_jobs([job], progress=False)[0].episodes))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    expected = json.loads(out.stdout.strip().splitlines()[-1])
    killed = []

    def kill_one() -> None:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not killed:
            workers = _ray_task_workers()
            if workers:
                os.kill(workers[0].pid, signal.SIGKILL)
                killed.append(workers[0].pid)
                return
            time.sleep(0.05)

    killer = threading.Thread(target=kill_one)
    killer.start()
    result = play_jobs([job], local_ray, progress=False)[0]
    killer.join()
    assert killed, "no Ray worker was found running a unit"
    assert result.failures == []
    assert result.episodes == expected
