"""The team VecEnv: one row per robot, sides swapped, truncation kept apart from termination."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

pytest.importorskip("stable_baselines3")
from mavsoccer.agents.evaluate import make_env  # noqa: E402
from mavsoccer.agents.team_vec_env import TeamVecEnv  # noqa: E402


class _FakeTeamEnv(gym.Env):
    """A 2-robot team env that ends by 'goal' (terminated) on odd matches, by clock on even."""

    def __init__(self, team: str) -> None:
        self.team, self.n_per_team, self.obs_dim = team, 2, 3
        self.observation_space = spaces.Box(-2, 2, (6,), np.float32)
        self.action_space = spaces.Box(-1, 1, (10,), np.float32)
        self.opponent = None
        self.matches = 0
        self.t = 0
        self.actions: list[np.ndarray] = []

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.matches += 1
        self.t = 0
        return np.full(6, 0.1 * self.matches, np.float32), {}

    def step(self, action):
        self.actions.append(np.asarray(action))
        self.t += 1
        done = self.t >= 3
        goal = done and self.matches % 2 == 1
        obs = np.arange(6, dtype=np.float32) / 10
        return obs, 1.0, goal, done and not goal, {}

    def episode_metrics(self):
        return {"goal_diff": 1.0}


def test_rows_sides_and_the_truncation_flag():
    sampled = []
    venv = TeamVecEnv(_FakeTeamEnv, n_games=2,
                      opponent_sampler=lambda rng, game: sampled.append(game) or "opponent",
                      seed=0)
    assert venv.num_envs == 4 and venv.observation_space.shape == (3,)
    obs = venv.reset()
    assert obs.shape == (4, 3)
    sides = []
    for _ in range(3):
        obs, rewards, dones, infos = venv.step(np.zeros((4, 5)))
    assert dones.all() and np.all(rewards == 1.0)
    # first match of the blue env of each game ended by a goal: a real terminal state
    assert all(info["TimeLimit.truncated"] is False for info in infos)
    assert np.allclose(infos[0]["terminal_observation"], [0.0, 0.1, 0.2])
    assert np.allclose(infos[1]["terminal_observation"], [0.3, 0.4, 0.5])
    sides.append(infos[0]["side"])
    for _ in range(3):
        obs, rewards, dones, infos = venv.step(np.zeros((4, 5)))
    # second match: the yellow env's first match, also a goal; third match: blue again, clock
    sides.append(infos[0]["side"])
    for _ in range(3):
        obs, rewards, dones, infos = venv.step(np.zeros((4, 5)))
    sides.append(infos[0]["side"])
    assert sides == ["blue", "yellow", "blue"]
    assert all(info["TimeLimit.truncated"] is True for info in infos)
    assert len(sampled) == 2 * 4  # a fresh opponent for every match of every game
    assert sorted(set(sampled)) == [0, 1] and sampled.count(0) == sampled.count(1) == 4


def test_actions_of_the_rows_reach_the_right_robots():
    venv = TeamVecEnv(_FakeTeamEnv, n_games=1, opponent_sampler=lambda rng, game: None, seed=0,
                      swap_sides=False)
    venv.reset()
    actions = np.arange(10, dtype=np.float32).reshape(2, 5) / 10
    venv.step(actions)
    assert np.allclose(venv.games[0]["blue"].actions[-1], actions.reshape(-1))


def test_on_the_real_game_a_match_ends_on_the_clock_as_a_truncation():
    def make_team_env(side):
        return make_env("mavsoccer/OmniSoccer5v5-v0", team=side, match_seconds=0.5)

    venv = TeamVecEnv(make_team_env, n_games=1, opponent_sampler=lambda rng, game: "idle",
                      seed=3)
    obs = venv.reset()
    assert obs.shape == (5, venv.obs_dim)
    for _ in range(15):
        obs, rewards, dones, infos = venv.step(np.zeros((5, 5)))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
    assert dones.all()
    assert all(info["TimeLimit.truncated"] for info in infos)
    assert infos[0]["side"] == "blue"
    assert venv.games[0]["yellow"].unwrapped.team == "yellow"
    venv.close()
