"""Rendering: frames show the robots, ball and score where they are; the match GIF is small."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import mavsoccer.envs  # noqa: F401
from mavsoccer.envs.soccer import parallel_env
from mavsoccer.envs.soccer.field import field_preset
from mavsoccer.envs.soccer.render import BALL, BLUE, YELLOW, FieldRenderer


def test_frame_puts_robots_and_ball_where_they_are() -> None:
    field = field_preset("paper")
    renderer = FieldRenderer(field, 0.09, 1)
    poses = np.array([[-1.0, 0.5, 0.0], [1.5, -1.0, np.pi / 2]])
    ball = np.array([0.3, 0.2])
    frame = renderer.draw(poses, ball, (2, 1), 12.3)
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3

    def colour_at(xy, offset=(0, 0)):
        r, c = renderer.to_px(np.asarray(xy))
        return frame[int(r) + offset[0], int(c) + offset[1]]

    # Sample a little off centre (the id digit and heading line sit at the centre).
    np.testing.assert_array_equal(colour_at(poses[0, :2], (5, -5)), BLUE)
    np.testing.assert_array_equal(colour_at(poses[1, :2], (5, 5)), YELLOW)
    np.testing.assert_array_equal(colour_at(ball), BALL)
    # Moving the ball moves its pixels; the background is cached, not repainted into.
    moved = renderer.draw(poses, ball + [0.5, 0.0], (2, 1), 12.3)
    np.testing.assert_array_equal(
        moved[tuple(int(v) for v in renderer.to_px(ball))],
        renderer._background[tuple(int(v) for v in renderer.to_px(ball))],
    )
    assert not np.array_equal(frame, moved)


def test_env_render_modes() -> None:
    env = parallel_env(render_mode="rgb_array")
    try:
        env.reset(seed=0)
        frame = env.render()
        assert frame.dtype == np.uint8 and frame.shape[2] == 3
        assert parallel_env().render() is None  # no render mode: nothing drawn
    finally:
        env.close()
    for env_id in ("mavsoccer/OmniGoTo-v0", "mavsoccer/OmniSoccer5v5-v0"):
        env = gym.make(env_id, render_mode="rgb_array")
        env.reset(seed=0)
        frame = env.render()
        assert frame.dtype == np.uint8 and frame.ndim == 3
        env.close()
    human = gym.make("mavsoccer/OmniDrive-v0", render_mode="human")
    human.reset(seed=0)
    human.step(human.action_space.sample())
    assert human.render() is None
    human.close()
