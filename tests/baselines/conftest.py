"""Fixtures shared by the baseline tests."""

from __future__ import annotations

import gymnasium as gym
import pytest

import mavsoccer.envs  # noqa: F401  (registers the ids)
from mavsoccer.baselines.rollout import play_episode


@pytest.fixture(scope="module")
def goto_env():
    env = gym.make("mavsoccer/OmniGoTo-v0")
    yield env
    env.close()


class _WithoutTruth:
    """The agent, shown every info without its ``truth`` fields (which no agent may read)."""

    def __init__(self, agent) -> None:
        self.agent = agent

    def reset(self, seed=None) -> None:
        self.agent.reset(seed=seed)

    def act(self, observation, info):
        return self.agent.act(observation, {k: v for k, v in info.items() if k != "truth"})


def _play(env, agent, seed, options=None):
    """One episode (the one loop, ``baselines.rollout``); the agent never sees
    ``info["truth"]``."""
    return play_episode(env, _WithoutTruth(agent), seed, options=options).metrics


@pytest.fixture
def play():
    """``play(env, agent, seed, options=None)``: one episode, the env's episode metrics."""
    return _play
