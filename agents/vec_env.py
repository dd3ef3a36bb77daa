"""Stable-Baselines3 on a batched Gymnasium ``VectorEnv`` (``MAVWaypoint-v0``'s N aircraft).

SB3's ``VecEnv`` resets an env inside the step that ends it and hands back the last
observation in ``infos[i]["terminal_observation"]``, with ``infos[i]["TimeLimit.truncated"]``
on a time limit so that PPO bootstraps there. ``GymVectorToSB3`` runs the vector env in
Gymnasium's SAME_STEP autoreset mode, which is exactly that, and turns Gymnasium's dict of
arrays into SB3's list of dicts. Seeding follows ``make_vec_env``: ``seed(s)`` then ``reset()``
seeds env i with s + i, so a batched run draws the same missions as one on ``DummyVecEnv``.

``make_batched_vec_env`` is what ``mavsoccer train`` builds when an env id has a vector entry
point (``mavsoccer.envs.VECTOR_ENTRY_POINTS``), wrapped in ``VecMonitor`` for the episode
statistics that ``make_vec_env``'s per-env ``Monitor`` would give.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

__all__ = ["GymVectorToSB3", "has_vector_entry_point", "make_batched_vec_env"]


def has_vector_entry_point(env_id: str) -> bool:
    """True when ``gym.make_vec(env_id, vectorization_mode="vector_entry_point")`` works."""
    from mavsoccer.envs import VECTOR_ENTRY_POINTS

    return env_id in VECTOR_ENTRY_POINTS


class GymVectorToSB3(VecEnv):
    """An SB3 ``VecEnv`` over a Gymnasium vector env in SAME_STEP autoreset mode."""

    def __init__(self, venv: Any) -> None:
        from gymnasium.vector import AutoresetMode

        if venv.metadata.get("autoreset_mode") is not AutoresetMode.SAME_STEP:
            raise ValueError("GymVectorToSB3 needs a vector env in SAME_STEP autoreset mode")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space,
                         venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds = list(self._seeds)
        seed = None if all(s is None for s in seeds) else seeds
        obs, _ = self.venv.reset(seed=seed)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, reward, terminated, truncated, infos = self.venv.step(self._actions)
        done = terminated | truncated
        out: list[dict[str, Any]] = []
        final = infos.get("final_obs")
        for i in range(self.num_envs):
            info: dict[str, Any] = {}
            if done[i]:
                info["terminal_observation"] = final[i].copy()
                info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                metrics = infos.get("final_info", {}).get("episode_metrics")
                if metrics is not None:
                    info["episode_metrics"] = {k: float(v[i]) for k, v in metrics.items()
                                               if not k.startswith("_")}
            out.append(info)
        return obs, reward.astype(np.float32), done, out

    def close(self) -> None:
        self.venv.close()

    # The attribute API of SB3's VecEnv, answered by the vector env for every index.

    def _indices(self, indices: Any) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None,
                   **kwargs: Any) -> list[Any]:
        method = getattr(self.venv, method_name)
        return [method(*args, **kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs


def make_batched_vec_env(env_id: str, n_envs: int, seed: int | None = None,
                         env_kwargs: dict[str, Any] | None = None) -> Any:
    """The SB3 ``VecEnv`` of ``env_id``'s batched implementation, in ``VecMonitor``."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import VecMonitor

    import mavsoccer.envs  # noqa: F401  (registers the ids)

    venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                        autoreset_mode="SameStep", **(env_kwargs or {}))
    vec = GymVectorToSB3(venv)
    if seed is not None:
        vec.seed(seed)
    return VecMonitor(vec)
