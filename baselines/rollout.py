"""The one episode loop: an agent plays one seeded episode of an env.

Everything that plays episodes goes through ``play_episode``: ``mavsoccer evaluate``, the
leaderboard, the 5v5 round robin, self-play's validation matches, the demo, the reproductions
and the MLP predictor's data collection. The order of calls is the protocol of
``baselines/base.py``: ``env.reset(seed=seed, options=options)``, then ``agent.reset(seed=seed)``,
then ``act`` on every observation and info the env returns until it terminates or truncates.

A caller that needs more than the episode's result passes ``on_step(t, observation, info)``,
called just before the agent acts on step ``t`` with what it is about to see (the reset's
observation and info for ``t = 0``, then each step's); what the env returned after the last step
is in the returned record (``final_observation``, ``final_info``). The loop lives here, below
``agents/``, so that the baselines (the SOM calibration, the predictor's data collection) can
use it too: dependencies point ``agents -> baselines -> envs``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from mavsoccer.baselines.base import Agent

__all__ = ["Episode", "StepHook", "play_episode"]

# on_step(t, observation, info): what the agent is about to act on at step t.
StepHook = Callable[[int, Any, dict[str, Any]], None]


@dataclass
class Episode:
    """One played episode: its seed, summed reward, number of steps, the env's
    ``episode_metrics()`` and what the env returned after the last step."""

    seed: int
    episode_return: float
    length: int
    metrics: dict[str, float]
    terminated: bool
    final_observation: Any = None
    final_info: dict[str, Any] = field(default_factory=dict)

    def row(self) -> dict[str, Any]:
        """The protocol's row (``mavsoccer evaluate``'s JSON): seed, return, length, metrics."""
        return {"seed": self.seed, "return": self.episode_return, "length": self.length,
                **self.metrics}


def play_episode(env: Any, agent: Agent, seed: int, options: dict[str, Any] | None = None,
                 on_step: StepHook | None = None) -> Episode:
    """Play one episode of ``agent`` on ``env`` (a Gymnasium env, wrapped or not) from
    ``env.reset(seed=seed, options=options)``; see the module docstring."""
    observation, info = env.reset(seed=seed, options=options)
    agent.reset(seed=seed)
    episode_return, t = 0.0, 0
    while True:
        if on_step is not None:
            on_step(t, observation, info)
        action = agent.act(observation, info)
        observation, reward, terminated, truncated, info = env.step(action)
        episode_return += float(reward)
        t += 1
        if terminated or truncated:
            break
    metrics = dict(env.unwrapped.episode_metrics())
    return Episode(seed=seed, episode_return=episode_return, length=t, metrics=metrics,
                   terminated=bool(terminated), final_observation=observation, final_info=info)
