"""The soccer envs with the RL clients users already have: Gymnasium's vector envs (sync and
async, episodes ending at different steps), SB3's ``SubprocVecEnv``, Gymnasium's passive env
checker over whole episodes, PettingZoo's AEC conversion and api test, and SuperSuit's
PettingZoo -> SB3 pipeline into PPO."""

from __future__ import annotations

import copy
import warnings
from functools import partial

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.utils.passive_env_checker import data_shares_objects

import mavsoccer.envs
from mavsoccer.envs.soccer import parallel_env
from mavsoccer.envs.soccer.latency import CommandLine, LatencyConfig

SOCCER_IDS = mavsoccer.envs.SOCCER_ENV_IDS
# Short episodes, so that a few steps cross an episode's end (30 frames a second).
SHORT = {env_id: {"time_limit_s": 0.2} for env_id in SOCCER_IDS}
SHORT[mavsoccer.envs.OMNI_SOCCER_5V5] = {"match_seconds": 0.2}


def _limit(env_id: str, seconds: float) -> dict:
    return {key: seconds for key in SHORT[env_id]}


def test_the_soccer_ids_are_the_registered_omni_ids() -> None:
    assert set(SOCCER_IDS) == {i for i in mavsoccer.envs.ENV_IDS if "/Omni" in i}
    assert len(SOCCER_IDS) == 4


@pytest.mark.parametrize("mode", ["sync", "async"])
@pytest.mark.parametrize("env_id", SOCCER_IDS)
def test_make_vec_steps_through_episode_ends(env_id: str, mode: str) -> None:
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode, **SHORT[env_id])
    try:
        obs, info = envs.reset(seed=0)
        assert obs.shape == (2, *envs.single_observation_space.shape)
        ends = 0
        for _ in range(14):  # two episodes of 6 frames and their autoresets
            obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
            assert np.isfinite(obs).all() and np.isfinite(reward).all()
            ends += int(np.sum(terminated | truncated))
        assert ends >= 4
        assert info["vision"]["time_s"].shape == (2,)
    finally:
        envs.close()


@pytest.mark.parametrize("vector_env", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv])
@pytest.mark.parametrize("env_id", SOCCER_IDS)
def test_vector_envs_batch_infos_when_episodes_end_apart(env_id: str, vector_env) -> None:
    # Episodes of 3 and 6 frames: one env restarts (an info with no command in flight) while
    # the other is mid-episode; every info entry keeps its shape, so the batch is built.
    fns = [partial(gym.make, env_id, **_limit(env_id, s)) for s in (0.1, 0.2)]
    envs = vector_env(fns)
    try:
        envs.reset(seed=1)
        for _ in range(10):
            _, _, _, _, info = envs.step(envs.action_space.sample())
        flight = info["commands_in_flight"]
        if isinstance(flight, dict):  # single-robot tasks: one dict, batched
            assert flight["body_velocity"].shape == (2, 2, 3)
            assert flight["count"].shape == (2,)
    finally:
        envs.close()


@pytest.mark.parametrize("env_id", SOCCER_IDS)
def test_sb3_subproc_vec_env(env_id: str) -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # SB3 makes the env in fresh processes (forkserver), which have not imported
    # mavsoccer.envs: the "module:id" form imports it first (Gymnasium's own route).
    envs = make_vec_env(f"mavsoccer.envs:{env_id}", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv,
                        env_kwargs=SHORT[env_id])
    try:
        obs = envs.reset()
        ends = []
        for _ in range(8):
            actions = np.stack([envs.action_space.sample() for _ in range(2)])
            obs, rewards, done, infos = envs.step(actions)
            assert np.isfinite(obs).all() and np.isfinite(rewards).all()
            ends += [info for info, d in zip(infos, done, strict=True) if d]
        assert len(ends) == 2  # both 6-frame episodes ended once, and restarted
        assert all(envs.observation_space.contains(e["terminal_observation"]) for e in ends)
    finally:
        envs.close()


@pytest.mark.parametrize("env_id", SOCCER_IDS)
def test_passive_checker_is_clean_and_kept_infos_stay_as_they_were(env_id: str) -> None:
    env = gym.make(env_id, **SHORT[env_id])  # gym.make wraps the passive env checker
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # any checker warning fails the test
            kept = []
            _, info = env.reset(seed=3)
            kept.append((info, copy.deepcopy(info)))
            for step in range(20):
                _, _, terminated, truncated, info = env.step(env.action_space.sample())
                assert not data_shares_objects(kept[-1][0], info), f"step {step}"
                kept.append((info, copy.deepcopy(info)))
                if terminated or truncated:
                    _, info = env.reset()
                    assert not data_shares_objects(kept[-1][0], info)
                    kept.append((info, copy.deepcopy(info)))
        # What a user kept is what the env handed out then.
        for i, (held, snapshot) in enumerate(kept):
            assert data_equivalence(held, snapshot), f"info {i} changed after it was returned"
    finally:
        env.close()


def test_parallel_infos_are_new_objects_every_step() -> None:
    env = parallel_env(match_seconds=0.3)
    try:
        _, infos = env.reset(seed=0)
        kept = [(infos, copy.deepcopy(infos))]
        while env.agents:
            actions = {a: env.action_space(a).sample() for a in env.agents}
            _, _, _, _, infos = env.step(actions)
            assert not data_shares_objects(kept[-1][0], infos)
            kept.append((infos, copy.deepcopy(infos)))
        for held, snapshot in kept:
            assert data_equivalence(held, snapshot)
    finally:
        env.close()


def test_parallel_env_through_parallel_to_aec_passes_the_aec_api_test() -> None:
    from pettingzoo.test import api_test
    from pettingzoo.utils import parallel_to_aec

    env = parallel_to_aec(parallel_env())
    try:
        api_test(env, num_cycles=30)
    finally:
        env.close()


def _standalone_frames(seed: int, frames: int) -> np.ndarray:
    """(frames + 1, 10, obs_dim) observations of a fresh game, idle robots, from ``seed``."""
    env = parallel_env(match_seconds=2.0)
    try:
        obs, _ = env.reset(seed=seed)
        out = [np.stack([obs[a] for a in env.possible_agents])]
        idle = {a: np.zeros(5, dtype=np.float32) for a in env.possible_agents}
        for _ in range(frames):
            obs, *_ = env.step(idle)
            out.append(np.stack([obs[a] for a in env.possible_agents]))
        return np.array(out)
    finally:
        env.close()


# SuperSuit's copies are cloudpickled in this process: each opens its own pybullet client.
@pytest.mark.parametrize("num_cpus", [0, 1])
def test_supersuit_pipeline_into_sb3_ppo(num_cpus: int) -> None:
    # SuperSuit copies the env with cloudpickle (one copy per vector slot): each copy must
    # run its own simulation, as a standalone env would from its seed.
    import supersuit as ss
    from stable_baselines3 import PPO

    env = parallel_env(match_seconds=2.0)
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    vec = ss.concat_vec_envs_v1(vec, 2, num_cpus=num_cpus, base_class="stable_baselines3")
    try:
        assert vec.num_envs == 20
        frames = 6
        obs, _ = vec.venv.reset(seed=7)  # copy i from seed 7 + i
        seen = [obs]
        for _ in range(frames):
            obs, *_ = vec.venv.step(np.zeros((20, 5), dtype=np.float32))
            seen.append(obs)
        seen = np.array(seen).reshape(frames + 1, 2, 10, -1)
        for i in range(2):
            np.testing.assert_array_equal(seen[:, i], _standalone_frames(7 + i, frames))
        # (no ``seed=``: SB3 would call ``seed()``, which SuperSuit's ConcatVecEnv lacks)
        model = PPO("MlpPolicy", vec, n_steps=16, batch_size=80, n_epochs=1,
                    device="cpu", policy_kwargs={"net_arch": [16]})
        model.learn(total_timesteps=640)  # two rollouts of 16 frames x 2 games x 10 robots
        assert model.num_timesteps >= 640
        obs = vec.reset()
        actions, _ = model.predict(obs, deterministic=True)
        obs, rewards, _, _ = vec.step(actions)
        assert obs.shape == (20, env.builder.dim) and np.isfinite(obs).all()
    finally:
        vec.close()
        env.close()


# -- fixed-shape commands in flight ---------------------------------------------------------------
@pytest.mark.parametrize("delay_s, jitter_s", [(0.08, 0.008), (0.013, 0.0045), (0.0, 0.0),
                                               (0.1, 0.0), (0.03, 0.05), (0.0999, 0.0002)])
def test_the_command_lines_fixed_rows_hold_every_command_in_flight(delay_s, jitter_s) -> None:
    config = LatencyConfig(vision_frames=1, command_delay_s=delay_s, jitter_s=jitter_s)
    line = CommandLine(3, 2, config, 1.0 / 120.0, 4)
    rng = np.random.default_rng(0)
    most = 0
    for frame in range(200):
        line.push(np.column_stack([np.full(3, frame), np.arange(3)]).astype(float), rng)
        line.schedule()
        line.end_frame()
        rows, wait, count = line.waiting(line.max_in_flight)
        _, all_wait, mask = line.in_flight()
        np.testing.assert_array_equal(count, mask.sum(axis=0))
        for robot in range(3):
            k = int(count[robot])
            # The waiting commands are the newest ones, oldest first, then empty rows.
            np.testing.assert_array_equal(rows[robot, :k, 0], np.arange(frame - k + 1, frame + 1))
            np.testing.assert_array_equal(wait[robot, :k], all_wait[mask[:, robot], robot])
            assert (wait[robot, :k] > 0).all() and np.isinf(wait[robot, k:]).all()
            assert not rows[robot, k:].any()
        most = max(most, int(count.max()))
    assert most == line.max_in_flight  # the bound is reached, never passed
