"""The SOM slip compensator and agent (Pruter et al. 2007, Sects. 2.2-2.4) on OmniDrive."""

from __future__ import annotations

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import mavsoccer.envs  # noqa: F401
from mavsoccer.baselines import make_agent, som_calibration
from mavsoccer.baselines.naive import NaiveDriveAgent
from mavsoccer.baselines.som import (
    DriveCalibration,
    SlipCompensator,
    SOMDriveAgent,
    SpeedScheduledCompensator,
    calibrate_drive,
    fit_body_velocity,
)
from mavsoccer.baselines.som_calibration import (
    CalibrationRun,
    _circle_measurement,
    _steady_measurement,
)
from mavsoccer.envs.soccer.drive import RobotConfig


def _track(body: np.ndarray, start: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Exact poses of a robot holding a constant body velocity."""
    vx, vy, w = body
    h = start[2] + w * times
    c_int = (np.sin(h) - math.sin(start[2])) / w
    s_int = (math.cos(start[2]) - np.cos(h)) / w
    x = start[0] + vx * c_int - vy * s_int
    y = start[1] + vx * s_int + vy * c_int
    return np.stack([x, y, h], axis=1)


def test_fit_body_velocity_recovers_a_turning_robot_exactly_and_through_camera_noise():
    body = np.array([0.6, -0.25, 0.15])
    times = np.arange(0.3, 3.0, 1 / 30)
    poses = _track(body, np.array([0.2, -0.4, 2.9]), times)  # wraps through pi on the way
    poses[:, 2] = np.remainder(poses[:, 2] + np.pi, 2 * np.pi) - np.pi
    assert np.allclose(fit_body_velocity(times, poses), body, atol=1e-9)
    rng = np.random.default_rng(0)
    noisy = poses + rng.normal(0, [0.003, 0.003, math.radians(2.0)], poses.shape)
    fitted = fit_body_velocity(times, noisy)
    assert np.allclose(fitted[:2], body[:2], atol=0.01)  # 3 mm, 2 deg camera
    assert abs(fitted[2] - body[2]) < 0.02


@pytest.mark.parametrize("labels", ["full", "residual"])
def test_uncalibrated_compensator_gives_the_naive_command(labels):
    robot = RobotConfig()
    compensator = SlipCompensator.nominal(robot, 32, labels)
    rng = np.random.default_rng(1)
    for direction, speed, omega, heading in rng.uniform([-4, 0.1, -3, -4], [4, 2.5, 3, 4],
                                                        (50, 4)):
        rel = direction - heading
        naive = np.array([speed * math.cos(rel), speed * math.sin(rel), omega])
        body = compensator.body_command(direction, speed, omega, heading)
        if labels == "residual":
            assert np.allclose(body, naive, atol=1e-12)
        else:  # linear interpolation between 32 nodes: a chord, < 0.01 deg and < 0.5 %
            error = math.remainder(math.atan2(body[1], body[0]) - rel, 2 * math.pi)
            assert abs(math.degrees(error)) < 0.01
            assert 0.995 * speed < math.hypot(body[0], body[1]) <= speed * (1 + 1e-12)
            assert body[2] == pytest.approx(omega, abs=1e-12)


def test_the_map_inverts_a_known_wheel_error_between_its_calibration_directions():
    """A robot whose motion is M @ command (wheel radius and motor errors act so, to first
    order): calibrated at 36 directions with the exact inverse, the map's commands at other
    directions drive it where it is sent, without turning."""
    robot = RobotConfig()
    mixing = np.array([[1.03, 0.02, 0.0], [-0.015, 0.97, 0.0], [0.12, -0.08, 1.0]])
    directions = np.arange(36) * (2 * np.pi / 36)
    speed = 0.75
    desired = np.stack([speed * np.cos(directions), speed * np.sin(directions),
                        np.zeros(36)], axis=1)
    commands = desired @ np.linalg.inv(mixing).T
    calibration = DriveCalibration(directions, speed, commands, np.zeros((1, 36, 3)), 36)
    compensator = SlipCompensator.fit(calibration, robot, 32, "full")
    naive_errors, som_errors = [], []
    for phi in np.deg2rad(np.arange(5, 360, 18)):
        for name, command in (("naive", np.array([speed * math.cos(phi),
                                                  speed * math.sin(phi), 0.0])),
                              ("som", compensator.body_command(phi, speed, 0.0, 0.0))):
            moved = mixing @ command
            error = abs(math.degrees(math.remainder(math.atan2(moved[1], moved[0]) - phi,
                                                    2 * math.pi)))
            (naive_errors if name == "naive" else som_errors).append((error, abs(moved[2])))
    naive_errors, som_errors = np.array(naive_errors), np.array(som_errors)
    assert naive_errors[:, 0].max() > 1.0 and naive_errors[:, 1].max() > 0.05
    assert som_errors[:, 0].max() < 0.1 * naive_errors[:, 0].max()
    assert som_errors[:, 1].max() < 0.1 * naive_errors[:, 1].max()


def test_calibration_of_an_ideal_robot_finds_the_nominal_kinematics():
    env = gym.make("mavsoccer/OmniDrive-v0", variation="none", vision="ideal", robot_seed=0)
    try:
        calibration = calibrate_drive(env, n_directions=6, iterations=1)
    finally:
        env.close()
    desired = np.stack([calibration.speed * np.cos(calibration.directions),
                        calibration.speed * np.sin(calibration.directions)], axis=1)
    measured = calibration.measured[0]
    angle = np.degrees(np.arctan2(measured[:, 1], measured[:, 0]) - calibration.directions)
    assert np.all(np.abs(np.remainder(angle + 180, 360) - 180) < 0.3)
    assert np.all(np.abs(measured[:, 2]) < math.radians(0.3))  # rad/s: no turning
    assert np.allclose(np.hypot(*measured[:, :2].T), np.hypot(*desired.T), rtol=0.03)
    # The chapter's 1 m circle: an ideal robot crosses it where it was sent.
    assert np.all(np.abs(np.degrees(calibration.circle_errors[0])) < 0.3)
    assert calibration.runs == 6 and calibration.measure == "circle"


def test_circle_measurement_of_a_known_track():
    """A straight track at 7 deg, commanded 30 deg, at rest until the command arrives (0.1 s),
    then at constant speed: the chord error is -23 deg and the lever, the mean time of the path
    after the command, half the time to the crossing."""
    times = np.arange(0.0, 3.0, 1 / 30)
    delay, speed, angle = 0.1, 0.75, math.radians(7.0)
    s = speed * np.maximum(times - delay, 0.0)
    poses = np.stack([0.4 + s * math.cos(angle), -0.2 + s * math.sin(angle),
                      np.zeros_like(times)], axis=1)
    error, lever = _circle_measurement(times, poses, math.radians(30.0), 1.0, delay)
    assert math.degrees(error) == pytest.approx(-23.0, abs=1e-9)
    assert lever == pytest.approx(0.5 * (1.0 / speed), abs=0.02)
    with pytest.raises(ValueError, match="never crossed"):
        _circle_measurement(times, poses, 0.0, 5.0, delay)


def test_steady_measurement_sees_the_travel_direction_without_the_starts_slip():
    """A track that slips sideways at the start (0.2 s at 60 deg) and then drives straight at
    7 deg, commanded 30 deg: the steady error is -23 deg exactly, the lever the mean time of
    the captures after the command; the chord to the circle also holds the slip."""
    times = np.arange(0.0, 3.0, 1 / 30)
    delay, speed = 0.1, 0.75
    slip, steady = math.radians(60.0), math.radians(7.0)
    in_slip = np.clip(times - delay, 0.0, 0.2) * speed
    after = np.maximum(times - delay - 0.2, 0.0) * speed
    poses = np.stack([in_slip * math.cos(slip) + after * math.cos(steady),
                      in_slip * math.sin(slip) + after * math.sin(steady),
                      np.zeros_like(times)], axis=1)
    at_speed = times >= 0.6
    error, lever = _steady_measurement(times[at_speed], poses[at_speed], math.radians(30.0),
                                       delay)
    assert math.degrees(error) == pytest.approx(-23.0, abs=1e-9)
    assert lever == pytest.approx(np.mean(times[at_speed]) - delay)
    chord, _ = _circle_measurement(times, poses, math.radians(30.0), 1.0, delay)
    assert math.degrees(chord) > -23.0 + 5.0  # the slip turns the chord toward 60 deg


def _model_robot(b: float, w0: float, chord, lever: float, steady_lever: float = math.nan):
    """A model robot in place of the env's runs (``drive_and_measure``): its steady motion turns
    the command by a drift ``b`` and rotates at the command's omega plus a bias ``w0``; the
    chord error is ``chord(aim_error, rate)`` with its ``lever``, the steady direction's error
    the drift plus the rotation's turn, rate x ``steady_lever``."""

    def model_run(env, command, direction_body, run_speed, seed):
        aim_error = math.remainder(math.atan2(command[1], command[0]) - direction_body,
                                   2 * math.pi)
        rate = command[2] + w0
        aim = direction_body + aim_error + b
        body = np.append(math.hypot(*command[:2]) * np.array([math.cos(aim), math.sin(aim)]),
                         rate)
        return CalibrationRun(body, chord(aim_error, rate), 1.0, lever,
                              aim_error + b + rate * steady_lever, steady_lever)

    return model_run


def test_steady_calibration_loop_cancels_the_steady_direction_of_a_model_robot(monkeypatch):
    """The model robot, measured by its steady direction: the drift b plus the rotation's turn
    omega x lever (the start's c0, in the chord, is not in it). Corrected by the steady
    measure, the rotation and the steady direction cancel in two steps."""
    b, w0, c0, speed = math.radians(4.0), 0.08, math.radians(-2.0), 0.75
    model_run = _model_robot(b, w0, lambda aim, rate: aim + b + c0 + rate * 0.8, 0.8, 1.7)
    monkeypatch.setattr(som_calibration, "drive_and_measure", model_run)
    env = SimpleNamespace(unwrapped=SimpleNamespace(speed_range=(0.5, 1.0)))
    calibration = som_calibration.calibrate_drive(env, n_directions=3, speed=speed,
                                                  iterations=3, measure="steady")
    errors = np.abs(calibration.steady_errors)
    assert errors[0].min() > math.radians(3.0)
    assert np.all(errors[2] < 1e-9), np.degrees(errors)
    assert calibration.measure == "steady"
    # The chord is not what it aims: the start's -2 deg stays in it.
    assert np.allclose(np.degrees(calibration.circle_errors[2]), -2.0, atol=1e-6)


def test_circle_calibration_loop_converges_on_a_robot_with_a_repeatable_start(monkeypatch):
    """The model robot (``_model_robot``), its rotation turning the chord by omega x lever;
    its start adds c0 to the chord, and the chord turns k times as far as the
    command (the start's transient changes with the direction). The chapter's two stages,
    corrected together with the coupling and the secant estimate of k, cancel the rotation
    and the chord in two steps (the model is linear); without the secant the chord is still
    off by c0 (1 - k)^2 after them."""
    b, w0, c0, k, lever, speed = math.radians(4.0), 0.08, math.radians(-2.0), 1.6, 0.8, 0.75
    model_run = _model_robot(b, w0, lambda aim, rate: k * aim + c0 + rate * lever, lever)
    monkeypatch.setattr(som_calibration, "drive_and_measure", model_run)
    env = SimpleNamespace(unwrapped=SimpleNamespace(speed_range=(0.5, 1.0)))
    calibration = som_calibration.calibrate_drive(env, n_directions=3, speed=speed,
                                                  iterations=3)
    errors = np.abs(calibration.circle_errors)
    assert errors[0].min() > math.radians(1.0)
    assert np.all(errors[2] < 1e-9), np.degrees(errors)
    assert np.allclose(calibration.measured[1:, :, 2], 0.0, atol=1e-12)  # stage 1 in one step
    assert np.allclose(np.hypot(*calibration.commands[:, :2].T), speed * np.ones(3))
    no_secant = c0 * (1 - k) ** 2
    assert abs(no_secant) > math.radians(0.5)  # what a fixed step would leave
    with pytest.raises(ValueError, match="measure"):
        som_calibration.calibrate_drive(env, n_directions=3, measure="chord")


def test_circle_calibration_cancels_a_real_robots_drift_at_the_circle():
    env = gym.make("mavsoccer/OmniDrive-v0", robot_seed=21)
    try:
        calibration = calibrate_drive(env, n_directions=4, speed=0.75, iterations=3)
    finally:
        env.close()
    errors = np.degrees(np.abs(calibration.circle_errors))
    rotation = np.degrees(np.abs(calibration.measured[:, :, 2]))
    assert errors[0].mean() > 1.0  # the nominal command drifts
    assert errors[-1].mean() < 0.25 * errors[0].mean(), errors
    assert rotation[-1].mean() < 0.5 * rotation[0].mean(), rotation


def test_speed_scheduled_compensator_interpolates_between_calibration_speeds():
    robot = RobotConfig()
    directions = np.arange(12) * (2 * np.pi / 12)
    unit = np.stack([np.cos(directions), np.sin(directions), np.zeros(12)], axis=1)
    slow = DriveCalibration(directions, 0.5, 0.5 * unit @ np.diag([1.1, 1.0, 1.0]),
                            np.zeros((1, 12, 3)), 12)
    fast = DriveCalibration(directions, 1.0, 1.0 * unit @ np.diag([1.0, 1.2, 1.0]),
                            np.zeros((1, 12, 3)), 12)
    scheduled = SpeedScheduledCompensator.fit([fast, slow], robot, 16)  # sorted by speed
    assert list(scheduled.speeds) == [0.5, 1.0]
    one = {c.speed: SlipCompensator.fit(c, robot, 16) for c in (slow, fast)}
    phi = math.radians(33.0)
    assert np.allclose(scheduled.wheel_factors(phi, 0.75),
                       0.5 * (one[0.5].wheel_factors(phi) + one[1.0].wheel_factors(phi)))
    assert np.allclose(scheduled.wheel_factors(phi, 0.2), one[0.5].wheel_factors(phi))
    assert np.allclose(scheduled.wheel_factors(phi, 1.0), one[1.0].wheel_factors(phi))
    assert np.allclose(scheduled.wheel_factors(phi, 2.0), one[1.0].wheel_factors(phi))
    assert np.allclose(scheduled.body_command(phi + 0.4, 0.6, 0.3, 0.4),
                       (scheduled.wheel_factors(phi, 0.6) * 0.6
                        + np.array([0.0, 0.0, 0.3]) @ one[0.5]._body_to_wheels)
                       @ one[0.5]._wheels_to_body)
    with pytest.raises(ValueError):
        scheduled.body_command(float("nan"), 0.5, 0.0, 0.0)


def test_som_agent_needs_a_fixed_robot():
    env = gym.make("mavsoccer/OmniDrive-v0", robot_seed=None)
    try:
        with pytest.raises(ValueError, match="robot_seed"):
            SOMDriveAgent(env)
    finally:
        env.close()


def test_som_reduces_drift_against_naive_on_held_out_directions(play):
    """Two robots not used in development; directions 18 k + 5 deg, never calibrated (the
    calibration drives k 20 deg here), at the calibration's 0.75 m/s; the registered agent's
    measurement and open-loop heading. (Measured: naive 1.69, som 0.90 deg; the open-loop map
    needs its directions close together: with 12 directions and 3 iterations som is 1.30.)"""
    naive_drift, som_drift = [], []
    for robot_seed in (21, 22):
        env = gym.make("mavsoccer/OmniDrive-v0", robot_seed=robot_seed)
        try:
            som = SOMDriveAgent(env, n_directions=18, iterations=2, calibration_speeds=(0.75,))
            assert [c.runs for c in som.calibrations] == [36]
            naive = NaiveDriveAgent(env)
            for k, phi in enumerate(np.deg2rad([5.0, 95.0, 185.0, 275.0])):
                options = {"direction": phi, "speed": 0.75}
                naive_drift.append(play(env, naive, 100 + k, options)["drift_deg"])
                som_drift.append(play(env, som, 100 + k, options)["drift_deg"])
        finally:
            env.close()
    assert np.mean(som_drift) < 0.7 * np.mean(naive_drift), (naive_drift, som_drift)


def test_registered_som_agent_acts_in_the_action_space():
    env = gym.make("mavsoccer/OmniDrive-v0", robot_seed=3, time_limit_s=0.5)
    try:
        agent = make_agent("som", env, n_directions=4, iterations=1)
        assert isinstance(agent, SOMDriveAgent)
        obs, info = env.reset(seed=0)
        agent.reset(0)
        action = agent.act(obs, {k: v for k, v in info.items() if k != "truth"})
        assert env.action_space.contains(action)
    finally:
        env.close()


def test_agents_for_one_robot_share_one_calibration_and_bad_settings_raise():
    env = gym.make("mavsoccer/OmniDrive-v0", robot_seed=3)
    try:
        settings = {"n_directions": 3, "iterations": 1, "calibration_speeds": (0.5, 1.0)}
        first, second = SOMDriveAgent(env, **settings), SOMDriveAgent(env, **settings)
        assert first.calibrations is second.calibrations  # the same runs, driven once
        assert [c.speed for c in first.calibrations] == [0.5, 1.0]
        with pytest.raises(ValueError, match="measure"):
            SOMDriveAgent(env, measure="chord")
        with pytest.raises(ValueError, match="increasing"):
            SOMDriveAgent(env, n_directions=3, iterations=1, calibration_speeds=(1.0, 0.5))
    finally:
        env.close()
