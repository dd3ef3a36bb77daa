"""The chapter's position/course EKF, "GPS smoothing" (Beard 2007 Sect. 6.2).

State x = (pn, pe, chi); inputs u = (Vg, q, r, phi, theta) — GPS ground speed, rate gyros and
the roll/pitch estimate; measurement GPS (pn, pe, chi) with C = I and the course innovation
wrapped into [-pi, pi):

    pn_dot = Vg cos(chi),  pe_dot = Vg sin(chi),  chi_dot = (q sin(phi) + r cos(phi)) / cos(theta)

chi_dot = psi_dot is exact only without wind or crab (Beard 2007, Sect. 6.2); the GPS bias is not
modelled, so the position error is bounded below by the bias (Beard 2007, Sect. 6.2).
The process noise is a diagonal Q for the neglected terms plus the gyro noise mapped into
chi_dot, σ_g² T_s / cos²(theta).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mavsoccer.estimators.cd_ekf import ContinuousDiscreteEKF, wrap_angle

__all__ = ["GPSEKF", "GPSEKFConfig", "course_residual"]


@dataclass(frozen=True)
class GPSEKFConfig:
    """Tuning of the GPS-smoothing EKF (our choice; mavsim's values are for a 7-state filter)."""

    N: int = 1  # sub-steps per output period (the output period is the 10 ms physics step)
    q_pos: float = 1.0  # m^2/s on pn and pe: ground-speed changes between 1 Hz fixes
    q_chi: float = 1e-3  # rad^2/s on chi: wind and sideslip make chi_dot differ from psi_dot
    p0_pos: float = 10.0**2  # m^2
    p0_chi: float = math.radians(10.0) ** 2


def course_residual(z: np.ndarray, hx: np.ndarray) -> np.ndarray:
    """z - h(x) with the course component wrapped (filterpy's ``residual=`` hook)."""
    y = z - hx
    y[2, 0] = wrap_angle(float(y[2, 0]))
    return y


def _H(x: np.ndarray) -> np.ndarray:
    return np.eye(3)


def _h(x: np.ndarray) -> np.ndarray:
    return x


class GPSEKF(ContinuousDiscreteEKF):
    """Position/course EKF at output period ``T_out``; ``R`` = diag(σn², σe², σχ²) of the GPS."""

    def __init__(
        self, T_out: float, gps_sigmas: Sequence[float], gyro_sigma: float,
        x0: Sequence[float] = (0.0, 0.0, 0.0), config: GPSEKFConfig = GPSEKFConfig(),
    ) -> None:
        self.config = config
        self.gyro_psd = gyro_sigma**2 * T_out
        P0 = np.diag([config.p0_pos, config.p0_pos, config.p0_chi])
        Q = np.diag([config.q_pos, config.q_pos, config.q_chi])
        super().__init__(3, 3, T_out, config.N, x0, P0, Q)
        # A floor keeps R invertible when the noise scale is zero.
        self.R = np.diag([max(s * s, 1e-6) for s in gps_sigmas])

    def f(self, x: np.ndarray, u: Sequence[float]) -> np.ndarray:
        Vg, q, r, phi, theta = u
        return np.array([
            Vg * math.cos(x[2]),
            Vg * math.sin(x[2]),
            (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta),
        ])

    def jacobian_f(self, x: np.ndarray, u: Sequence[float]) -> np.ndarray:
        Vg = u[0]
        return np.array([
            [0.0, 0.0, -Vg * math.sin(x[2])],
            [0.0, 0.0, Vg * math.cos(x[2])],
            [0.0, 0.0, 0.0],
        ])

    def process_noise(self, x: np.ndarray, u: Sequence[float]) -> np.ndarray:
        c = math.cos(u[4])
        cfg = self.config
        return np.diag([cfg.q_pos, cfg.q_pos, cfg.q_chi + self.gyro_psd / (c * c)])

    def propagate(self, u: Sequence[float]) -> None:
        """``ContinuousDiscreteEKF.propagate`` unrolled on floats (same arithmetic)."""
        Vg, q, r, phi, theta = u[0], u[1], u[2], u[3], u[4]
        h = self.T_out / self.N
        pn, pe, chi = float(self.x[0, 0]), float(self.x[1, 0]), float(self.x[2, 0])
        P = self.P.tolist()
        cth = math.cos(theta)
        chi_dot = (q * math.sin(phi) + r * math.cos(phi)) / cth
        cfg = self.config
        qp, qc = cfg.q_pos, cfg.q_chi + self.gyro_psd / (cth * cth)
        (p00, p01, p02), (p10, p11, p12), (p20, p21, p22) = P
        for _ in range(self.N):
            pn, pe, chi = pn + h * Vg * math.cos(chi), pe + h * Vg * math.sin(chi), \
                chi + h * chi_dot
            a0, a1 = -Vg * math.sin(chi), Vg * math.cos(chi)
            # A has only a02 = a0 and a12 = a1: (A P)_ij = a_i P_2j, (P A^T)_ij = P_i2 a_j.
            p00, p01, p02, p10, p11, p12, p20, p21, p22 = (
                p00 + h * (a0 * p20 + p02 * a0 + qp),
                p01 + h * (a0 * p21 + p02 * a1),
                p02 + h * (a0 * p22),
                p10 + h * (a1 * p20 + p12 * a0),
                p11 + h * (a1 * p21 + p12 * a1 + qp),
                p12 + h * (a1 * p22),
                p20 + h * (p22 * a0),
                p21 + h * (p22 * a1),
                p22 + h * qc,
            )
        P = [[p00, p01, p02], [p10, p11, p12], [p20, p21, p22]]
        self.x = np.array([[pn], [pe], [wrap_angle(chi)]])
        self.P = np.array(P)
        self.x_prior = self.x
        self.P_prior = self.P

    def update_gps(self, pn: float, pe: float, chi: float) -> None:
        """Measurement update with one GPS fix; the course state is re-wrapped afterwards."""
        z = np.array([[pn], [pe], [chi]])
        self.correct(z, _H, _h, self.R, residual=course_residual)
        self.x[2, 0] = wrap_angle(float(self.x[2, 0]))
