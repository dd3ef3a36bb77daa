"""A benchmark worker for bench_soccer.py: steps the soccer envs of whichever mavsoccer its
interpreter imports (this tree, or an older checkout put first on PYTHONPATH), so that two code
versions are timed side by side in one run.

Protocol (one line each way): the parent writes ``ENV_NAME STEPS``; the worker steps that env
(made, warmed up and timed on first use: the first call's compile or cache load is reported as
``first_call_s`` and kept out of the rates) and answers a JSON line with ``wall`` and ``cpu``
steps per second. ``ENV_NAME`` is a gym id or ``parallel`` (the PettingZoo 5v5 game). Actions
are drawn ahead of the timed loop (256 random actions, cycled), as the peers' harness does.
"""

from __future__ import annotations

import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def _make(name: str):
    if name == "parallel":
        from mavsoccer.envs.soccer import parallel_env

        env = parallel_env(match_seconds=None)
        env.reset(seed=0)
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
        wall, cpu = time.perf_counter(), time.process_time()
        runs[name](n)
        reply["wall"] = n / (time.perf_counter() - wall)
        reply["cpu"] = n / (time.process_time() - cpu)
        print(json.dumps(reply), flush=True)


if __name__ == "__main__":
    main()
