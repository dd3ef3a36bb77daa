"""N aircraft flown as arrays by one compiled loop: ``FlightSim``'s step, batched.

Per physics step and aircraft the loop does what ``flight.FlightSim`` does, in its order: the
autopilot (if used) turns the commands and the estimate into surfaces; the gust filters
advance; air data and forces give RK4's first stage; the sensors read the state with that
specific force; RK4 advances; the observer takes the reading and propagates. An aircraft
stops at ground contact, as the env's substep loop does.

Each aircraft keeps its own generator. Noise is drawn one agent step (``window`` physics steps)
at a time, ``rng.standard_normal((window, N_NOISE_ROW))``, exactly as ``FlightSim`` draws it with
``FlightConfig(noise_block=window)``, so that aircraft i of a batch flies the flight a single
``FlightSim`` (or env) flies from the same generator (tests/envs/mav/test_compiled.py).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from mavsoccer.envs.mav import compiled as C
from mavsoccer.envs.mav.autopilot import compute_gains
from mavsoccer.envs.mav.dynamics import air_data, euler_to_quaternion
from mavsoccer.envs.mav.flight import N_NOISE_ROW, FlightConfig, nominal_trim
from mavsoccer.envs.mav.params import AEROSONDE, AerosondeParams
from mavsoccer.envs.mav.wind import WIND_LEVELS, DrydenGusts, draw_steady_wind
from mavsoccer.estimators import compiled as E
from mavsoccer.estimators.messages import ESTIMATE_FIELDS, Estimate

__all__ = ["MODE_ATTITUDE", "MODE_COURSE", "MODE_SURFACES", "FlightBatch"]

MODE_SURFACES, MODE_ATTITUDE, MODE_COURSE = 0, 1, 2
E_READING = C.N_READING
# The compiled code indexes estimate rows by position (phi = 6, chi = 13, ...).
if ESTIMATE_FIELDS != ("pn", "pe", "h", "Va", "alpha", "beta", "phi", "theta", "psi", "p", "q",
                       "r", "Vg", "chi", "wn", "we"):  # pragma: no cover
    raise ImportError("Estimate's field order changed; update envs/mav/compiled.py")


@numba.njit(cache=True, nogil=True)
def _start(x, wind, sens, obmem, est, truth, delta, noise_row, P, S, O):
    """The t = 0 sample that initialises the observer (FlightSim.reset's last lines)."""
    k1 = np.empty(13)
    y = np.empty(E_READING)
    Va, fx, fy, fz = C.state_derivative(x, delta, wind, P, k1)
    C.sense(x, Va, fx, fy, fz, k1, 0, sens, noise_row[5:13], noise_row[13:18], S, y)
    C.true_estimate(x, wind, truth)
    E.observer_update(obmem, y, truth, O, est)


@numba.njit(cache=True, nogil=True)
def _fly(mode, commands, active, n_steps, x, wind, gust, sens, step, obmem, apmem, est, truth,
         delta, t, noise, gusty, G, P, S, O, A, dt):
    """``n_steps`` physics steps of every aircraft with ``active[i]``; ``commands[i]`` are the
    surfaces (surfaces mode), (phi_c, theta_c, Va_c) or (chi_c, h_c, Va_c). Stops an aircraft at
    ground contact. ``truth`` is left holding each aircraft's true state at the end."""
    k1 = np.empty(13)
    y = np.empty(E_READING)
    tr = np.empty(16)
    for i in range(x.shape[0]):
        if not active[i]:
            continue
        xi, wi, di = x[i], wind[i], delta[i]
        for k in range(n_steps):
            if mode == 1:
                C.autopilot_attitude(commands[i, 0], commands[i, 1], commands[i, 2], est[i], A,
                                     apmem[i], di)
            elif mode == 2:
                C.autopilot_course(commands[i, 0], commands[i, 1], commands[i, 2], est[i], A,
                                   apmem[i], di)
            else:
                for j in range(4):
                    di[j] = commands[i, j]
            row = noise[i, k]
            if gusty:
                gu, gv, gw = C.gust_step(gust[i], G, row[0:5])
                wi[3], wi[4], wi[5] = gu, gv, gw
            Va, fx, fy, fz = C.state_derivative(xi, di, wi, P, k1)
            C.sense(xi, Va, fx, fy, fz, k1, step[i], sens[i], row[5:13], row[13:18], S, y)
            step[i] += 1
            C.rk4_step(xi, di, wi, dt, P, k1)
            t[i] += dt
            if O.kind == 2:
                C.true_estimate(xi, wi, tr)
            E.observer_update(obmem[i], y, tr, O, est[i])
            if xi[2] >= 0.0:
                break
        C.true_estimate(xi, wi, truth[i])


def _gust_coefficients(gusts: DrydenGusts) -> tuple[float, ...]:
    return (gusts._u_phi, gusts._u_in, gusts._u_gain, *gusts._v, *gusts._w)


class FlightBatch:
    """``n`` aircraft with the flight ``config``; reset one at a time, flown all at once.

    Arrays (one row per aircraft): ``x`` the 13-state, ``wind`` (steady NED, gust body),
    ``est`` and ``truth`` in ``Estimate`` field order, ``delta`` the surfaces, ``t``.
    """

    def __init__(self, n: int, config: FlightConfig | None = None,
                 P: AerosondeParams = AEROSONDE) -> None:
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise ValueError(f"the number of aircraft must be an integer >= 1, got {n!r}")
        self.n = n = int(n)
        self.config = cfg = config or FlightConfig()
        if cfg.control_on != "estimate":
            raise ValueError("FlightBatch flies on the estimate (control_on='estimate')")
        self.P = P
        self.trim, self.tf = nominal_trim(cfg.Va0, P)
        gains = compute_gains(self.tf, cfg.autopilot, P.gravity)
        d = cfg.autopilot
        de0, da0, dr0, dt0 = self.trim.delta
        self._A = C.AutopilotConsts(
            cfg.dt, gains.roll_kp, gains.roll_kd, gains.course_kp, gains.course_ki,
            gains.pitch_kp, gains.pitch_kd, gains.altitude_kp, gains.altitude_ki,
            gains.airspeed_kp, gains.airspeed_ki, gains.yaw_damper_kr, gains.yaw_damper_p_wo,
            de0, da0, dr0, dt0, self.trim.theta, d.delta_max, d.phi_c_max, d.theta_c_max)
        self.wind_level = WIND_LEVELS[cfg.wind]
        self._G = _gust_coefficients(DrydenGusts(self.wind_level, cfg.dt))
        self.sensor_params = sp = cfg.sensors.scaled(cfg.noise_scale)
        if not sp.gps_period >= cfg.dt:
            raise ValueError(f"gps_period ({sp.gps_period}) must be >= the step ({cfg.dt})")
        self._S = C.SensorConsts(
            sp.gyro_sigma, sp.accel_sigma, sp.static_pres_sigma, sp.diff_pres_sigma,
            max(1, round(sp.gps_period / cfg.dt)), math.exp(-sp.gps_k * sp.gps_period),
            sp.gps_n_sigma, sp.gps_e_sigma, sp.gps_h_sigma, sp.gps_Vg_sigma,
            sp.gps_course_sigma, sp.ground_altitude, P.rho, P.gravity, P.mass)
        self._O = E.observer_consts(cfg.estimator, cfg.dt, sp.gyro_sigma,
                                    (sp.gps_n_sigma, sp.gps_e_sigma, sp.gps_course_sigma),
                                    P.rho, P.gravity, sp.ground_altitude, cfg.observer)
        self._P = C.aero_consts(P)
        self.x = np.zeros((n, 13))
        self.wind = np.zeros((n, 6))
        self.gust = np.zeros((n, 5))
        self.sens = np.zeros((n, C.SN_SIZE))
        self.step_count = np.zeros(n, dtype=np.int64)
        self.obmem = np.zeros((n, E.OB_SIZE))
        self.apmem = np.zeros((n, C.AP_SIZE))
        self.est = np.zeros((n, 16))
        self.truth = np.zeros((n, 16))
        self.delta = np.zeros((n, 4))
        self.t = np.zeros(n)
        self.rngs: list[np.random.Generator | None] = [None] * n
        self._noise = np.zeros((n, 1, N_NOISE_ROW))
        self._all = np.ones(n, dtype=np.bool_)

    # --- one aircraft --------------------------------------------------------------------

    def reset_one(self, i: int, rng: np.random.Generator, pn: float = 0.0, pe: float = 0.0,
                  h: float = 100.0, psi: float = 0.0) -> None:
        """FlightSim.reset for aircraft ``i``: trimmed, wings level at (pn, pe, h), heading psi."""
        self.rngs[i] = rng
        steady = draw_steady_wind(self.wind_level, rng)
        wind = (*steady, 0.0, 0.0, 0.0)
        trim = self.trim
        e = euler_to_quaternion(0.0, trim.theta, psi)
        state = [pn, pe, -h, trim.state[3], trim.state[4], trim.state[5], *e, 0.0, 0.0, 0.0]
        ur, vr, wr = air_data(state, wind)[3:6]
        state[3] += trim.state[3] - ur
        state[4] += trim.state[4] - vr
        state[5] += trim.state[5] - wr
        self.x[i] = state
        self.wind[i] = wind
        self.gust[i] = 0.0
        self.delta[i] = trim.delta
        self.t[i] = 0.0
        ap = self.apmem[i]
        ap[:] = 0.0
        ap[C.AP_THETA_C] = trim.theta
        self.sens[i] = 0.0
        bmax = self.sensor_params.gyro_bias_max
        if bmax > 0:
            self.sens[i, C.SN_GYRO_BIAS:C.SN_GYRO_BIAS + 3] = rng.uniform(-bmax, bmax, 3)
        self.step_count[i] = 1  # the t = 0 sample below is sample 0
        self.obmem[i] = 0.0
        row = rng.standard_normal(N_NOISE_ROW)
        _start(self.x[i], self.wind[i], self.sens[i], self.obmem[i], self.est[i], self.truth[i],
               self.delta[i], row, self._P, self._S, self._O)

    # --- all aircraft --------------------------------------------------------------------

    def fly(self, mode: int, commands: np.ndarray, n_steps: int,
            active: np.ndarray | None = None) -> None:
        """``n_steps`` physics steps of the aircraft in ``active`` (all by default)."""
        active = self._all if active is None else active
        if self._noise.shape[1] != n_steps:
            self._noise = np.zeros((self.n, n_steps, N_NOISE_ROW))
        noise = self._noise
        for i in range(self.n):
            if active[i]:
                noise[i] = self.rngs[i].standard_normal((n_steps, N_NOISE_ROW))
        _fly(mode, commands, active, n_steps, self.x, self.wind, self.gust, self.sens,
             self.step_count, self.obmem, self.apmem, self.est, self.truth, self.delta, self.t,
             noise, self.wind_level.gusty, self._G, self._P, self._S, self._O, self._A,
             self.config.dt)

    # --- views in the reference's terms --------------------------------------------------

    def estimate_of(self, i: int) -> Estimate:
        return Estimate(*self.est[i].tolist())

    def truth_of(self, i: int) -> Estimate:
        return Estimate(*self.truth[i].tolist())

    def covariances_of(self, i: int) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(P of the roll/pitch EKF, P of the GPS EKF) of aircraft ``i`` (None for other kinds)."""
        if self.config.estimator != "ekf":
            return None, None
        m = self.obmem[i]
        return (m[E.OB_ATT_P:E.OB_ATT_P + 4].reshape(2, 2).copy(),
                m[E.OB_GPS_P:E.OB_GPS_P + 9].reshape(3, 3).copy())
