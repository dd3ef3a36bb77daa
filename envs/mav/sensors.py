"""The chapter's sensor models: rate gyros, accelerometers, static and differential pressure,
and a 1 Hz GPS with a Gauss–Markov bias (Beard 2007 Sect. 2; mavsim
``models/mav_dynamics_sensors.py``; Beard & McLain 2012, Ch. 7).

Default noise levels are mavsim's *legacy* set (the commented block of
``parameters/sensor_parameters.py`` and the MATLAB/Simulink versions). We pick it over mavsim's
current set because its GPS runs at 1 Hz, the chapter's typical period (p. 180) and this
project's specification, while the current set models a 5 Hz "2017 GPS" with 20× smaller
noise. We pick it over Beard's Table 2 (Aviones) because Table 2 gives its GPS error as
constants and sinusoids of unknown frequency (Beard 2007, Sect. 2 and Table 2), so it cannot be
simulated as printed. The legacy set has no gyro bias (the current file draws one at import
time, outside any seed); ``gyro_bias_max`` can add one drawn per episode.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from mavsoccer.envs.mav.dynamics import specific_force
from mavsoccer.envs.mav.params import AEROSONDE, AerosondeParams
from mavsoccer.estimators.messages import SensorReading

__all__ = ["N_NOISE_PER_STEP", "SensorParams", "Sensors"]

# Standard normals a sensor step takes: gyro 3, accelerometer 3, static 1, differential 1, then
# five for a GPS fix (bias north, east, height; ground speed; course), used on fix steps only.
# Drawing the fix's normals with every step's, not from the generator when a fix comes, keeps the
# generator's stream independent of when fixes fall, so that a batch of aircraft can draw a whole
# agent step's noise at once (envs/mav/batch.py) and stay in step with this reference.
N_NOISE_PER_STEP = 13
_SIGMAS = ("gyro_sigma", "accel_sigma", "static_pres_sigma", "diff_pres_sigma", "gps_n_sigma",
           "gps_e_sigma", "gps_h_sigma", "gps_Vg_sigma", "gps_course_sigma")


@dataclass(frozen=True)
class SensorParams:
    """Noise levels (1σ) and rates. Source: mavsim legacy sensor parameters (see module doc)."""

    gyro_sigma: float = math.radians(0.13)  # rad/s
    accel_sigma: float = 0.0025 * 9.81  # m/s^2 (0.0025 g; legacy files write 0.0025*9.8)
    static_pres_sigma: float = 0.01 * 1000.0  # Pa
    diff_pres_sigma: float = 0.002 * 1000.0  # Pa
    gps_period: float = 1.0  # s (legacy; current mavsim 0.2 s)
    gps_k: float = 1.0 / 1100.0  # 1/s, Gauss–Markov time constant 1100 s
    gps_n_sigma: float = 0.21  # m, driving noise of the bias per fix
    gps_e_sigma: float = 0.21
    gps_h_sigma: float = 0.40
    gps_Vg_sigma: float = 0.05  # m/s
    gps_course_sigma: float = 0.05 / 10.0  # rad (mavsim: gps_Vg_sigma / 10)
    gyro_bias_max: float = 0.0  # rad/s; bias ~ U(-max, max) per axis, drawn per episode
    ground_altitude: float = 0.0  # m; static pressure reads rho g (h - h_ground)

    def __post_init__(self) -> None:
        for name in (*_SIGMAS, "gyro_bias_max"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"SensorParams.{name} must be finite and >= 0, got {value}")
        if not self.gps_period > 0.0:
            raise ValueError(f"SensorParams.gps_period must be > 0, got {self.gps_period}")

    def scaled(self, scale: float) -> SensorParams:
        """Every noise σ (white noise and the GPS bias's driving noise) times ``scale``."""
        if not (math.isfinite(scale) and scale >= 0.0):
            raise ValueError(f"sensor noise scale must be finite and >= 0, got {scale}")
        return replace(self, **{name: getattr(self, name) * scale for name in _SIGMAS})


class Sensors:
    """Samples every sensor each physics step; GPS every ``gps_period``.

    White noise (and a fix's five normals) come in as a row of ``N_NOISE_PER_STEP`` standard
    normals from the env's generator; the gyro bias draws from ``rng`` at reset.
    """

    def __init__(self, params: SensorParams, dt: float, P: AerosondeParams = AEROSONDE) -> None:
        if not params.gps_period >= dt:
            raise ValueError(f"gps_period ({params.gps_period}) must be >= the step ({dt})")
        self.params = params
        self.dt = dt
        self.P = P
        self._gps_every = max(1, round(params.gps_period / dt))
        self._gm = math.exp(-params.gps_k * params.gps_period)
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        bmax = self.params.gyro_bias_max
        self.gyro_bias = tuple(float(v) for v in rng.uniform(-bmax, bmax, 3)) if bmax > 0 \
            else (0.0, 0.0, 0.0)
        self.gps_bias = [0.0, 0.0, 0.0]  # mavsim starts the Gauss–Markov bias at zero
        self._step = 0
        self._gps = (0.0, 0.0, 0.0, 0.0, 0.0)

    def sample(
        self, t: float, state: Sequence[float], Va: float, fm: Sequence[float],
        ned_velocity: Sequence[float], noise: Sequence[float],
    ) -> SensorReading:
        """Read every sensor at ``state`` (forces ``fm``, true airspeed ``Va``)."""
        sp = self.params
        P = self.P
        ax, ay, az = specific_force(state, fm, P)
        bx, by, bz = self.gyro_bias
        sg, sa = sp.gyro_sigma, sp.accel_sigma
        h = -state[2]
        gps_new = self._step % self._gps_every == 0
        if gps_new:
            self._gps = self._gps_fix(state, ned_velocity, noise[8:13])
        self._step += 1
        gn, ge, gh, gvg, gchi = self._gps
        return SensorReading(
            t,
            state[10] + bx + sg * noise[0],
            state[11] + by + sg * noise[1],
            state[12] + bz + sg * noise[2],
            ax + sa * noise[3],
            ay + sa * noise[4],
            az + sa * noise[5],
            P.rho * P.gravity * (h - sp.ground_altitude) + sp.static_pres_sigma * noise[6],
            0.5 * P.rho * Va * Va + sp.diff_pres_sigma * noise[7],
            gn, ge, gh, gvg, gchi, gps_new,
        )

    def _gps_fix(self, state: Sequence[float], vel: Sequence[float],
                 n: Sequence[float]) -> tuple[float, ...]:
        sp = self.params
        b = self.gps_bias
        b[0] = self._gm * b[0] + sp.gps_n_sigma * n[0]
        b[1] = self._gm * b[1] + sp.gps_e_sigma * n[1]
        b[2] = self._gm * b[2] + sp.gps_h_sigma * n[2]
        vn, ve = vel[0], vel[1]
        course = math.atan2(ve, vn) + sp.gps_course_sigma * n[4]
        course = (course + math.pi) % (2.0 * math.pi) - math.pi
        return (
            state[0] + b[0],
            state[1] + b[1],
            -state[2] + b[2],
            math.sqrt(vn * vn + ve * ve) + sp.gps_Vg_sigma * n[3],
            course,
        )
