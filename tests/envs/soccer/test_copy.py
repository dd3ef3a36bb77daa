"""Pickling and deep-copying the soccer world and every soccer env: the copy is independent
(its own pybullet client; stepping it leaves the original where it was) and continues the
original's trajectory bit for bit."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

import mavsoccer.envs  # noqa: F401
from mavsoccer.envs.soccer import parallel_env
from mavsoccer.envs.soccer.field import field_preset, line_up_poses
from mavsoccer.envs.soccer.world import SoccerWorld

GYM_IDS = ["mavsoccer/OmniDrive-v0", "mavsoccer/OmniGoTo-v0", "mavsoccer/OmniNavigate-v0",
           "mavsoccer/OmniSoccer5v5-v0"]
COPIES = {"deepcopy": copy.deepcopy, "pickle": lambda env: pickle.loads(pickle.dumps(env))}


def _assert_same(a, b, path: str = "") -> None:
    """Exact equality of observations, rewards and infos (nested dicts, lists, arrays)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for key in a:
            _assert_same(a[key], b[key], f"{path}/{key}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=path)
    else:
        assert a == b or (a != a and b != b), f"{path}: {a!r} != {b!r}"  # NaN == NaN here


def _world_truth(world: SoccerWorld) -> np.ndarray:
    return np.concatenate([world.robot_poses.ravel(), world.robot_velocities.ravel(),
                           world.ball_position, world.wheel_speeds.ravel(),
                           world.encoder_ticks.ravel().astype(float), [world.time]])


def _play_world(world: SoccerWorld, rng: np.random.Generator, frames: int) -> np.ndarray:
    n = world.n_robots
    trace = []
    for _ in range(frames):
        kick = np.where(rng.random(n) < 0.1, 5.0, 0.0)
        world.step_frame(rng.uniform(-80.0, 80.0, (n, 3)), kick, rng.random(n) < 0.5)
        trace.append(_world_truth(world))
    return np.array(trace)


@pytest.mark.parametrize("how", list(COPIES))
def test_a_world_copy_is_independent_and_continues_the_same_trajectory(how):
    world = SoccerWorld(field_preset("paper"))
    try:
        world.reset(np.random.default_rng(3), line_up_poses(world.field, 5),
                    np.array([0.05, -0.02]), np.array([0.4, 0.1]))
        _play_world(world, np.random.default_rng(1), 15)
        world.set_robot_pose(2, np.array([0.3, 0.2, 1.0]))  # placements and contact queries
        world.ball_contacts()  # are part of the history a copy replays
        _play_world(world, np.random.default_rng(2), 10)
        twin = COPIES[how](world)
        try:
            assert twin.client_id != world.client_id
            np.testing.assert_array_equal(_world_truth(twin), _world_truth(world))
            before = _world_truth(world)
            ahead = _play_world(twin, np.random.default_rng(4), 20)
            np.testing.assert_array_equal(_world_truth(world), before)  # the original stood
            np.testing.assert_array_equal(_play_world(world, np.random.default_rng(4), 20),
                                          ahead)
            world.close()
            twin.step_frame(np.zeros((twin.n_robots, 3)))  # the copy outlives the original
        finally:
            twin.close()
    finally:
        world.close()


def _env_world(env) -> SoccerWorld:
    unwrapped = env.unwrapped
    game = unwrapped.game if hasattr(unwrapped, "game") else unwrapped.game_env.game
    return game.world


def _gym_run(env, actions) -> list:
    out = []
    for action in actions:
        observation, reward, terminated, truncated, info = env.step(action)
        out.append((observation, reward, terminated, truncated, info))
        if terminated or truncated:
            out.append(env.reset())
    return out


@pytest.mark.parametrize("how", list(COPIES))
@pytest.mark.parametrize("env_id", GYM_IDS)
def test_a_gym_env_copy_is_independent_and_continues_the_same_trajectory(env_id, how):
    env = gym.make(env_id)
    env.reset(seed=5)
    rng = np.random.default_rng(0)
    shape = env.action_space.shape
    _gym_run(env, rng.uniform(-1, 1, (25, *shape)).astype(np.float32))
    twin = COPIES[how](env)
    try:
        world, twin_world = _env_world(env), _env_world(twin)
        assert twin_world.client_id != world.client_id
        before = _world_truth(world)
        # Long enough that OmniDrive's 90-frame episodes end and reset within it.
        actions = rng.uniform(-1, 1, (80, *shape)).astype(np.float32)
        ahead = _gym_run(twin, actions)
        np.testing.assert_array_equal(_world_truth(world), before)
        _assert_same(_gym_run(env, actions), ahead)
    finally:
        twin.close()
        env.close()


@pytest.mark.parametrize("how", list(COPIES))
def test_the_parallel_env_copy_is_independent_and_continues_the_same_trajectory(how):
    env = parallel_env(match_seconds=None)
    env.reset(seed=2)
    rng = np.random.default_rng(1)

    def actions(k: int) -> list[dict]:
        return [{a: rng.uniform(-1, 1, 5).astype(np.float32) for a in env.possible_agents}
                for _ in range(k)]

    for step in actions(20):
        env.step(step)
    twin = COPIES[how](env)
    try:
        assert twin.game.world.client_id != env.game.world.client_id
        before = _world_truth(env.game.world)
        plan = actions(30)
        ahead = [twin.step(step) for step in plan]
        np.testing.assert_array_equal(_world_truth(env.game.world), before)
        _assert_same([env.step(step) for step in plan], ahead)
    finally:
        twin.close()
        env.close()
