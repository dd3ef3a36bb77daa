"""The continuous-discrete extended Kalman filter of Beard 2007, Algorithm 2, on filterpy.

Propagation is ours: every output period T_out the estimate and covariance are integrated in N
Euler sub-steps (Algorithm 2 steps 3–6),

    x <- x + (T_out/N) f(x, u);  A <- df/dx at x;  P <- P + (T_out/N)(A P + P A^T + Q_c(x, u)),

where Q_c is the continuous-time process-noise intensity (the chapter's G Q G^T). filterpy's
``ExtendedKalmanFilter.predict`` is linear only (x = F x + B u; ``filterpy/kalman/EKF.py``), so it
is not used. The measurement update is filterpy's ``ExtendedKalmanFilter.update`` unchanged: Joseph
form, x of shape (n, 1), z and h(x) of shape (m, 1), R per call (one filter fuses sensors of
different sizes), ``residual=`` for angle wrapping. Algorithm 2 prints the innovation as
y - C x; for a nonlinear h we use y - h(x), the standard EKF (Beard 2007, Algorithm 2, step 13).

Subclasses supply ``f``, ``jacobian_f`` and ``process_noise`` on 1-D float arrays. They may also
override ``propagate`` with an unrolled scalar version of the same arithmetic (the 2- and 3-state
filters here do, because numpy's per-call cost dominates on 2×2 matrices at 100 Hz);
``ContinuousDiscreteEKF.propagate`` stays the reference the tests compare them with.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

__all__ = ["ContinuousDiscreteEKF", "wrap_angle"]


def wrap_angle(a: float) -> float:
    """a wrapped into [-pi, pi)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


class ContinuousDiscreteEKF(ExtendedKalmanFilter):
    """Algorithm 2: N propagation sub-steps per ``T_out``, filterpy's update per measurement."""

    def __init__(
        self, dim_x: int, dim_z: int, T_out: float, N: int,
        x0: Sequence[float], P0: np.ndarray, Q: np.ndarray,
    ) -> None:
        if not T_out > 0.0:
            raise ValueError(f"T_out must be > 0, got {T_out}")
        if int(N) != N or N < 1:
            raise ValueError(f"N must be a positive integer, got {N}")
        super().__init__(dim_x, dim_z)
        self.T_out = float(T_out)
        self.N = int(N)
        self.x = np.asarray(x0, dtype=float).reshape(dim_x, 1)
        self.P = np.array(P0, dtype=float).reshape(dim_x, dim_x)
        self.Q = np.array(Q, dtype=float).reshape(dim_x, dim_x)
        self.x_prior = self.x.copy()
        self.P_prior = self.P.copy()

    # --- the model (subclasses) ------------------------------------------------------------

    def f(self, x: np.ndarray, u: Sequence[float]) -> np.ndarray:
        """x_dot = f(x, u) on a 1-D state."""
        raise NotImplementedError

    def jacobian_f(self, x: np.ndarray, u: Sequence[float]) -> np.ndarray:
        """A = df/dx at (x, u)."""
        raise NotImplementedError

    def process_noise(self, x: np.ndarray, u: Sequence[float]) -> np.ndarray:
        """Q_c(x, u), the continuous-time process-noise intensity; default the constant Q."""
        return self.Q

    # --- Algorithm 2 ---------------------------------------------------------------------

    def propagate(self, u: Sequence[float]) -> None:
        """Integrate x and P over one output period T_out in N Euler sub-steps."""
        h = self.T_out / self.N
        x = self.x[:, 0].copy()
        P = self.P
        for _ in range(self.N):
            x = x + h * self.f(x, u)
            A = self.jacobian_f(x, u)
            P = P + h * (A @ P + P @ A.T + self.process_noise(x, u))
        self.x = x.reshape(-1, 1)
        self.P = P
        self.x_prior = self.x.copy()
        self.P_prior = P.copy()

    def correct(
        self, z: np.ndarray, H: Callable[..., np.ndarray], h: Callable[..., np.ndarray],
        R: np.ndarray, args: tuple[Any, ...] = (),
        residual: Callable[[np.ndarray, np.ndarray], np.ndarray] = np.subtract,
    ) -> None:
        """One measurement update by filterpy (Joseph form); ``z`` of shape (m, 1)."""
        if z.ndim != 2 or z.shape[1] != 1:
            raise ValueError(f"z must have shape (m, 1) (filterpy broadcasts (m,)), got {z.shape}")
        self.update(z, H, h, R=R, args=args, hx_args=args, residual=residual)

    @property
    def state(self) -> np.ndarray:
        """The estimate as a 1-D array (a copy)."""
        return self.x[:, 0].copy()
