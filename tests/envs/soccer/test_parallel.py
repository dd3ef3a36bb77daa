"""The 5v5 PettingZoo env: API and seeding tests, shared spaces, zero-sum goals, the referee at
work, latency that the observations show, clear errors."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from mavsoccer.envs.soccer import parallel_env
from mavsoccer.envs.soccer.parallel import RewardConfig


@pytest.fixture
def env():
    e = parallel_env()
    yield e
    e.close()


def test_parallel_api(env) -> None:
    parallel_api_test(env, num_cycles=40)


def test_parallel_seed() -> None:
    parallel_seed_test(lambda: parallel_env(), num_cycles=12)


def test_agents_and_shared_spaces(env) -> None:
    assert env.possible_agents == [f"blue_{i}" for i in range(5)] + [
        f"yellow_{i}" for i in range(5)
    ]
    obs_space, act_space = env.observation_space("blue_0"), env.action_space("blue_0")
    for agent in env.possible_agents:
        assert env.observation_space(agent) is obs_space
        assert env.action_space(agent) is act_space
    assert act_space.shape == (5,) and float(act_space.low.min()) == -1.0
    # The documented size: 82 + 3 H, H = 7 commands kept for the "paper" latency.
    assert env.config.history_frames == 7 and obs_space.shape == (103,)
    obs, infos = env.reset(seed=3)
    assert set(obs) == set(env.possible_agents) == set(infos)
    for agent in env.agents:
        assert obs_space.contains(obs[agent])


def test_ssl_b_preset_has_six_a_side() -> None:
    env = parallel_env(field="ssl-b")
    try:
        env.reset(seed=0)
        assert len(env.agents) == 12 and env.agents[-1] == "yellow_5"
    finally:
        env.close()


def test_each_team_sees_its_own_goal_at_minus_x(env) -> None:
    obs, _ = env.reset(seed=1)
    lay = env.observation_layout
    # The goalkeepers (robot 0) stand in front of their own goal in every team's view.
    assert obs["blue_0"][lay["self"].start] < -0.7
    assert obs["yellow_0"][lay["self"].start] < -0.7
    # Blue's robots are yellow's opponents: the mirrored x of blue_0 in yellow's view is > 0.
    opp = obs["yellow_0"][lay["opponents"]].reshape(5, 7)
    assert opp[0, 0] > 0.7


def _actions(env, value=None):
    value = np.zeros(5) if value is None else value
    return {agent: np.array(value, dtype=np.float32) for agent in env.agents}


def test_goal_is_zero_sum_and_kicks_off(env) -> None:
    env.reset(seed=2)
    world = env.game.world
    half = env.config.field.length / 2
    # Roll the ball into yellow's goal (+x): blue scores.
    world.set_ball(np.array([half - 0.05, 0.0, world.ball_position[2]]), np.array([2.0, 0.0, 0.0]))
    for _ in range(10):
        _, rewards, terms, truncs, infos = env.step(_actions(env))
        if infos["blue_0"]["game"]["event"] == "goal_blue":
            break
    assert infos["blue_0"]["game"]["score"] == (1, 0)
    assert all(rewards[a] == 1.0 for a in env.agents if a.startswith("blue"))
    assert all(rewards[a] == -1.0 for a in env.agents if a.startswith("yellow"))
    assert sum(rewards.values()) == 0.0
    assert not any(terms.values()) and not any(truncs.values())  # play goes on
    # Kick-off: the ball back on the centre spot, robots in their halves.
    np.testing.assert_allclose(world.ball_position[0:2], 0.0, atol=1e-6)
    m = env.config.n_per_team
    assert np.all(world.robot_poses[:m, 0] < 0) and np.all(world.robot_poses[m:, 0] > 0)


def test_end_on_goal_terminates() -> None:
    env = parallel_env(end_on_goal=True, latency="ideal")
    try:
        env.reset(seed=0)
        world = env.game.world
        half = env.config.field.length / 2
        world.set_ball(
            np.array([-half + 0.05, 0.1, world.ball_position[2]]), np.array([-2.0, 0.0, 0.0])
        )
        for _ in range(10):
            _, rewards, terms, _, _ = env.step(_actions(env))
            if any(terms.values()):
                break
        assert all(terms.values()) and env.agents == []
        assert rewards["yellow_3"] == 1.0 and rewards["blue_3"] == -1.0
    finally:
        env.close()


def test_ball_out_is_placed_back(env) -> None:
    env.reset(seed=4)
    world = env.game.world
    half_w = env.config.field.width / 2
    world.set_ball(np.array([1.0, half_w + 0.1, world.ball_position[2]]), np.zeros(3))
    _, _, _, _, infos = env.step(_actions(env))
    assert infos["blue_0"]["game"]["event"] == "out"
    assert abs(world.ball_position[1]) <= half_w - 0.19
    assert np.linalg.norm(world.ball_velocity[0:2]) < 0.5


def test_shaping_is_off_by_default_and_documented_terms_work() -> None:
    assert RewardConfig() == RewardConfig(1.0, 0.0, 0.0, 0.0)
    env = parallel_env(reward=RewardConfig(ball_progress=1.0), latency="ideal")
    try:
        env.reset(seed=5)
        world = env.game.world
        world.set_ball(np.array([0.5, 1.0, world.ball_position[2]]), np.array([1.5, 0.0, 0.0]))
        _, rewards, _, _, _ = env.step(_actions(env))
        assert rewards["blue_0"] > 0 and rewards["yellow_0"] == -rewards["blue_0"]
    finally:
        env.close()


def test_match_time_truncates() -> None:
    env = parallel_env(match_seconds=1.0)
    try:
        env.reset(seed=0)
        for step in range(1, 31):
            _, _, terms, truncs, _ = env.step(_actions(env))
            if step < 30:
                assert not any(truncs.values())
        assert all(truncs.values()) and not any(terms.values()) and env.agents == []
        with pytest.raises(RuntimeError):
            env.step({})
    finally:
        env.close()


@pytest.mark.parametrize("latency, still_frames", [("ideal", 0), ("paper", 6)])
def test_observations_show_the_latency(latency: str, still_frames: int) -> None:
    """A robot told to drive at once appears to move only after the delay lines' frames."""
    env = parallel_env(latency=latency, vision="ideal", start_jitter_m=0.0)
    try:
        obs, _ = env.reset(seed=0)
        x0 = obs["blue_0"][env.observation_layout["self"].start]
        moved_at = None
        for step in range(1, 15):
            acts = _actions(env)
            acts["blue_0"] = np.array([0.5, 0.0, 0.0, -1.0, -1.0], dtype=np.float32)
            obs, *_ = env.step(acts)
            x = obs["blue_0"][env.observation_layout["self"].start]
            if moved_at is None and abs(x - x0) > 1e-5:
                moved_at = step
        cfg = env.config.latency
        # Vision frames plus the frames the command spends in flight.
        assert moved_at is not None and moved_at > still_frames
        assert moved_at <= cfg.vision_frames + int(np.ceil(cfg.command_delay_s * 30 + 0.3)) + 1
        # The commands in flight are in the observation, newest last.
        hist = obs["blue_0"][env.observation_layout["commands"]].reshape(-1, 3)
        if len(hist):
            np.testing.assert_allclose(hist[-1], [0.5, 0.0, 0.0])
    finally:
        env.close()


def test_bad_actions_raise_naming_the_agent(env) -> None:
    env.reset(seed=0)
    acts = _actions(env)
    acts["yellow_2"] = np.zeros(4)
    with pytest.raises(ValueError, match=r"yellow_2.*\(5,\)"):
        env.step(acts)
    acts = _actions(env)
    acts["blue_4"] = np.array([0.0, np.nan, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="blue_4"):
        env.step(acts)
    acts = _actions(env)
    del acts["blue_1"]
    with pytest.raises(ValueError, match="blue_1"):
        env.step(acts)
    # Out-of-bounds values are clipped, not refused.
    acts = _actions(env, [3.0, -3.0, 2.0, 5.0, 1.0])
    env.step(acts)
    np.testing.assert_array_equal(env._actions[0], [1.0, -1.0, 1.0, 1.0, 1.0])


def test_infos_carry_truth_beside_vision(env) -> None:
    _, infos = env.reset(seed=0)
    game = infos["blue_0"]["game"]
    assert game["truth"]["robot_poses"].shape == (10, 3)
    assert game["vision"]["robots"].shape == (10, 3)
    err = game["vision"]["robots"][:, 0:2] - game["truth"]["robot_poses"][:, 0:2]
    assert 0 < np.abs(err).max() < 0.02  # the paper camera's noise, a few mm
    assert infos["yellow_1"]["team"] == "yellow" and infos["yellow_1"]["index"] == 1


def test_close_twice_is_safe() -> None:
    env = parallel_env()
    env.reset(seed=0)
    env.close()
    env.close()


def test_infos_carry_each_robots_encoders_and_commands_in_flight(env) -> None:
    env.reset(seed=1)
    actions = {a: np.zeros(5, dtype=np.float32) for a in env.agents}
    actions["yellow_2"] = np.array([0.5, -0.2, 0.1, 0.0, 1.0], dtype=np.float32)
    for _ in range(4):
        _, _, _, _, infos = env.step(actions)
    game, cfg = env.game, env.config
    vision = infos["blue_0"]["game"]["vision"]
    assert vision["robot_age_frames"].shape == (10,) and "ball_age_frames" in vision
    assert vision["robot_age_frames"].min() >= cfg.latency.vision_frames
    for name, info in infos.items():
        i = env._index[name]
        np.testing.assert_array_equal(info["encoders"]["wheel_speeds"], game.encoder_speeds[i])
        np.testing.assert_array_equal(info["encoders"]["ticks"], game.world.encoder_ticks[i])
        flight = info["commands_in_flight"]
        assert flight["count"] == 2 and flight["body_velocity"].shape == (2, 3)
    flight = infos["yellow_2"]["commands_in_flight"]
    body = [0.5 * cfg.robot.max_speed, -0.2 * cfg.robot.max_speed,
            0.1 * cfg.robot.max_angular_speed]
    np.testing.assert_allclose(flight["body_velocity"], [body, body], rtol=1e-6)
    assert flight["dribble"].all() and not flight["kick_speed"].any()
    assert not infos["blue_0"]["commands_in_flight"]["body_velocity"].any()


def test_a_team_agent_plays_the_parallel_game_as_it_plays_the_gym_view() -> None:
    # The parallel infos hold all a team agent reads, so the scripted team acts the same in
    # the PettingZoo game (act_parallel) as in OmniSoccer5v5-v0 (act), frame by frame.
    import gymnasium as gym

    import mavsoccer.envs
    from mavsoccer.baselines.scripted_team import ScriptedTeamAgent

    frames = 40
    gym_env = gym.make(mavsoccer.envs.OMNI_SOCCER_5V5, opponent="idle")
    par = parallel_env()
    try:
        agent = ScriptedTeamAgent(gym_env)
        obs, info = gym_env.reset(seed=11)
        agent.reset(seed=0)
        via_gym = []
        for _ in range(frames):
            via_gym.append(agent.act(obs, info))
            obs, _, _, _, info = gym_env.step(via_gym[-1])
        agent = ScriptedTeamAgent(par)
        observations, infos = par.reset(seed=11)
        agent.reset(seed=0)
        idle = {f"yellow_{i}": np.zeros(5, dtype=np.float32) for i in range(5)}
        via_parallel = []
        for _ in range(frames):
            blue = {n: i for n, i in infos.items() if n.startswith("blue")}
            actions = agent.act_parallel(observations, blue)
            via_parallel.append(np.concatenate([actions[f"blue_{i}"] for i in range(5)]))
            observations, _, _, _, infos = par.step({**actions, **idle})
    finally:
        gym_env.close()
        par.close()
    np.testing.assert_array_equal(np.array(via_parallel), np.array(via_gym))
    assert np.abs(np.array(via_gym)[:, 0:2]).max() > 0.1  # the team moved
