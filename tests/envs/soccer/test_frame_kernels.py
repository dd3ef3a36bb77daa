"""The compiled per-frame kernels (frame_kernels.py) give what a straightforward numpy
evaluation of the same model gives, bit for bit, on random inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavsoccer.envs.soccer import frame_kernels as fk
from mavsoccer.envs.soccer.drive import RobotConfig
from mavsoccer.envs.soccer.field import field_preset
from mavsoccer.envs.soccer.latency import CommandLine, LatencyConfig
from mavsoccer.envs.soccer.observation import ObservationScales, SoccerObservation
from mavsoccer.envs.soccer.vision import Camera, VisionConfig, wrap_angle


def _same_bits(a: np.ndarray, b: np.ndarray) -> None:
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    if a.dtype.kind == "f":
        a, b = a.view(f"i{a.itemsize}"), b.view(f"i{b.itemsize}")
    np.testing.assert_array_equal(a, b)


def test_wrap_is_numpys_wrap_angle_bit_for_bit() -> None:
    rng = np.random.default_rng(0)
    angles = np.concatenate([
        rng.uniform(-50.0, 50.0, 5000), rng.normal(0.0, 1e-3, 500),
        [0.0, -0.0, math.pi, -math.pi, 2 * math.pi, -2 * math.pi, 3 * math.pi, 1e-300, 1e6],
        np.nextafter(math.pi, [0.0, 10.0]), np.nextafter(-math.pi, [0.0, -10.0]),
    ])
    _same_bits(np.array([fk.wrap(float(a)) for a in angles]), wrap_angle(angles))


class _ReferenceCamera:
    """The camera model as plain numpy on a (n + 1, 7) state: measure with noise, velocity from
    the last detection over the frames since it, hold missed objects and count their age, start
    new tracks for placed objects."""

    def __init__(self, camera: Camera) -> None:
        self.state = camera.state.copy()
        self.sigma, self.dropout, self.dt = camera._sigma, camera._dropout, camera.frame_dt
        self.restart = np.zeros(camera.n + 1, dtype=bool)
        self.config = camera.config

    def capture(self, rng, truth: np.ndarray) -> None:
        pose, velocity, age = self.state[:, 0:3], self.state[:, 3:6], self.state[:, 6]
        meas = truth.copy()
        if self.config.noisy:
            meas = rng.standard_normal(truth.shape) * self.sigma + truth
            meas[:, 2] = wrap_angle(meas[:, 2])
        delta = meas - pose
        delta[:, 2] = wrap_angle(delta[:, 2])
        if (age > 0).any():
            delta = delta / ((age + 1.0) * self.dt)[:, None]
        else:
            delta = delta * (1.0 / self.dt)
        seen = np.ones(len(age), dtype=bool)
        if self.config.drops:
            seen = rng.random(len(age)) >= self.dropout
        fresh = self.restart & seen
        delta[fresh] = 0.0
        self.restart[fresh] = False
        velocity[seen] = delta[seen]
        pose[seen] = meas[seen]
        age[~seen] += 1.0
        age[seen] = 0.0


@pytest.mark.parametrize("config", [
    VisionConfig(),
    VisionConfig(0.01, 0.05, 0.02, 0.3, 0.5),
    VisionConfig(0.0, 0.0, 0.0, 0.2, 0.0),
    VisionConfig(0.003, 0.03, 0.003, 0.0, 0.0),
    VisionConfig(0.0, 0.0, 0.0, 0.0, 0.0),
])
def test_camera_frame_is_the_numpy_camera(config: VisionConfig) -> None:
    n = 6
    rng = np.random.default_rng(3)
    camera = Camera(n, config, 30.0)
    truth = np.column_stack([rng.uniform(-2, 2, (n + 1, 2)), rng.uniform(-3, 3, n + 1)])
    truth[n, 2] = 0.0
    camera.reset(np.random.default_rng(4), truth[:n], truth[n])
    reference = _ReferenceCamera(camera)
    ours, theirs = np.random.default_rng(5), np.random.default_rng(5)
    for frame in range(300):
        truth[:, 0:2] += rng.normal(0.0, 0.03, (n + 1, 2))
        truth[:n, 2] = wrap_angle(truth[:n, 2] + rng.normal(0.0, 0.4, n))
        if frame % 17 == 5:  # a placement: robots 1 and 3 and the ball start new tracks
            camera.restart_tracks(np.array([1, 3, n]))
            reference.restart[[1, 3, n]] = True
        camera.capture(ours, truth[:n], truth[n])
        reference.capture(theirs, truth)
        _same_bits(camera.state, reference.state)
    assert camera.report.frame == 300


@pytest.mark.parametrize("delay_s, jitter_s, hz, draw", [
    (0.08, 0.008, 120, True), (0.08, 0.008, 120, False), (0.0, 0.0, 120, True),
    (0.03, 0.05, 240, True), (0.013, 0.0045, 120, True), (0.1, 0.0, 120, True),
])
def test_command_frame_is_push_then_schedule(delay_s, jitter_s, hz, draw) -> None:
    n, substeps, width = 4, hz // 30, 13
    config = LatencyConfig(vision_frames=2, command_delay_s=delay_s, jitter_s=jitter_s)
    numpy_line = CommandLine(n, width, config, 1.0 / hz, substeps, min_capacity=6)
    compiled = CommandLine(n, width, config, 1.0 / hz, substeps, min_capacity=6)
    rng = np.random.default_rng(6)
    ours, theirs = np.random.default_rng(7), np.random.default_rng(7)
    for _ in range(120):
        rows = rng.uniform(-30.0, 30.0, (n, width))
        rows[:, 11] = np.maximum(rows[:, 11], 0.0) * (rng.random(n) < 0.3)
        rows[:, 12] = rng.uniform(-1, 1, n)
        numpy_line.push(rows, theirs if draw else None)
        acting = numpy_line.schedule()
        setpoints, kick, dribble, requested = compiled.send(rows, ours if draw else None, 25.0)
        _same_bits(setpoints, np.clip(acting[..., 8:11], -25.0, 25.0))
        _same_bits(kick, acting[..., 11])
        _same_bits(dribble, acting[..., 12] > 0.0)
        assert requested == bool(acting[..., 11:13].max() > 0.0)
        for rows_kept in range(compiled.max_in_flight, compiled.capacity + 1):
            for robot in (None, 2):
                rows_out, wait, count = numpy_line.waiting(rows_kept, robot)
                body, kicks, dribbles, wait_c, count_c = compiled.waiting_parts(rows_kept, robot)
                _same_bits(body, rows_out[..., 5:8])
                _same_bits(kicks, rows_out[..., 11])
                _same_bits(dribbles, rows_out[..., 12] > 0.0)
                _same_bits(wait_c, wait)
                _same_bits(count_c, count)
        numpy_line.end_frame()
        compiled.end_frame()
        np.testing.assert_array_equal(compiled._eff, numpy_line._eff)


def test_command_frame_without_a_clip_passes_set_points_through() -> None:
    config = LatencyConfig(vision_frames=1, command_delay_s=0.0, jitter_s=0.0)
    line = CommandLine(2, 13, config, 1.0 / 120, 4)
    rows = np.full((2, 13), 80.0)
    setpoints, _, _, requested = line.send(rows, None, None)
    np.testing.assert_array_equal(setpoints, 80.0)
    assert requested


def _reference_rows(actions: np.ndarray, row_map: np.ndarray) -> np.ndarray:
    """The game's action map as numpy: the product with the map summed term by term in index
    order; the body and wheel columns from the action with its (vx, vy) norm clipped to 1;
    negative kicks to 0."""
    clipped = actions.copy()
    clipped[:, 0:2] *= (1.0 / np.maximum(np.hypot(actions[:, 0], actions[:, 1]), 1.0))[:, None]

    def product(a: np.ndarray) -> np.ndarray:
        total = a[:, 0:1] * row_map[0]
        for j in range(1, a.shape[1]):
            total = total + a[:, j:j + 1] * row_map[j]
        return total

    rows = product(actions)
    rows[:, 5:11] = product(clipped)[:, 5:11]
    rows[:, 11] = np.maximum(rows[:, 11], 0.0)
    return rows


def test_action_rows_are_the_term_by_term_product() -> None:
    from mavsoccer.envs.soccer.game import SoccerGame, make_game_config

    game = SoccerGame(make_game_config(n_per_team=5, referee=None))
    try:
        row_map = game._row_map
        rng = np.random.default_rng(3)
        for scale in (0.5, 1.0, 1.5):  # norms below 1, around it and mostly above it
            actions = np.clip(rng.uniform(-scale, scale, (10, 5)), -1.0, 1.0)
            actions[0, 0:2] = (1.0, 0.0)  # the norm exactly 1
            actions[1, 0:2] = (-0.0, 0.0)
            rows = np.empty((10, row_map.shape[1]))
            fk.action_rows(actions, row_map, rows)
            _same_bits(rows, _reference_rows(actions, row_map))
            np.testing.assert_array_equal(rows[:, 0:5], actions)  # the action itself
            _same_bits(game._command_rows(actions), rows)
            # A BLAS product (numpy's matmul) may round the sums differently: the same values.
            norm = np.maximum(np.hypot(actions[:, 0], actions[:, 1]), 1.0)
            clipped = actions.copy()
            clipped[:, 0:2] /= norm[:, None]
            np.testing.assert_allclose(rows[:, 5:11], (clipped @ row_map)[:, 5:11],
                                       rtol=1e-12, atol=1e-12)
    finally:
        game.close()


def test_action_frame_sends_the_action_rows() -> None:
    n, width = 4, 13
    config = LatencyConfig(vision_frames=2, command_delay_s=0.08, jitter_s=0.008)
    by_rows = CommandLine(n, width, config, 1.0 / 120, 4, min_capacity=6)
    by_actions = CommandLine(n, width, config, 1.0 / 120, 4, min_capacity=6)
    rng, first, second = (np.random.default_rng(k) for k in (8, 9, 9))
    row_map = rng.uniform(-30.0, 30.0, (5, width))
    for _ in range(60):
        actions = rng.uniform(-1.0, 1.0, (n, 5))
        rows = np.empty((n, width))
        fk.action_rows(actions, row_map, rows)
        expected = by_rows.send(rows, first, 25.0)
        got = by_actions.send(actions, second, 25.0, row_map)
        for a, b in zip(got[:3], expected[:3], strict=True):
            _same_bits(a, b)
        assert got[3] == expected[3]
        by_rows.end_frame()
        by_actions.end_frame()
        _same_bits(by_actions.ring, by_rows.ring)


def test_clip_actions_clips_finite_actions_and_refuses_the_rest() -> None:
    rng = np.random.default_rng(4)
    actions = rng.uniform(-3.0, 3.0, (10, 5))
    out = np.full((10, 5), 7.0)
    assert fk.clip_actions(actions, out)
    _same_bits(out, np.clip(actions, -1.0, 1.0))
    for bad in (np.nan, np.inf, -np.inf):
        broken = actions.copy()
        broken[6, 2] = bad
        kept = np.full((10, 5), 7.0)
        assert not fk.clip_actions(broken, kept)
        np.testing.assert_array_equal(kept, 7.0)  # nothing written


@pytest.mark.parametrize("m, history", [(5, 7), (1, 3), (6, 0)])
def test_observation_frame_is_the_numpy_builder(m: int, history: int) -> None:
    scales = ObservationScales.from_configs(field_preset("paper"), RobotConfig())
    builder = SoccerObservation(m, history, scales)
    rng = np.random.default_rng(8)
    n = 2 * m
    for _ in range(50):
        state = np.column_stack([
            rng.uniform(-4, 4, (n + 1, 2)), rng.uniform(-math.pi, math.pi, n + 1),
            rng.uniform(-5, 5, (n + 1, 3)), rng.integers(0, 15, n + 1).astype(float),
        ])
        wheels = rng.uniform(-150, 150, (n, 3))
        # A command ring of 9 slots at a random frame; the history is its newest commands.
        ring = rng.uniform(-1, 1, (9, n, 13))
        frame = int(rng.integers(0, 40))
        order = (frame + np.arange(9)) % 9  # oldest first
        commands = ring[order[9 - history:]]
        time_left = float(rng.uniform(0, 1))
        expected = builder.build(state[:n, 0:3], state[:n, 3:6], state[:n, 6], state[n, 0:2],
                                 state[n, 3:5], float(state[n, 6]), wheels, commands,
                                 time_left)
        _same_bits(builder.build_compiled(state, wheels, ring, frame, time_left), expected)
    if history:
        with pytest.raises(ValueError, match="exceeds"):
            builder.build_compiled(state, wheels, ring[: history - 1], 0, 0.5)


@pytest.mark.parametrize("history, frames", [(7, 40), (3, 2), (0, 5), (9, 9)])
def test_own_frame_is_a_blue_robots_own_part_then_the_clip(history: int, frames: int) -> None:
    """The single-robot observation: each robot's own part is what the 5v5 builder gives a
    blue robot there (the numpy evaluation), with the line's command history; the task's part
    is left as written, and everything is clipped to +-OBS_BOUND."""
    m, task_dim = 3, 6
    n = 2 * m
    scales = ObservationScales.from_configs(field_preset("paper"), RobotConfig())
    builder = SoccerObservation(m, history, scales)
    own_dim = builder.layout["ball"].start
    line = CommandLine(n, 13, LatencyConfig(), 1.0 / 120, 4, min_capacity=history)
    rng = np.random.default_rng(9)
    reciprocals = np.array(scales.reciprocals)
    for _ in range(frames):
        line.push(rng.uniform(-1.2, 1.2, (n, 13)), rng)
        line.end_frame()
    for _ in range(20):
        state = np.column_stack([
            rng.uniform(-8, 8, (n + 1, 2)), rng.uniform(-math.pi, math.pi, n + 1),
            rng.uniform(-10, 10, (n + 1, 3)), rng.integers(0, 15, n + 1).astype(float),
        ])
        wheels = rng.uniform(-300, 300, (n, 3))
        commands = line.history(history)
        expected = builder.build(state[:n, 0:3], state[:n, 3:6], state[:n, 6], state[n, 0:2],
                                 state[n, 3:5], float(state[n, 6]), wheels, commands, 1.0)
        for robot in (0, m - 1):
            task = rng.uniform(-3, 3, task_dim)
            out = np.empty(own_dim + task_dim, dtype=np.float32)
            out[own_dim:] = task
            heading = state[robot, 2]
            fk.own_frame(out, state[robot], np.sin(heading), np.cos(heading), wheels[robot],
                         line.ring, line.frame, robot, history, reciprocals)
            _same_bits(out[:own_dim], expected[robot, :own_dim])
            _same_bits(out[own_dim:], np.clip(task.astype(np.float32), -2.0, 2.0))


def test_wheel_truth_is_the_numpy_formula() -> None:
    rng = np.random.default_rng(9)
    wheels = rng.normal(0.0, 50.0, (8, 5, 3))
    radius = rng.uniform(0.02, 0.04, (3, 8))
    ticks, speeds = np.empty((8, 3), dtype=np.int64), np.empty((8, 3))
    fk.wheel_truth(wheels, radius, 0.37, ticks, speeds)
    travel, rim = wheels[:, 4, :].T, wheels[:, 1, :].T
    _same_bits(ticks, np.floor(travel * 0.37 / radius).astype(np.int64).T)
    _same_bits(speeds, (rim / radius).T)


def test_near_requests_are_the_kickers_distance_test() -> None:
    rng = np.random.default_rng(10)
    out = np.empty(10, dtype=np.int64)
    for _ in range(200):
        body = rng.uniform(-1, 1, (10, 10))
        kick = np.where(rng.random(10) < 0.4, rng.uniform(0, 6, 10), 0.0)
        dribble = rng.random(10) < 0.4
        bx, by, near = *rng.uniform(-1, 1, 2), 0.3
        count = fk.near_requests(body, bx, by, near, kick, dribble, out)
        dx, dy = bx - body[:, 0], by - body[:, 1]
        expected = [i for i in range(10) if (kick[i] > 0.0 or dribble[i])
                    and not dx[i] * dx[i] + dy[i] * dy[i] > near]
        assert out[:count].tolist() == expected


def test_the_compiled_sends_and_the_action_check_refuse_wrong_shapes() -> None:
    """The kernels do not check bounds, so their callers do: a command line given rows, or
    actions and a row map, of the wrong shape raises ValueError and keeps its ring; so does
    ``validate_actions`` with an output buffer of the wrong shape or one it may not write."""
    from mavsoccer.envs.soccer.parallel import validate_actions

    config = LatencyConfig(vision_frames=1, command_delay_s=0.0, jitter_s=0.0)
    line = CommandLine(2, 13, config, 1.0 / 120, 4)
    row_map = np.ones((5, 13))
    for commands, table in ((np.ones((3, 5)), row_map), (np.ones((2, 6)), row_map),
                            (np.ones((2, 5)), np.ones((5, 12))), (np.ones((2, 12)), None)):
        with pytest.raises(ValueError, match="shape"):
            line.send(commands, None, None, table)
    np.testing.assert_array_equal(line.ring, 0.0)
    names = ["a", "b"]
    actions = {"a": np.zeros(5), "b": np.ones(5)}
    frozen = np.zeros((2, 5))
    frozen.setflags(write=False)
    for out in (np.zeros((2, 4)), np.zeros((1, 5)), frozen):
        with pytest.raises(ValueError):
            validate_actions(actions, names, out)
    out = np.full((3, 5), 7.0)  # more rows than agents: the first ones are written
    validate_actions(actions, names, out)
    np.testing.assert_array_equal(out, [[0.0] * 5, [1.0] * 5, [7.0] * 5])
