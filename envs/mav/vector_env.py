"""``gym.make_vec("mavsoccer/MAVWaypoint-v0", num_envs=N)``: N aircraft flown as arrays.

A Gymnasium ``VectorEnv`` on a ``WaypointBatch`` of N tasks: sub-env i is ``MAVWaypointEnv``
with the same keyword arguments — the same missions, wind, sensors, estimator, reward and
observations for the same seeds (``reset(seed=s)`` seeds sub-env i with s + i, as Gymnasium's
``SyncVectorEnv`` does; tests/envs/mav/test_vector_env.py checks a batch against N single envs).

Autoreset follows Gymnasium 1.x (``metadata["autoreset_mode"]``): by default NEXT_STEP — the
step that ends an episode returns its last observation; the next ``step`` resets that sub-env
(its action ignored) and returns the first observation with reward 0 and
terminated = truncated = False. ``autoreset_mode="SameStep"`` resets within the ending step and
puts the last observation in ``infos["final_obs"]`` (and ``infos["final_info"]``), as the SB3
adapter (``mavsoccer.agents.vec_env``) needs.

Infos are Gymnasium's vector layout, every array fresh each step: ``t``, ``active_index``,
``reached``, ``n_waypoints`` and ``failure`` (strings) for every sub-env, and
``episode_metrics`` (a dict of arrays, masked by ``_episode_metrics``) where an episode ended.
The per-aircraft truth and estimate dicts of the single env are left out to keep the batch
fast; ``truth`` and ``estimate`` arrays (N, 16) in ``Estimate`` field order are on the env.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from mavsoccer.envs.mav.mission import generate_mission
from mavsoccer.envs.mav.waypoint_batch import FAILURES, WaypointBatch
from mavsoccer.envs.mav.waypoint_env import MAVWaypointConfig

__all__ = ["MAVWaypointVectorEnv"]

_METRIC_KEYS = ("completed", "time_s", "cross_track_m", "roll_rms_deg", "pitch_rms_deg",
                "course_rms_deg", "position_rms_m", "waypoints_reached", "failed")


class MAVWaypointVectorEnv(VectorEnv):
    """``num_envs`` MAVWaypoint tasks stepped together; keyword arguments as ``MAVWaypointEnv``."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        control_mode: str | None = None,
        estimator: str | None = None,
        wind: str | None = None,
        sensor_noise: float | None = None,
        agent_rate_hz: float | None = None,
        time_limit_s: float | None = None,
        config: MAVWaypointConfig | None = None,
        engine: str = "compiled",
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
    ) -> None:
        if not (isinstance(num_envs, (int, np.integer)) and not isinstance(num_envs, bool)
                and num_envs >= 1):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("MAVWaypointVectorEnv does not render; use MAVWaypointEnv")
        mode = AutoresetMode(autoreset_mode)
        if mode is AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode must be NextStep or SameStep")
        given = {"control_mode": control_mode, "estimator": estimator, "wind": wind,
                 "sensor_noise": sensor_noise, "agent_rate_hz": agent_rate_hz,
                 "time_limit_s": time_limit_s}
        self.config = cfg = replace(config or MAVWaypointConfig(),
                                    **{k: v for k, v in given.items() if v is not None})
        self.num_envs = n = int(num_envs)
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        self.render_mode = None
        self._batch = batch = WaypointBatch(n, cfg, engine)
        self.agent_dt = batch.agent_dt
        self.substeps = batch.substeps
        self.single_action_space = spaces.Box(-1.0, 1.0, (batch.action_dim,), dtype=np.float32)
        self.single_observation_space = spaces.Box(-10.0, 10.0, (batch.obs_dim,),
                                                   dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._needs_reset = np.zeros(n, dtype=np.bool_)
        self._started = False

    # --- views -----------------------------------------------------------------------------

    @property
    def truth(self) -> np.ndarray:
        """(N, 16) true states, ``Estimate`` field order (a copy)."""
        return self._batch.flight.truth.copy()

    @property
    def estimate(self) -> np.ndarray:
        """(N, 16) estimates, ``Estimate`` field order (a copy)."""
        return self._batch.flight.est.copy()

    def episode_metrics(self, i: int) -> dict[str, float]:
        """``MAVWaypointEnv.episode_metrics`` of sub-env ``i``."""
        return self._batch.metrics(i)

    # --- Gymnasium API -----------------------------------------------------------------------

    def _reset_one(self, i: int, seed: int | None) -> None:
        if seed is not None or self._rngs[i] is None:
            # What gym.Env.reset(seed=...) does for a single env.
            self._rngs[i], _ = seeding.np_random(seed)
        rng = self._rngs[i]
        self._batch.reset_one(i, rng, generate_mission(rng, self.config.mission))

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None):
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"reset(seed=...) needs {n} seeds, got {len(seeds)}")
        mask = (options or {}).get("reset_mask")
        mask = np.ones(n, dtype=np.bool_) if mask is None else np.asarray(mask, dtype=np.bool_)
        if mask.shape != (n,):
            raise ValueError(f"options['reset_mask'] must have shape ({n},), got {mask.shape}")
        if (options or {}).get("mission") is not None:
            raise ValueError("MAVWaypointVectorEnv draws its missions; options['mission'] is "
                             "for MAVWaypointEnv")
        for i in np.flatnonzero(mask):
            self._reset_one(int(i), seeds[i])
            self._needs_reset[i] = False
        self._started = True
        return self._batch.obs.copy(), self._infos(None)

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        b = self._batch
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, b.action_dim):
            raise ValueError(f"MAVWaypointVectorEnv expects actions of shape "
                             f"({self.num_envs}, {b.action_dim}), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("MAVWaypointVectorEnv expects finite actions")
        resetting = self._needs_reset.copy()
        stepping = ~resetting
        b.step(a, stepping)
        done = stepping & (b.terminated | b.truncated)
        reward = np.where(stepping, b.reward, 0.0)
        terminated = stepping & b.terminated
        truncated = stepping & b.truncated
        if self.autoreset_mode is AutoresetMode.NEXT_STEP:
            for i in np.flatnonzero(resetting):
                self._reset_one(int(i), None)
            self._needs_reset = done
            infos = self._infos(done)
            obs = b.obs.copy()
        else:
            infos = self._infos(done)
            if done.any():
                final_obs = np.where(done[:, None], b.obs, 0.0).astype(np.float32)
                final_info = infos
                for i in np.flatnonzero(done):
                    self._reset_one(int(i), None)
                # The reset sub-envs' first infos; the ending step's in final_info.
                infos = self._infos(None)
                infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
                infos["final_info"], infos["_final_info"] = final_info, done.copy()
            obs = b.obs.copy()
        return obs, reward, terminated, truncated, infos

    def _infos(self, done: np.ndarray | None) -> dict[str, Any]:
        b = self._batch
        n = self.num_envs
        every = np.ones(n, dtype=np.bool_)
        infos: dict[str, Any] = {
            "t": b.flight.t.copy(), "_t": every.copy(),
            "active_index": b.active.copy(), "_active_index": every.copy(),
            "reached": b.active + b.completed, "_reached": every.copy(),
            "n_waypoints": b.n_wp.copy(), "_n_waypoints": every.copy(),
            "failure": np.array([FAILURES[f] for f in b.failure], dtype=object),
            "_failure": every.copy(),
        }
        if done is not None and done.any():
            metrics = {k: np.zeros(n) for k in _METRIC_KEYS}
            for i in np.flatnonzero(done):
                for k, v in b.metrics(int(i)).items():
                    metrics[k][i] = v
            for k in _METRIC_KEYS:
                metrics[f"_{k}"] = done.copy()
            infos["episode_metrics"] = metrics
            infos["_episode_metrics"] = done.copy()
        return infos

    def close_extras(self, **kwargs: Any) -> None:
        return None
