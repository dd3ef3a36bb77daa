"""The evaluation protocol: seeded episodes of one agent on one env, with the env's metrics.

Every task env exposes ``episode_metrics() -> dict[str, float]`` on its unwrapped instance,
computed over the episode that just ended (whatever ended it: the task, a crash or a time
limit). This module plays episodes and collects those dicts; it knows nothing task-specific.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

import gymnasium as gym
import numpy as np

import mavsoccer.envs  # noqa: F401  (registers the env ids)
from mavsoccer.baselines import Agent
from mavsoccer.baselines.rollout import play_episode as rollout

__all__ = [
    "HELD_OUT_SEED_BASE",
    "VALIDATION_SEED_BASE",
    "evaluate_agent",
    "make_env",
    "play_episode",
    "resolve_env_id",
    "summarise",
]

# The seed ranges of the protocol. Training envs use seed * 1000 + i (far below both ranges);
# EvalCallback during training uses the validation range; the leaderboard uses only the held-out
# range, which no training or model selection ever sees.
VALIDATION_SEED_BASE = 500_000
HELD_OUT_SEED_BASE = 1_000_000


def resolve_env_id(env_id: str) -> str:
    """Accept ``mavsoccer/OmniDrive-v0``, ``OmniDrive-v0`` or ``OmniDrive``."""
    if env_id in gym.registry:
        return env_id
    for candidate in (f"mavsoccer/{env_id}", f"mavsoccer/{env_id}-v0"):
        if candidate in gym.registry:
            return candidate
    known = ", ".join(mavsoccer.envs.ENV_IDS)
    raise ValueError(f"unknown env id {env_id!r}; mavsoccer envs: {known}")


def make_env(env_id: str, **env_kwargs: Any) -> gym.Env:
    """``gym.make`` for a mavsoccer id (short names allowed)."""
    return gym.make(resolve_env_id(env_id), **env_kwargs)


def play_episode(env: gym.Env, agent: Agent, seed: int) -> dict[str, Any]:
    """One episode from ``env.reset(seed=seed)`` (``baselines.rollout``); the protocol's row:
    seed, return, length and the env's metrics."""
    return rollout(env, agent, seed).row()


def summarise(episodes: Iterable[dict[str, Any]]) -> dict[str, float]:
    """Mean of every numeric field but the seed (NaN entries are skipped, e.g. no settling)."""
    episodes = list(episodes)
    summary: dict[str, float] = {}
    if not episodes:
        return summary
    for key in episodes[0]:
        if key == "seed":
            continue
        values = [float(ep[key]) for ep in episodes if isinstance(ep.get(key), (int, float))]
        finite = [v for v in values if math.isfinite(v)]
        summary[key] = float(np.mean(finite)) if finite else float("nan")
    return summary


def evaluate_agent(
    env_id: str,
    agent_factory: Callable[[gym.Env], Agent],
    agent_name: str,
    episodes: int,
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Play ``episodes`` episodes with seeds ``seed, seed+1, ...``; the ``evaluate`` JSON layout."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    env_id = resolve_env_id(env_id)
    env = make_env(env_id, **(env_kwargs or {}))
    try:
        agent = agent_factory(env)
        seeds = range(seed, seed + episodes)
        if progress:
            from tqdm.auto import tqdm

            seeds = tqdm(seeds, desc=f"{agent_name} on {env_id}", unit="ep", leave=False)
        results = [play_episode(env, agent, s) for s in seeds]
    finally:
        env.close()
    return {
        "env_id": env_id,
        "agent": agent_name,
        "env_kwargs": env_kwargs or {},
        "episodes": results,
        "summary": summarise(results),
    }
