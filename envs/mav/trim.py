"""Trim solver and the transfer-function coefficients the autopilot gains are computed from.

``compute_trim`` is mavsim's ``compute_trim`` (``models/trim.py``; checked by
``launch_files/chap05/chap5_check.py``): minimise
``||x_dot* - f(x, delta)||^2`` over the state and inputs, for the state-derivative entries 3…13
(pd_dot and the body accelerations, quaternion and rate derivatives), subject to
``||(u, v, w)|| = Va``, ``v = 0``, a unit quaternion with ``e1 = e3 = 0`` (zero roll and yaw)
and zero body rates. With the propeller torque and ``v = phi = 0`` forced, the problem is a
least-squares compromise, not an exact equilibrium (the side force of the aileron and rudder
trim is left over), which is why mavsim's alpha_trim and theta_trim differ in the 7th digit.
We solve the same problem to convergence.

Note (measured, tests/envs/mav/test_trim.py): the trim state that mavsim's ``chap5_check.py``
prints and hard-codes is *not* a converged solution of this problem for this model: mavsim's own
``f_euler`` at it shows w_dot = 9.99e-3 m/s^2. Our solver reaches a residual ~30,000 times
smaller; its alpha differs from the published one by 9.6e-5 rad. The transfer-function
coefficients evaluated at the published trim reproduce mavsim's printout to 1e-14.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from mavsoccer.envs.mav.dynamics import (
    air_data,
    derivatives,
    euler_to_quaternion,
    forces_moments,
    motor_thrust_torque,
    quaternion_to_euler,
)
from mavsoccer.envs.mav.params import AEROSONDE, AerosondeParams

__all__ = ["Trim", "TransferFunctions", "compute_trim", "transfer_functions"]

_NO_WIND = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Trim:
    """A trim point: the 13-state (at the origin, 100 m up) and the inputs (de, da, dr, dt)."""

    Va: float
    gamma: float
    state: tuple[float, ...]
    delta: tuple[float, float, float, float]
    cost: float

    @property
    def alpha(self) -> float:
        return air_data(self.state, _NO_WIND)[1]

    @property
    def theta(self) -> float:
        return quaternion_to_euler(*self.state[6:10])[1]


def _objective(x: np.ndarray, Va: float, gamma: float, P: AerosondeParams) -> float:
    state = x[:13].tolist()
    delta = x[13:17].tolist()
    Va_s, alpha, beta = air_data(state, _NO_WIND)[:3]
    f = derivatives(state, forces_moments(state, delta, Va_s, alpha, beta, P), P)
    desired = [0.0] * 13
    desired[2] = -Va * math.sin(gamma)
    return float(sum((desired[i] - f[i]) ** 2 for i in range(2, 13)))


def compute_trim(
    Va: float = 25.0, gamma: float = 0.0, P: AerosondeParams = AEROSONDE, altitude: float = 100.0
) -> Trim:
    """Wings-level trim at airspeed ``Va`` and flight-path angle ``gamma`` (mavsim's problem)."""
    e = euler_to_quaternion(0.0, gamma, 0.0)
    x0 = np.array([0.0, 0.0, -altitude, Va, 0.0, 0.0, *e, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5])

    def constraints(x: np.ndarray) -> np.ndarray:
        return np.array([
            x[3] ** 2 + x[4] ** 2 + x[5] ** 2 - Va**2,
            x[4],
            x[6] ** 2 + x[7] ** 2 + x[8] ** 2 + x[9] ** 2 - 1.0,
            x[7],
            x[9],
            x[10],
            x[11],
            x[12],
            # The position does not enter f; pin it so the problem is well posed.
            x[0],
            x[1],
            x[2] + altitude,
        ])

    res = minimize(
        _objective, x0, args=(Va, gamma, P), method="SLSQP",
        constraints={"type": "eq", "fun": constraints},
        bounds=[(None, None)] * 16 + [(0.0, 1.0)],
        options={"ftol": 1e-15, "maxiter": 500},
    )
    x = res.x
    # Polish the free variables (u, w, e0, e2 and the four inputs, with the constraints
    # eliminated: u = Va cos a, w = Va sin a, e = (cos t/2, 0, sin t/2, 0)) by Newton-like
    # least squares, so that the result does not depend on SLSQP's stopping rule.
    a0 = math.atan2(x[5], x[3])
    t0 = 2.0 * math.atan2(x[8], x[6])
    z0 = np.array([a0, t0, *x[13:17]])

    def full(z: np.ndarray) -> np.ndarray:
        a, t = z[0], z[1]
        return np.array([0.0, 0.0, -altitude, Va * math.cos(a), 0.0, Va * math.sin(a),
                         math.cos(t / 2), 0.0, math.sin(t / 2), 0.0, 0.0, 0.0, 0.0, *z[2:6]])

    res2 = minimize(lambda z: _objective(full(z), Va, gamma, P), z0, method="BFGS",
                    options={"gtol": 1e-13, "maxiter": 2000})
    best = res2.x if res2.fun <= _objective(full(z0), Va, gamma, P) else z0
    xf = full(best)
    return Trim(
        Va=Va,
        gamma=gamma,
        state=tuple(float(v) for v in xf[:13]),
        delta=tuple(float(v) for v in xf[13:17]),  # type: ignore[arg-type]
        cost=_objective(xf, Va, gamma, P),
    )


@dataclass(frozen=True)
class TransferFunctions:
    """The book's Ch. 5 transfer-function coefficients at a trim point (Beard & McLain 2012, Ch.
    5)."""

    Va_trim: float
    alpha_trim: float
    theta_trim: float
    a_phi1: float
    a_phi2: float
    a_theta1: float
    a_theta2: float
    a_theta3: float
    a_V1: float
    a_V2: float
    a_V3: float
    dT_dVa: float
    dT_ddelta_t: float


def transfer_functions(
    state: tuple[float, ...] | list[float], delta: tuple[float, ...] | list[float],
    P: AerosondeParams = AEROSONDE,
) -> TransferFunctions:
    """a_phi1…a_V3 at a trim ``state``/``delta`` with mavsim's formulas (``compute_models.py``).

    dT/dVa and dT/d(delta_t) are forward differences with step 0.01: that is the step that
    reproduces mavsim's printed 90.279…/−2.3522… (the exact derivative is 89.51). a_V1 uses the
    *linear* drag C_D_0 + C_D_alpha alpha, inconsistent with the parabolic drag of the force
    model; mavsim does the same, and so do we so that the gains match.
    """
    Va, alpha, _ = air_data(state, _NO_WIND)[:3]
    theta = quaternion_to_euler(*state[6:10])[1]
    de, dt = delta[0], delta[3]
    rho, S, b, c = P.rho, P.S_wing, P.b, P.c
    eps = 1e-2
    T0 = motor_thrust_torque(Va, dt, P)[0]
    dT_dVa = (motor_thrust_torque(Va + eps, dt, P)[0] - T0) / eps
    dT_ddt = (motor_thrust_torque(Va, dt + eps, P)[0] - T0) / eps
    k_theta = rho * Va**2 * c * S / (2.0 * P.Jy)
    return TransferFunctions(
        Va_trim=Va,
        alpha_trim=alpha,
        theta_trim=theta,
        a_phi1=-0.5 * rho * Va**2 * S * b * P.C_p_p * b / (2.0 * Va),
        a_phi2=0.5 * rho * Va**2 * S * b * P.C_p_delta_a,
        a_theta1=-k_theta * P.C_m_q * c / (2.0 * Va),
        a_theta2=-k_theta * P.C_m_alpha,
        a_theta3=k_theta * P.C_m_delta_e,
        a_V1=(rho * Va * S / P.mass) * (P.C_D_0 + P.C_D_alpha * alpha + P.C_D_delta_e * de)
        - dT_dVa / P.mass,
        a_V2=dT_ddt / P.mass,
        a_V3=P.gravity * math.cos(theta - alpha),
        dT_dVa=dT_dVa,
        dT_ddelta_t=dT_ddt,
    )
