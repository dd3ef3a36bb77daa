"""One simulated flight: truth dynamics, wind, sensors, estimator and autopilot, stepped at 100 Hz.

This is the MAV's loop (docs/architecture.md) without the task: the waypoint env and the
reproduction of the
chapter's figures both drive it. Per physics step ``k`` (state x_k, estimate x̂_k):

1. the autopilot (if used) turns its commands and x̂_k into surface deflections δ_k;
2. the gust filters advance; air data and forces at (x_k, δ_k) give the RK4's first stage;
3. the sensors read x_k with that specific force — a sample consistent with δ_k;
4. RK4 carries x_k to x_{k+1};
5. the observer takes the sample and propagates to t_{k+1}, giving x̂_{k+1}.

``FlightSim`` is the pure-Python reference of this loop; ``batch.FlightBatch`` flies it compiled
for N aircraft at once (the env's default engine), on the same random numbers.

The autopilot acts on the estimate by default (``control_on="estimate"``); the reproduction flies
the chapter's manoeuvre on the truth (``"truth"``) so that every estimator sees the same flight.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from mavsoccer.envs.mav.autopilot import Autopilot, AutopilotDesign, compute_gains
from mavsoccer.envs.mav.dynamics import (
    air_data,
    euler_to_quaternion,
    quaternion_to_euler,
    rk4_step,
    rotation_body_to_ned,
    state_derivative,
)
from mavsoccer.envs.mav.params import AEROSONDE, AerosondeParams
from mavsoccer.envs.mav.sensors import N_NOISE_PER_STEP, SensorParams, Sensors
from mavsoccer.envs.mav.trim import TransferFunctions, Trim, compute_trim, transfer_functions
from mavsoccer.envs.mav.wind import WIND_LEVELS, DrydenGusts, WindLevel, draw_steady_wind
from mavsoccer.estimators.messages import Estimate, SensorReading
from mavsoccer.estimators.observer import OBSERVER_KINDS, Observer, ObserverConfig

__all__ = ["FlightConfig", "FlightSim", "nominal_trim", "true_estimate"]

N_NOISE_ROW = 5 + N_NOISE_PER_STEP  # normals a physics step takes: gusts 5, then the sensors


@functools.lru_cache(maxsize=4)
def nominal_trim(
    Va: float = 25.0, P: AerosondeParams = AEROSONDE
) -> tuple[Trim, TransferFunctions]:
    """Wings-level trim at ``Va`` and its transfer-function coefficients (cached)."""
    trim = compute_trim(Va, 0.0, P)
    return trim, transfer_functions(trim.state, trim.delta, P)


@dataclass(frozen=True)
class FlightConfig:
    """Everything a flight is made of; envs map their keyword arguments onto it."""

    dt: float = 0.01  # mavsim ts_simulation
    Va0: float = 25.0  # trim airspeed (mavsim u0)
    wind: str = "light"
    sensors: SensorParams = field(default_factory=SensorParams)
    noise_scale: float = 1.0
    estimator: str = "ekf"
    observer: ObserverConfig = field(default_factory=ObserverConfig)
    autopilot: AutopilotDesign = field(default_factory=AutopilotDesign)
    control_on: str = "estimate"
    # Physics steps of noise drawn from the generator at once. The env sets its agent step's
    # physics steps, so that a batch of aircraft (envs/mav/batch.py) drawing one agent step's
    # noise at a time consumes each generator exactly as this reference does.
    noise_block: int = 10

    def __post_init__(self) -> None:
        if self.wind not in WIND_LEVELS:
            raise ValueError(f"wind must be one of {tuple(WIND_LEVELS)}, got {self.wind!r}")
        if self.estimator not in OBSERVER_KINDS:
            raise ValueError(f"estimator must be one of {OBSERVER_KINDS}, got {self.estimator!r}")
        if self.control_on not in ("estimate", "truth"):
            raise ValueError(f"control_on must be 'estimate' or 'truth', got {self.control_on!r}")
        if not (math.isfinite(self.noise_scale) and self.noise_scale >= 0.0):
            raise ValueError(f"sensor noise scale must be finite and >= 0, got {self.noise_scale}")
        if not (isinstance(self.noise_block, int) and self.noise_block >= 1):
            raise ValueError(f"noise_block must be an integer >= 1, got {self.noise_block!r}")
        if not (math.isfinite(self.dt) and 0.0 < self.dt <= 0.05):
            raise ValueError(f"dt must be in (0, 0.05] s, got {self.dt}")


def true_estimate(state: list[float], wind: tuple[float, ...]) -> Estimate:
    """The true flight state in the estimator's terms (``info["truth"]``)."""
    phi, theta, psi = quaternion_to_euler(*state[6:10])
    Va, alpha, beta = air_data(state, wind)[:3]
    (r00, r01, r02), (r10, r11, r12), _ = rotation_body_to_ned(*state[6:10])
    u, v, w = state[3], state[4], state[5]
    vn = r00 * u + r01 * v + r02 * w
    ve = r10 * u + r11 * v + r12 * w
    # Total wind in NED: the steady part plus the body-axis gust rotated out.
    gu, gv, gw = wind[3], wind[4], wind[5]
    wn = wind[0] + r00 * gu + r01 * gv + r02 * gw
    we = wind[1] + r10 * gu + r11 * gv + r12 * gw
    return Estimate(
        state[0], state[1], -state[2], Va, alpha, beta, phi, theta, psi,
        state[10], state[11], state[12], math.sqrt(vn * vn + ve * ve), math.atan2(ve, vn), wn, we,
    )


class FlightSim:
    """Truth, wind, sensors, observer and autopilot of one aircraft."""

    def __init__(self, config: FlightConfig | None = None, P: AerosondeParams = AEROSONDE) -> None:
        self.config = cfg = config or FlightConfig()
        self.P = P
        self.trim, self.tf = nominal_trim(cfg.Va0, P)
        self.gains = compute_gains(self.tf, cfg.autopilot, P.gravity)
        self.autopilot = Autopilot(self.gains, cfg.dt, self.trim.delta, self.trim.theta,
                                   cfg.autopilot)
        self.wind_level: WindLevel = WIND_LEVELS[cfg.wind]
        self.gusts = DrydenGusts(self.wind_level, cfg.dt)
        sp = cfg.sensors.scaled(cfg.noise_scale)
        self.sensor_params = sp
        self.sensors = Sensors(sp, cfg.dt, P)
        self.observer = self.make_observer(cfg.estimator)
        # Extra observers that see every reading but steer nothing (to compare estimators on one
        # flight: the reproduction, the accuracy tests).
        self.shadow_observers: list[Observer] = []
        self.reset(np.random.default_rng(0))

    def make_observer(self, kind: str, config: ObserverConfig | None = None) -> Observer:
        """An observer of ``kind`` matched to this flight's sensors (not attached to it)."""
        sp = self.sensor_params
        return Observer(kind, self.config.dt, sp.gyro_sigma,
                        (sp.gps_n_sigma, sp.gps_e_sigma, sp.gps_course_sigma),
                        self.P.rho, self.P.gravity, sp.ground_altitude,
                        config or self.config.observer)

    def add_shadow_observer(self, kind: str, config: ObserverConfig | None = None) -> Observer:
        """An observer of ``kind`` fed the same readings from the next reset on."""
        obs = self.make_observer(kind, config)
        self.shadow_observers.append(obs)
        return obs

    # --- episode ---------------------------------------------------------------------------

    def reset(self, rng: np.random.Generator, pn: float = 0.0, pe: float = 0.0,
              h: float = 100.0, psi: float = 0.0) -> Estimate:
        """Start trimmed, wings level, at (pn, pe, h) heading ``psi``; return the estimate."""
        self.rng = rng
        self.steady_wind = draw_steady_wind(self.wind_level, rng)
        self.gusts.reset()
        self.wind = (*self.steady_wind, 0.0, 0.0, 0.0)
        trim = self.trim
        theta = trim.theta
        e = euler_to_quaternion(0.0, theta, psi)
        # Trim air-relative body velocity plus the steady wind seen in body axes.
        state = [pn, pe, -h, trim.state[3], trim.state[4], trim.state[5], *e, 0.0, 0.0, 0.0]
        ur, vr, wr = air_data(state, self.wind)[3:6]
        state[3] += trim.state[3] - ur
        state[4] += trim.state[4] - vr
        state[5] += trim.state[5] - wr
        self.state = state
        self.delta = trim.delta
        self.t = 0.0
        self.autopilot.reset()
        self.sensors.reset(rng)
        self.observer.reset()
        for obs in self.shadow_observers:
            obs.reset()
        self._noise: list[list[float]] = []
        self._noise_i = 0
        self.reading: SensorReading | None = None
        # One sensor sample at t = 0 initialises the filters (no time passes).
        k1, air, fm = state_derivative(state, self.delta, self.wind, P=self.P)
        # Its own row of normals (the gust part unused), before the first block.
        row = self.rng.standard_normal(N_NOISE_ROW).tolist()
        reading = self.sensors.sample(0.0, state, air[0], fm, k1, row[5:])
        self._truth = None
        self.estimate = self.observer.update(reading, self._truth_for(self.observer))
        for obs in self.shadow_observers:
            obs.update(reading, self._truth_for(obs))
        self.reading = reading
        return self.estimate

    @property
    def truth(self) -> Estimate:
        """The true state now, in the estimator's terms (computed on first use each step)."""
        if self._truth is None:
            self._truth = true_estimate(self.state, self.wind)
        return self._truth

    def _truth_for(self, observer: Observer) -> Estimate | None:
        return self.truth if observer.kind == "truth" else None

    def _noise_row(self) -> list[float]:
        if self._noise_i >= len(self._noise):
            self._noise = self.rng.standard_normal(
                (self.config.noise_block, N_NOISE_ROW)).tolist()
            self._noise_i = 0
        row = self._noise[self._noise_i]
        self._noise_i += 1
        return row

    # --- one physics step --------------------------------------------------------------------

    def step(self, delta: tuple[float, float, float, float]) -> Estimate:
        """Advance ``dt`` with surfaces ``delta`` (δe, δa, δr, δt); return the new estimate."""
        noise = self._noise_row()
        if self.wind_level.gusty:
            gust = self.gusts.step(noise)
            sw = self.steady_wind
            self.wind = (sw[0], sw[1], sw[2], gust[0], gust[1], gust[2])
        state, wind, P = self.state, self.wind, self.P
        self.delta = delta
        k1, air, fm = state_derivative(state, delta, wind, P)
        self.reading = self.sensors.sample(self.t, state, air[0], fm, k1, noise[5:])
        self.state = rk4_step(state, delta, wind, self.config.dt, P, k1=k1)
        self.t += self.config.dt
        self._truth = None
        self.estimate = self.observer.update(self.reading, self._truth_for(self.observer))
        for obs in self.shadow_observers:
            obs.update(self.reading, self._truth_for(obs))
        return self.estimate

    def _control_state(self) -> Estimate:
        return self.estimate if self.config.control_on == "estimate" else self.truth

    def step_attitude(self, phi_c: float, theta_c: float, Va_c: float) -> Estimate:
        """One step with the inner loops holding roll, pitch and airspeed commands."""
        return self.step(self.autopilot.attitude(phi_c, theta_c, Va_c, self._control_state()))

    def step_course(self, chi_c: float, h_c: float, Va_c: float,
                    phi_ff: float = 0.0) -> Estimate:
        """One step with the whole autopilot holding course, altitude and airspeed commands."""
        return self.step(self.autopilot.course(chi_c, h_c, Va_c, self._control_state(), phi_ff))
