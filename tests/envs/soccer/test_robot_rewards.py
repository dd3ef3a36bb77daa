"""Per-robot reward terms of the 5v5 parallel env (``envs/soccer/rewards.py``): each pays what
its docstring says, and all are off by default."""

from __future__ import annotations

import numpy as np
import pytest

from mavsoccer.envs.soccer.parallel import RewardConfig, SoccerParallelEnv
from mavsoccer.envs.soccer.rewards import (
    approach_terms,
    ball_credit_terms,
    spacing_terms,
)


def test_pure_terms():
    np.testing.assert_allclose(approach_terms([1.0, 2.0], [0.7, 2.5], 2.0), [0.15, -0.25])
    # Blue (0, 1) attacks +x, yellow (2, 3) -x; only owners are paid.
    np.testing.assert_allclose(ball_credit_terms(np.array([1]), 0.3, 2, 3.0), [0, 0.1, 0, 0])
    np.testing.assert_allclose(ball_credit_terms(np.array([2]), 0.3, 2, 3.0), [0, 0, -0.1, 0])
    np.testing.assert_allclose(ball_credit_terms(np.array([], int), 0.3, 2, 3.0), 0.0)
    poses = np.array([[0, 0, 0], [0.25, 0, 0], [3, 0, 0], [0.1, 0, 0], [2, 2, 0], [2, 1.6, 0]])
    # Blue 0..2: 0 and 1 are 0.25 m apart (half of 0.5 m: -0.5 each), 2 is far; yellow 3..5:
    # 4 and 5 are 0.4 m apart (-0.2), 3 is far from both (a blue robot near it does not count).
    np.testing.assert_allclose(spacing_terms(poses, 3, 0.5), [-0.5, -0.5, 0, 0, -0.2, -0.2])
    with pytest.raises(ValueError, match="spacing_m"):
        spacing_terms(poses, 3, 0.0)
    with pytest.raises(ValueError, match="spacing_m"):  # refused when the env is built
        SoccerParallelEnv(reward={"spacing": 1.0, "spacing_m": -1.0})


def test_off_by_default_so_the_team_reward_is_unchanged():
    config = RewardConfig()
    assert config.own_approach == config.ball_credit == config.spacing == 0.0
    assert config.zero_sum and not RewardConfig(spacing=1.0).zero_sum
    env = SoccerParallelEnv(match_seconds=2.0)
    assert env._robot_terms is None
    env.close()


def _truth(info):
    truth = info["blue_0"]["game"]["truth"]
    return np.asarray(truth["robot_poses"]), np.asarray(truth["ball"])


def test_own_approach_and_spacing_pay_each_robot_its_own():
    env = SoccerParallelEnv(reward={"goal": 0.0, "own_approach": 2.0, "spacing": 0.5,
                                    "spacing_m": 1.0}, match_seconds=3.0)
    obs, info = env.reset(seed=3)
    half = env.config.field.length / 2
    poses, ball = _truth(info)
    rng = np.random.default_rng(0)
    distinct = set()
    for _ in range(40):
        previous = np.hypot(poses[:, 0] - ball[0], poses[:, 1] - ball[1])
        actions = {n: rng.uniform(-1, 1, 5).astype(np.float32) for n in env.agents}
        obs, rewards, term, trunc, info = env.step(actions)
        poses, ball = _truth(info)
        now = np.hypot(poses[:, 0] - ball[0], poses[:, 1] - ball[1])
        expected = 2.0 * (previous - now) / half + 0.5 * spacing_terms(poses, 5, 1.0)
        if info["blue_0"]["game"]["event"] != "none":
            continue
        got = np.array([rewards[n] for n in env.possible_agents])
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
        distinct.add(len(np.unique(np.round(got[:5], 9))))
    assert max(distinct) > 1  # the robots of a team are paid differently
    env.close()


def test_ball_credit_pays_the_pusher_and_the_kicker_for_the_kicks_flight():
    env = SoccerParallelEnv(reward={"goal": 0.0, "ball_credit": 1.0}, match_seconds=10.0,
                            variation="none", start_jitter_m=0.0)
    env.reset(seed=1)
    world = env.game.world
    half = env.config.field.length / 2
    gap = world.robot.radius + world.ball_config.radius + 0.002
    world.set_robot_pose(0, np.array([-1.0, 0.0, 0.0]))  # blue_0 faces +x, the ball before it
    world.set_ball(np.array([-1.0 + gap, 0.0]))
    env._robot_terms.reset(world)  # the ball and robot were placed by hand
    actions = {n: np.zeros(5, np.float32) for n in env.agents}
    pushed = flew = 0
    for t in range(14):
        actions["blue_0"] = np.array([0.3, 0, 0, 1.0 if t >= 10 else 0.0, 0], np.float32)
        x0 = float(world.ball_position[0])
        _, rewards, _, _, info = env.step(actions)
        dx = float(world.ball_position[0]) - x0
        assert info["blue_0"]["game"]["event"] == "none"
        others = [rewards[n] for n in env.possible_agents[1:]]
        if list(env._robot_terms.owners) != [0]:
            continue
        assert rewards["blue_0"] == pytest.approx(dx / half, abs=1e-12)
        assert others == [0.0] * 9  # nobody else touched it
        touching = 0 in world.ball_contacts()
        pushed += touching and dx > 0
        flew += (not touching) and dx > 0.02  # the kicked ball, off the robot
    assert pushed >= 3 and flew >= 1
    env.close()
