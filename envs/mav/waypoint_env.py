"""``mavsoccer/MAVWaypoint-v0``: fly a waypoint mission seeing only the EKF's estimate."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mavsoccer.envs.mav.batch import FlightBatch
from mavsoccer.envs.mav.mission import Mission, MissionConfig, generate_mission
from mavsoccer.envs.mav.render import FlightHistory, draw_flight, figure_to_rgb
from mavsoccer.envs.mav.sensors import SensorParams
from mavsoccer.envs.mav.waypoint_batch import FAILURES, PHYSICS_HZ, WaypointBatch
from mavsoccer.envs.mav.wind import WIND_LEVELS
from mavsoccer.estimators.cd_ekf import wrap_angle
from mavsoccer.estimators.messages import ESTIMATE_FIELDS, Estimate
from mavsoccer.estimators.observer import OBSERVER_KINDS, ObserverConfig

__all__ = ["CONTROL_MODES", "PHYSICS_HZ", "CompiledFlightView", "MAVWaypointConfig",
           "MAVWaypointEnv"]

CONTROL_MODES = ("surfaces", "attitude", "course")


def _as_float(value: Any) -> float | None:
    """``float(value)`` for real numbers (not bools or strings), else None."""
    if isinstance(value, (bool, str)) or not isinstance(value, (int, float, np.number)):
        return None
    return float(value)


@dataclass(frozen=True)
class MAVWaypointConfig:
    """The env's configuration; the keyword arguments of ``MAVWaypointEnv`` map onto it."""

    control_mode: str = "attitude"
    estimator: str = "ekf"
    wind: str = "light"
    sensor_noise: float = 1.0  # scale on every noise σ of SensorParams
    agent_rate_hz: float = 10.0
    time_limit_s: float = 300.0  # 3000 steps at 10 Hz
    n_lookahead: int = 2  # waypoints in the observation (active and next)
    mission: MissionConfig = field(default_factory=MissionConfig)
    sensors: SensorParams = field(default_factory=SensorParams)
    observer: ObserverConfig = field(default_factory=ObserverConfig)
    # Action scaling (ours): surfaces ±45° (the autopilot's limit), commanded roll ±45°, pitch
    # ±25°, airspeed 25 ± 7 m/s, course ±180°, altitude 100 ± 60 m.
    delta_max: float = math.radians(45.0)
    phi_max: float = math.radians(45.0)
    theta_max: float = math.radians(25.0)
    Va_nominal: float = 25.0
    Va_range: float = 7.0
    h_nominal: float = 100.0
    h_range: float = 60.0
    # Reward (ours): progress per 100 m, bonus per waypoint, penalty for a crash or lost control.
    progress_scale: float = 100.0
    waypoint_bonus: float = 10.0
    crash_penalty: float = 50.0
    # Loss of control: the true state leaving this envelope ends the episode.
    phi_limit: float = math.radians(80.0)
    theta_limit: float = math.radians(60.0)
    Va_min: float = 12.0  # m/s; the Aerosonde cannot hold level flight near here (C_L > 2)
    Va_max: float = 45.0
    max_range: float = 3000.0  # m from the active leg

    def __post_init__(self) -> None:
        if self.control_mode not in CONTROL_MODES:
            raise ValueError(f"control_mode must be one of {CONTROL_MODES}, "
                             f"got {self.control_mode!r}")
        if self.estimator not in OBSERVER_KINDS:
            raise ValueError(f"estimator must be one of {OBSERVER_KINDS}, got {self.estimator!r}")
        if self.wind not in WIND_LEVELS:
            raise ValueError(f"wind must be one of {tuple(WIND_LEVELS)}, got {self.wind!r}")
        noise = _as_float(self.sensor_noise)
        if noise is None or not (math.isfinite(noise) and noise >= 0.0):
            raise ValueError(
                f"sensor_noise must be a finite number >= 0, got {self.sensor_noise!r}")
        rate = _as_float(self.agent_rate_hz)
        if rate is None or not (math.isfinite(rate) and 0.0 < rate <= PHYSICS_HZ
                                and abs(PHYSICS_HZ / rate - round(PHYSICS_HZ / rate)) < 1e-9):
            raise ValueError(f"agent_rate_hz must divide {PHYSICS_HZ:g} Hz (e.g. 10, 20, 50, 100), "
                             f"got {self.agent_rate_hz!r}")
        limit = _as_float(self.time_limit_s)
        if limit is None or not (math.isfinite(limit) and limit > 0.0):
            raise ValueError(f"time_limit_s must be a finite number > 0, got {self.time_limit_s!r}")
        if not (isinstance(self.n_lookahead, int) and self.n_lookahead >= 1):
            raise ValueError(f"n_lookahead must be an integer >= 1, got {self.n_lookahead!r}")


class MAVWaypointEnv(gym.Env):
    """Fly an Aerosonde through a seeded waypoint mission, seeing only the estimated state.

    The aircraft is a 6-DOF Aerosonde (RK4, 100 Hz) in steady wind and Dryden gusts. Its rate
    gyros, accelerometers, pressure sensors and 1 Hz GPS feed the estimator — by default the
    cascaded continuous-discrete EKFs of Beard (2007) — and everything the agent observes comes
    from that estimate. The agent acts at ``agent_rate_hz`` (10 Hz); in "attitude" and "course"
    mode the env's autopilot closes the inner loops at 100 Hz, also on the estimate.

    ## Action Space

    ``Box(-1, 1)``; values outside are clipped; a wrong shape or a non-finite value raises
    ValueError.

    | mode | dim | meaning (a ∈ [-1, 1]) |
    |---|---|---|
    | "surfaces" | 4 | δe, δa, δr = a·45°; throttle δt = (a + 1)/2 |
    | "attitude" (default) | 3 | roll command a·45°, pitch command a·25°, airspeed 25 + 7a m/s |
    | "course" | 3 | course command a·180°, altitude 100 + 60a m, airspeed 25 + 7a m/s |

    ## Observation Space

    ``Box(-10, 10, (9 + 4·n_lookahead + action_dim,), float32)`` built from the estimate only
    (from the truth only when estimator="truth"), values clipped into the bounds:

    | index | observation |
    |---|---|
    | 0, 1 | roll / π, pitch / (π/2) |
    | 2, 3, 4 | p, q, r / π (rad/s) |
    | 5, 6 | sin, cos of the course estimate |
    | 7 | (altitude − 100 m) / 50 m |
    | 8 | (airspeed − 25 m/s) / 10 m/s |
    | 9 + 4j … 12 + 4j | waypoint j (0 active, 1 next): forward, right distance / 500 m |
    | | (course frame), altitude difference / 50 m, 1 if it exists (else four zeros) |
    | then | the previous action |

    With the default n_lookahead = 2 the size is 17 + action dim (20 in "attitude" mode).

    ## Rewards

    Per step: (d_before − d_after) / 100 m, the decrease of the true 3-D distance to the active
    waypoint; +10 when a waypoint is reached (true horizontal distance ≤ 75 m and altitude
    within 15 m); −50 on a crash or loss of control.

    ## Starting State

    Trimmed wings-level flight at 25 m/s air-relative, 100 m up at the mission's start, heading
    drawn uniformly; the steady wind (speed and direction), the gusts, the sensor noise, the
    GPS bias and the mission (4–6 waypoints, legs 350–600 m, turns ≤ 80°, ±25 m a leg) are all
    drawn from the seed. ``reset(options={"mission": Mission(...)})`` flies a given mission.

    ## Episode End

    Terminated when the last waypoint is reached, on ground contact (true altitude ≤ 0), or on
    loss of control (true |roll| > 80°, |pitch| > 60°, airspeed outside 12–45 m/s, or more than
    3 km from the active leg). Truncated at ``time_limit_s`` (300 s). On the last step
    ``info["episode_metrics"]`` holds ``episode_metrics()``.

    ## Info

    ``truth``, ``estimate``, ``estimate_error`` (estimate − truth, angles wrapped): dicts of
    pn, pe, h, Va, alpha, beta, phi, theta, psi, p, q, r, Vg, chi, wn, we. ``mission``: the
    ``waypoints`` array, of fixed shape (max waypoints, 3 — north, east, altitude) whatever the
    mission so that vectorised envs can stack it, its first ``n_waypoints`` rows the mission
    and zeros after; ``start``, ``active_index``, ``reached``, ``capture_radius``,
    ``turn_radius``. A guidance law may use ``estimate`` and ``mission``; ``truth`` is for
    analysis only. Every info is built fresh: keeping one is safe.

    ## Arguments

    ``control_mode`` ("surfaces" | "attitude" | "course"), ``estimator`` ("ekf" | "lpf" |
    "truth"), ``wind`` ("none" | "light" | "moderate"), ``sensor_noise`` (scale ≥ 0),
    ``agent_rate_hz`` (divides 100), ``time_limit_s``, ``render_mode`` ("rgb_array" | "human"),
    and ``config=MAVWaypointConfig(...)`` for everything else (keyword arguments given override
    its fields). Defaults: "attitude", "ekf", "light", 1.0, 10 Hz, 300 s. Bad values raise
    ValueError. ``engine``: "compiled" (default; the numba loop of ``batch.py``) or
    "reference" (the pure-Python ``FlightSim``, the same flight to rounding, about 15 times
    slower; its ``env.sim`` takes shadow observers).

    ``gym.make_vec("mavsoccer/MAVWaypoint-v0", num_envs=N)`` builds ``MAVWaypointVectorEnv``
    (``vector_env.py``): N of these flown as arrays, the same flights for the same seeds.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        control_mode: str | None = None,
        estimator: str | None = None,
        wind: str | None = None,
        sensor_noise: float | None = None,
        agent_rate_hz: float | None = None,
        time_limit_s: float | None = None,
        render_mode: str | None = None,
        config: MAVWaypointConfig | None = None,
        engine: str = "compiled",
    ) -> None:
        # Keyword arguments given override the matching fields of ``config`` (or the defaults).
        given = {"control_mode": control_mode, "estimator": estimator, "wind": wind,
                 "sensor_noise": sensor_noise, "agent_rate_hz": agent_rate_hz,
                 "time_limit_s": time_limit_s}
        config = replace(config or MAVWaypointConfig(),
                         **{k: v for k, v in given.items() if v is not None})
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, "
                             f"got {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.engine = engine
        self._batch = batch = WaypointBatch(1, config, engine)
        self.sim = batch.sims[0] if batch.sims is not None else CompiledFlightView(batch.flight)
        self.substeps = batch.substeps
        self.agent_dt = batch.agent_dt
        self.max_steps = batch.max_steps
        self.action_dim = batch.action_dim
        self.action_space = spaces.Box(-1.0, 1.0, (self.action_dim,), dtype=np.float32)
        self.obs_dim = batch.obs_dim
        self.observation_space = spaces.Box(-10.0, 10.0, (self.obs_dim,), dtype=np.float32)
        self.history = FlightHistory()
        self._fig = None
        self.mission: Mission | None = None

    # --- pickling: the compiled batch holds numba dispatchers' arguments only (arrays and
    # tuples), so the default state pickles; matplotlib's figure does not and is dropped.

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_fig"] = None
        state.pop("_ax", None)
        state.pop("_img", None)
        return state

    # --- gym API ---------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        mission = (options or {}).get("mission")
        if mission is None:
            mission = generate_mission(rng, self.config.mission)
        elif not isinstance(mission, Mission):
            raise ValueError(f"options['mission'] must be a Mission, got {type(mission).__name__}")
        self.mission = mission
        self._path = mission.path
        self._batch.reset_one(0, rng, mission)
        self._metrics: dict[str, float] | None = None
        self.history.clear()
        self._record()
        return self._batch.obs[0].copy(), self._info()

    def step(self, action):
        if self.mission is None:
            raise RuntimeError("call reset() before step()")
        a = self._check_action(action)
        b = self._batch
        b.step(a[None, :])
        terminated, truncated = bool(b.terminated[0]), bool(b.truncated[0])
        self._record()
        info = self._info()
        if terminated or truncated:
            self._metrics = b.metrics(0)
            info["episode_metrics"] = dict(self._metrics)
        if self.render_mode == "human":
            self.render()
        return b.obs[0].copy(), float(b.reward[0]), terminated, truncated, info

    # --- the task's state, read from the batch -----------------------------------------------

    @property
    def active(self) -> int:
        """Index of the active waypoint."""
        return int(self._batch.active[0])

    @property
    def steps(self) -> int:
        return int(self._batch.steps[0])

    @property
    def prev_action(self) -> np.ndarray:
        return self._batch.prev_action[0].copy()

    @property
    def _completed(self) -> bool:
        return bool(self._batch.completed[0])

    @property
    def _failure(self) -> str:
        return FAILURES[int(self._batch.failure[0])]

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; "
                            "pass render_mode='rgb_array' or 'human' to the constructor")
            return None
        if self.mission is None:
            raise RuntimeError("call reset() before render()")
        title = f"MAVWaypoint — {self.config.estimator}, t = {self.sim.t:.1f} s"
        fig = draw_flight(self.history, self._path, self.active, title=title)
        if self.render_mode == "rgb_array":
            return figure_to_rgb(fig)
        import matplotlib.pyplot as plt

        rgb = figure_to_rgb(fig)
        if self._fig is None:
            self._fig = plt.figure(figsize=(9, 6))
            self._ax = self._fig.add_axes((0, 0, 1, 1))
            self._ax.axis("off")
            self._img = self._ax.imshow(rgb)
        else:
            self._img.set_data(rgb)
        plt.pause(1.0 / self.metadata["render_fps"])
        return None

    def close(self) -> None:
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = None

    # --- metrics -----------------------------------------------------------------------------

    def episode_metrics(self) -> dict[str, float]:
        """Metrics of the episode that just ended (or of the one in progress)."""
        if self._metrics is not None:
            return dict(self._metrics)
        if self.mission is None:
            raise RuntimeError("call reset() before episode_metrics()")
        return self._batch.metrics(0)

    # --- helpers -----------------------------------------------------------------------------

    def _check_action(self, action) -> np.ndarray:
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as err:
            raise ValueError(f"MAVWaypointEnv ({self.config.control_mode} mode) expects an action "
                             f"of shape ({self.action_dim},), got {action!r}") from err
        if a.shape != (self.action_dim,):
            raise ValueError(f"MAVWaypointEnv ({self.config.control_mode} mode) expects an action "
                             f"of shape ({self.action_dim},), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"MAVWaypointEnv expects a finite action of shape "
                             f"({self.action_dim},), got {a.tolist()}")
        return a

    def _record(self) -> None:
        f = self._batch.flight
        self.history.append_rows(float(f.t[0]), f.truth[0], f.est[0])

    def _info(self) -> dict[str, Any]:
        """Fresh objects every call: a caller may keep an info (Gymnasium's passive checker
        asks that consecutive infos share nothing)."""
        b = self._batch
        f = b.flight
        truth, est = f.truth[0].tolist(), f.est[0].tolist()
        t = dict(zip(ESTIMATE_FIELDS, truth, strict=True))
        e = dict(zip(ESTIMATE_FIELDS, est, strict=True))
        err = {k: e[k] - t[k] for k in ESTIMATE_FIELDS}
        for k in ("phi", "theta", "psi", "chi"):
            err[k] = wrap_angle(err[k])
        m = self.mission
        active = int(b.active[0])
        return {
            "truth": t,
            "estimate": e,
            "estimate_error": err,
            "mission": {
                # Fixed shape (max waypoints, 3) whatever the mission, so that vectorised
                # envs can stack infos; rows past ``n_waypoints`` are zeros.
                "waypoints": b.wps[0].copy(),
                "n_waypoints": int(b.n_wp[0]),
                "start": np.array(m.start, dtype=float),
                "start_heading": m.start_heading,
                "active_index": active,
                "reached": active + (1 if b.completed[0] else 0),
                "capture_radius": self.config.mission.capture_radius,
                "turn_radius": self.config.mission.turn_radius,
            },
            "t": float(f.t[0]),
            "failure": FAILURES[int(b.failure[0])],
        }


class CompiledFlightView:
    """The compiled flight of aircraft ``i`` in ``FlightSim``'s terms (state, truth, estimate,
    t, observer covariances), for analysis and tests."""

    def __init__(self, flight: FlightBatch, i: int = 0) -> None:
        self._f = flight
        self._i = i

    @property
    def state(self) -> list[float]:
        return self._f.x[self._i].tolist()

    @property
    def truth(self) -> Estimate:
        return self._f.truth_of(self._i)

    @property
    def estimate(self) -> Estimate:
        return self._f.estimate_of(self._i)

    @property
    def t(self) -> float:
        return float(self._f.t[self._i])

    @property
    def covariances(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        return self._f.covariances_of(self._i)
