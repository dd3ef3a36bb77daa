"""The naive OmniDrive and OmniGoTo agents (the "before" of the chapter's drift and stopping
figures)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import mavsoccer.envs  # noqa: F401
from mavsoccer.baselines import make_agent
from mavsoccer.baselines.naive import (
    GoToController,
    GoToGains,
    HeadingFilter,
    NaiveDriveAgent,
    NaiveGoToAgent,
    body_velocity_to_action,
)
from mavsoccer.envs.soccer.drive import RobotConfig


def _fake_env(robot: RobotConfig | None = None):
    robot = robot or RobotConfig()
    return SimpleNamespace(unwrapped=SimpleNamespace(config=SimpleNamespace(robot=robot)))


def _drive_info(direction, speed, camera_heading, start_heading=0.0):
    return {"target": {"direction": direction, "speed": speed, "heading": start_heading},
            "vision": {"pose": np.array([0.0, 0.0, camera_heading])}}


def play(env, agent, seed, options=None, drop_truth=True):
    """One episode; the agent never sees ``info["truth"]`` (removed before it acts)."""
    obs, info = env.reset(seed=seed, options=options)
    agent.reset(seed)
    while True:
        if drop_truth:
            info = {k: v for k, v in info.items() if k != "truth"}
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        if terminated or truncated:
            return env.unwrapped.episode_metrics()


def test_naive_drive_is_the_inverse_kinematics_rotated_by_the_camera_heading():
    robot = RobotConfig()
    agent = NaiveDriveAgent(_fake_env(robot))
    direction, speed, heading = math.radians(100.0), 0.9, math.radians(30.0)
    action = agent.act(None, _drive_info(direction, speed, heading))
    rel = direction - heading
    expected = np.array([math.cos(rel), math.sin(rel), 0.0]) * speed / robot.max_speed
    assert action.dtype == np.float32 and action.shape == (3,)
    assert np.allclose(action, expected, atol=1e-6)


def test_action_mapping_clips_like_the_env():
    action = body_velocity_to_action(np.array([4.0, 3.0, -20.0]), 3.0, 6.0)
    assert np.isclose(math.hypot(action[0], action[1]), 1.0)  # norm clipped, direction kept
    assert np.isclose(action[1] / action[0], 3.0 / 4.0)
    assert action[2] == -1.0


def test_heading_filter_averages_the_camera_noise_and_follows_a_step():
    rng = np.random.default_rng(0)
    f = HeadingFilter(0.1)
    f.reset(0.0)
    estimates = [f.update(float(rng.normal(0.0, math.radians(2.0)))) for _ in range(400)]
    # sigma sqrt(g / (2 - g)) = 0.46 deg for 2 deg of camera noise
    assert 0.3 < math.degrees(np.std(estimates[50:])) < 0.65
    for _ in range(60):
        f.update(1.0)
    assert abs(f.estimate - 1.0) < 0.01  # 0.9^60 of the step is left
    f.reset(3.1)
    assert abs(f.update(-3.1) - 3.1) < 0.01  # wraps: -3.1 is 0.08 rad from 3.1


def test_naive_drive_drives_straight_on_an_ideal_robot():
    env = gym.make("mavsoccer/OmniDrive-v0", variation="none", vision="ideal")
    try:
        agent = NaiveDriveAgent(env)
        for k, phi in enumerate((0.3, 2.0, 4.4)):
            metrics = play(env, agent, k, {"direction": phi, "speed": 0.8})
            assert metrics["drift_deg"] < 0.5, (phi, metrics)
            assert 0.9 < metrics["speed_ratio"] < 1.05
    finally:
        env.close()


def test_goto_controller_brakes_within_its_deceleration_and_stops_at_the_target():
    gains = GoToGains()
    controller = GoToController(gains)
    target = np.array([1.0, 0.5, 0.3])
    assert np.allclose(controller.body_command(target, target), 0.0)
    far = controller.body_command(np.array([-3.0, 0.5, 0.3]), target)
    assert np.isclose(math.hypot(far[0], far[1]), gains.max_speed)
    near = controller.body_command(np.array([0.98, 0.5, 0.3]), target)
    assert math.hypot(near[0], near[1]) <= math.sqrt(2 * gains.deceleration * 0.02) + 1e-12
    # The command points at the target in the robot frame: a robot facing +y sees +x as -y.
    body = controller.body_command(np.array([0.0, 0.5, math.pi / 2]), target)
    assert body[0] == pytest.approx(0.0, abs=1e-12) and body[1] < 0


def test_naive_goto_needs_no_prediction_without_latency_and_overshoots_with_the_papers():
    seeds = (1_000_000, 1_000_001, 1_000_002)
    ideal = gym.make("mavsoccer/OmniGoTo-v0", latency="ideal")
    paper = gym.make("mavsoccer/OmniGoTo-v0")
    try:
        without = [play(ideal, NaiveGoToAgent(ideal), s) for s in seeds]
        with_latency = [play(paper, NaiveGoToAgent(paper), s) for s in seeds]
    finally:
        ideal.close()
        paper.close()
    assert all(m["settled"] == 1.0 for m in without)
    # The stopping problem (Fig. 13): the 7-frame-old pose makes it run past the target, on
    # every seed by at least 10 cm more than the same controller without latency (which can
    # still overshoot by a few cm when it turns a long way while it drives).
    for lat, no_lat in zip(with_latency, without, strict=True):
        assert lat["overshoot_m"] > no_lat["overshoot_m"] + 0.10
        assert lat["settle_time_s"] > no_lat["settle_time_s"]


def test_registered_names_build_the_naive_agents():
    drive = gym.make("mavsoccer/OmniDrive-v0")
    goto = gym.make("mavsoccer/OmniGoTo-v0")
    try:
        assert isinstance(make_agent("naive_drive", drive), NaiveDriveAgent)
        assert isinstance(make_agent("naive_goto", goto), NaiveGoToAgent)
        action = make_agent("naive_goto", goto).act(*goto.reset(seed=0))
        assert goto.action_space.contains(action)
    finally:
        drive.close()
        goto.close()
