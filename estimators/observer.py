"""The cascade that turns one sensor reading per physics step into the estimated flight state.

Kinds:

- ``"ekf"`` (default) — the chapter's cascade: low-pass-filtered gyros for p, q, r, the
  static and differential pressures inverted for h and Va (Sect. 4), the roll/pitch EKF
  (Sect. 6.1) on the raw gyros, the airspeed estimate and the accelerometers, and the
  position/course EKF (Sect. 6.2) on the GPS, the gyros and the roll/pitch estimate.
- ``"lpf"`` — model inversion only (Sect. 4): the same rates, h and Va; roll and pitch from
  the low-passed accelerometers as if the flight were unaccelerated; pn, pe and chi as the
  low-passed 1 Hz GPS (Eqs. 11–13), held between fixes.
- ``"truth"`` — the simulator's true state, for analysis and as an upper bound.

Each step the filters first take the new sample and then propagate to the next step, so the
estimate handed out is the filters' prediction for the time of the next physics step — what an
autopilot acting on the next step can know.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from mavsoccer.estimators.attitude_ekf import AttitudeEKF, AttitudeEKFConfig
from mavsoccer.estimators.gps_ekf import GPSEKF, GPSEKFConfig
from mavsoccer.estimators.lowpass import (
    AlphaFilter,
    AngleAlphaFilter,
    airspeed_from_diff_pressure,
    altitude_from_static_pressure,
    roll_pitch_from_accel,
)
from mavsoccer.estimators.messages import Estimate, SensorReading

__all__ = ["OBSERVER_KINDS", "Observer", "ObserverConfig"]

OBSERVER_KINDS = ("ekf", "lpf", "truth")


@dataclass(frozen=True)
class ObserverConfig:
    """Filter tuning. Alpha values: between PyUAVSIM's ``uavsim/observer.py`` and USU mav_sim's
    ``mav_sim/chap8/observer.py``."""

    alpha_gyro: float = 0.5  # PyUAVSIM 0.5 (commit 582ba0d), USU 0.7
    alpha_accel: float = 0.7  # USU 0.7 (lpf kind only)
    alpha_static: float = 0.9  # both
    alpha_diff: float = 0.7  # USU 0.7, PyUAVSIM 0.5
    alpha_gps: float = 0.5  # per 1 Hz fix (lpf kind only); the chapter gives no value
    attitude: AttitudeEKFConfig = field(default_factory=AttitudeEKFConfig)
    gps: GPSEKFConfig = field(default_factory=GPSEKFConfig)


class Observer:
    """One estimator of the kinds in ``OBSERVER_KINDS``, stepped once per physics step ``dt``.

    ``gyro_sigma`` and ``gps_sigmas`` (north, east, course) are the sensor noise levels the
    filters assume; ``rho``, ``g`` and ``ground_altitude`` invert the pressure sensors.
    """

    def __init__(
        self, kind: str, dt: float, gyro_sigma: float, gps_sigmas: tuple[float, float, float],
        rho: float, g: float, ground_altitude: float = 0.0,
        config: ObserverConfig | None = None,
    ) -> None:
        if kind not in OBSERVER_KINDS:
            raise ValueError(f"estimator must be one of {OBSERVER_KINDS}, got {kind!r}")
        self.kind = kind
        self.dt = dt
        self.gyro_sigma = gyro_sigma
        self.gps_sigmas = gps_sigmas
        self.rho, self.g, self.ground_altitude = rho, g, ground_altitude
        self.config = config or ObserverConfig()
        self.attitude_ekf: AttitudeEKF | None = None
        self.gps_ekf: GPSEKF | None = None
        self.reset()

    def reset(self) -> None:
        """Forget everything; the next reading initialises the filters."""
        cfg = self.config
        self._lp = [AlphaFilter(cfg.alpha_gyro) for _ in range(3)]
        self._lp_static = AlphaFilter(cfg.alpha_static)
        self._lp_diff = AlphaFilter(cfg.alpha_diff)
        self._lp_accel = [AlphaFilter(cfg.alpha_accel) for _ in range(3)]
        self._lp_gps = [AlphaFilter(cfg.alpha_gps), AlphaFilter(cfg.alpha_gps)]
        self._lp_course = AngleAlphaFilter(cfg.alpha_gps)
        self.attitude_ekf = None
        self.gps_ekf = None
        self.estimate = Estimate()
        self._started = False

    def update(self, y: SensorReading, truth: Estimate | None = None) -> Estimate:
        """Take one reading; return the estimate for the next step (a new object each call)."""
        if self.kind == "truth":
            if truth is None:
                raise ValueError("the 'truth' estimator needs the true state")
            self.estimate = truth.copy()
            return self.estimate
        if not self._started:
            self._start(y)
        lp = self._lp
        p = lp[0].update(y.gyro_x)
        q = lp[1].update(y.gyro_y)
        r = lp[2].update(y.gyro_z)
        h = altitude_from_static_pressure(
            self._lp_static.update(y.static_pressure), self.rho, self.g, self.ground_altitude)
        Va = airspeed_from_diff_pressure(self._lp_diff.update(y.diff_pressure), self.rho)
        est = Estimate(h=h, Va=Va, p=p, q=q, r=r, Vg=y.gps_Vg)
        if self.kind == "ekf":
            att = self.attitude_ekf
            att.update_accel((y.accel_x, y.accel_y, y.accel_z), y.gyro_x, y.gyro_y, y.gyro_z, Va)
            att.propagate((y.gyro_x, y.gyro_y, y.gyro_z, Va))
            phi, theta = float(att.x[0, 0]), float(att.x[1, 0])
            gps = self.gps_ekf
            if y.gps_new:
                gps.update_gps(y.gps_n, y.gps_e, y.gps_course)
            gps.propagate((y.gps_Vg, y.gyro_y, y.gyro_z, phi, theta))
            est.pn, est.pe, est.chi = float(gps.x[0, 0]), float(gps.x[1, 0]), float(gps.x[2, 0])
        else:
            la = self._lp_accel
            phi, theta = roll_pitch_from_accel(
                la[0].update(y.accel_x), la[1].update(y.accel_y), la[2].update(y.accel_z), self.g)
            if y.gps_new:
                self._lp_gps[0].update(y.gps_n)
                self._lp_gps[1].update(y.gps_e)
                self._lp_course.update(y.gps_course)
            est.pn, est.pe, est.chi = self._lp_gps[0].y, self._lp_gps[1].y, self._lp_course.y
        est.phi, est.theta, est.psi = phi, theta, est.chi
        self.estimate = est
        return est

    def _start(self, y: SensorReading) -> None:
        self._started = True
        if self.kind == "ekf":
            # The chapter starts from x_hat = 0. We start roll/pitch from the first
            # accelerometer sample (AttitudeEKFConfig.init_from_accel) and the position and
            # course from the first GPS fix, so that a mission may start anywhere.
            cfg = self.config.attitude
            x0 = roll_pitch_from_accel(y.accel_x, y.accel_y, y.accel_z, self.g) \
                if cfg.init_from_accel else (0.0, 0.0)
            self.attitude_ekf = AttitudeEKF(self.dt, self.gyro_sigma, self.g, cfg, x0=x0)
            self.gps_ekf = GPSEKF(self.dt, self.gps_sigmas, self.gyro_sigma,
                                  x0=(y.gps_n, y.gps_e, y.gps_course), config=self.config.gps)

    @property
    def covariances(self) -> tuple[object, object]:
        """(P of the roll/pitch EKF, P of the GPS EKF); None before the first reading or for
        kinds without EKFs."""
        att = self.attitude_ekf.P if self.attitude_ekf is not None else None
        gps = self.gps_ekf.P if self.gps_ekf is not None else None
        return att, gps
