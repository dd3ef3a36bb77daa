"""The pose predictors through the latency (Pruter et al. 2007, Sects. 3.3, 4.1) and the
kinematics they integrate: dead reckoning, the kinds, the pattern logs and the network."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import mavsoccer.envs  # noqa: F401
from mavsoccer.baselines.kinematics import (
    STEP_RULES,
    dead_reckon,
    integrate_body_velocity,
    integrate_steps,
    wheel_to_body_matrix,
)
from mavsoccer.baselines.mlp_predictor import decode_prediction, load_mlp, save_mlp
from mavsoccer.baselines.mlp_training import collect_goto_log, predict_on_log, train_mlp_predictor
from mavsoccer.baselines.prediction import (
    PREDICTOR_KINDS,
    NoPrediction,
    OdometryPredictor,
    PoseHistory,
    command_horizon,
    make_pose_predictor,
)
from mavsoccer.envs.soccer.drive import (
    RobotConfig,
    body_to_wheel_speeds,
    wheel_to_body_velocity,
)

DT = 1.0 / 30.0
DELAY = 0.08  # the "paper" command delay, s
ROBOT = RobotConfig()


@pytest.fixture(scope="module")
def logs(goto_env):
    u = goto_env.unwrapped
    return collect_goto_log(u, 10, seed=11), collect_goto_log(u, 5, seed=22)


def test_integration_follows_the_exact_arc():
    start = np.array([0.3, -0.2, 0.4])
    assert np.allclose(integrate_body_velocity(start, [1.0, 0.0, 0.0], 0.5),
                       [0.3 + 0.5 * math.cos(0.4), -0.2 + 0.5 * math.sin(0.4), 0.4])
    # A full turn on a circle comes back to the start, in one step or in thirty.
    body = np.array([0.5, 0.2, 2 * math.pi])
    assert np.allclose(integrate_body_velocity(start, body, 1.0), start, atol=1e-12)
    pose = start
    for _ in range(30):
        pose = integrate_body_velocity(pose, body, 1.0 / 30.0)
    assert np.allclose(pose, start, atol=1e-12)


def test_dead_reckoning_is_exact_without_slip():
    """Wheel speeds that the body velocities imply (no slip): dead reckoning over the frames
    lands on the pose the circle-arc formula gives, whatever the speeds do between frames."""
    robot = RobotConfig()
    rng = np.random.default_rng(0)
    bodies = rng.uniform([-1.5, -1.5, -4.0], [1.5, 1.5, 4.0], (6, 3))
    start = np.array([1.0, -0.5, 2.5])
    expected = start
    for body in bodies:  # the arc of each frame in closed form
        vx, vy, w = body
        h0, h1 = expected[2], expected[2] + w * DT
        dx = (vx * (math.sin(h1) - math.sin(h0)) + vy * (math.cos(h1) - math.cos(h0))) / w
        dy = (vx * (math.cos(h0) - math.cos(h1)) + vy * (math.sin(h1) - math.sin(h0))) / w
        expected = np.array([expected[0] + dx, expected[1] + dy, math.remainder(h1, 2 * math.pi)])
    wheels = body_to_wheel_speeds(bodies, robot)
    assert np.allclose(dead_reckon(start, wheels, robot, DT), expected, atol=1e-12)
    assert np.allclose(dead_reckon(start, wheels[:0], robot, DT), start)


def test_dead_reckoning_in_the_simulator_tracks_the_truth_over_the_vision_delay():
    env = gym.make("mavsoccer/OmniDrive-v0", variation="none", robot_seed=0)
    robot = env.unwrapped.config.robot
    try:
        _, info = env.reset(seed=0, options={"direction": 0.7, "speed": 0.8})
        action = np.array([0.8 * math.cos(0.7) / 3, 0.8 * math.sin(0.7) / 3, 0.3],
                          dtype=np.float32)
        truth, encoders = [info["truth"]["pose"].copy()], [None]
        for _ in range(60):
            _, _, _, _, info = env.step(action)
            truth.append(info["truth"]["pose"].copy())
            encoders.append(info["encoders"]["wheel_speeds"].copy())
    finally:
        env.close()
    for k in range(5, 61):  # accelerating, turning at 1.8 rad/s, then steady
        pose = dead_reckon(truth[k - 4], np.array(encoders[k - 3:k + 1]), robot, DT)
        assert math.hypot(*(pose[:2] - truth[k][:2])) < 1e-3
        assert abs(math.remainder(pose[2] - truth[k][2], 2 * math.pi)) < math.radians(0.1)


def test_simple_predictors_on_a_straight_line():
    robot = RobotConfig()
    velocity = np.array([0.6, -0.3])
    poses = np.array([[0.1 + velocity[0] * k * DT, 0.2 + velocity[1] * k * DT, 1.0]
                      for k in range(5)])
    none = make_pose_predictor("none", _config_env())
    cv = make_pose_predictor("constant_velocity", _config_env(), horizon=7)
    assert np.allclose(none.predict(poses, None, np.zeros((0, 3)), None), poses[-1])
    ahead = cv.predict(poses, None, np.zeros((0, 3)), None, camera_age_frames=4)
    assert np.allclose(ahead[:2], poses[-1, :2] + 7 * DT * velocity)
    # A report two frames staler is extrapolated two frames further (the same instant).
    stale = cv.predict(poses, None, np.zeros((0, 3)), None, camera_age_frames=6)
    assert np.allclose(stale[:2], poses[-1, :2] + 9 * DT * velocity)
    # Odometry: 4 encoder frames since the capture, then the command in flight as it acts.
    odometry = make_pose_predictor("odometry", _config_env(), horizon=7)
    body = np.array([0.5, 0.0, 0.0])
    wheels = np.repeat(body_to_wheel_speeds(body, robot)[None], 6, axis=0)
    flight = {"body_velocity": np.array([[0.0, 0.5, 0.0]]), "time_to_act_s": np.array([DT])}
    pose = odometry.predict(poses[-1:], flight, wheels, None, camera_age_frames=4)
    c, s = math.cos(1.0), math.sin(1.0)
    forward = 0.5 * 5 * DT  # 4 frames dead-reckoned + 1 frame at the measured velocity
    sideways = 0.5 * 2 * DT  # then the command in flight for the last 2 of the 3 frames
    assert np.allclose(pose[:2], poses[-1, :2] + forward * np.array([c, s])
                       + sideways * np.array([-s, c]))


def _config_env():
    env = gym.make("mavsoccer/OmniGoTo-v0")
    env.close()
    return env


def test_make_pose_predictor_knows_its_kinds(goto_env):
    with pytest.raises(ValueError, match="unknown predictor kind"):
        make_pose_predictor("kalman", goto_env)
    assert set(PREDICTOR_KINDS) == {"none", "constant_velocity", "odometry", "mlp",
                                    "mlp_commands"}
    assert make_pose_predictor("odometry", goto_env).horizon == 7  # the paper's 7 frames


def test_the_network_predicts_better_than_no_compensation_on_other_episodes(logs, goto_env,
                                                                          tmp_path):
    train, test = logs
    model = train_mlp_predictor(goto_env, log=train, max_iterations=3000)
    assert min(model.error_history) < 0.5 * model.error_history[0]
    x, y, idx = test.patterns(7)
    assert x.shape[1] == 9 and len(idx) > 100
    current = test.poses[idx]
    label = decode_prediction(y, current)
    predictor = make_pose_predictor("mlp", goto_env, model=model)
    errors = {}
    for name, p in (("mlp", predictor), ("none", make_pose_predictor("none", goto_env)),
                    ("odometry", make_pose_predictor("odometry", goto_env))):
        out = predict_on_log(p, test, idx)
        errors[name] = np.mean(np.hypot(*(out[:, :2] - label[:, :2]).T))
    assert errors["mlp"] < 0.6 * errors["none"], errors
    assert errors["odometry"] < errors["mlp"], errors  # the encoders know more than the camera
    # The .npz round trip keeps the predictions.
    path = tmp_path / "mlp.npz"
    save_mlp(model, path, horizon=7)
    assert np.allclose(load_mlp(path).predict(x[:5]), model.predict(x[:5]))
    # The commands variant sees 9 + 3 x 7 inputs.
    xc, _, _ = test.patterns(7, with_commands=True)
    assert xc.shape[1] == 9 + 21


def test_pose_history_feeds_a_predictor_like_the_infos():
    history = PoseHistory(length=5, n_commands=2)
    history.push([0.0, 0.0, 0.0], 4, [1.0, 2.0, 3.0])
    assert history.camera_poses.shape == (3, 3)  # the first report stands for the earlier ones
    for k in range(1, 5):
        history.push([0.1 * k, 0.0, 0.0], 4, [0.0, 0.0, 0.0])
        history.record_command([k, 0.0, 0.0])
    assert history.camera_poses.shape == (5, 3) and history.camera_poses[-1, 0] == 0.4
    assert history.encoder_speeds.shape == (5, 3) and history.encoder_speeds[0, 1] == 2.0
    assert np.allclose(history.recent_commands, [[3.0, 0, 0], [4.0, 0, 0]])


def test_the_wheel_to_body_matrix_inverts_the_nominal_kinematics() -> None:
    matrix = wheel_to_body_matrix(ROBOT)
    bodies = np.random.default_rng(3).uniform(-2.0, 2.0, (5, 3))
    wheels = body_to_wheel_speeds(bodies, ROBOT)
    np.testing.assert_allclose(wheels @ matrix.T, bodies, atol=1e-12)
    np.testing.assert_allclose(wheels @ matrix.T, wheel_to_body_velocity(wheels, ROBOT),
                               atol=1e-12)
    assert wheel_to_body_matrix(RobotConfig()) is matrix  # once per robot configuration
    assert not matrix.flags.writeable


def _command_predictor(kind: str = "odometry", step_rule: str = "midpoint"):
    """The scripted team's predictor: to the moment a command sent now acts (DELAY later)."""
    predictor = NoPrediction if kind == "none" else OdometryPredictor
    return predictor(ROBOT, DT, 4, 4 + DELAY / DT, step_rule)


def _no_flight() -> dict[str, np.ndarray]:
    return {"body_velocity": np.zeros((0, 3)), "time_to_act_s": np.zeros(0)}


def _feed(predictor, history, camera, age, flight, wheels):
    history.push(camera, age, wheels, flight)
    return predictor.predict_from(history, None)


def test_command_horizon_is_the_vision_frames_plus_the_command_delay(goto_env) -> None:
    assert command_horizon(goto_env) == pytest.approx(4 + DELAY / DT)


@pytest.mark.parametrize("step_rule", STEP_RULES)
def test_dead_reckoning_is_exact_for_straight_driving_without_slip(step_rule) -> None:
    body = np.array([1.2, -0.4, 0.0])
    wheels = body_to_wheel_speeds(body, ROBOT)
    predictor = _command_predictor(step_rule=step_rule)
    history = PoseHistory(length=32, n_commands=0)
    camera = np.array([0.3, -0.2, 0.5])
    for _ in range(10):
        pose = _feed(predictor, history, camera, 6, _no_flight(), wheels)
    # 6 frames since the picture, then the acting command until the new one acts.
    c, s = math.cos(0.5), math.sin(0.5)
    travel = 6 * DT + DELAY
    expected = camera + travel * np.array([c * body[0] - s * body[1],
                                           s * body[0] + c * body[1], 0.0])
    np.testing.assert_allclose(pose, expected, atol=1e-12)
    none = _command_predictor("none")
    np.testing.assert_allclose(_feed(none, PoseHistory(), camera, 6, None, wheels), camera)


@pytest.mark.parametrize(("step_rule", "atol"), [("midpoint", 2e-4), ("arc", 1e-12)])
def test_dead_reckoning_follows_an_arc_and_uses_the_commands_in_flight(step_rule, atol) -> None:
    v, omega = 1.0, 2.0
    wheels = body_to_wheel_speeds(np.array([v, 0.0, omega]), ROBOT)
    predictor = _command_predictor(step_rule=step_rule)
    history = PoseHistory(length=32, n_commands=0)
    for _ in range(8):
        pose = _feed(predictor, history, np.zeros(3), 7, _no_flight(), wheels)
    t = 7 * DT + DELAY
    exact = np.array([v / omega * math.sin(omega * t), v / omega * (1 - math.cos(omega * t)),
                      omega * t])
    np.testing.assert_allclose(pose, exact, atol=atol)  # the midpoint rule: per frame
    # Two commands in flight: stop at 0.02 s, drive +y at 1 m/s from 0.05 s (rest: DELAY).
    flight = {"body_velocity": np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
              "time_to_act_s": np.array([0.02, 0.05])}
    driving = body_to_wheel_speeds(np.array([1.0, 0.0, 0.0]), ROBOT)
    pose = _feed(predictor, PoseHistory(), np.zeros(3), 0, flight, driving)
    np.testing.assert_allclose(pose, [0.02, DELAY - 0.05, 0.0], atol=1e-12)


@pytest.mark.parametrize("step_rule", STEP_RULES)
def test_integrate_steps_holds_each_velocity_in_turn(step_rule) -> None:
    pose = integrate_steps(np.array([1.0, 2.0, 0.0]),
                           [(1.0, 0.0, 0.0, 0.5), (0.0, 1.0, 0.0, 0.25)], step_rule)
    np.testing.assert_allclose(pose, [1.5, 2.25, 0.0])
    with pytest.raises(ValueError, match="step_rule"):
        integrate_steps(pose, [], "euler")
