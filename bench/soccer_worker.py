"""A benchmark worker for bench_soccer.py: steps the soccer envs of whichever mavsoccer its
interpreter imports (this tree, or an older checkout put first on PYTHONPATH), so that two code
versions are timed side by side in one run.

Protocol (one line each way): the parent writes ``ENV_NAME STEPS``; the worker steps that env
(made, warmed up and timed on first use: the first call's compile or cache load is reported as
``first_call_s`` and kept out of the rates) and answers a JSON line with ``wall`` and ``cpu``
steps per second. ``ENV_NAME`` is a gym id or ``parallel`` (the PettingZoo 5v5 game). Actions
are drawn ahead of the timed loop (256 random actions, cycled), as the peers' harness does.

For ``parallel`` the reply also has ``world_share``: the fraction of the block's wall time spent
inside the world's ``run_frame`` (pybullet stepping the contacts, the drive, the kicker and
their bookkeeping), timed around each call (two clock reads a frame, about 0.2 us of ~600 us),
so that the parent can say what the 5v5 rate would be if nothing outside the world cost
anything.
"""

from __future__ import annotations

import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

WORLD_SECONDS = [0.0]  # wall seconds inside the 5v5 world's run_frame since the last block


def _timed_run_frame(world) -> None:
    """Route ``world.run_frame`` through a wall-clock timer adding to WORLD_SECONDS."""
    run_frame, clock = world.run_frame, time.perf_counter

    def timed(setpoints, kick, dribble):
        start = clock()
        run_frame(setpoints, kick, dribble)
        WORLD_SECONDS[0] += clock() - start

    world.run_frame = timed


def _make(name: str):
    if name == "parallel":
        from mavsoccer.envs.soccer import parallel_env

        env = parallel_env(match_seconds=None)
        env.reset(seed=0)
        if hasattr(env.game.world, "run_frame"):  # an old checkout may not have it
            _timed_run_frame(env.game.world)
        rng = np.random.default_rng(0)
        pool = [{a: rng.uniform(-1, 1, 5).astype(np.float32) for a in env.possible_agents}
                for _ in range(256)]

        def run(n: int) -> None:
            for k in range(n):
                env.step(pool[k % 256])

        return run
    import gymnasium as gym

    import mavsoccer.envs  # noqa: F401

    kwargs = {"opponent": "random"} if "Soccer5v5" in name else {}
    env = gym.make(name, **kwargs)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    pool = rng.uniform(-1, 1, (256,) + env.action_space.shape).astype(np.float32)

    def run(n: int) -> None:
        for k in range(n):
            _, _, terminated, truncated, _ = env.step(pool[k % 256])
            if terminated or truncated:
                env.reset()

    return run


def main() -> None:
    runs = {}
    for line in sys.stdin:
        name, steps = line.split()
        reply = {}
        if name not in runs:
            start = time.perf_counter()
            runs[name] = _make(name)
            runs[name](1)
            reply["first_call_s"] = time.perf_counter() - start
            runs[name](50)  # warm-up
        n = int(steps)
        WORLD_SECONDS[0] = 0.0
        wall, cpu = time.perf_counter(), time.process_time()
        runs[name](n)
        seconds = time.perf_counter() - wall
        reply["wall"] = n / seconds
        reply["cpu"] = n / (time.process_time() - cpu)
        if name == "parallel" and WORLD_SECONDS[0] > 0.0:
            reply["world_share"] = WORLD_SECONDS[0] / seconds
        print(json.dumps(reply), flush=True)


if __name__ == "__main__":
    main()
