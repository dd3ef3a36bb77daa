"""The four Gymnasium soccer tasks: checkers, metrics, the info the baselines need, and the
task facts each metric is about."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import mavsoccer.envs  # noqa: F401  (registers the ids)

SOCCER_IDS = [
    ("mavsoccer/OmniDrive-v0", {"drift_deg"}),
    ("mavsoccer/OmniGoTo-v0", {"settle_time_s", "overshoot_m", "final_error_m"}),
    ("mavsoccer/OmniNavigate-v0", {"success", "collisions", "time_s"}),
    ("mavsoccer/OmniSoccer5v5-v0", {"goal_diff", "goals_for", "goals_against"}),
]
# The documented default time limits, in 30 Hz frames (3 s, 8 s, 15 s, 60 s).
DEFAULT_STEPS = {
    "mavsoccer/OmniDrive-v0": 90,
    "mavsoccer/OmniGoTo-v0": 240,
    "mavsoccer/OmniNavigate-v0": 450,
    "mavsoccer/OmniSoccer5v5-v0": 1800,
}


@pytest.mark.parametrize("env_id, keys", SOCCER_IDS)
def test_checkers_and_metrics(env_id: str, keys: set[str]) -> None:
    env = gym.make(env_id)
    try:
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped)
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        max_steps = DEFAULT_STEPS[env_id]
        steps = 0
        while True:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            steps += 1
            assert np.isfinite(reward) and np.all(np.isfinite(obs))
            if terminated or truncated:
                break
        assert steps <= max_steps
        if not terminated:
            assert steps == max_steps  # the env truncates itself at its time limit
        metrics = env.unwrapped.episode_metrics()
        assert keys <= set(metrics)
        assert info["episode_metrics"] == metrics
        assert all(math.isfinite(v) for v in metrics.values())
    finally:
        env.close()


@pytest.mark.parametrize("env_id", [i for i, _ in SOCCER_IDS[:3]])
def test_single_robot_info_for_baselines(env_id: str) -> None:
    env = gym.make(env_id)
    try:
        _, info = env.reset(seed=1)
        for _ in range(3):
            _, _, _, _, info = env.step(np.array([0.3, 0.0, 0.0], dtype=np.float32))
        vision = info["vision"]
        assert vision["pose"].shape == (3,) and vision["ball"].shape == (2,)
        assert vision["age_frames"] >= env.unwrapped.config.latency.vision_frames
        assert vision["capture_time_s"] <= vision["time_s"]
        assert info["encoders"]["wheel_speeds"].shape == (3,)
        assert info["encoders"]["ticks"].dtype.kind == "i"
        flight = info["commands_in_flight"]
        # Paper latency: the last two commands (0.3 x max_speed forward) are still in flight,
        # in the two fixed rows (80 ms + up to 8 ms jitter: 10 or 11 substeps of 4 a frame).
        assert env.unwrapped.game.in_flight_rows == 2 and flight["count"] == 2
        assert flight["body_velocity"].shape == (2, 3) and flight["time_to_act_s"].shape == (2,)
        np.testing.assert_allclose(
            flight["body_velocity"], [[0.3 * env.unwrapped.config.robot.max_speed, 0.0, 0.0]] * 2
        )
        assert 0.0 < flight["time_to_act_s"][0] < flight["time_to_act_s"][1] <= 0.088 + 1e-9
        assert info["truth"]["pose"].shape == (3,)
        assert info["target"]
        cfg = env.unwrapped.config
        assert cfg.robot.max_speed > 0 and cfg.latency.name == "paper"
        assert 6.5 < env.unwrapped.latency_frames < 7.0  # transport; the robot adds ~0.35
        own = 11 + 3 * cfg.history_frames
        assert env.observation_space.shape[0] == own + env.unwrapped.task_dim
    finally:
        env.close()


def _drive_straight(env, options: dict, seed: int) -> dict:
    _, info = env.reset(seed=seed, options=options)
    phi = info["target"]["direction_body"]
    speed = info["target"]["speed"] / env.unwrapped.config.robot.max_speed
    while True:
        _, _, term, trunc, info = env.step(
            np.array([speed * math.cos(phi), speed * math.sin(phi), 0.0])
        )
        if term or trunc:
            return info


@pytest.mark.parametrize("env_id", [i for i, _ in SOCCER_IDS[:3]])
def test_time_limit_kwarg(env_id: str) -> None:
    env = gym.make(env_id, time_limit_s=0.5)
    try:
        env.reset(seed=0)
        steps, term, trunc = 0, False, False
        while not (term or trunc) and steps < 20:
            _, _, term, trunc, info = env.step(np.zeros(3, dtype=np.float32))
            steps += 1
        assert trunc and steps == 15 and "episode_metrics" in info
    finally:
        env.close()
    with pytest.raises(ValueError, match="time_limit_s"):
        gym.make(env_id, time_limit_s=-1.0)


def test_drive_robot_seed_fixes_the_robot() -> None:
    opts = {"direction": math.radians(30.0), "speed": 0.8}
    kw = {"latency": "ideal", "vision": "ideal"}
    same = gym.make("mavsoccer/OmniDrive-v0", robot_seed=7, **kw)
    fresh = gym.make("mavsoccer/OmniDrive-v0", robot_seed=None, **kw)
    try:
        a = _drive_straight(same, opts, seed=1)["truth"]["pose"]
        b = _drive_straight(same, opts, seed=2)["truth"]["pose"]
        np.testing.assert_array_equal(a, b)  # same robot, different episode seeds
        c = _drive_straight(fresh, opts, seed=1)["truth"]["pose"]
        d = _drive_straight(fresh, opts, seed=2)["truth"]["pose"]
        assert np.abs(c - d).max() > 1e-4  # a new robot each episode
    finally:
        same.close()
        fresh.close()


def test_drive_options_and_drift() -> None:
    ideal = gym.make("mavsoccer/OmniDrive-v0", variation="none", latency="ideal", vision="ideal")
    real = gym.make("mavsoccer/OmniDrive-v0", robot_seed=3)
    try:
        _, info = ideal.reset(seed=0, options={"direction": 1.0, "speed": 0.5})
        assert info["target"]["direction"] == pytest.approx(1.0)
        assert info["target"]["speed"] == 0.5
        _drive_straight(ideal, {"direction": 1.0, "speed": 0.5}, seed=0)
        perfect = ideal.unwrapped.episode_metrics()
        assert perfect["drift_deg"] < 1.0  # identical wheels: straight as commanded
        drifts = []
        for phi in np.radians([0, 90, 180, 270]):
            _drive_straight(real, {"direction": float(phi), "speed": 1.0}, seed=0)
            drifts.append(real.unwrapped.episode_metrics()["drift_deg"])
        assert max(drifts) > perfect["drift_deg"] + 0.5  # a real robot drifts open loop
    finally:
        ideal.close()
        real.close()


def _p_controller(info: dict, source: str, gain: float = 3.0) -> np.ndarray:
    """Drive towards the target from ``info[source]`` pose (a test helper, not a baseline)."""
    pose = info["truth"]["pose"] if source == "truth" else info["vision"]["pose"]
    target = info["target"]["pose"]
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    c, s = math.cos(pose[2]), math.sin(pose[2])
    err_h = (target[2] - pose[2] + math.pi) % (2 * math.pi) - math.pi
    return np.clip(
        [gain * (c * dx + s * dy) / 3.0, gain * (c * dy - s * dx) / 3.0, gain * err_h / 6.0], -1, 1
    )


def _goto_episode(env, source: str, seed: int) -> dict:
    opts = {"start": (-1.0, 0.0, 0.0), "target": (0.5, 0.0, 0.0)}
    _, info = env.reset(seed=seed, options=opts)
    while True:
        _, _, term, trunc, info = env.step(_p_controller(info, source))
        if term or trunc:
            return env.unwrapped.episode_metrics()


def test_goto_settles_without_latency_and_overshoots_with_it() -> None:
    """The chapter's stopping problem (Fig. 13): the same controller on the 7-frame-old camera
    pose overshoots where it settles on a fresh one."""
    fast = gym.make("mavsoccer/OmniGoTo-v0", latency="ideal", vision="ideal", variation="none")
    slow = gym.make("mavsoccer/OmniGoTo-v0", vision="ideal", variation="none")
    try:
        good = _goto_episode(fast, "vision", seed=0)
        assert good["settled"] == 1.0 and good["final_error_m"] < 0.05
        assert good["settle_time_s"] < 8.0
        bad = _goto_episode(slow, "vision", seed=0)
        assert bad["overshoot_m"] > good["overshoot_m"] + 0.05
        assert bad["settle_time_s"] > good["settle_time_s"]
    finally:
        fast.close()
        slow.close()


def test_navigate_success_and_collisions() -> None:
    env = gym.make(
        "mavsoccer/OmniNavigate-v0",
        n_obstacles=1,
        latency="ideal",
        vision="ideal",
        variation="none",
    )
    try:

        def run(obstacle):
            opts = {
                "start": (-2.0, 0.0, 0.0),
                "goal": (2.0, 0.0),
                "obstacles": [obstacle],
                "obstacle_speeds": [0.0],
            }
            env.reset(seed=0, options=opts)
            while True:
                _, _, term, trunc, info = env.step(np.array([0.4, 0.0, 0.0]))
                if term or trunc:
                    return env.unwrapped.episode_metrics()

        clear = run((0.0, 1.5, 0.0))
        assert clear["success"] == 1.0 and clear["collisions"] == 0.0
        assert clear["time_s"] < 15.0
        blocked = run((0.0, 0.0, 0.0))
        assert blocked["collisions"] >= 1.0
    finally:
        env.close()


def test_soccer5v5_opponents_and_goals() -> None:
    calls = []

    def opponent(observations, info):
        calls.append(observations.shape)
        return np.zeros((5, 5))

    env = gym.make("mavsoccer/OmniSoccer5v5-v0", opponent=opponent)
    try:
        obs, info = env.reset(seed=0)
        assert obs.shape == (5 * env.unwrapped.obs_dim,)
        assert env.action_space.shape == (25,)
        world = env.unwrapped.game_env.game.world
        half = env.unwrapped.config.field.length / 2
        world.set_ball(
            np.array([half - 0.05, 0.0, world.ball_position[2]]), np.array([2.0, 0.0, 0.0])
        )
        total = 0.0
        for _ in range(5):
            _, reward, _, _, info = env.step(np.zeros(25, dtype=np.float32))
            total += reward
        assert calls and calls[0] == (5, env.unwrapped.obs_dim)
        assert env.unwrapped.episode_metrics()["goals_for"] == 1.0 and total == 1.0
        assert info["encoders"]["wheel_speeds"].shape == (5, 3)
        assert len(info["commands_in_flight"]) == 5
        bad = np.zeros(25)
        bad[7] = np.inf
        with pytest.raises(ValueError, match="blue_1"):
            env.step(bad)
        with pytest.raises(ValueError, match=r"\(25,\)"):
            env.step(np.zeros(24))
    finally:
        env.close()
    with pytest.raises(ValueError):
        gym.make("mavsoccer/OmniSoccer5v5-v0", opponent="clever")


def test_soccer5v5_as_yellow() -> None:
    env = gym.make("mavsoccer/OmniSoccer5v5-v0", team="yellow", opponent="random")
    try:
        obs, info = env.reset(seed=1)
        lay = env.unwrapped.observation_layout
        # Yellow's goalkeeper sees itself in front of its own goal, at -x in its mirrored view.
        assert obs[lay["self"].start] < -0.7
        np.testing.assert_array_equal(info["own"], np.arange(5, 10))
        world = env.unwrapped.game_env.game.world
        half = env.unwrapped.config.field.length / 2
        world.set_ball(
            np.array([-half + 0.05, 0.0, world.ball_position[2]]), np.array([-2.0, 0.0, 0.0])
        )
        total = 0.0
        for _ in range(5):
            _, reward, _, _, info = env.step(np.zeros(25, dtype=np.float32))
            total += reward
        assert total == 1.0 and info["score"] == (1, 0)
        assert env.unwrapped.episode_metrics()["goal_diff"] == 1.0
    finally:
        env.close()


def test_bad_single_robot_actions_raise() -> None:
    env = gym.make("mavsoccer/OmniGoTo-v0")
    try:
        env.reset(seed=0)
        with pytest.raises(ValueError, match=r"\(3,\)"):
            env.step(np.zeros(5))
        with pytest.raises(ValueError, match="finite"):
            env.step(np.array([0.0, np.nan, 0.0]))
    finally:
        env.close()


def test_many_envs_leak_no_pybullet_connection() -> None:
    import pybullet as p

    first = gym.make("mavsoccer/OmniDrive-v0")
    first_id = first.unwrapped.game.world.client_id
    first.close()
    ids = []
    for _ in range(200):
        env = gym.make("mavsoccer/OmniDrive-v0")
        ids.append(env.unwrapped.game.world.client_id)
        env.close()
        env.close()
    assert max(ids) <= first_id + 1  # freed ids are reused: nothing accumulates
    assert not p.isConnected(physicsClientId=ids[-1])


@pytest.mark.parametrize("env_id", [i for i, _ in SOCCER_IDS[:3]])
def test_single_robot_own_part_is_the_5v5_observations_own_part(env_id: str) -> None:
    from mavsoccer.envs.soccer.observation import SoccerObservation

    env = gym.make(env_id)
    try:
        u = env.unwrapped
        builder = SoccerObservation(u.config.n_per_team, u.history, u.scales)
        for key in ("self", "encoders", "commands"):
            assert u.observation_layout[key] == builder.layout[key]
        own = u.observation_layout["task"].start
        assert u.observation_layout["task"].stop == env.observation_space.shape[0]
        obs, _ = env.reset(seed=2)
        rng = np.random.default_rng(2)
        for _ in range(12):
            obs, *_ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            report, game = u.game.vision.delayed(), u.game
            five = builder.build(report.robots, report.robot_velocities, report.robot_age,
                                 report.ball, report.ball_velocity, float(report.ball_age[0]),
                                 game.encoder_speeds, game.commands.history(u.history), 1.0)
            np.testing.assert_array_equal(obs[:own], five[0, :own])  # the same values, exactly
        # The encoders' part is rounded once to float32 (from the float64 product).
        expected = (game.encoder_speeds[0] * (1.0 / u.scales.max_wheel_speed)).astype(np.float32)
        np.testing.assert_array_equal(obs[u.observation_layout["encoders"]],
                                      np.clip(expected, -2.0, 2.0))
    finally:
        env.close()
