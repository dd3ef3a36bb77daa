"""Envs in Ray actors give the arrays local envs give for the same seeds, and SB3 learns on them
exactly as it does locally (the 5v5 self-play games in actors: test_selfplay_ray.py)."""

from __future__ import annotations

import numpy as np
import pytest

ray = pytest.importorskip("ray")

from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import mavsoccer.envs  # noqa: E402,F401  (registers the env ids)
from mavsoccer.agents.ray_vec_env import RayVecEnv  # noqa: E402

GOTO = "mavsoccer/OmniGoTo-v0"
SHORT = {"time_limit_s": 0.5}  # 15 steps: several auto-resets in a short test


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _rollout(venv, steps: int, seed: int = 0) -> list:
    rng = np.random.default_rng(seed)
    out = [venv.reset()]
    for _ in range(steps):
        actions = rng.uniform(-1, 1, size=(venv.num_envs, *venv.action_space.shape))
        obs, rewards, dones, infos = venv.step(actions.astype(np.float32))
        terminal = [info.get("terminal_observation") for info in infos]
        out.append((obs, rewards, dones, terminal))
    return out


def _same(a, b) -> None:
    assert len(a) == len(b)
    np.testing.assert_array_equal(a[0], b[0])
    for (o1, r1, d1, t1), (o2, r2, d2, t2) in zip(a[1:], b[1:], strict=True):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for x, y in zip(t1, t2, strict=True):
            assert (x is None) == (y is None)
            if x is not None:
                np.testing.assert_array_equal(x, y)


def test_ray_actors_step_exactly_like_a_dummy_vec_env(local_ray):
    local = make_vec_env(GOTO, n_envs=4, seed=7, env_kwargs=SHORT, vec_env_cls=DummyVecEnv)
    remote = make_vec_env(GOTO, n_envs=4, seed=7, env_kwargs=SHORT, vec_env_cls=RayVecEnv,
                          vec_env_kwargs={"envs_per_actor": 2})
    try:
        assert remote.num_envs == 4 and len(remote.actors) == 2
        a, b = _rollout(local, 20), _rollout(remote, 20)
        _same(a, b)
        assert any(d.any() for _, _, d, _ in a[1:])  # episodes ended and were reset
        assert remote.get_attr("frame_dt", [1, 3]) == local.get_attr("frame_dt", [1, 3])
        assert remote.env_method("episode_metrics", indices=[2]) == \
            local.env_method("episode_metrics", indices=[2])
    finally:
        local.close()
        remote.close()


@pytest.mark.slow  # a PPO update on top of actor start-up: about 90 s on a loaded 2-core machine
def test_sb3_learns_the_same_weights_on_ray_envs(local_ray):
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    params = []
    for cls, kwargs in ((DummyVecEnv, None), (RayVecEnv, {"envs_per_actor": 1})):
        venv = make_vec_env(GOTO, n_envs=2, seed=3, env_kwargs=SHORT, vec_env_cls=cls,
                            vec_env_kwargs=kwargs)
        model = PPO("MlpPolicy", venv, n_steps=16, batch_size=16, n_epochs=1, seed=3,
                    device="cpu")
        model.learn(32)
        params.append([p.detach().clone() for p in model.policy.parameters()])
        venv.close()
    for p, q in zip(*params, strict=True):
        assert torch.equal(p, q)
