"""Steady wind plus Dryden gusts (Beard & McLain 2012, Sect. 4.4; mavsim
``models/wind_simulation.py``).

The gust filters are discretised exactly (Van Loan) for the physics step. The book's gains
(σ √(2Va/(π L)) etc.) give a variance of σ² for white noise of *one-sided* unit spectral
density; driven by white noise of unit two-sided density they would give σ²/π. We drive them
with two-sided density π, so that each gust's standard deviation is the tabled σ whatever the
step (tests/envs/mav/test_wind_sensors.py). Their output is in body axes;
the filters use a fixed nominal airspeed (25 m/s), as mavsim's template asks. All random numbers
come from the caller (the env's ``np_random``), five standard normals per step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import cholesky, expm

__all__ = ["WIND_LEVELS", "DrydenGusts", "WindLevel", "draw_steady_wind"]


@dataclass(frozen=True)
class WindLevel:
    """A named wind condition: steady-wind speed range and Dryden gust parameters."""

    steady_speed_max: float  # m/s; speed ~ U(0, max), direction ~ U(-pi, pi), horizontal
    sigma_u: float  # = sigma_v, m/s
    sigma_w: float
    L_u: float  # = L_v, m
    L_w: float

    @property
    def gusty(self) -> bool:
        return self.sigma_u > 0.0 or self.sigma_w > 0.0


WIND_LEVELS: dict[str, WindLevel] = {
    "none": WindLevel(0.0, 0.0, 0.0, 200.0, 50.0),
    # Steady wind up to 4 m/s: mavsim's Simulink default (3, 2, 0) is 3.6 m/s, the chap-10 test
    # (3, -3) 4.2 m/s. Gusts: book Table 4.1, low altitude (50 m), light.
    "light": WindLevel(4.0, 1.06, 0.7, 200.0, 50.0),
    # Twice the steady range; book Table 4.1, low altitude, moderate.
    "moderate": WindLevel(8.0, 2.12, 1.4, 200.0, 50.0),
}


def draw_steady_wind(level: WindLevel, rng: np.random.Generator) -> tuple[float, float, float]:
    """A horizontal steady wind (wn, we, 0) for one episode."""
    if level.steady_speed_max <= 0.0:
        return 0.0, 0.0, 0.0
    speed = float(rng.uniform(0.0, level.steady_speed_max))
    direction = float(rng.uniform(-math.pi, math.pi))
    return speed * math.cos(direction), speed * math.sin(direction), 0.0


def _discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, chol(Q_d)) of x' = A x + B n, n white noise of two-sided density pi (Van Loan)."""
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = math.pi * (B @ B.T)
    M[n:, n:] = A.T
    E = expm(M * dt)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    Qd = 0.5 * (Qd + Qd.T)
    return Phi, cholesky(Qd, lower=True)


class DrydenGusts:
    """Body-axis gusts (gu, gv, gw) from the three Dryden filters, stepped with ``dt``."""

    def __init__(self, level: WindLevel, dt: float, Va: float = 25.0) -> None:
        self.level = level
        self.dt = dt
        su, sw, Lu, Lw = level.sigma_u, level.sigma_w, level.L_u, level.L_w
        # H_u = su sqrt(2Va/(pi Lu)) / (s + Va/Lu): one state.
        a = Va / Lu
        self._u_phi = math.exp(-a * dt)
        self._u_in = math.sqrt(math.pi * (1.0 - math.exp(-2.0 * a * dt)) / (2.0 * a))
        self._u_gain = su * math.sqrt(2.0 * Va / (math.pi * Lu))
        # H_v, H_w = s sqrt(3Va/(pi L)) (s + Va/(sqrt3 L)) / (s + Va/L)^2: controllable form.
        self._v = self._second_order(su, Lu, Va, dt)
        self._w = self._second_order(sw, Lw, Va, dt)
        self.reset()

    @staticmethod
    def _second_order(sigma: float, L: float, Va: float, dt: float) -> tuple[float, ...]:
        a = Va / L
        A = np.array([[0.0, 1.0], [-a * a, -2.0 * a]])
        B = np.array([[0.0], [1.0]])
        Phi, C = _discretise(A, B, dt)
        gain = sigma * math.sqrt(3.0 * Va / (math.pi * L))
        zero = Va / (math.sqrt(3.0) * L)
        return (*Phi.ravel().tolist(), C[0, 0], C[1, 0], C[1, 1], gain * zero, gain)

    def reset(self) -> None:
        self._xu = 0.0
        self._xv = [0.0, 0.0]
        self._xw = [0.0, 0.0]
        self.gust = (0.0, 0.0, 0.0)

    def step(self, n: Sequence[float]) -> tuple[float, float, float]:
        """Advance one step with five standard normals ``n``; return the new gust."""
        if not self.level.gusty:
            return self.gust
        self._xu = self._u_phi * self._xu + self._u_in * n[0]
        gu = self._u_gain * self._xu
        gv = self._step2(self._xv, self._v, n[1], n[2])
        gw = self._step2(self._xw, self._w, n[3], n[4])
        self.gust = (gu, gv, gw)
        return self.gust

    @staticmethod
    def _step2(x: list[float], c: tuple[float, ...], n1: float, n2: float) -> float:
        p00, p01, p10, p11, l00, l10, l11, c0, c1 = c
        x0, x1 = x
        x[0] = p00 * x0 + p01 * x1 + l00 * n1
        x[1] = p10 * x0 + p11 * x1 + l10 * n1 + l11 * n2
        return c0 * x[0] + c1 * x[1]
