"""Speed of the soccer envs with every effect on (latency lines with jitter, camera noise and
dropouts, slip, referee), agent at 30 Hz, physics at 120 Hz (4 substeps per step), side by side
with rSoccer and with an older version of this code, in one run.

Targets (issue 9): the 5v5 parallel env >= 12x rSoccer's 5v5 simulated seconds per wall second
(rSoccer 1.4 + rc-robosim 1.2, 5 + 5 robots, 40 Hz, through /work/shared/peers/peer_rates.py);
the single-robot tasks >= 2x the rates of commit 0b16a48 on the same machine in the same run.

Every env runs in a worker process (bench/soccer_worker.py) that makes it, warms it up and
times blocks of steps; blocks of the compared codes alternate (ours, peer, ours, ... or new,
old, new, ...) and the figures are paired medians of the blocks' ratios. The first call's cost
(numba compiling the drive, or loading it from its cache) is reported apart
(``soccer_first_call_s``) and kept out of the rates. Rates are wall-clock steps per second (the
peers' harness measures the wall clock too); with ``bench/run_all.py`` every process is pinned
to one core.

Keys: ``soccer5v5_steps_per_s`` and ``soccer5v5_sim_seconds_per_s`` (ours, median block),
``rsoccer5v5_sim_seconds_per_s`` (the peer, median block), ``soccer5v5_ratio_to_rsoccer`` (paired
median); ``soccer5v5_world_share``, the fraction of a 5v5 block's wall time spent inside the
world's ``run_frame`` (pybullet, the drive, the kicker and their bookkeeping; the rest is the env
layer: action checks, command line, camera, encoders, referee, rewards, observations, infos),
and ``soccer5v5_ratio_to_rsoccer_world_only``, the paired median of the ratio the same blocks
would give if that rest cost nothing (ours / share / peer): the most that any speed-up of the
env layer could reach.

``omnidrive_steps_per_s``, ``omnigoto_steps_per_s``, ``omninavigate_steps_per_s``,
``omnisoccer5v5_gym_steps_per_s``, ``parallel5v5_steps_per_s`` (the PettingZoo game again, in
the blocks paired with the old code's) and ``single_robot_steps_per_s`` (the slower of
OmniDrive and OmniGoTo); with an old checkout, ``*_old_steps_per_s`` and ``*_speedup`` (paired
medians) and ``single_robot_speedup`` (the smaller of OmniDrive's and OmniGoTo's);
``*_speedup_cpu``, the same pairs' ratio of steps per CPU second of the worker process (on a
machine shared with other work the wall clock also counts the time the worker waits for the
core; CPU time counts less of it). ``soccer_env_compile_s``, a fresh process's first 5v5 game
(import, build, reset, one step) with an empty numba cache (the drive and the frame kernels
compile, once per machine), and ``soccer_env_cached_first_step_s`` the same with the cache
filled.

The old code: a checkout of it, e.g. ``git worktree add /tmp/mavsoccer-0b16a48 0b16a48``, named
by ``MAVSOCCER_BENCH_OLD_TREE`` (default that path); skipped, with a note, when absent. The peer:
``~/.cache/mavsoccer-peers/bin/python`` (``MAVSOCCER_PEER_PYTHON``) and ``peer_rates.py``
(``MAVSOCCER_PEER_RATES``); skipped, with a note, when absent.

    python bench/bench_soccer.py [--quick]
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

BENCH_DIR = Path(__file__).resolve().parent
WORKER = BENCH_DIR / "soccer_worker.py"
OLD_TREE = Path(os.environ.get("MAVSOCCER_BENCH_OLD_TREE", "/tmp/mavsoccer-0b16a48"))
OLD_COMMIT = os.environ.get("MAVSOCCER_BENCH_OLD_COMMIT", "0b16a48")  # its label only
PEER_PYTHON = Path(os.environ.get("MAVSOCCER_PEER_PYTHON",
                                  Path.home() / ".cache/mavsoccer-peers/bin/python"))
PEER_RATES = Path(os.environ.get("MAVSOCCER_PEER_RATES", "/work/shared/peers/peer_rates.py"))
FRAME_S = 1 / 30  # one env step is one camera frame
SINGLE = {"omnidrive": "mavsoccer/OmniDrive-v0", "omnigoto": "mavsoccer/OmniGoTo-v0",
          "omninavigate": "mavsoccer/OmniNavigate-v0"}


class Worker:
    """A soccer_worker.py process; ``python_path`` first on its path (an old checkout)."""

    def __init__(self, python_path: str | None = None) -> None:
        env = dict(os.environ)
        if python_path is not None:
            env["PYTHONPATH"] = python_path + os.pathsep + env.get("PYTHONPATH", "")
        self.process = subprocess.Popen(
            [sys.executable, str(WORKER)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL, text=True, env=env, cwd=tempfile.gettempdir())
        self.first_call: dict[str, float] = {}
        self.cpu: float = float("nan")  # the last block's steps per CPU second
        self.world_share: float = float("nan")  # the last 5v5 block's share in the world

    def rate(self, name: str, steps: int) -> float:
        self.process.stdin.write(f"{name} {steps}\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise RuntimeError(f"the benchmark worker died stepping {name}")
        reply = json.loads(line)
        if "first_call_s" in reply:
            self.first_call[name] = reply["first_call_s"]
        self.cpu = float(reply["cpu"])
        self.world_share = float(reply.get("world_share", "nan"))
        return float(reply["wall"])

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait(timeout=60)


def _old_path() -> str | None:
    """A directory whose ``mavsoccer`` is the old checkout (the package is a namespace over the
    tree's folders), or None when there is no checkout."""
    if not (OLD_TREE / "envs" / "soccer" / "world.py").exists():
        return None
    root = Path(tempfile.mkdtemp(prefix="mavsoccer-old-"))
    (root / "mavsoccer").symlink_to(OLD_TREE, target_is_directory=True)
    return str(root)


def _peer_rate(seconds: float) -> float | None:
    out = subprocess.run([str(PEER_PYTHON), str(PEER_RATES), "rsoccer5v5", str(seconds)],
                         capture_output=True, text=True, timeout=600)
    for line in reversed(out.stdout.strip().splitlines()):
        try:
            return float(line.split()[-1])
        except (ValueError, IndexError):
            continue
    return None


_FIRST_STEP = """
import time
start = time.perf_counter()
from mavsoccer.envs.soccer import parallel_env
env = parallel_env()
env.reset(seed=0)
env.step({a: [0.5, 0.0, 0.1, 1.0, 1.0] for a in env.agents})
print(time.perf_counter() - start)
"""


def first_step_seconds(cache_dir: str) -> float:
    """Seconds of a fresh process's first 5v5 game (imported, built, reset and stepped once),
    with numba's cache in ``cache_dir`` (empty: numba compiles the drive and the frame
    kernels; filled: it loads them)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", _FIRST_STEP], capture_output=True, text=True,
                         env=env, timeout=600, check=True, cwd=tempfile.gettempdir())
    return float(out.stdout.strip().splitlines()[-1])


def run(quick: bool = False) -> dict[str, float | str]:
    blocks = 2 if quick else 5
    steps = 300 if quick else 2000
    peer_seconds = 2.0 if quick else 6.0
    results: dict[str, float | str] = {}
    new = Worker()
    try:
        # The 5v5 game against the peer, alternating.
        have_peer = PEER_PYTHON.exists() and PEER_RATES.exists()
        ours, theirs, shares = [], [], []
        for _ in range(blocks):
            ours.append(new.rate("parallel", steps) * FRAME_S)
            shares.append(new.world_share)
            if have_peer:
                peer = _peer_rate(peer_seconds)
                if peer is not None:
                    theirs.append(peer)
        results["soccer5v5_sim_seconds_per_s"] = float(np.median(ours))
        results["soccer5v5_steps_per_s"] = float(np.median(ours)) / FRAME_S
        results["soccer5v5_world_share"] = float(np.median(shares))
        if theirs and len(theirs) == len(ours):
            results["rsoccer5v5_sim_seconds_per_s"] = float(np.median(theirs))
            results["soccer5v5_ratio_to_rsoccer"] = float(np.median(np.array(ours)
                                                                    / np.array(theirs)))
            # The bound: the same blocks with everything outside the world free.
            results["soccer5v5_ratio_to_rsoccer_world_only"] = float(np.median(
                np.array(ours) / np.array(shares) / np.array(theirs)))
        else:
            results["soccer5v5_ratio_to_rsoccer_note"] = (
                f"skipped: no peer venv at {PEER_PYTHON} or no {PEER_RATES}")
        # The single-robot tasks and the 5v5 gym env, new against old, alternating.
        old_path = _old_path()
        old = Worker(old_path) if old_path is not None else None
        try:
            names = {**SINGLE, "omnisoccer5v5_gym": "mavsoccer/OmniSoccer5v5-v0",
                     "parallel5v5": "parallel"}
            for key, env_id in names.items():
                rates, old_rates, cpu, old_cpu = [], [], [], []
                for _ in range(blocks):
                    rates.append(new.rate(env_id, steps))
                    cpu.append(new.cpu)
                    if old is not None:
                        old_rates.append(old.rate(env_id, steps))
                        old_cpu.append(old.cpu)
                results[f"{key}_steps_per_s"] = float(np.median(rates))
                if old is not None:
                    results[f"{key}_old_steps_per_s"] = float(np.median(old_rates))
                    results[f"{key}_speedup"] = float(np.median(np.array(rates)
                                                                / np.array(old_rates)))
                    results[f"{key}_speedup_cpu"] = float(np.median(np.array(cpu)
                                                                    / np.array(old_cpu)))
        finally:
            if old is not None:
                old.close()
        results["single_robot_steps_per_s"] = min(results["omnidrive_steps_per_s"],
                                                  results["omnigoto_steps_per_s"])
        if old is not None:
            results["single_robot_speedup"] = min(results["omnidrive_speedup"],
                                                  results["omnigoto_speedup"])
            results["single_robot_speedup_baseline"] = f"commit {OLD_COMMIT} at {OLD_TREE}"
        else:
            results["single_robot_speedup_note"] = (
                f"skipped: no old checkout at {OLD_TREE} (git worktree add {OLD_TREE} "
                f"{OLD_COMMIT})")
        results["soccer_first_call_s"] = max(new.first_call.values())
    finally:
        new.close()
    with tempfile.TemporaryDirectory() as cache:
        results["soccer_env_compile_s"] = first_step_seconds(cache)
        results["soccer_env_cached_first_step_s"] = first_step_seconds(cache)
    return results


if __name__ == "__main__":
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    for key, value in run(quick="--quick" in sys.argv).items():
        print(f"{key:<40} {value:10.4g}" if isinstance(value, float) else f"{key:<40} {value}")
