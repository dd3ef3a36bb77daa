"""The chapter's roll/pitch EKF (Beard 2007 Sect. 6.1; Beard & McLain 2012, Ch. 8).

State x = (phi, theta); inputs u = (p, q, r, Va) — the rate gyros and the airspeed estimate;
measurement the three accelerometers, modelled with u' = v' = w' = 0, alpha = theta, beta = 0:

    f(x, u) = ( p + q sin(phi) tan(theta) + r cos(phi) tan(theta),  q cos(phi) - r sin(phi) )
    h(x, u) = ( q Va sin(theta) + g sin(theta),
                r Va cos(theta) - p Va sin(theta) - g cos(theta) sin(phi),
               -q Va cos(theta) - g cos(theta) cos(phi) )            [m/s^2: Eq. 27 times g]

df/dx[0, 1] is (q sin(phi) + r cos(phi))/cos^2(theta): the seed text prints a minus, the
derivative has a plus (differentiate the chapter's f; Beard 2007, Sect. 6.1). The process noise is
the gyro noise mapped through df/d(p, q, r) — for white gyro noise of σ_g per sample of period T_s
its intensity is σ_g² T_s G G^T = σ_g² T_s diag(1/cos^2(theta), 1) — plus a small Q for model error
(chapter Sect. 6.1 puts Q directly on phi_dot, theta_dot).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mavsoccer.estimators.cd_ekf import ContinuousDiscreteEKF

__all__ = ["AttitudeEKF", "AttitudeEKFConfig", "accel_jacobian", "accel_model"]


@dataclass(frozen=True)
class AttitudeEKFConfig:
    """Tuning of the roll/pitch EKF. Starting points: USU mav_sim ``mav_sim/chap8/observer.py`` /
    PyUAVSIM ``uavsim/observer.py``."""

    N: int = 2  # sub-steps per output period (USU and PyUAVSIM use 2)
    q_model: float = 1e-6  # rad^2/s on phi and theta (USU's 1e-6)
    # Accelerometer measurement variance, (m/s^2)^2, far above the sensor's own
    # sigma_a^2 = 6e-4: it must cover what the model neglects — u', v', w', alpha - theta, and
    # the side force of gust-driven sideslip (beta = 0 is assumed). r_rate adds variance per
    # (m/s^2)^2 of |omega| Va: the neglected terms (q Va (sin theta - sin alpha) in a climbing
    # turn, for one) grow with the body rates, so the accelerometers are trusted less while the
    # aircraft manoeuvres; r_rate = 0 gives the chapter's constant R. Tuned (ours) on the
    # chapter's manoeuvre and on missions, in no, light and moderate wind
    # (tests/estimators/test_ekf_accuracy.py; the scan is in the MAV report).
    r_accel: float = 2.0
    r_rate: float = 1.0
    p0: float = math.radians(10.0) ** 2  # initial variance of each angle
    # Reject an accelerometer sample whose innovation y^T S^-1 y exceeds this (chi^2 with 3
    # degrees of freedom at q = 0.01: 11.34, PyUAVSIM's and USU's gate); None: no gate.
    gate: float | None = 11.345
    # Start from the accelerometer inversion of the first sample (the flights here start in
    # trimmed, unaccelerated flight, where it is exact) instead of the chapter's x_hat = 0.
    init_from_accel: bool = True


def accel_model(phi: float, theta: float, p: float, q: float, r: float, Va: float,
                g: float) -> tuple[float, float, float]:
    """h(x, u): the accelerometer model in m/s^2."""
    sph, cph = math.sin(phi), math.cos(phi)
    sth, cth = math.sin(theta), math.cos(theta)
    return (
        q * Va * sth + g * sth,
        r * Va * cth - p * Va * sth - g * cth * sph,
        -q * Va * cth - g * cth * cph,
    )


def accel_jacobian(phi: float, theta: float, p: float, q: float, r: float, Va: float,
                   g: float) -> tuple[tuple[float, float], ...]:
    """dh/dx, 3×2 (chapter p. 196, times g)."""
    sph, cph = math.sin(phi), math.cos(phi)
    sth, cth = math.sin(theta), math.cos(theta)
    return (
        (0.0, q * Va * cth + g * cth),
        (-g * cph * cth, -r * Va * sth - p * Va * cth + g * sph * sth),
        (g * sph * cth, (q * Va + g * cph) * sth),
    )


def _H(x: np.ndarray, p: float, q: float, r: float, Va: float, g: float) -> np.ndarray:
    return np.array(accel_jacobian(x[0, 0], x[1, 0], p, q, r, Va, g))


def _h(x: np.ndarray, p: float, q: float, r: float, Va: float, g: float) -> np.ndarray:
    return np.array(accel_model(x[0, 0], x[1, 0], p, q, r, Va, g)).reshape(3, 1)


class AttitudeEKF(ContinuousDiscreteEKF):
    """Roll/pitch EKF at output period ``T_out`` (one physics step) with gyro noise ``gyro_sigma``
    sampled every ``T_out``."""

    def __init__(
        self, T_out: float, gyro_sigma: float, g: float = 9.81,
        config: AttitudeEKFConfig = AttitudeEKFConfig(), x0: Sequence[float] = (0.0, 0.0),
    ) -> None:
        self.config = config
        self.g = g
        # Intensity of the gyro noise: sigma^2 per sample times the sample period.
        self.gyro_psd = gyro_sigma**2 * T_out
        super().__init__(
            2, 3, T_out, config.N, x0, np.eye(2) * config.p0, np.eye(2) * config.q_model
        )
        self.R = np.eye(3) * config.r_accel
        self._R_eye = np.eye(3)
        self.rejected = 0  # accelerometer samples refused by the gate

    def f(self, x: np.ndarray, u: Sequence[float]) -> np.ndarray:
        p, q, r = u[0], u[1], u[2]
        sph, cph, tth = math.sin(x[0]), math.cos(x[0]), math.tan(x[1])
        return np.array([p + q * sph * tth + r * cph * tth, q * cph - r * sph])

    def jacobian_f(self, x: np.ndarray, u: Sequence[float]) -> np.ndarray:
        q, r = u[1], u[2]
        sph, cph = math.sin(x[0]), math.cos(x[0])
        tth, cth = math.tan(x[1]), math.cos(x[1])
        return np.array([
            [q * cph * tth - r * sph * tth, (q * sph + r * cph) / (cth * cth)],
            [-q * sph - r * cph, 0.0],
        ])

    def process_noise(self, x: np.ndarray, u: Sequence[float]) -> np.ndarray:
        cth = math.cos(x[1])
        qm, gp = self.config.q_model, self.gyro_psd
        return np.array([[qm + gp / (cth * cth), 0.0], [0.0, qm + gp]])

    def propagate(self, u: Sequence[float]) -> None:
        """``ContinuousDiscreteEKF.propagate`` unrolled on floats (same arithmetic)."""
        p, q, r = u[0], u[1], u[2]
        h = self.T_out / self.N
        phi, theta = float(self.x[0, 0]), float(self.x[1, 0])
        P = self.P
        p00, p01, p11 = float(P[0, 0]), float(P[0, 1]), float(P[1, 1])
        p10 = float(P[1, 0])
        qm, gp = self.config.q_model, self.gyro_psd
        for _ in range(self.N):
            sph, cph, tth = math.sin(phi), math.cos(phi), math.tan(theta)
            phi, theta = phi + h * (p + q * sph * tth + r * cph * tth), \
                theta + h * (q * cph - r * sph)
            sph, cph = math.sin(phi), math.cos(phi)
            tth, cth = math.tan(theta), math.cos(theta)
            a00 = q * cph * tth - r * sph * tth
            a01 = (q * sph + r * cph) / (cth * cth)
            a10 = -q * sph - r * cph
            # A P + P A^T with a11 = 0, written element by element.
            p00, p01, p10, p11 = (
                p00 + h * ((a00 * p00 + a01 * p10) + (p00 * a00 + p01 * a01)
                           + qm + gp / (cth * cth)),
                p01 + h * ((a00 * p01 + a01 * p11) + p00 * a10),
                p10 + h * (a10 * p00 + (p10 * a00 + p11 * a01)),
                p11 + h * (a10 * p01 + p10 * a10 + qm + gp),
            )
        self.x = np.array([[phi], [theta]])
        self.P = np.array([[p00, p01], [p10, p11]])
        self.x_prior = self.x
        self.P_prior = self.P

    def update_accel(self, accel: Sequence[float], p: float, q: float, r: float,
                     Va: float) -> bool:
        """Measurement update with one accelerometer sample (m/s^2); False if gated out.

        filterpy's update has no gate (``filterpy/kalman/EKF.py``), so it runs and its squared
        Mahalanobis distance y^T S^-1 y of the prior innovation decides: above the gate the
        prior estimate and covariance are put back.
        """
        z = np.array(accel, dtype=float).reshape(3, 1)
        x_prior, P_prior = self.x, self.P
        R = self.R
        if self.config.r_rate > 0.0:
            R = self._R_eye * (self.config.r_accel
                               + self.config.r_rate * (p * p + q * q + r * r) * Va * Va)
        self.correct(z, _H, _h, R, args=(p, q, r, Va, self.g))
        gate = self.config.gate
        if gate is not None and self.mahalanobis**2 > gate:
            self.x, self.P = x_prior, P_prior
            self.x_post, self.P_post = x_prior, P_prior
            self.rejected += 1
            return False
        return True
