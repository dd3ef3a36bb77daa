"""Six-degree-of-freedom rigid-body dynamics of the Aerosonde, in pure scalar functions.

The model is mavsim's (``models/mav_dynamics_control.py``; Beard & McLain 2012, Ch. 3–4): a
quaternion state ``[pn, pe, pd, u, v, w, e0, e1, e2, e3, p, q, r]`` in NED, air data from the body
velocity minus the wind, lift and drag with the stall blend and the parabolic drag polar, the McLain
motor–propeller equilibrium, and RK4 with quaternion renormalisation.

These pure-Python functions are the reference: ``compiled.py`` is the same arithmetic compiled
with numba for the env's 100 Hz loop, and tests/envs/mav/test_compiled.py holds the two together.
Unlike mavsim, which holds the forces from the start of the step through all four RK4 stages,
``rk4_step`` re-evaluates air data and forces at every stage (the wind is held over the step).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mavsoccer.envs.mav.params import AEROSONDE, AerosondeParams

__all__ = [
    "air_data",
    "derivatives",
    "euler_to_quaternion",
    "forces_moments",
    "gravity_body",
    "motor_thrust_torque",
    "quaternion_to_euler",
    "rk4_step",
    "rotation_body_to_ned",
    "specific_force",
    "state_derivative",
]

State = Sequence[float]
Delta = Sequence[float]  # (delta_e, delta_a, delta_r, delta_t)
Wind = Sequence[float]  # (wn, we, wd) steady in NED, then (gu, gv, gw) gust in body axes


# --- quaternion utilities -------------------------------------------------------------------


def euler_to_quaternion(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """Unit quaternion (e0, e1, e2, e3) of the 3-2-1 Euler angles (book eq. B.3)."""
    cph, sph = math.cos(0.5 * phi), math.sin(0.5 * phi)
    cth, sth = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cps, sps = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (
        cps * cth * cph + sps * sth * sph,
        cps * cth * sph - sps * sth * cph,
        cps * sth * cph + sps * cth * sph,
        sps * cth * cph - cps * sth * sph,
    )


def quaternion_to_euler(e0: float, e1: float, e2: float, e3: float) -> tuple[float, float, float]:
    """3-2-1 Euler angles (phi, theta, psi) of a unit quaternion (book eq. B.1)."""
    phi = math.atan2(2.0 * (e0 * e1 + e2 * e3), e0 * e0 + e3 * e3 - e1 * e1 - e2 * e2)
    s = 2.0 * (e0 * e2 - e1 * e3)
    theta = math.asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
    psi = math.atan2(2.0 * (e0 * e3 + e1 * e2), e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3)
    return phi, theta, psi


def rotation_body_to_ned(
    e0: float, e1: float, e2: float, e3: float
) -> tuple[tuple[float, float, float], ...]:
    """Rotation matrix R (rows) with v_ned = R v_body."""
    e00, e11, e22, e33 = e0 * e0, e1 * e1, e2 * e2, e3 * e3
    return (
        (e11 + e00 - e22 - e33, 2.0 * (e1 * e2 - e3 * e0), 2.0 * (e1 * e3 + e2 * e0)),
        (2.0 * (e1 * e2 + e3 * e0), e22 + e00 - e11 - e33, 2.0 * (e2 * e3 - e1 * e0)),
        (2.0 * (e1 * e3 - e2 * e0), 2.0 * (e2 * e3 + e1 * e0), e33 + e00 - e11 - e22),
    )


def gravity_body(
    e0: float, e1: float, e2: float, e3: float, g: float
) -> tuple[float, float, float]:
    """Gravity acceleration in body axes, R^T (0, 0, g)."""
    return (
        2.0 * g * (e1 * e3 - e2 * e0),
        2.0 * g * (e2 * e3 + e1 * e0),
        g * (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2),
    )


# --- air data, propulsion, forces ---------------------------------------------------------


def air_data(state: State, wind: Wind) -> tuple[float, float, float, float, float, float]:
    """(Va, alpha, beta, u_r, v_r, w_r) of the body velocity relative to the air mass.

    The steady wind (NED) is rotated into body axes and the body-axis gust added (mavsim
    ``_update_velocity_data``). beta = asin(v_r / sqrt(u_r^2 + w_r^2)) as in mavsim's check; the
    textbook asin(v_r / Va) misses the wind case of mavsim's ``launch_files/chap04/chap4_check.py``.
    """
    e0, e1, e2, e3 = state[6], state[7], state[8], state[9]
    wn, we, wd = wind[0], wind[1], wind[2]
    # R^T w_steady, written out.
    wbx = (e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3) * wn + 2.0 * (e1 * e2 + e3 * e0) * we \
        + 2.0 * (e1 * e3 - e2 * e0) * wd
    wby = 2.0 * (e1 * e2 - e3 * e0) * wn + (e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3) * we \
        + 2.0 * (e2 * e3 + e1 * e0) * wd
    wbz = 2.0 * (e1 * e3 + e2 * e0) * wn + 2.0 * (e2 * e3 - e1 * e0) * we \
        + (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2) * wd
    ur = state[3] - wbx - wind[3]
    vr = state[4] - wby - wind[4]
    wr = state[5] - wbz - wind[5]
    Va = math.sqrt(ur * ur + vr * vr + wr * wr)
    alpha = math.atan2(wr, ur)
    uw = math.sqrt(ur * ur + wr * wr)
    beta = math.asin(vr / uw) if uw > 0.0 else 0.0
    return Va, alpha, beta, ur, vr, wr


def motor_thrust_torque(
    Va: float, delta_t: float, P: AerosondeParams = AEROSONDE
) -> tuple[float, float]:
    """Propeller thrust T_p and torque Q_p (the propeller model of McLain's supplement to Beard &
    McLain 2012, as in mavsim)."""
    rho, D = P.rho, P.D_prop
    v_in = P.V_max * delta_t
    two_pi = 2.0 * math.pi
    a = P.C_Q0 * rho * D**5 / two_pi**2
    b = P.C_Q1 * rho * D**4 * Va / two_pi + P.KQ * P.KV / P.R_motor
    c = P.C_Q2 * rho * D**3 * Va * Va - P.KQ * v_in / P.R_motor + P.KQ * P.i0
    disc = b * b - 4.0 * a * c
    # disc < 0 only for throttle far below 0 (outside the actuator's range); clamp, never NaN.
    omega = (-b + math.sqrt(disc if disc > 0.0 else 0.0)) / (2.0 * a)
    J = two_pi * Va / (omega * D)
    C_T = P.C_T2 * J * J + P.C_T1 * J + P.C_T0
    C_Q = P.C_Q2 * J * J + P.C_Q1 * J + P.C_Q0
    n2 = (omega / two_pi) ** 2
    return rho * n2 * D**4 * C_T, rho * n2 * D**5 * C_Q


def forces_moments(
    state: State, delta: Delta, Va: float, alpha: float, beta: float,
    P: AerosondeParams = AEROSONDE,
) -> tuple[float, float, float, float, float, float, float, float]:
    """Body forces and moments (fx, fy, fz, Mx, My, Mz) with gravity, plus (T_p, Q_p).

    The air data are arguments, not recomputed from the state: mavsim's chap-4 check evaluates
    its case 2 with stale air data (mavsim ``launch_files/chap04/chap4_check.py``), and the RK4
    stages pass fresh ones.
    """
    e0, e1, e2, e3 = state[6], state[7], state[8], state[9]
    p, q, r = state[10], state[11], state[12]
    de, da, dr, dt = delta[0], delta[1], delta[2], delta[3]
    mg = P.mass * P.gravity
    fgx = 2.0 * mg * (e1 * e3 - e2 * e0)
    fgy = 2.0 * mg * (e2 * e3 + e1 * e0)
    fgz = mg * (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2)

    qbar = 0.5 * P.rho * Va * Va * P.S_wing
    ca, sa = math.cos(alpha), math.sin(alpha)
    # Stall blend sigma(alpha); the exponents are clipped so that a tumbling state cannot overflow.
    M, a0 = P.M, P.alpha0
    x1 = -M * (alpha - a0)
    x2 = M * (alpha + a0)
    t1 = math.exp(x1 if x1 < 700.0 else 700.0)
    t2 = math.exp(x2 if x2 < 700.0 else 700.0)
    sigma = (1.0 + t1 + t2) / ((1.0 + t1) * (1.0 + t2))
    CL_lin = P.C_L_0 + P.C_L_alpha * alpha
    CL = (1.0 - sigma) * CL_lin + sigma * (2.0 * math.copysign(1.0, alpha) * sa * sa * ca)
    CD = P.C_D_p + CL_lin * CL_lin / (math.pi * P.e * P.AR)
    if Va > 0.0:
        cq = P.c * q / (2.0 * Va)
        bp = P.b * p / (2.0 * Va)
        br = P.b * r / (2.0 * Va)
    else:
        cq = bp = br = 0.0
    F_lift = qbar * (CL + P.C_L_q * cq + P.C_L_delta_e * de)
    F_drag = qbar * (CD + P.C_D_q * cq + P.C_D_delta_e * de)

    T_p, Q_p = motor_thrust_torque(Va, dt, P)

    fx = fgx + T_p - ca * F_drag + sa * F_lift
    fy = fgy + qbar * (P.C_Y_0 + P.C_Y_beta * beta + P.C_Y_p * bp + P.C_Y_r * br
                       + P.C_Y_delta_a * da + P.C_Y_delta_r * dr)
    fz = fgz - sa * F_drag - ca * F_lift
    qbar_b = qbar * P.b
    Mx = qbar_b * (P.C_ell_0 + P.C_ell_beta * beta + P.C_ell_p * bp + P.C_ell_r * br
                   + P.C_ell_delta_a * da + P.C_ell_delta_r * dr) - Q_p
    My = qbar * P.c * (P.C_m_0 + P.C_m_alpha * alpha + P.C_m_q * cq + P.C_m_delta_e * de)
    Mz = qbar_b * (P.C_n_0 + P.C_n_beta * beta + P.C_n_p * bp + P.C_n_r * br
                   + P.C_n_delta_a * da + P.C_n_delta_r * dr)
    return fx, fy, fz, Mx, My, Mz, T_p, Q_p


def specific_force(
    state: State, fm: Sequence[float], P: AerosondeParams = AEROSONDE
) -> tuple[float, float, float]:
    """What an ideal body-mounted accelerometer reads: (forces - gravity)/m, in m/s^2.

    This is the chapter's Eq. (7), y = (u' + q w - r v)/g + sin(theta), ..., multiplied by g.
    """
    gx, gy, gz = gravity_body(state[6], state[7], state[8], state[9], P.gravity)
    m = P.mass
    return fm[0] / m - gx, fm[1] / m - gy, fm[2] / m - gz


# --- equations of motion ------------------------------------------------------------------


def derivatives(state: State, fm: Sequence[float], P: AerosondeParams = AEROSONDE) -> list[float]:
    """Time derivative of the 13-state for body forces/moments ``fm`` (book eqs. 3.14–3.17)."""
    u, v, w = state[3], state[4], state[5]
    e0, e1, e2, e3 = state[6], state[7], state[8], state[9]
    p, q, r = state[10], state[11], state[12]
    fx, fy, fz, l, m, n = fm[0], fm[1], fm[2], fm[3], fm[4], fm[5]
    mass = P.mass
    pn_dot = (e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3) * u + 2.0 * (e1 * e2 - e3 * e0) * v \
        + 2.0 * (e1 * e3 + e2 * e0) * w
    pe_dot = 2.0 * (e1 * e2 + e3 * e0) * u + (e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3) * v \
        + 2.0 * (e2 * e3 - e1 * e0) * w
    pd_dot = 2.0 * (e1 * e3 - e2 * e0) * u + 2.0 * (e2 * e3 + e1 * e0) * v \
        + (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2) * w
    return [
        pn_dot,
        pe_dot,
        pd_dot,
        r * v - q * w + fx / mass,
        p * w - r * u + fy / mass,
        q * u - p * v + fz / mass,
        0.5 * (-p * e1 - q * e2 - r * e3),
        0.5 * (p * e0 + r * e2 - q * e3),
        0.5 * (q * e0 - r * e1 + p * e3),
        0.5 * (r * e0 + q * e1 - p * e2),
        P.gamma1 * p * q - P.gamma2 * q * r + P.gamma3 * l + P.gamma4 * n,
        P.gamma5 * p * r - P.gamma6 * (p * p - r * r) + m / P.Jy,
        P.gamma7 * p * q - P.gamma1 * q * r + P.gamma4 * l + P.gamma8 * n,
    ]


def state_derivative(
    state: State, delta: Delta, wind: Wind, P: AerosondeParams = AEROSONDE
) -> tuple[list[float], tuple[float, ...], tuple[float, ...]]:
    """(x_dot, air data, forces/moments) with air data evaluated at ``state``."""
    air = air_data(state, wind)
    fm = forces_moments(state, delta, air[0], air[1], air[2], P)
    return derivatives(state, fm, P), air, fm


def rk4_step(
    state: State, delta: Delta, wind: Wind, dt: float, P: AerosondeParams = AEROSONDE,
    k1: Sequence[float] | None = None,
) -> list[float]:
    """One classical RK4 step of length ``dt`` with inputs and wind held; quaternion renormalised.

    ``k1`` may pass the derivative at ``state`` when the caller already has it (the env computes
    it anyway for the accelerometer), saving one force evaluation.
    """
    if k1 is None:
        k1 = state_derivative(state, delta, wind, P)[0]
    h2 = 0.5 * dt
    x2 = [s + h2 * d for s, d in zip(state, k1, strict=True)]
    k2 = state_derivative(x2, delta, wind, P)[0]
    x3 = [s + h2 * d for s, d in zip(state, k2, strict=True)]
    k3 = state_derivative(x3, delta, wind, P)[0]
    x4 = [s + dt * d for s, d in zip(state, k3, strict=True)]
    k4 = state_derivative(x4, delta, wind, P)[0]
    h6 = dt / 6.0
    out = [
        s + h6 * (a + 2.0 * b + 2.0 * c + d)
        for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
    ]
    norm = math.sqrt(out[6] ** 2 + out[7] ** 2 + out[8] ** 2 + out[9] ** 2)
    out[6] /= norm
    out[7] /= norm
    out[8] /= norm
    out[9] /= norm
    return out
