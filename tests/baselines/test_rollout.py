"""The one episode loop: the protocol's order of calls, the hook, the record."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mavsoccer.baselines.rollout import play_episode


class _CountingEnv(gym.Env):
    """Observation = step count; ends after ``length`` steps; logs every call."""

    observation_space = spaces.Box(0.0, 100.0, shape=(1,), dtype=np.float32)
    action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def __init__(self, calls: list, length: int = 3) -> None:
        self.calls, self.length, self.t = calls, length, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.calls.append(("env.reset", seed, options))
        self.t = 0
        return np.array([0.0], dtype=np.float32), {"t": 0}

    def step(self, action):
        self.calls.append(("env.step", round(float(action[0]), 6)))
        self.t += 1
        done = self.t >= self.length
        return np.array([self.t], dtype=np.float32), 0.5, done, False, {"t": self.t}

    def episode_metrics(self) -> dict[str, float]:
        return {"steps": float(self.t)}


class _LoggingAgent:
    def __init__(self, calls: list) -> None:
        self.calls = calls

    def reset(self, seed=None) -> None:
        self.calls.append(("agent.reset", seed))

    def act(self, observation, info):
        self.calls.append(("agent.act", int(observation[0]), info["t"]))
        return np.array([0.1 * info["t"]], dtype=np.float32)


def test_env_reset_comes_first_then_the_agent_with_the_same_seed_then_act_step_pairs():
    calls: list = []
    seen: list = []
    episode = play_episode(_CountingEnv(calls), _LoggingAgent(calls), seed=7,
                           options={"speed": 1.0},
                           on_step=lambda t, obs, info: seen.append((t, int(obs[0]), info["t"])))
    assert calls[:2] == [("env.reset", 7, {"speed": 1.0}), ("agent.reset", 7)]
    assert calls[2:] == [("agent.act", 0, 0), ("env.step", 0.0), ("agent.act", 1, 1),
                         ("env.step", 0.1), ("agent.act", 2, 2), ("env.step", 0.2)]
    # The hook sees what the agent is about to act on; the last step's return is in the record.
    assert seen == [(0, 0, 0), (1, 1, 1), (2, 2, 2)]
    assert episode.final_info == {"t": 3} and int(episode.final_observation[0]) == 3
    assert episode.terminated
    assert episode.row() == {"seed": 7, "return": 1.5, "length": 3, "steps": 3.0}


def test_the_same_seed_replays_a_real_episode_bit_for_bit(goto_env):
    from mavsoccer.baselines import make_agent

    agent = make_agent("random", goto_env)
    first = play_episode(goto_env, agent, seed=5)
    second = play_episode(goto_env, agent, seed=5)
    assert first.row() == second.row()
    assert np.array_equal(first.final_observation, second.final_observation)
