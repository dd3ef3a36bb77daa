"""The batched MAVWaypoint VectorEnv against N single envs, its autoreset modes, and the SB3
adapter against SB3's DummyVecEnv on single envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import mavsoccer.envs  # noqa: F401  (registers the ids)
from mavsoccer.envs.mav.vector_env import MAVWaypointVectorEnv
from mavsoccer.envs.mav.waypoint_env import MAVWaypointEnv

ENV_ID = "mavsoccer/MAVWaypoint-v0"
KW = {"wind": "moderate", "time_limit_s": 20.0}


def _actions(rng, n):
    # Sub-env 0 dives (ground contact within about 10 s), sub-env 1 flies level to the 20 s
    # time limit, the rest fly random turns: both kinds of episode end and their resets occur.
    base = np.array([[0.5, -0.9, 0.0], [0.1, 0.05, 0.0]] + [[-0.3, 0.0, 0.2]] * (n - 2))[:n]
    return (base + rng.uniform(-0.2, 0.2, (n, 3))).astype(np.float32)


def test_make_vec_builds_the_batched_env_and_declares_its_autoreset_mode():
    env = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(env, MAVWaypointVectorEnv)
    assert env.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert env.observation_space.shape == (3, 20) and env.action_space.shape == (3, 3)
    default = gym.make_vec(ENV_ID, num_envs=2)  # the vector entry point is the default
    assert isinstance(default, MAVWaypointVectorEnv)
    with pytest.raises(ValueError, match="num_envs"):
        MAVWaypointVectorEnv(num_envs=0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(3, 3\)"):
        env.step(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full((3, 3), np.nan))


def test_batch_equals_n_single_envs_over_missions_with_next_step_autoreset():
    n = 3
    batch = MAVWaypointVectorEnv(num_envs=n, **KW)
    singles = [MAVWaypointEnv(**KW) for _ in range(n)]
    obs, _ = batch.reset(seed=40)
    np.testing.assert_array_equal(obs, [e.reset(seed=40 + i)[0] for i, e in enumerate(singles)])
    rng = np.random.default_rng(0)
    pending = [False] * n
    ends = {"terminated": 0, "truncated": 0}
    for _ in range(450):
        a = _actions(rng, n)
        obs, reward, term, trunc, infos = batch.step(a)
        for i, env in enumerate(singles):
            if pending[i]:  # NEXT_STEP: this step resets sub-env i and ignores its action
                o, r, te, tr = env.reset()[0], 0.0, False, False
            else:
                o, r, te, tr, info = env.step(a[i])
                if te or tr:
                    assert infos["_episode_metrics"][i]
                    for k, v in info["episode_metrics"].items():
                        assert infos["episode_metrics"][k][i] == pytest.approx(v, nan_ok=True)
            np.testing.assert_array_equal(obs[i], o)
            assert reward[i] == r and term[i] == te and trunc[i] == tr
            assert infos["active_index"][i] == env.active
            pending[i] = te or tr
            ends["terminated"] += te
            ends["truncated"] += tr
    assert ends["terminated"] >= 2 and ends["truncated"] >= 2


def test_same_step_autoreset_returns_the_final_observation_in_infos():
    n = 2
    nxt = MAVWaypointVectorEnv(num_envs=n, **KW)
    same = MAVWaypointVectorEnv(num_envs=n, autoreset_mode="SameStep", **KW)
    assert same.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    o1, _ = nxt.reset(seed=7)
    o2, _ = same.reset(seed=7)
    rng = np.random.default_rng(3)
    seen = 0
    for _ in range(300):
        a = _actions(rng, n)
        o1, r1, t1, tr1, _ = nxt.step(a)
        o2, r2, t2, tr2, i2 = same.step(a)
        done = t1 | tr1
        np.testing.assert_array_equal(r1, r2)
        for i in range(n):
            if done[i]:
                seen += 1
                assert i2["_final_obs"][i]
                np.testing.assert_array_equal(i2["final_obs"][i], o1[i])
        if done.any():
            break
    assert seen >= 1
    # After the ending step, SAME_STEP has already reset: its observation is the first of the
    # next episode, which NEXT_STEP hands out one call later.
    o1b, r1b, *_ = nxt.step(np.zeros((n, 3), dtype=np.float32))
    for i in np.flatnonzero(done):
        np.testing.assert_array_equal(o2[i], o1b[i])
        assert r1b[i] == 0.0


def test_sb3_adapter_equals_dummy_vec_env_on_single_envs():
    from stable_baselines3.common.env_util import make_vec_env

    from mavsoccer.agents.vec_env import make_batched_vec_env

    a = make_batched_vec_env(ENV_ID, 3, seed=5, env_kwargs=KW)
    b = make_vec_env(ENV_ID, n_envs=3, seed=5, env_kwargs=KW)
    np.testing.assert_array_equal(a.reset(), b.reset())
    rng = np.random.default_rng(1)
    ends = 0
    for _ in range(250):
        act = _actions(rng, 3)
        oa, ra, da, ia = a.step(act)
        ob, rb, db, ib = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_allclose(ra, rb, rtol=1e-6)
        np.testing.assert_array_equal(da, db)
        for i in np.flatnonzero(da):
            ends += 1
            np.testing.assert_array_equal(ia[i]["terminal_observation"],
                                          ib[i]["terminal_observation"])
            assert ia[i]["TimeLimit.truncated"] == ib[i].get("TimeLimit.truncated", False)
            assert ia[i]["episode"]["l"] == ib[i]["episode"]["l"]
            assert ia[i]["episode"]["r"] == pytest.approx(ib[i]["episode"]["r"], abs=1e-3)
    assert ends >= 2
    a.close()
    b.close()


def test_mav_training_runs_on_the_batched_env(tmp_path, monkeypatch):
    import yaml

    from mavsoccer.agents import vec_env
    from mavsoccer.agents.train import VEC_ENV_FACTORIES, train

    assert ENV_ID in VEC_ENV_FACTORIES
    built = []
    real = vec_env.make_batched_vec_env

    def spy(*args, **kwargs):
        built.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(vec_env, "make_batched_vec_env", spy)
    zoo = tmp_path / "ppo.yml"
    zoo.write_text(yaml.safe_dump({ENV_ID: {
        "policy": "MlpPolicy", "n_timesteps": 256, "n_envs": 2,
        "normalize": {"norm_obs": True, "norm_reward": True},
        "env_kwargs": {"time_limit_s": 5.0}, "n_steps": 64, "batch_size": 64, "n_epochs": 1,
        "policy_kwargs": "dict(net_arch=[16, 16])"}}))
    protocol = tmp_path / "protocol.yml"
    protocol.write_text(yaml.safe_dump({"ppo": {ENV_ID: {"eval_freq": 128, "eval_episodes": 1}}}))
    result = train(ENV_ID, "ppo", config_path=zoo, protocol_path=protocol,
                   runs_dir=tmp_path / "runs", progress=False)
    # The training envs and the validation env, both batched (seeds from the protocol).
    assert sorted(args[:2] for args in built) == [(ENV_ID, 1), (ENV_ID, 2)]
    assert result.checkpoint.is_file() and result.timesteps == 256
