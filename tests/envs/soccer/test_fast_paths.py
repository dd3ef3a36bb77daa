"""The env layer's shortcuts give what the general code gives, value for value."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavsoccer.envs.soccer.latency import CommandLine, LatencyConfig
from mavsoccer.envs.soccer.vision import wrap_angle, wrap_scalar


@pytest.mark.parametrize("delay_s, jitter_s", [(0.08, 0.008), (0.0, 0.0), (0.03, 0.05)])
def test_one_robots_waiting_commands_are_its_rows_of_everyones(delay_s, jitter_s) -> None:
    config = LatencyConfig(vision_frames=1, command_delay_s=delay_s, jitter_s=jitter_s)
    line = CommandLine(3, 2, config, 1.0 / 120.0, 4)
    rng = np.random.default_rng(1)
    for frame in range(60):
        line.push(rng.uniform(-1, 1, (3, 2)), rng)
        line.schedule()
        line.end_frame()
        rows, wait, count = line.waiting(line.max_in_flight)
        for robot in range(3):
            one = line.waiting(line.max_in_flight, robot)
            assert [a.shape[0] for a in one] == [1, 1, 1]
            np.testing.assert_array_equal(one[0][0], rows[robot])
            np.testing.assert_array_equal(one[1][0], wait[robot])
            assert one[2][0] == count[robot], frame


def test_wrap_scalar_is_wrap_angle_bit_for_bit() -> None:
    rng = np.random.default_rng(2)
    angles = np.concatenate([
        rng.uniform(-50.0, 50.0, 5000),
        [0.0, -0.0, math.pi, -math.pi, 2 * math.pi, -2 * math.pi, 3 * math.pi, 1e-300, 1e6],
        np.nextafter(math.pi, [0.0, 10.0]), np.nextafter(-math.pi, [0.0, -10.0]),
    ])
    expected = wrap_angle(angles)
    got = np.array([wrap_scalar(float(a)) for a in angles])
    np.testing.assert_array_equal(got.view(np.int64), expected.view(np.int64))


def test_one_robots_commands_in_flight_are_its_entry_of_everyones() -> None:
    import gymnasium as gym

    import mavsoccer.envs  # noqa: F401

    env = gym.make("mavsoccer/OmniDrive-v0")
    env.reset(seed=3)
    game = env.unwrapped.game
    rng = np.random.default_rng(3)
    for _ in range(20):
        env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        one, everyone = game.commands_in_flight(0), game.commands_in_flight()[0]
        assert one.keys() == everyone.keys()
        for key, value in everyone.items():
            np.testing.assert_array_equal(one[key], value)
            assert np.asarray(one[key]).dtype == np.asarray(value).dtype
    env.close()
