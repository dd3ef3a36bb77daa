"""MAVWaypoint-v0 with the standard clients: gym.make_vec (sync, async), SB3's SubprocVecEnv,
Gymnasium's passive checker while stepping (fresh infos), pickling."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import mavsoccer.envs  # noqa: F401  (registers the ids)
from mavsoccer.envs.mav.mission import Mission
from mavsoccer.envs.mav.waypoint_env import MAVWaypointEnv

ENV_ID = "mavsoccer/MAVWaypoint-v0"


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec_sync_and_async_stack_missions_of_different_lengths(mode):
    env = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode=mode)
    # Seeds 0 and 3 draw missions of different lengths; the info's array has a fixed shape.
    _, infos = env.reset(seed=[0, 3])
    n = infos["mission"]["n_waypoints"]
    assert n[0] != n[1]
    assert infos["mission"]["waypoints"].shape == (2, 6, 3)
    for _ in range(3):
        obs, *_, infos = env.step(env.action_space.sample())
    assert obs.shape == (2, 20)
    env.close()


def test_sb3_subproc_vec_env_runs():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # Worker processes import by module path (they have not imported mavsoccer.envs).
    env = make_vec_env("mavsoccer.envs:" + ENV_ID, n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    obs = env.reset()
    for _ in range(3):
        obs, reward, done, infos = env.step(np.zeros((2, 3)))
    assert obs.shape == (2, 20) and np.all(np.isfinite(reward))
    env.close()


def test_passive_checker_is_clean_and_infos_are_fresh_every_step():
    env = gym.make(ENV_ID)  # with Gymnasium's passive env checker
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, info = env.reset(seed=1)
        kept = [info]
        for _ in range(5):
            *_, info = env.step(env.action_space.sample())
            kept.append(info)
    first_truth = dict(kept[0]["truth"])
    assert kept[0]["truth"] == first_truth  # not overwritten by later steps
    for a, b in zip(kept, kept[1:], strict=False):
        for key in ("truth", "estimate", "estimate_error", "mission"):
            assert a[key] is not b[key]
        assert a["mission"]["waypoints"] is not b["mission"]["waypoints"]
        assert a["mission"]["start"] is not b["mission"]["start"]
        assert a["truth"]["pn"] != b["truth"]["pn"]
    env.close()


def test_info_waypoints_are_fixed_shape_and_a_given_longer_mission_widens_them():
    env = MAVWaypointEnv()
    _, info = env.reset(seed=0)
    m = info["mission"]
    assert m["waypoints"].shape == (6, 3)
    np.testing.assert_array_equal(m["waypoints"][:m["n_waypoints"]], env.mission.waypoints)
    assert not m["waypoints"][m["n_waypoints"]:].any()
    long = Mission((0.0, 0.0, 100.0), 0.0, np.array([[400.0 * k, 0.0, 100.0]
                                                       for k in range(1, 9)]))
    _, info = env.reset(seed=0, options={"mission": long})
    assert info["mission"]["n_waypoints"] == 8 and info["mission"]["waypoints"].shape == (8, 3)


def test_env_pickles_and_the_copy_continues_the_same_flight():
    env = MAVWaypointEnv(wind="moderate")
    env.reset(seed=4)
    for _ in range(5):
        env.step(np.array([0.2, 0.05, 0.0]))
    copy = pickle.loads(pickle.dumps(env))
    for _ in range(20):
        a = np.array([-0.3, 0.1, 0.2])
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = copy.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2
    # Independent: stepping the copy leaves the original where it was.
    before = env.sim.state
    copy.step(np.zeros(3))
    assert env.sim.state == before
