"""The waypoint task for N aircraft at once: actions to commands, reward, waypoint capture,
failure, metrics and the estimate-only observation, compiled; the flights in a ``FlightBatch``.

``MAVWaypointEnv`` is this with N = 1 and ``MAVWaypointVectorEnv`` with N = num_envs, so that a
batch and N single envs fly the same missions with the same reward for the same seeds. The
task's definition (reward, observation layout, episode end) is documented on
``MAVWaypointEnv``. ``engine="reference"`` flies each aircraft with the pure-Python
``FlightSim`` instead of the compiled loop (the tests compare the two).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from mavsoccer.envs.mav.batch import FlightBatch
from mavsoccer.envs.mav.flight import FlightConfig, FlightSim
from mavsoccer.envs.mav.mission import Mission
from mavsoccer.estimators.messages import ESTIMATE_FIELDS

__all__ = ["ENGINES", "FAILURES", "PHYSICS_HZ", "WaypointBatch"]

PHYSICS_HZ = 100.0  # mavsim ts_simulation = 0.01 s
ENGINES = ("compiled", "reference")
FAILURES = ("", "non-finite state", "ground contact", "attitude out of envelope",
            "airspeed out of envelope", "left the mission area")
MODES = ("surfaces", "attitude", "course")

TaskConsts = namedtuple("TaskConsts", [
    "mode", "delta_max", "phi_max", "theta_max", "Va_nominal", "Va_range", "h_nominal",
    "h_range", "progress_scale", "waypoint_bonus", "crash_penalty", "phi_limit", "theta_limit",
    "Va_min", "Va_max", "max_range", "capture_radius", "capture_altitude", "n_lookahead",
    "max_steps",
])


@numba.njit(cache=True, nogil=True)
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True, nogil=True)
def _commands(a, T, out):
    """The env's action scaling: surfaces, (roll, pitch, airspeed) or (course, altitude,
    airspeed) commands from an action in [-1, 1]."""
    if T.mode == 0:
        dm = T.delta_max
        out[0], out[1], out[2] = a[0] * dm, a[1] * dm, a[2] * dm
        out[3] = 0.5 * (a[3] + 1)
    elif T.mode == 1:
        out[0], out[1] = a[0] * T.phi_max, a[1] * T.theta_max
        out[2] = T.Va_nominal + T.Va_range * a[2]
    else:
        out[0] = math.pi * a[0]
        out[1] = T.h_nominal + T.h_range * a[1]
        out[2] = T.Va_nominal + T.Va_range * a[2]


@numba.njit(cache=True, nogil=True)
def _segment_distance(pn, pe, a0, a1, b0, b1):
    """Horizontal distance of (pn, pe) from the segment a -> b (mission.segment_distance)."""
    dn, de = b0 - a0, b1 - a1
    length2 = dn * dn + de * de
    s = 0.0 if length2 == 0.0 else ((pn - a0) * dn + (pe - a1) * de) / length2
    s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
    return math.hypot(pn - a0 - s * dn, pe - a1 - s * de)


@numba.njit(cache=True, nogil=True)
def _distance(tr, wp):
    return math.sqrt((tr[0] - wp[0]) ** 2 + (tr[1] - wp[1]) ** 2 + (tr[2] - wp[2]) ** 2)


@numba.njit(cache=True, nogil=True)
def _leg(i, active, start, wps):
    """The active leg's ends: the start or the previous waypoint, and the active waypoint."""
    a = start[i] if active[i] == 0 else wps[i, active[i] - 1]
    return a, wps[i, active[i]]


@numba.njit(cache=True, nogil=True)
def _observe(i, est, wps, n_wp, active, completed, prev_action, T, out):
    """The observation of ``MAVWaypointEnv`` from the estimate row ``est``."""
    chi = est[13]
    c, s = math.cos(chi), math.sin(chi)
    v = np.zeros(out.shape[0])
    v[0], v[1] = est[6] / math.pi, est[7] / (0.5 * math.pi)
    v[2], v[3], v[4] = est[9] / math.pi, est[10] / math.pi, est[11] / math.pi
    v[5], v[6] = s, c
    v[7], v[8] = (est[2] - 100.0) / 50.0, (est[3] - 25.0) / 10.0
    for j in range(T.n_lookahead):
        k = active[i] + j
        b = 9 + 4 * j
        if k < n_wp[i] and not completed[i]:
            dn, de = wps[i, k, 0] - est[0], wps[i, k, 1] - est[1]
            v[b] = (c * dn + s * de) / 500.0
            v[b + 1] = (-s * dn + c * de) / 500.0
            v[b + 2] = (wps[i, k, 2] - est[2]) / 50.0
            v[b + 3] = 1.0
    b = 9 + 4 * T.n_lookahead
    for j in range(prev_action.shape[1]):
        v[b + j] = prev_action[i, j]
    for j in range(out.shape[0]):
        o = np.float32(v[j])
        if math.isnan(o):
            o = np.float32(0.0)
        out[j] = min(max(o, np.float32(-10.0)), np.float32(10.0))


@numba.njit(cache=True, nogil=True)
def _score(mask, x, truth, est, wps, n_wp, start, active, completed, failure, steps, d_active,
           msum, mcount, prev_action, T, reward, terminated, truncated, obs):
    """After the flight: reward, capture, failure, episode end, metrics and observation."""
    for i in range(x.shape[0]):
        if not mask[i]:
            continue
        tr = truth[i]
        steps[i] += 1
        d = _distance(tr, wps[i, active[i]])
        r = (d_active[i] - d) / T.progress_scale
        wp = wps[i, active[i]]
        if (math.hypot(tr[0] - wp[0], tr[1] - wp[1]) <= T.capture_radius
                and abs(tr[2] - wp[2]) <= T.capture_altitude):
            r += T.waypoint_bonus
            active[i] += 1
            if active[i] >= n_wp[i]:
                completed[i] = True
                active[i] = n_wp[i] - 1
            d = _distance(tr, wps[i, active[i]])
        d_active[i] = d
        a, b = _leg(i, active, start, wps)
        f = 0
        for j in range(13):
            if not math.isfinite(x[i, j]):
                f = 1
        if f == 0:
            if tr[2] <= 0.0:
                f = 2
            elif abs(tr[6]) > T.phi_limit or abs(tr[7]) > T.theta_limit:
                f = 3
            elif not T.Va_min <= tr[3] <= T.Va_max:
                f = 4
            elif _segment_distance(tr[0], tr[1], a[0], a[1], b[0], b[1]) > T.max_range:
                f = 5
        failure[i] = f
        if f:
            r -= T.crash_penalty
        terminated[i] = completed[i] or f != 0
        truncated[i] = not terminated[i] and steps[i] >= T.max_steps
        e = est[i]
        msum[i, 0] += _segment_distance(tr[0], tr[1], a[0], a[1], b[0], b[1])
        msum[i, 1] += (e[6] - tr[6]) ** 2
        msum[i, 2] += (e[7] - tr[7]) ** 2
        msum[i, 3] += _wrap(e[13] - tr[13]) ** 2
        msum[i, 4] += (e[0] - tr[0]) ** 2 + (e[1] - tr[1]) ** 2
        mcount[i] += 1
        reward[i] = r if math.isfinite(r) else -T.crash_penalty
        _observe(i, e, wps, n_wp, active, completed, prev_action, T, obs[i])


@numba.njit(cache=True, nogil=True)
def _prepare(mask, actions, prev_action, commands, T):
    """Clip the actions into [-1, 1] (kept as float32, the previous action of the observation)
    and scale them to commands."""
    a = np.empty(actions.shape[1])
    for i in range(actions.shape[0]):
        if not mask[i]:
            continue
        for j in range(actions.shape[1]):
            prev_action[i, j] = np.float32(min(max(actions[i, j], -1.0), 1.0))
            a[j] = prev_action[i, j]
        _commands(a, T, commands[i])


class WaypointBatch:
    """N waypoint tasks; ``config`` is a ``MAVWaypointConfig``."""

    def __init__(self, n: int, config, engine: str = "compiled") -> None:
        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
        self.n = n
        self.config = cfg = config
        self.engine = engine
        self.substeps = round(PHYSICS_HZ / float(cfg.agent_rate_hz))
        self.agent_dt = self.substeps / PHYSICS_HZ
        self.max_steps = math.ceil(float(cfg.time_limit_s) / self.agent_dt - 1e-9)
        self.action_dim = 4 if cfg.control_mode == "surfaces" else 3
        self.obs_dim = 9 + 4 * cfg.n_lookahead + self.action_dim
        self.mode = MODES.index(cfg.control_mode)
        flight = FlightConfig(
            dt=1.0 / PHYSICS_HZ, Va0=cfg.Va_nominal, wind=cfg.wind, sensors=cfg.sensors,
            noise_scale=float(cfg.sensor_noise), estimator=cfg.estimator,
            observer=cfg.observer, noise_block=self.substeps)
        self.flight = FlightBatch(n, flight)
        self.sims = [FlightSim(flight) for _ in range(n)] if engine == "reference" else None
        m = cfg.mission
        self.T = TaskConsts(
            self.mode, cfg.delta_max, cfg.phi_max, cfg.theta_max, cfg.Va_nominal, cfg.Va_range,
            cfg.h_nominal, cfg.h_range, cfg.progress_scale, cfg.waypoint_bonus,
            cfg.crash_penalty, cfg.phi_limit, cfg.theta_limit, cfg.Va_min, cfg.Va_max,
            cfg.max_range, m.capture_radius, m.capture_altitude, int(cfg.n_lookahead),
            int(self.max_steps))
        self._allocate_missions(m.n_waypoints[1])
        self.start = np.zeros((n, 3))
        self.missions: list[Mission | None] = [None] * n
        self.active = np.zeros(n, dtype=np.int64)
        self.completed = np.zeros(n, dtype=np.bool_)
        self.failure = np.zeros(n, dtype=np.int64)
        self.steps = np.zeros(n, dtype=np.int64)
        self.d_active = np.zeros(n)
        self.msum = np.zeros((n, 5))
        self.mcount = np.zeros(n, dtype=np.int64)
        self.prev_action = np.zeros((n, self.action_dim), dtype=np.float32)
        self.commands = np.zeros((n, 4))
        self.obs = np.zeros((n, self.obs_dim), dtype=np.float32)
        self.reward = np.zeros(n)
        self.terminated = np.zeros(n, dtype=np.bool_)
        self.truncated = np.zeros(n, dtype=np.bool_)
        self._all = np.ones(n, dtype=np.bool_)

    def _allocate_missions(self, width: int) -> None:
        old = getattr(self, "wps", None)
        self.wps = np.zeros((self.n, width, 3))
        if old is not None:
            self.wps[:, :old.shape[1]] = old
        else:
            self.n_wp = np.zeros(self.n, dtype=np.int64)

    # --- reset -------------------------------------------------------------------------

    def reset_one(self, i: int, rng: np.random.Generator, mission: Mission) -> None:
        """Start task ``i`` on ``mission`` (the generator has drawn it already)."""
        k = len(mission.waypoints)
        if k > self.wps.shape[1]:
            self._allocate_missions(k)
        self.missions[i] = mission
        self.wps[i] = 0.0
        self.wps[i, :k] = mission.waypoints
        self.n_wp[i] = k
        self.start[i] = mission.start
        s = mission.start
        if self.sims is not None:
            sim = self.sims[i]
            sim.reset(rng, s[0], s[1], s[2], mission.start_heading)
            self._copy_from_sim(i)
        else:
            self.flight.reset_one(i, rng, s[0], s[1], s[2], mission.start_heading)
        self.active[i] = 0
        self.completed[i] = False
        self.failure[i] = 0
        self.steps[i] = 0
        self.msum[i] = 0.0
        self.mcount[i] = 0
        self.prev_action[i] = 0.0
        self.terminated[i] = self.truncated[i] = False
        self.d_active[i] = _distance(self.flight.truth[i], self.wps[i, 0])
        _observe(i, self.flight.est[i], self.wps, self.n_wp, self.active, self.completed,
                 self.prev_action, self.T, self.obs[i])

    def _copy_from_sim(self, i: int) -> None:
        sim, f = self.sims[i], self.flight
        f.x[i] = sim.state
        f.wind[i] = sim.wind
        f.t[i] = sim.t
        f.truth[i] = [getattr(sim.truth, k) for k in ESTIMATE_FIELDS]
        f.est[i] = [getattr(sim.estimate, k) for k in ESTIMATE_FIELDS]

    # --- step --------------------------------------------------------------------------

    def step(self, actions: np.ndarray, mask: np.ndarray | None = None) -> None:
        """One agent step of the tasks in ``mask`` with ``actions`` (n, action_dim), finite;
        results in ``obs``, ``reward``, ``terminated``, ``truncated``."""
        mask = self._all if mask is None else mask
        _prepare(mask, actions, self.prev_action, self.commands, self.T)
        if self.sims is None:
            self.flight.fly(self.mode, self.commands, self.substeps, mask)
        else:
            self._fly_reference(mask)
        f = self.flight
        _score(mask, f.x, f.truth, f.est, self.wps, self.n_wp, self.start, self.active,
               self.completed, self.failure, self.steps, self.d_active, self.msum, self.mcount,
               self.prev_action, self.T, self.reward, self.terminated, self.truncated, self.obs)

    def _fly_reference(self, mask: np.ndarray) -> None:
        for i in np.flatnonzero(mask):
            sim = self.sims[i]
            c = tuple(float(v) for v in self.commands[i])
            for _ in range(self.substeps):
                if self.mode == 0:
                    sim.step(c)
                elif self.mode == 1:
                    sim.step_attitude(c[0], c[1], c[2])
                else:
                    sim.step_course(c[0], c[1], c[2])
                if sim.state[2] >= 0.0:
                    break
            self._copy_from_sim(i)

    # --- metrics -----------------------------------------------------------------------

    def metrics(self, i: int) -> dict[str, float]:
        """``MAVWaypointEnv.episode_metrics`` of task ``i``."""
        n = int(self.mcount[i])
        s = self.msum[i]
        nan = float("nan")
        completed = bool(self.completed[i])
        return {
            "completed": 1.0 if completed else 0.0,
            "time_s": float(self.steps[i] * self.agent_dt),
            "cross_track_m": float(s[0] / n) if n else nan,
            "roll_rms_deg": math.degrees(math.sqrt(s[1] / n)) if n else nan,
            "pitch_rms_deg": math.degrees(math.sqrt(s[2] / n)) if n else nan,
            "course_rms_deg": math.degrees(math.sqrt(s[3] / n)) if n else nan,
            "position_rms_m": math.sqrt(s[4] / n) if n else nan,
            "waypoints_reached": float(self.active[i] + (1 if completed else 0)),
            "failed": 1.0 if self.failure[i] else 0.0,
        }
