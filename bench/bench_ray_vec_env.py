"""What putting envs in Ray actors costs per step: ``RayVecEnv`` against the same envs in this
process, side by side in one run.

Two workloads, each as the training runs build them:

- ``omnigoto``: 8 ``OmniGoTo-v0`` envs, in one ``DummyVecEnv`` or in 2 actors of 4 envs;
- ``team5v5``: the 5v5 self-play games (``selfplay_games.SelfPlayGames``, 2 games, 10 rows, the
  idle warm-up opponent so that the opponent's policy costs nothing), in this process or in 2
  actors of one game each (``mavsoccer train ... --ray --env-actors 2``).

Blocks of steps alternate (local, Ray, local, ...) after a warm-up block each (numba's first
call, Ray's first messages); every figure is a median over blocks. One step of a ``RayVecEnv``
sends one message to every actor (the actions of its envs) and waits for every reply, so the
overhead per message is (Ray ms per step - local ms per step) / actors. With ``run_all.py`` the
learner and the Ray processes it starts share one core (they inherit its affinity), so the
overhead is measured without the actors' parallelism to hide it: it is what the messages cost,
not what spreading envs over cores gains.

Keys, for each workload W: ``rayvec_W_local_ms_per_step``, ``rayvec_W_ray_ms_per_step``,
``rayvec_W_overhead_ms_per_step``, ``rayvec_W_overhead_ms_per_message`` (medians of the paired
blocks), ``rayvec_W_ratio`` (paired median of Ray / local), ``rayvec_W_actors``,
``rayvec_W_rows``.

    python bench/bench_ray_vec_env.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from functools import partial
from typing import Any

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

GOTO = "mavsoccer/OmniGoTo-v0"
SOCCER = "mavsoccer/OmniSoccer5v5-v0"


def _goto(ray_actors: int | None) -> Any:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    from mavsoccer.agents.ray_vec_env import RayVecEnv

    if ray_actors is None:
        return make_vec_env(GOTO, n_envs=8, seed=0, vec_env_cls=DummyVecEnv)
    return make_vec_env(GOTO, n_envs=8, seed=0, vec_env_cls=RayVecEnv,
                        vec_env_kwargs={"envs_per_actor": 8 // ray_actors})


def _team(ray_actors: int | None) -> Any:
    from mavsoccer.agents.ray_vec_env import RayVecEnv
    from mavsoccer.agents.selfplay_games import SelfPlayConfig, SelfPlayGames, game_groups

    sp = SelfPlayConfig(n_games=2, warmup_opponent="idle", warmup_timesteps=10**9)
    kwargs = {"match_seconds": 30.0}
    if ray_actors is None:
        return SelfPlayGames(SOCCER, kwargs, sp, 0, 2)
    return RayVecEnv(vec_env_fns=[partial(SelfPlayGames, SOCCER, kwargs, sp, 0, n, first, 2)
                                  for first, n in game_groups(2, ray_actors)],
                     seed_offsets=False)


def _block(venv: Any, actions: np.ndarray) -> float:
    """Wall seconds per step over the block's steps."""
    start = time.perf_counter()
    for a in actions:
        venv.step(a)
    return (time.perf_counter() - start) / len(actions)


def _compare(make: Any, actors: int, steps: int, blocks: int) -> dict[str, float]:
    local, remote = make(None), make(actors)
    try:
        rows = local.num_envs
        shape = (steps, rows, *local.action_space.shape)
        actions = np.random.default_rng(0).uniform(-1, 1, shape).astype(np.float32)
        local.reset()
        remote.reset()
        _block(local, actions)  # warm-up: compiled code, first messages
        _block(remote, actions)
        pairs = []
        for _ in range(blocks):
            pairs.append((_block(local, actions), _block(remote, actions)))
    finally:
        local.close()
        remote.close()
    pairs_ms = np.asarray(pairs) * 1e3
    overhead = pairs_ms[:, 1] - pairs_ms[:, 0]
    return {"local_ms_per_step": float(np.median(pairs_ms[:, 0])),
            "ray_ms_per_step": float(np.median(pairs_ms[:, 1])),
            "overhead_ms_per_step": float(np.median(overhead)),
            "overhead_ms_per_message": float(np.median(overhead) / actors),
            "ratio": float(np.median(pairs_ms[:, 1] / pairs_ms[:, 0])),
            "actors": actors, "rows": rows}


def run(quick: bool = False) -> dict[str, float]:
    import ray

    import mavsoccer.envs  # noqa: F401  (registers the ids)
    from mavsoccer.agents.dispatch import pin_torch_threads

    pin_torch_threads()
    blocks = 2 if quick else 7
    # Logical CPUs for the 2 actors; the processes still run where this one may (its affinity).
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        figures: dict[str, float] = {}
        for name, make, steps in (("omnigoto", _goto, 20 if quick else 100),
                                  ("team5v5", _team, 10 if quick else 40)):
            for key, value in _compare(make, 2, steps, blocks).items():
                figures[f"rayvec_{name}_{key}"] = value
        return figures
    finally:
        ray.shutdown()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    print(json.dumps(run(quick=args.quick), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
