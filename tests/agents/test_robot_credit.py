"""Self-play trains each robot on its own reward: with per-robot terms (envs/soccer/rewards.py)
the team VecEnv's rows get their robot's reward; without them, the team's."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
from mavsoccer.agents.evaluate import make_env  # noqa: E402
from mavsoccer.agents.team_vec_env import TeamVecEnv  # noqa: E402

SOCCER = "mavsoccer/OmniSoccer5v5-v0"


def _venv(reward):
    def make_team_env(side):
        return make_env(SOCCER, team=side, match_seconds=2.0, reward=reward)

    return TeamVecEnv(make_team_env, n_games=1, opponent_sampler=lambda rng, game: "idle",
                      seed=4)


def _distances(venv):
    env = venv.games[0]["blue"].unwrapped  # the side of the first match (seed 4: blue)
    assert env.team == "blue"
    world = env.game_env.game.world
    poses, ball = world.robot_poses[:5], world.ball_position
    return np.hypot(poses[:, 0] - ball[0], poses[:, 1] - ball[1]), env


def test_each_row_is_paid_its_own_robots_approach():
    venv = _venv({"goal": 0.0, "own_approach": 1.0})
    venv.reset()
    before, env = _distances(venv)
    half = env.game_env.config.field.length / 2
    rng = np.random.default_rng(1)
    differ = False
    for _ in range(20):
        _, rewards, dones, _ = venv.step(rng.uniform(-1, 1, (5, 5)))
        after, _ = _distances(venv)
        np.testing.assert_allclose(rewards, (before - after) / half, rtol=0, atol=1e-6)
        differ |= np.ptp(rewards) > 1e-6
        before = after
    assert differ
    venv.close()


def test_without_per_robot_terms_every_row_gets_the_team_reward():
    venv = _venv({"goal": 1.0, "ball_approach": 1.0})
    venv.reset()
    rng = np.random.default_rng(2)
    paid = False
    for _ in range(20):
        _, rewards, _, _ = venv.step(rng.uniform(-1, 1, (5, 5)))
        assert np.ptp(rewards) == 0.0
        paid |= bool(rewards[0] != 0.0)
    assert paid
    venv.close()
