"""Classical guidance for ``mavsoccer/MAVWaypoint-v0``: fillet path manager, vector-field
straight-line and orbit followers, successive-loop-closure autopilot — on the estimate.

Book (Beard & McLain 2012) Ch. 10–11 (PyUAVSIM ``uavsim/path_follower.py`` and ``path_manager.py``
for the details):

- **Fillet path manager** (Sect. 11.2): follow the line w_{i−1}→w_i until the half-plane
  H(w_i − (R/tan(ϱ/2)) q_{i−1}, q_{i−1}), then the orbit of radius R tangent to both legs until
  H(w_i + (R/tan(ϱ/2)) q_i, q_i). R is the env's planning turn radius R_min (136.6 m).
- **Straight line**: χ_c = χ_q − χ_∞ (2/π) atan(k_path e_py); the altitude command ramps
  along the leg between the two waypoints' altitudes.
- **Orbit**: χ_c = φ + λ(π/2 + atan(k_orbit (d − ρ)/ρ)); roll feed-forward λ atan(Va²/(g ρ))
  near the orbit.
- **Autopilot** (envs/mav/autopilot.py, gains from the formulas with the negative-k_d clamp):
  in "course" mode the env's own autopilot closes every loop and the agent commands course,
  altitude and airspeed; in "attitude" mode this agent closes the course and altitude loops at
  the agent rate; in "surfaces" mode it runs the whole autopilot at the agent rate.

The agent reads ``info["estimate"]`` and ``info["mission"]`` only, never ``info["truth"]``.
When the env has not counted a waypoint the manager has already turned past (a capture miss in
wind), the agent flies straight back at that waypoint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import gymnasium as gym
import numpy as np

from mavsoccer.envs.mav.autopilot import Autopilot, AutopilotDesign, compute_gains
from mavsoccer.envs.mav.flight import nominal_trim
from mavsoccer.estimators.cd_ekf import wrap_angle
from mavsoccer.estimators.messages import Estimate

__all__ = ["FilletPathManager", "GuidanceAgent", "GuidanceConfig", "PathCommand",
           "follow_line", "follow_orbit"]


@dataclass(frozen=True)
class GuidanceConfig:
    """Follower gains and the autopilot designs. Ours, within the ranges of public
    implementations: χ_∞ = 60° (implementations use 50–80°), k_path = 0.02 1/m (PyUAVSIM
    0.05, USU 0.01), k_orbit = 4 (0.4–10 in use)."""

    chi_inf: float = math.radians(60.0)
    k_path: float = 0.02
    k_orbit: float = 4.0
    Va_command: float = 25.0
    g: float = 9.81
    autopilot: AutopilotDesign = AutopilotDesign()
    # In "surfaces" mode at 10 Hz the 15 rad/s pitch loop would sample too slowly; below
    # ``fast_rate_hz`` the pitch loop is designed for ``slow_wn_pitch`` instead.
    fast_rate_hz: float = 50.0
    slow_wn_pitch: float = 11.0


@dataclass
class PathCommand:
    """What the path manager hands the follower: a line (r, q) or an orbit (c, rho, lam)."""

    kind: str  # "line" or "orbit"
    r: tuple[float, float, float] = (0.0, 0.0, 0.0)  # line origin (north, east, altitude)
    q: tuple[float, float] = (1.0, 0.0)  # horizontal unit direction
    h_end: float = 0.0  # altitude at the line's end
    length: float = 1.0  # horizontal length over which the altitude ramps
    c: tuple[float, float] = (0.0, 0.0)  # orbit centre
    rho: float = 1.0
    lam: int = 1  # +1 clockwise (right turn), -1 counter-clockwise
    h: float = 0.0  # orbit altitude


def follow_line(cmd: PathCommand, est: Estimate, cfg: GuidanceConfig) -> tuple[float, float]:
    """(χ_c, h_c) of the vector-field straight-line follower."""
    rn, re, rh = cmd.r
    qn, qe = cmd.q
    chi_q = math.atan2(qe, qn)
    dn, de = est.pn - rn, est.pe - re
    e_py = -math.sin(chi_q) * dn + math.cos(chi_q) * de
    chi_c = chi_q - cfg.chi_inf * (2.0 / math.pi) * math.atan(cfg.k_path * e_py)
    s = min(max(dn * qn + de * qe, 0.0), cmd.length)
    h_c = rh + (cmd.h_end - rh) * s / cmd.length
    return chi_c, h_c


def follow_orbit(cmd: PathCommand, est: Estimate, cfg: GuidanceConfig) -> tuple[float, float,
                                                                                  float]:
    """(χ_c, h_c, φ_ff) of the vector-field orbit follower."""
    cn, ce = cmd.c
    d = math.hypot(est.pn - cn, est.pe - ce)
    varphi = math.atan2(est.pe - ce, est.pn - cn)
    rel = (d - cmd.rho) / cmd.rho
    chi_c = varphi + cmd.lam * (0.5 * math.pi + math.atan(cfg.k_orbit * rel))
    phi_ff = cmd.lam * math.atan(cfg.Va_command**2 / (cfg.g * cmd.rho)) if abs(rel) < 0.25 \
        else 0.0
    return chi_c, cmd.h, phi_ff


class FilletPathManager:
    """The book's fillet state machine over ``path`` = start followed by the waypoints."""

    def __init__(self, radius: float) -> None:
        self.R = radius
        self.reset()

    def reset(self) -> None:
        self.i = 1  # index in path of the corner (waypoint) being approached
        self.state = "line"
        self._direct_from: tuple[float, float, float] | None = None

    def update(self, path: np.ndarray, target: int, est: Estimate) -> PathCommand:
        """Command for the aircraft at ``est``; ``target`` is the env's active path index."""
        k = len(path) - 1
        if target > self.i + 1:
            # The env counted waypoints this manager has not turned at yet: catch up. (One
            # ahead is normal: the capture radius is reached before the fillet ends.)
            self.i, self.state, self._direct_from = target, "line", None
        if self.i > target:
            # The manager turned past a waypoint the env has not counted: fly back at it.
            if self._direct_from is None:
                self._direct_from = (est.pn, est.pe, est.h)
            return self._direct(path[target], est)
        self._direct_from = None
        p = np.array([est.pn, est.pe])
        w_prev, w = path[self.i - 1], path[self.i]
        q_prev = self._unit(w[:2] - w_prev[:2])
        length = float(np.linalg.norm(w[:2] - w_prev[:2]))
        line = PathCommand("line", r=tuple(w_prev), q=tuple(q_prev), h_end=float(w[2]),
                           length=max(length, 1e-6))
        if self.i == k:
            # Last waypoint: the line only. Passing it uncaptured sends us back at it.
            if float((p - w[:2]) @ q_prev) > 0.0:
                self.i = k + 1
                self._direct_from = (est.pn, est.pe, est.h)
                return self._direct(w, est)
            return line
        w_next = path[self.i + 1]
        q_next = self._unit(w_next[:2] - w[:2])
        cos_rho = float(np.clip(-q_prev @ q_next, -1.0, 1.0))
        varrho = math.acos(cos_rho)
        if varrho > math.pi - math.radians(2.0):
            # Almost straight on: no fillet, switch at the bisecting half-plane through w.
            if float((p - w[:2]) @ (q_prev + q_next)) >= 0.0:
                self.i += 1
            return line
        tan_half = math.tan(0.5 * varrho)
        if self.state == "line":
            z1 = w[:2] - (self.R / tan_half) * q_prev
            if float((p - z1) @ q_prev) >= 0.0:
                self.state = "orbit"
            else:
                return line
        # Orbit phase.
        z2 = w[:2] + (self.R / tan_half) * q_next
        if float((p - z2) @ q_next) >= 0.0:
            self.i += 1
            self.state = "line"
            return self.update(path, target, est)
        bis = self._unit(q_prev - q_next)
        c = w[:2] - (self.R / math.sin(0.5 * varrho)) * bis
        lam = 1 if q_prev[0] * q_next[1] - q_prev[1] * q_next[0] > 0.0 else -1
        return PathCommand("orbit", c=(float(c[0]), float(c[1])), rho=self.R, lam=lam,
                           h=float(w[2]))

    def _direct(self, w: np.ndarray, est: Estimate) -> PathCommand:
        rn, re, rh = self._direct_from
        d = np.array([w[0] - rn, w[1] - re])
        dist = float(np.linalg.norm(d))
        if dist < 1.0 or float((np.array([est.pn - w[0], est.pe - w[1]])) @ d) > 0.0:
            # Passed it again: start a new approach from here.
            self._direct_from = (est.pn, est.pe, est.h)
            rn, re, rh = self._direct_from
            d = np.array([w[0] - rn, w[1] - re])
            dist = max(float(np.linalg.norm(d)), 1e-6)
        return PathCommand("line", r=(rn, re, rh), q=tuple(d / dist), h_end=float(w[2]),
                           length=1e-6)

    @staticmethod
    def _unit(v: np.ndarray) -> np.ndarray:
        n = float(np.linalg.norm(v))
        return v / n if n > 0.0 else np.array([1.0, 0.0])


class GuidanceAgent:
    """Fillet path manager + vector-field follower + autopilot, acting on the estimate."""

    def __init__(self, env: gym.Env, config: GuidanceConfig | None = None) -> None:
        base = env.unwrapped
        if not hasattr(base, "config") or not hasattr(base.config, "control_mode"):
            raise ValueError("GuidanceAgent plays mavsoccer/MAVWaypoint-v0 only")
        self.cfg = cfg = config or GuidanceConfig()
        self.env_cfg = base.config
        self.mode = base.config.control_mode
        self.dt = base.agent_dt
        design = cfg.autopilot
        if self.mode == "surfaces" and 1.0 / self.dt < cfg.fast_rate_hz:
            design = replace(design, wn_pitch=cfg.slow_wn_pitch)
        trim, tf = nominal_trim(base.config.Va_nominal)
        self.autopilot = Autopilot(compute_gains(tf, design, cfg.g), self.dt, trim.delta,
                                   trim.theta, design)
        self.manager = FilletPathManager(base.config.mission.turn_radius)
        self.last_command: PathCommand | None = None

    def reset(self, seed: int | None = None) -> None:
        self.autopilot.reset()
        self.manager.reset()
        self.last_command = None

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        est = Estimate(**info["estimate"])
        mission = info["mission"]
        # The info's waypoint array has a fixed shape; its first n_waypoints rows are the mission.
        waypoints = np.asarray(mission["waypoints"], dtype=float)
        waypoints = waypoints[:int(mission.get("n_waypoints", len(waypoints)))]
        path = np.vstack([np.asarray(mission["start"], dtype=float)[None, :], waypoints])
        cmd = self.manager.update(path, int(mission["active_index"]) + 1, est)
        self.last_command = cmd
        cfg, ecfg = self.cfg, self.env_cfg
        if cmd.kind == "line":
            chi_c, h_c = follow_line(cmd, est, cfg)
            phi_ff = 0.0
        else:
            chi_c, h_c, phi_ff = follow_orbit(cmd, est, cfg)
        Va_c = cfg.Va_command
        if self.mode == "course":
            action = [wrap_angle(chi_c) / math.pi, (h_c - ecfg.h_nominal) / ecfg.h_range,
                      (Va_c - ecfg.Va_nominal) / ecfg.Va_range]
        elif self.mode == "attitude":
            phi_c = self.autopilot.course_loop(chi_c, est, phi_ff)
            theta_c = self.autopilot.altitude_loop(h_c, est)
            action = [phi_c / ecfg.phi_max, theta_c / ecfg.theta_max,
                      (Va_c - ecfg.Va_nominal) / ecfg.Va_range]
        else:
            de, da, dr, dt = self.autopilot.course(chi_c, h_c, Va_c, est, phi_ff)
            dm = ecfg.delta_max
            action = [de / dm, da / dm, dr / dm, 2.0 * dt - 1.0]
        return np.clip(np.array(action, dtype=np.float32), -1.0, 1.0)
