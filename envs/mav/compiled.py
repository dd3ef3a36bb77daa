"""The 100 Hz flight physics compiled with numba: forces and moments, RK4, Dryden gusts, sensors
and the autopilot's loops, for aircraft held in arrays.

The equations are those of the pure-Python reference modules, written the same way and in the
same order so that the compiled and reference flights agree to rounding
(tests/envs/mav/test_compiled.py):

- air data, forces and moments, propeller: ``dynamics.py`` (Beard & McLain, *Small Unmanned
  Aircraft*, 2012, eqs. 2.7, 4.6-4.19, and McLain's propulsion addendum; mavsim
  ``models/mav_dynamics_control.py``);
- the equations of motion: Beard & McLain eqs. 3.14-3.17 with the quaternion kinematics (B.3);
- RK4 with the air data and forces re-evaluated at every stage, the quaternion renormalised;
- Dryden gusts: ``wind.py`` (Beard & McLain Sect. 4.4), exact discretisation, coefficients
  computed in Python by ``DrydenGusts`` and handed over as a tuple;
- sensors: ``sensors.py`` (Beard 2007 Sect. 2);
- autopilot: ``autopilot.py`` (Beard & McLain Ch. 6, successive loop closure).

Constants travel as named tuples (numba compiles attribute access on them), state as float64
arrays, one row per aircraft. Nothing here allocates per step except RK4's stage vectors.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import fields

import numba
import numpy as np

from mavsoccer.envs.mav.params import AEROSONDE, AerosondeParams

__all__ = [
    "AeroConsts",
    "AutopilotConsts",
    "SensorConsts",
    "aero_consts",
    "air_data",
    "autopilot_attitude",
    "autopilot_course",
    "derivatives",
    "forces_moments",
    "gust_step",
    "motor_thrust_torque",
    "rk4_step",
    "sense",
    "state_derivative",
    "true_estimate",
]

_jit = numba.njit(cache=True, nogil=True)

AeroConsts = namedtuple("AeroConsts", [f.name for f in fields(AerosondeParams)])
"""Every field of ``AerosondeParams`` (derived ones included) as a numba-friendly tuple."""

SensorConsts = namedtuple("SensorConsts", [
    "gyro_sigma", "accel_sigma", "static_pres_sigma", "diff_pres_sigma", "gps_every", "gps_gm",
    "gps_n_sigma", "gps_e_sigma", "gps_h_sigma", "gps_Vg_sigma", "gps_course_sigma",
    "ground_altitude", "rho", "gravity", "mass",
])

AutopilotConsts = namedtuple("AutopilotConsts", [
    "dt", "roll_kp", "roll_kd", "course_kp", "course_ki", "pitch_kp", "pitch_kd",
    "altitude_kp", "altitude_ki", "airspeed_kp", "airspeed_ki", "yaw_damper_kr",
    "yaw_damper_p_wo", "de0", "da0", "dr0", "dt0", "theta_trim", "delta_max", "phi_c_max",
    "theta_c_max",
])

# Autopilot memory, one row per aircraft.
AP_INT_COURSE, AP_INT_ALTITUDE, AP_INT_AIRSPEED, AP_WASHOUT, AP_PHI_C, AP_THETA_C = range(6)
AP_SIZE = 6


def aero_consts(P: AerosondeParams = AEROSONDE) -> AeroConsts:
    """The airframe constants of ``P`` for the compiled functions."""
    return AeroConsts(*(float(getattr(P, f.name)) for f in fields(AerosondeParams)))


# --- air data, propulsion, forces (dynamics.py) ------------------------------------------------


@_jit
def air_data(x, wind):
    """(Va, alpha, beta, u_r, v_r, w_r): body velocity minus steady wind (rotated) and gust."""
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    wn, we, wd = wind[0], wind[1], wind[2]
    wbx = (e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3) * wn + 2.0 * (e1 * e2 + e3 * e0) * we \
        + 2.0 * (e1 * e3 - e2 * e0) * wd
    wby = 2.0 * (e1 * e2 - e3 * e0) * wn + (e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3) * we \
        + 2.0 * (e2 * e3 + e1 * e0) * wd
    wbz = 2.0 * (e1 * e3 + e2 * e0) * wn + 2.0 * (e2 * e3 - e1 * e0) * we \
        + (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2) * wd
    ur = x[3] - wbx - wind[3]
    vr = x[4] - wby - wind[4]
    wr = x[5] - wbz - wind[5]
    Va = math.sqrt(ur * ur + vr * vr + wr * wr)
    alpha = math.atan2(wr, ur)
    uw = math.sqrt(ur * ur + wr * wr)
    beta = math.asin(vr / uw) if uw > 0.0 else 0.0
    return Va, alpha, beta, ur, vr, wr


@_jit
def motor_thrust_torque(Va, delta_t, P):
    """Propeller thrust and torque at the motor-propeller equilibrium speed (McLain addendum)."""
    rho, D = P.rho, P.D_prop
    v_in = P.V_max * delta_t
    two_pi = 2.0 * math.pi
    a = P.C_Q0 * rho * D**5 / two_pi**2
    b = P.C_Q1 * rho * D**4 * Va / two_pi + P.KQ * P.KV / P.R_motor
    c = P.C_Q2 * rho * D**3 * Va * Va - P.KQ * v_in / P.R_motor + P.KQ * P.i0
    disc = b * b - 4.0 * a * c
    omega = (-b + math.sqrt(disc if disc > 0.0 else 0.0)) / (2.0 * a)
    J = two_pi * Va / (omega * D)
    C_T = P.C_T2 * J * J + P.C_T1 * J + P.C_T0
    C_Q = P.C_Q2 * J * J + P.C_Q1 * J + P.C_Q0
    n2 = (omega / two_pi) ** 2
    return rho * n2 * D**4 * C_T, rho * n2 * D**5 * C_Q


@_jit
def forces_moments(x, de, da, dr, dt, Va, alpha, beta, P):
    """(fx, fy, fz, Mx, My, Mz, T_p, Q_p): gravity, lift/drag with the stall blend, side force,
    propeller and the aerodynamic moments, in body axes."""
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    p, q, r = x[10], x[11], x[12]
    mg = P.mass * P.gravity
    fgx = 2.0 * mg * (e1 * e3 - e2 * e0)
    fgy = 2.0 * mg * (e2 * e3 + e1 * e0)
    fgz = mg * (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2)

    qbar = 0.5 * P.rho * Va * Va * P.S_wing
    ca, sa = math.cos(alpha), math.sin(alpha)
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


# --- equations of motion ------------------------------------------------------------------


@_jit
def derivatives(x, fx, fy, fz, l, m, n, P, out):
    """x_dot of the 13-state into ``out`` (Beard & McLain eqs. 3.14-3.17, quaternion form)."""
    u, v, w = x[3], x[4], x[5]
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    p, q, r = x[10], x[11], x[12]
    mass = P.mass
    out[0] = (e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3) * u + 2.0 * (e1 * e2 - e3 * e0) * v \
        + 2.0 * (e1 * e3 + e2 * e0) * w
    out[1] = 2.0 * (e1 * e2 + e3 * e0) * u + (e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3) * v \
        + 2.0 * (e2 * e3 - e1 * e0) * w
    out[2] = 2.0 * (e1 * e3 - e2 * e0) * u + 2.0 * (e2 * e3 + e1 * e0) * v \
        + (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2) * w
    out[3] = r * v - q * w + fx / mass
    out[4] = p * w - r * u + fy / mass
    out[5] = q * u - p * v + fz / mass
    out[6] = 0.5 * (-p * e1 - q * e2 - r * e3)
    out[7] = 0.5 * (p * e0 + r * e2 - q * e3)
    out[8] = 0.5 * (q * e0 - r * e1 + p * e3)
    out[9] = 0.5 * (r * e0 + q * e1 - p * e2)
    out[10] = P.gamma1 * p * q - P.gamma2 * q * r + P.gamma3 * l + P.gamma4 * n
    out[11] = P.gamma5 * p * r - P.gamma6 * (p * p - r * r) + m / P.Jy
    out[12] = P.gamma7 * p * q - P.gamma1 * q * r + P.gamma4 * l + P.gamma8 * n


@_jit
def state_derivative(x, delta, wind, P, out):
    """x_dot into ``out``; returns (Va, fx, fy, fz) for the sensors."""
    Va, alpha, beta, _, _, _ = air_data(x, wind)
    fx, fy, fz, l, m, n, _, _ = forces_moments(x, delta[0], delta[1], delta[2], delta[3],
                                               Va, alpha, beta, P)
    derivatives(x, fx, fy, fz, l, m, n, P, out)
    return Va, fx, fy, fz


@_jit
def rk4_step(x, delta, wind, dt, P, k1):
    """One classical RK4 step of ``x`` in place, inputs and wind held; ``k1`` = x_dot at x."""
    h2 = 0.5 * dt
    xs = np.empty(13)
    k2 = np.empty(13)
    k3 = np.empty(13)
    k4 = np.empty(13)
    for j in range(13):
        xs[j] = x[j] + h2 * k1[j]
    state_derivative(xs, delta, wind, P, k2)
    for j in range(13):
        xs[j] = x[j] + h2 * k2[j]
    state_derivative(xs, delta, wind, P, k3)
    for j in range(13):
        xs[j] = x[j] + dt * k3[j]
    state_derivative(xs, delta, wind, P, k4)
    h6 = dt / 6.0
    for j in range(13):
        x[j] = x[j] + h6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    norm = math.sqrt(x[6] ** 2 + x[7] ** 2 + x[8] ** 2 + x[9] ** 2)
    for j in range(6, 10):
        x[j] /= norm


# --- Dryden gusts (wind.py) ---------------------------------------------------------------


@_jit
def gust_step(g, c, n):
    """Advance the gust filter state ``g`` (xu, xv0, xv1, xw0, xw1) with five normals ``n``;
    returns (gu, gv, gw). ``c``: DrydenGusts' coefficients (u_phi, u_in, u_gain, then nine for
    v and nine for w: Phi row-major, the Cholesky factor l00, l10, l11, output gains)."""
    g[0] = c[0] * g[0] + c[1] * n[0]
    gu = c[2] * g[0]
    x0, x1 = g[1], g[2]
    g[1] = c[3] * x0 + c[4] * x1 + c[7] * n[1]
    g[2] = c[5] * x0 + c[6] * x1 + c[8] * n[1] + c[9] * n[2]
    gv = c[10] * g[1] + c[11] * g[2]
    x0, x1 = g[3], g[4]
    g[3] = c[12] * x0 + c[13] * x1 + c[16] * n[3]
    g[4] = c[14] * x0 + c[15] * x1 + c[17] * n[3] + c[18] * n[4]
    gw = c[19] * g[3] + c[20] * g[4]
    return gu, gv, gw


# --- sensors (sensors.py) -----------------------------------------------------------------

# Sensor memory, one row per aircraft: gyro bias (3), GPS Gauss-Markov bias (3), last fix (5).
SN_GYRO_BIAS, SN_GPS_BIAS, SN_FIX = 0, 3, 6
SN_SIZE = 11

# A sensor reading: gyros, accelerometers, static and differential pressure, GPS (n, e, h, Vg,
# course), then 1.0 when the fix is new. The same order as ``estimators.messages.SensorReading``
# less its time stamp.
N_READING = 14


@_jit
def sense(x, Va, fx, fy, fz, k1, step, mem, noise, gps_noise, S, y):
    """Read every sensor at ``x`` into ``y``; a GPS fix every ``S.gps_every`` samples (``step``
    counts samples from 0). ``noise``: eight normals (gyros, accels, static, differential);
    ``gps_noise``: five (north, east, height bias, ground speed, course), used on a fix."""
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    g, m = S.gravity, S.mass
    # Specific force (forces - gravity)/m, the chapter's Eq. (7) times g.
    ax = fx / m - 2.0 * g * (e1 * e3 - e2 * e0)
    ay = fy / m - 2.0 * g * (e2 * e3 + e1 * e0)
    az = fz / m - g * (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2)
    sg, sa = S.gyro_sigma, S.accel_sigma
    h = -x[2]
    gps_new = step % S.gps_every == 0
    if gps_new:
        b = mem[SN_GPS_BIAS:SN_GPS_BIAS + 3]
        b[0] = S.gps_gm * b[0] + S.gps_n_sigma * gps_noise[0]
        b[1] = S.gps_gm * b[1] + S.gps_e_sigma * gps_noise[1]
        b[2] = S.gps_gm * b[2] + S.gps_h_sigma * gps_noise[2]
        vn, ve = k1[0], k1[1]
        course = math.atan2(ve, vn) + S.gps_course_sigma * gps_noise[4]
        course = (course + math.pi) % (2.0 * math.pi) - math.pi
        mem[SN_FIX] = x[0] + b[0]
        mem[SN_FIX + 1] = x[1] + b[1]
        mem[SN_FIX + 2] = -x[2] + b[2]
        mem[SN_FIX + 3] = math.sqrt(vn * vn + ve * ve) + S.gps_Vg_sigma * gps_noise[3]
        mem[SN_FIX + 4] = course
    y[0] = x[10] + mem[0] + sg * noise[0]
    y[1] = x[11] + mem[1] + sg * noise[1]
    y[2] = x[12] + mem[2] + sg * noise[2]
    y[3] = ax + sa * noise[3]
    y[4] = ay + sa * noise[4]
    y[5] = az + sa * noise[5]
    y[6] = S.rho * S.gravity * (h - S.ground_altitude) + S.static_pres_sigma * noise[6]
    y[7] = 0.5 * S.rho * Va * Va + S.diff_pres_sigma * noise[7]
    for j in range(5):
        y[8 + j] = mem[SN_FIX + j]
    y[13] = 1.0 if gps_new else 0.0


# --- the true state in the estimator's terms (flight.true_estimate) ---------------------------


@_jit
def true_estimate(x, wind, out):
    """pn, pe, h, Va, alpha, beta, phi, theta, psi, p, q, r, Vg, chi, wn, we into ``out``."""
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    phi = math.atan2(2.0 * (e0 * e1 + e2 * e3), e0 * e0 + e3 * e3 - e1 * e1 - e2 * e2)
    s = 2.0 * (e0 * e2 - e1 * e3)
    theta = math.asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
    psi = math.atan2(2.0 * (e0 * e3 + e1 * e2), e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3)
    Va, alpha, beta, _, _, _ = air_data(x, wind)
    e00, e11, e22, e33 = e0 * e0, e1 * e1, e2 * e2, e3 * e3
    r00, r01, r02 = e11 + e00 - e22 - e33, 2.0 * (e1 * e2 - e3 * e0), 2.0 * (e1 * e3 + e2 * e0)
    r10, r11, r12 = 2.0 * (e1 * e2 + e3 * e0), e22 + e00 - e11 - e33, 2.0 * (e2 * e3 - e1 * e0)
    u, v, w = x[3], x[4], x[5]
    vn = r00 * u + r01 * v + r02 * w
    ve = r10 * u + r11 * v + r12 * w
    gu, gv, gw = wind[3], wind[4], wind[5]
    out[0], out[1], out[2] = x[0], x[1], -x[2]
    out[3], out[4], out[5] = Va, alpha, beta
    out[6], out[7], out[8] = phi, theta, psi
    out[9], out[10], out[11] = x[10], x[11], x[12]
    out[12] = math.sqrt(vn * vn + ve * ve)
    out[13] = math.atan2(ve, vn)
    out[14] = wind[0] + r00 * gu + r01 * gv + r02 * gw
    out[15] = wind[1] + r10 * gu + r11 * gv + r12 * gw


# --- autopilot (autopilot.py) -------------------------------------------------------------


@_jit
def _clip(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


@_jit
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@_jit
def autopilot_attitude(phi_c, theta_c, Va_c, est, A, mem, delta):
    """Roll (PD), pitch (PD), yaw damper (washout) and airspeed (PI, anti-windup) loops; the
    surfaces (de, da, dr, dt) into ``delta``. ``est``: an estimate row (true_estimate order)."""
    dmax = A.delta_max
    mem[AP_PHI_C], mem[AP_THETA_C] = phi_c, theta_c
    delta[1] = _clip(A.da0 + A.roll_kp * (phi_c - est[6]) - A.roll_kd * est[9], -dmax, dmax)
    delta[0] = _clip(A.de0 + A.pitch_kp * (theta_c - est[7]) - A.pitch_kd * est[10],
                     -dmax, dmax)
    r = est[11]
    mem[AP_WASHOUT] += A.dt * A.yaw_damper_p_wo * (r - mem[AP_WASHOUT])
    delta[2] = _clip(A.dr0 + A.yaw_damper_kr * (r - mem[AP_WASHOUT]), -dmax, dmax)
    e_V = Va_c - est[3]
    u = A.dt0 + A.airspeed_kp * e_V + A.airspeed_ki * (mem[AP_INT_AIRSPEED] + A.dt * e_V)
    delta_t = _clip(u, 0.0, 1.0)
    if u == delta_t or (u > 1.0 and e_V < 0.0) or (u < 0.0 and e_V > 0.0):
        mem[AP_INT_AIRSPEED] += A.dt * e_V
    delta[3] = delta_t


@_jit
def autopilot_course(chi_c, h_c, Va_c, est, A, mem, delta, phi_ff=0.0):
    """Course (PI on the wrapped error) and altitude (PI about the trim pitch) loops with
    anti-windup, then the attitude loops."""
    e = _wrap(chi_c - est[13])
    u = phi_ff + A.course_kp * e + A.course_ki * (mem[AP_INT_COURSE] + A.dt * e)
    phi_c = _clip(u, -A.phi_c_max, A.phi_c_max)
    if u == phi_c or (u > phi_c and e < 0.0) or (u < phi_c and e > 0.0):
        mem[AP_INT_COURSE] += A.dt * e
    e = h_c - est[2]
    u = A.theta_trim + A.altitude_kp * e + A.altitude_ki * (mem[AP_INT_ALTITUDE] + A.dt * e)
    theta_c = _clip(u, -A.theta_c_max, A.theta_c_max)
    if u == theta_c or (u > theta_c and e < 0.0) or (u < theta_c and e > 0.0):
        mem[AP_INT_ALTITUDE] += A.dt * e
    autopilot_attitude(phi_c, theta_c, Va_c, est, A, mem, delta)
