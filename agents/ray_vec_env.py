"""An SB3 VecEnv whose sub-envs live in Ray actors, several per actor, on any node of a cluster.

Each actor holds an ordinary VecEnv — a ``DummyVecEnv`` of its share of the env factories, or
any VecEnv a factory builds (the 5v5 ``TeamVecEnv``) — and steps it where it lives; the learner
sends one message per actor and step, with the actions of all that actor's envs, and gets one
back with their observations, rewards, dones and infos. For 5v5 self-play a factory builds a
group of the run's games with its own opponent pool in each actor (``selfplay_games.py``), and
``apply`` hands every pool the learner's new snapshots. The actor's VecEnv does the auto-reset
and writes ``terminal_observation`` exactly as it would locally, so for the same seeds a
``RayVecEnv`` gives the very arrays a local ``DummyVecEnv`` gives (``seed(s)`` gives actor ``k``
the seeds ``s + offset_k + i`` that a local VecEnv would give its envs).

RLlib would carry remote envs too, but pins gymnasium 1.2 while this project is on 1.4, so the
trainer stays SB3 and Ray Core carries the envs (Ray docs, "Actors"). Ray is imported when a
``RayVecEnv`` is made, never by importing this module.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

__all__ = ["EnvHost", "RayVecEnv"]


class EnvHost:
    """What runs inside one actor: a VecEnv and the calls the learner makes on it."""

    def __init__(self, make_vec_env: Callable[[], VecEnv]) -> None:
        import mavsoccer.envs  # noqa: F401  (registers the env ids make_vec_env may name)
        from mavsoccer.agents.dispatch import pin_torch_threads

        pin_torch_threads()  # an opponent policy in the env must act as it would locally
        self.venv = make_vec_env()

    def spaces(self) -> tuple[Any, Any, int]:
        return self.venv.observation_space, self.venv.action_space, self.venv.num_envs

    def seed(self, seed: int | None) -> list:
        return self.venv.seed(seed)

    def set_options(self, options: Any) -> None:
        self.venv.set_options(options)

    def reset(self) -> tuple[Any, list[dict]]:
        obs = self.venv.reset()
        return obs, list(getattr(self.venv, "reset_infos", [{}] * self.venv.num_envs))

    def step(self, actions: np.ndarray) -> tuple:
        return self.venv.step(actions)

    def get_attr(self, name: str, indices: list[int]) -> list:
        return self.venv.get_attr(name, indices)

    def set_attr(self, name: str, value: Any, indices: list[int]) -> None:
        self.venv.set_attr(name, value, indices)

    def env_method(self, name: str, args: tuple, kwargs: dict, indices: list[int]) -> list:
        return self.venv.env_method(name, *args, indices=indices, **kwargs)

    def env_is_wrapped(self, wrapper_class: type, indices: list[int]) -> list[bool]:
        return self.venv.env_is_wrapped(wrapper_class, indices)

    def apply(self, function: Callable[[VecEnv], Any]) -> Any:
        return function(self.venv)

    def close(self) -> None:
        self.venv.close()


def _dummy(env_fns: Sequence[Callable[[], Any]]) -> Callable[[], VecEnv]:
    def make() -> VecEnv:
        from stable_baselines3.common.vec_env import DummyVecEnv

        return DummyVecEnv(list(env_fns))

    return make


def _concat(parts: list[Any]) -> Any:
    if isinstance(parts[0], dict):  # Dict observation spaces: one array per key
        return {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    return np.concatenate(parts)


class RayVecEnv(VecEnv):
    """``env_fns`` split over actors of ``envs_per_actor`` envs each (or ``vec_env_fns``: one
    actor per VecEnv factory). The signature fits SB3's ``make_vec_env(vec_env_cls=...,
    vec_env_kwargs={"envs_per_actor": 4})``.

    ``ray_address``: joins that cluster if Ray is not initialised yet (``None``: a local Ray).
    ``actor_options``: passed to ``ray.remote`` (e.g. ``{"num_cpus": 1}``, the default).
    ``seed_offsets``: ``seed(s)`` gives actor ``k`` the seed ``s + offset_k`` (its first row), as
    a local VecEnv seeds its envs; ``False`` gives every actor ``s`` itself, for VecEnvs that
    spread a seed over their rows on their own (the self-play games, ``selfplay_games.py``).
    """

    def __init__(self, env_fns: Sequence[Callable[[], Any]] | None = None,
                 envs_per_actor: int = 4, ray_address: str | None = None,
                 actor_options: dict[str, Any] | None = None,
                 vec_env_fns: Sequence[Callable[[], VecEnv]] | None = None,
                 seed_offsets: bool = True) -> None:
        import ray

        if (env_fns is None) == (vec_env_fns is None):
            raise ValueError("give either env_fns or vec_env_fns")
        if envs_per_actor < 1:
            raise ValueError(f"envs_per_actor must be >= 1, got {envs_per_actor}")
        if env_fns is not None:
            env_fns = list(env_fns)
            vec_env_fns = [_dummy(env_fns[i:i + envs_per_actor])
                           for i in range(0, len(env_fns), envs_per_actor)]
        if not vec_env_fns:
            raise ValueError("no envs")
        if not ray.is_initialized():
            ray.init(address=ray_address, log_to_driver=False,
                     **({} if ray_address else {"include_dashboard": False}))
        self._ray = ray
        options = {"num_cpus": 1} | dict(actor_options or {})
        wanted = options["num_cpus"] * len(vec_env_fns)
        available = ray.cluster_resources().get("CPU", 0.0)
        if wanted > available:
            import warnings

            # Ray queues actors it cannot place: without this, reset() would wait forever
            warnings.warn(f"{len(vec_env_fns)} actors of {options['num_cpus']} CPU need "
                          f"{wanted:g} CPUs, the cluster has {available:g}: pass more "
                          "envs_per_actor or actor_options={'num_cpus': ...}", stacklevel=2)
        host = ray.remote(**options)(EnvHost)
        self.actors = [host.remote(fn) for fn in vec_env_fns]
        spaces = ray.get([actor.spaces.remote() for actor in self.actors])
        self.sizes = [n for _, _, n in spaces]
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes)]).astype(int)
        super().__init__(int(self.offsets[-1]), spaces[0][0], spaces[0][1])
        self._pending: list | None = None
        self.seed_offsets = seed_offsets
        self.closed = False

    # -- the VecEnv API ------------------------------------------------------------------------
    def seed(self, seed: int | None = None) -> list:
        offsets = self.offsets[:-1] if self.seed_offsets else np.zeros(len(self.actors), int)
        calls = [actor.seed.remote(None if seed is None else seed + int(offset))
                 for actor, offset in zip(self.actors, offsets, strict=True)]
        return [s for part in self._ray.get(calls) for s in part]

    def set_options(self, options: Any = None) -> None:
        if isinstance(options, list):
            parts = [options[a:b] for a, b in zip(self.offsets[:-1], self.offsets[1:],
                                                  strict=True)]
        else:
            parts = [options] * len(self.actors)
        self._ray.get([actor.set_options.remote(p) for actor, p in zip(self.actors, parts,
                                                                       strict=True)])

    def reset(self) -> Any:
        results = self._ray.get([actor.reset.remote() for actor in self.actors])
        self.reset_infos = [info for _, infos in results for info in infos]
        return _concat([obs for obs, _ in results])

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions)
        self._pending = [actor.step.remote(actions[a:b]) for actor, a, b in
                         zip(self.actors, self.offsets[:-1], self.offsets[1:], strict=True)]

    def step_wait(self) -> tuple:
        if self._pending is None:
            raise RuntimeError("step_wait without step_async")
        results = self._ray.get(self._pending)
        self._pending = None
        obs = _concat([r[0] for r in results])
        rewards = np.concatenate([r[1] for r in results])
        dones = np.concatenate([r[2] for r in results])
        infos = [info for r in results for info in r[3]]
        return obs, rewards, dones, infos

    def apply(self, function: Callable[[VecEnv], Any]) -> list:
        """``function(venv)`` on every actor's VecEnv (picklable), e.g. to hand the self-play
        opponent pool inside each actor a new snapshot of the learner."""
        return self._ray.get([actor.apply.remote(function) for actor in self.actors])

    def close(self) -> None:
        if self.closed:
            return
        try:
            self._ray.get([actor.close.remote() for actor in self.actors])
        finally:
            for actor in self.actors:
                self._ray.kill(actor)
            self.closed = True

    def _by_actor(self, indices: Any) -> list[tuple[int, list[int]]]:
        grouped: dict[int, list[int]] = {}
        for i in self._get_indices(indices):
            k = int(np.searchsorted(self.offsets, i, side="right") - 1)
            grouped.setdefault(k, []).append(int(i - self.offsets[k]))
        return sorted(grouped.items())

    def get_attr(self, attr_name: str, indices: Any = None) -> list:
        calls = [self.actors[k].get_attr.remote(attr_name, local)
                 for k, local in self._by_actor(indices)]
        return [v for part in self._ray.get(calls) for v in part]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        self._ray.get([self.actors[k].set_attr.remote(attr_name, value, local)
                       for k, local in self._by_actor(indices)])

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> list:
        calls = [self.actors[k].env_method.remote(method_name, method_args, method_kwargs,
                                                  local)
                 for k, local in self._by_actor(indices)]
        return [v for part in self._ray.get(calls) for v in part]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        calls = [self.actors[k].env_is_wrapped.remote(wrapper_class, local)
                 for k, local in self._by_actor(indices)]
        return [v for part in self._ray.get(calls) for v in part]
