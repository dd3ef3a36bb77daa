"""Egocentric team features: geometry a reader can check by hand on constructed rows."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import mavsoccer.envs  # noqa: F401
from mavsoccer.agents.team_features import (
    FAR_M,
    FEATURE_NAMES,
    NEAR_M,
    EgocentricFeatures,
    feature_transform,
)


@pytest.fixture(scope="module")
def game():
    env = gym.make("mavsoccer/OmniSoccer5v5-v0", match_seconds=2.0)
    observation, _ = env.reset(seed=3)
    features = EgocentricFeatures.from_env(env)
    layout = env.unwrapped.observation_layout
    yield features, layout, np.asarray(observation).reshape(5, -1), env
    env.close()


def column(out: np.ndarray, name: str, obs_dim: int) -> np.ndarray:
    return out[:, obs_dim + FEATURE_NAMES.index(name)]


def place(rows, layout, features, robot_xyh, ball_xy, ball_v=(0.0, 0.0), commands=None):
    """Rows with the robot at ``robot_xyh`` (m, rad), the ball at ``ball_xy``, everything else
    as it was."""
    rows = rows.copy()
    x, y, h = robot_xyh
    own = layout["self"]
    rows[:, own.start:own.start + 4] = (x / features.half_x, y / features.half_y,
                                         math.sin(h), math.cos(h))
    ball = layout["ball"]
    rows[:, ball.start:ball.start + 4] = (ball_xy[0] / features.half_x,
                                          ball_xy[1] / features.half_y,
                                          ball_v[0] / features.max_speed,
                                          ball_v[1] / features.max_speed)
    history = rows[:, layout["commands"]].reshape(len(rows), -1, 3)
    history[:] = 0.0 if commands is None else commands
    rows[:, layout["commands"]] = history.reshape(len(rows), -1)
    return rows


def test_with_no_commands_the_ball_is_where_the_observation_puts_it(game):
    features, layout, rows, _ = game
    still = place(rows, layout, features, (-1.0, 0.5, 0.7), (0.3, -0.4))
    out = features(still, np.arange(5))
    dim = rows.shape[1]
    np.testing.assert_array_equal(out[:, :dim], still.astype(np.float32))  # the row is kept
    # The observation's own ball_local (camera pose, robot frame, / half field) and the
    # feature agree when nothing is in flight: FAR_M is that half field.
    assert features.half_x == pytest.approx(FAR_M)
    dx, dy = 0.3 - (-1.0), -0.4 - 0.5
    forward = math.cos(0.7) * dx + math.sin(0.7) * dy
    left = -math.sin(0.7) * dx + math.cos(0.7) * dy
    np.testing.assert_allclose(column(out, "ball_f", dim), forward / FAR_M, atol=1e-6)
    np.testing.assert_allclose(column(out, "ball_l", dim), left / FAR_M, atol=1e-6)
    np.testing.assert_allclose(column(out, "ball_distance", dim), math.hypot(dx, dy) / FAR_M,
                               atol=1e-6)


def test_dead_reckoning_carries_the_pose_over_the_commands_in_flight(game):
    features, layout, rows, _ = game
    dim, frames = rows.shape[1], features.history
    ahead = place(rows, layout, features, (0.0, 0.0, 0.0), (1.5, 0.0),
                  commands=(1.0, 0.0, 0.0))
    out = features(ahead, np.arange(5))
    travelled = frames * features.frame_dt * features.max_speed  # full speed ahead each frame
    np.testing.assert_allclose(column(out, "ball_f", dim), (1.5 - travelled) / FAR_M, atol=1e-6)
    np.testing.assert_allclose(column(out, "x", dim), travelled / features.half_x, atol=1e-6)
    turning = place(rows, layout, features, (0.0, 0.0, 0.0), (1.5, 0.0),
                    commands=(0.0, 0.0, 0.5))
    out = features(turning, np.arange(5))
    turned = frames * features.frame_dt * 0.5 * features.max_angular_speed
    np.testing.assert_allclose(column(out, "sin_heading", dim), math.sin(turned), atol=1e-6)
    np.testing.assert_allclose(column(out, "heading_error", dim), -turned / math.pi, atol=1e-6)


def test_a_moving_ball_is_carried_forward_over_the_same_time(game):
    features, layout, rows, _ = game
    dim = rows.shape[1]
    rolling = place(rows, layout, features, (0.0, 0.0, 0.0), (1.0, 0.0), ball_v=(0.0, 1.0))
    out = features(rolling, np.arange(5))
    lead = features.history * features.frame_dt
    np.testing.assert_allclose(column(out, "ball_l", dim), lead / FAR_M, atol=1e-6)
    np.testing.assert_allclose(column(out, "ball_vl", dim), 1.0 / features.max_speed, atol=1e-6)


def test_a_robot_behind_the_ball_on_the_shot_line_is_aligned(game):
    features, layout, rows, _ = game
    dim = rows.shape[1]
    goal = (features.field_half_length, 0.0)
    ball = np.array([1.0, 0.6])
    line = (np.array(goal) - ball) / np.linalg.norm(np.array(goal) - ball)
    heading = math.atan2(line[1], line[0])
    stand = ball - 0.3 * line
    out = features(place(rows, layout, features, (*stand, heading), ball), np.arange(5))
    np.testing.assert_allclose(column(out, "heading_error", dim), 0.0, atol=1e-6)
    np.testing.assert_allclose(column(out, "across", dim), 0.0, atol=1e-6)
    np.testing.assert_allclose(column(out, "behind", dim), -0.3 / FAR_M, atol=1e-6)
    np.testing.assert_allclose(column(out, "line_f", dim), 1.0, atol=1e-6)
    # The staging point lies on the line, between robot and ball, at the fine scale.
    stage = 0.3 - (features.contact_m + 0.08)
    np.testing.assert_allclose(column(out, "stage_near_f", dim), stage / NEAR_M, atol=1e-6)
    np.testing.assert_allclose(column(out, "stage_near_l", dim), 0.0, atol=1e-6)


def test_slots_are_one_hot_and_extreme_rows_stay_finite(game):
    features, _, rows, _ = game
    out = features(rows, np.array([3, 0, 4, 1, 2]))
    slots = out[:, rows.shape[1] + len(FEATURE_NAMES):]
    np.testing.assert_array_equal(slots.argmax(axis=1), [3, 0, 4, 1, 2])
    assert out.shape == (5, rows.shape[1] + features.size) and out.dtype == np.float32
    for value in (-2.0, 0.0, 2.0):  # the observation's bounds, and all zeros (no heading)
        extreme = features(np.full_like(rows, value), np.arange(5))
        assert np.all(np.isfinite(extreme))


def test_the_own_set_is_the_egocentric_row_without_the_others_raw_parts(game):
    features, _, rows, env = game
    own = feature_transform("egocentric_own", env)
    full = features(rows, np.arange(5))
    out = own(rows, np.arange(5))
    layout = {part: (start, stop) for part, start, stop in features.layout}
    others = np.r_[slice(*layout["teammates"]), slice(*layout["opponents"])]
    assert out.shape == (5, rows.shape[1] + own.width_change) and own.width_change < 0
    np.testing.assert_array_equal(out, np.delete(full, others, axis=1))
    # The features still see the others: the nearest opponent is the same in both.
    index = FEATURE_NAMES.index("opponent_distance")
    np.testing.assert_array_equal(out[:, out.shape[1] - own.size + index],
                                  full[:, rows.shape[1] + index])


def test_unknown_feature_sets_are_refused(game):
    *_, env = game
    assert feature_transform("none", env) is None
    with pytest.raises(ValueError, match="egocentric"):
        feature_transform("allocentric", env)


def test_dead_reckoning_follows_the_arc_of_a_turning_move(game):
    """Constant body velocity and turn rate: the robot moves on a circle, in closed form."""
    features, layout, rows, _ = game
    dim = rows.shape[1]
    x0, y0, h0 = 0.3, -0.2, 0.6
    command = (0.4, 0.3, 0.5)
    vx, vy = command[0] * features.max_speed, command[1] * features.max_speed
    omega = command[2] * features.max_angular_speed
    duration = features.history * features.frame_dt
    s0, c0 = math.sin(h0), math.cos(h0)
    s1, c1 = math.sin(h0 + omega * duration), math.cos(h0 + omega * duration)
    x1 = x0 + (vx * (s1 - s0) + vy * (c1 - c0)) / omega
    y1 = y0 + (-vx * (c1 - c0) + vy * (s1 - s0)) / omega
    out = features(place(rows, layout, features, (x0, y0, h0), (1.0, 1.0), commands=command),
                   np.arange(5))
    # The midpoint rule is exact up to sinc(omega dt / 2) - 1, here 4e-4 of the step.
    np.testing.assert_allclose(column(out, "x", dim) * features.half_x, x1, atol=2e-3)
    np.testing.assert_allclose(column(out, "y", dim) * features.half_y, y1, atol=2e-3)
    np.testing.assert_allclose(column(out, "sin_heading", dim), s1, atol=1e-6)
    np.testing.assert_allclose(column(out, "cos_heading", dim), c1, atol=1e-6)


def test_dead_reckoning_caps_the_speed_as_the_game_does(game):
    features, layout, rows, _ = game
    dim = rows.shape[1]
    diagonal = place(rows, layout, features, (0.0, 0.0, 0.0), (1.5, 0.0),
                     commands=(1.0, 1.0, 0.0))
    out = features(diagonal, np.arange(5))
    travelled = features.history * features.frame_dt * features.max_speed / math.sqrt(2.0)
    np.testing.assert_allclose(column(out, "x", dim) * features.half_x, travelled, atol=1e-6)
    np.testing.assert_allclose(column(out, "y", dim) * features.half_y, travelled, atol=1e-6)


def test_opponents_team_mates_and_goals_in_the_robot_frame(game):
    features, layout, rows, _ = game
    dim = rows.shape[1]
    facing_up = place(rows, layout, features, (0.0, 0.0, math.pi / 2), (1.0, 0.0))

    def put(part: str, positions: list[tuple[float, float]]) -> None:
        block = facing_up[:, layout[part]].reshape(5, -1, 7)
        for j, (px, py) in enumerate(positions):
            block[:, j, 0:2] = (px / features.half_x, py / features.half_y)
        facing_up[:, layout[part]] = block.reshape(5, -1)

    # One opponent just ahead and to the left of a robot facing +y; the rest far away.
    put("opponents", [(-0.1, 0.2), (2.0, 1.5), (2.0, -1.5), (-2.0, 1.5), (-2.0, -1.5)])
    # Three team-mates nearer the ball (1 m away from the robot), one farther.
    put("teammates", [(1.5, 0.0), (1.0, 0.8), (0.6, -0.3), (-1.5, 1.0)])
    out = features(facing_up, np.arange(5))
    np.testing.assert_allclose(column(out, "opponent_near_f", dim), 0.2 / NEAR_M, atol=1e-6)
    np.testing.assert_allclose(column(out, "opponent_near_l", dim), 0.1 / NEAR_M, atol=1e-6)
    np.testing.assert_allclose(column(out, "mates_nearer", dim), 3 / 4)
    goal = features.field_half_length / FAR_M
    np.testing.assert_allclose(column(out, "goal_f", dim), 0.0, atol=1e-6)
    np.testing.assert_allclose(column(out, "goal_l", dim), -goal, atol=1e-6)  # on its right
    np.testing.assert_allclose(column(out, "own_goal_l", dim), goal, atol=1e-6)
    np.testing.assert_allclose(column(out, "ball_l", dim), -1.0 / FAR_M, atol=1e-6)


def test_a_robot_beside_the_shot_line_is_across_it_on_that_side(game):
    features, layout, rows, _ = game
    dim = rows.shape[1]
    ball = np.array([0.5, 0.0])  # the shot line is +x
    for side in (+1.0, -1.0):
        out = features(place(rows, layout, features, (0.2, 0.1 * side, 0.0), ball), np.arange(5))
        np.testing.assert_allclose(column(out, "across", dim), 0.1 * side / FAR_M, atol=1e-6)
        np.testing.assert_allclose(column(out, "behind", dim), -0.3 / FAR_M, atol=1e-6)
        np.testing.assert_allclose(column(out, "stage_near_l", dim), -0.1 * side / NEAR_M,
                                   atol=1e-6)


def test_dead_reckoning_is_the_project_integrators_midpoint_rule(game):
    """Random rows against ``kinematics.integrate_steps`` run on each row alone."""
    from mavsoccer.baselines.kinematics import integrate_steps

    features, layout, rows, _ = game
    dim, rng = rows.shape[1], np.random.default_rng(7)
    many = np.repeat(rows[:1], 40, axis=0)
    own, history = layout["self"], layout["commands"]
    heading = rng.uniform(-np.pi, np.pi, 40)
    many[:, own.start] = rng.uniform(-0.8, 0.8, 40)
    many[:, own.start + 1] = rng.uniform(-0.8, 0.8, 40)
    many[:, own.start + 2], many[:, own.start + 3] = np.sin(heading), np.cos(heading)
    commands = rng.uniform(-0.7, 0.7, (40, features.history, 3))  # norms below the cap
    many[:, history] = commands.reshape(40, -1)
    many = many.astype(np.float32).astype(np.float64)  # what the row holds
    out = features(many, np.arange(40))
    for k in range(40):
        pose = (many[k, own.start] * features.half_x, many[k, own.start + 1] * features.half_y,
                math.atan2(many[k, own.start + 2], many[k, own.start + 3]))
        steps = [(vx * features.max_speed, vy * features.max_speed,
                  w * features.max_angular_speed, features.frame_dt)
                 for vx, vy, w in many[k, history].reshape(-1, 3)]
        x, y, h = integrate_steps(np.array(pose), steps, step_rule="midpoint")
        predicted = out[k, dim + np.array([FEATURE_NAMES.index(n) for n in ("x", "y")])]
        np.testing.assert_allclose(predicted * (features.half_x, features.half_y), (x, y),
                                   atol=1e-5)
        assert out[k, dim + FEATURE_NAMES.index("sin_heading")] == pytest.approx(math.sin(h),
                                                                                abs=1e-6)
