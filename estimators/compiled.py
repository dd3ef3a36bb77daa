"""The estimator cascade of ``observer.py`` compiled with numba, one memory row per aircraft.

Same equations, same order, as the Python reference (tests/estimators/test_compiled.py checks
both on the same readings):

- alpha filters and model inversion (Beard 2007 Sect. 4, Eqs. 10-18; ``lowpass.py``);
- the roll/pitch EKF (Sect. 6.1; ``attitude_ekf.py``) and the position/course EKF (Sect. 6.2;
  ``gps_ekf.py``): Algorithm 2's propagation in N Euler sub-steps, unrolled as in the reference.

The **measurement update moved here too**. filterpy's ``ExtendedKalmanFilter.update`` (Joseph
form) costs about 25 us a call on these 3x2 and 3x3 problems — numpy's per-call overhead on tiny
matrices — and the accelerometer update runs at every 10 ms physics step: alone it was half of
the estimator's 53 us and a quarter of the whole physics step, more than the compiled loop's
entire budget (bench/bench_mav.py, ``mav_filterpy_update_us``). ``ekf_update`` below is the
same algorithm written out (S = H P H^T + R, K = P H^T S^-1, x += K y,
P = (I - K H) P (I - K H)^T + K R K^T), and a test checks it against filterpy's on the same
inputs. The innovation's squared Mahalanobis distance y^T S^-1 y gates the accelerometers as
the reference does.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from mavsoccer.estimators.observer import OBSERVER_KINDS, ObserverConfig

__all__ = ["ObserverConsts", "ekf_update", "observer_consts", "observer_update",
           "OB_SIZE", "OB_ATT_X", "OB_ATT_P", "OB_GPS_X", "OB_GPS_P", "OB_REJECTED"]

_jit = numba.njit(cache=True, nogil=True)

ObserverConsts = namedtuple("ObserverConsts", [
    "kind", "dt", "rho", "g", "ground_altitude",
    "alpha_gyro", "alpha_accel", "alpha_static", "alpha_diff", "alpha_gps",
    "att_N", "att_q_model", "att_gyro_psd", "att_r_accel", "att_r_rate", "att_p0", "att_gate",
    "att_init_from_accel",
    "gps_N", "gps_q_pos", "gps_q_chi", "gps_gyro_psd", "gps_p0_pos", "gps_p0_chi",
    "gps_R0", "gps_R1", "gps_R2",
])

# Memory row: low-pass outputs, started flag, the two EKFs' x and P, rejected accel samples.
OB_LP_GYRO, OB_LP_STATIC, OB_LP_DIFF, OB_LP_ACCEL, OB_LP_GPS, OB_LP_COURSE = 0, 3, 4, 5, 8, 10
OB_STARTED = 11
OB_ATT_X, OB_ATT_P = 12, 14  # x (phi, theta), P row-major 2x2
OB_GPS_X, OB_GPS_P = 18, 21  # x (pn, pe, chi), P row-major 3x3
OB_REJECTED = 30
OB_SIZE = 31


def observer_consts(kind: str, dt: float, gyro_sigma: float,
                    gps_sigmas: tuple[float, float, float], rho: float, g: float,
                    ground_altitude: float = 0.0,
                    config: ObserverConfig | None = None) -> ObserverConsts:
    """The constants of ``Observer(kind, dt, gyro_sigma, gps_sigmas, ...)`` for the kernel."""
    if kind not in OBSERVER_KINDS:
        raise ValueError(f"estimator must be one of {OBSERVER_KINDS}, got {kind!r}")
    c = config or ObserverConfig()
    a, gp = c.attitude, c.gps
    psd = gyro_sigma**2 * dt
    R = [max(s * s, 1e-6) for s in gps_sigmas]  # the floor of GPSEKF.R
    return ObserverConsts(
        OBSERVER_KINDS.index(kind), float(dt), float(rho), float(g), float(ground_altitude),
        c.alpha_gyro, c.alpha_accel, c.alpha_static, c.alpha_diff, c.alpha_gps,
        int(a.N), a.q_model, psd, a.r_accel, a.r_rate, a.p0,
        math.inf if a.gate is None else float(a.gate), bool(a.init_from_accel),
        int(gp.N), gp.q_pos, gp.q_chi, psd, gp.p0_pos, gp.p0_chi, R[0], R[1], R[2],
    )


@_jit
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@_jit
def _lp(mem, j, alpha, u, first):
    """The alpha filter y <- alpha y + (1 - alpha) u (Eq. 10); the first sample sets y."""
    mem[j] = u if first else alpha * mem[j] + (1.0 - alpha) * u
    return mem[j]


@_jit
def _inv3(S, out):
    """Inverse of a 3x3 matrix by its adjugate."""
    a, b, c = S[0, 0], S[0, 1], S[0, 2]
    d, e, f = S[1, 0], S[1, 1], S[1, 2]
    g, h, i = S[2, 0], S[2, 1], S[2, 2]
    A, B, C = e * i - f * h, -(d * i - f * g), d * h - e * g
    det = a * A + b * B + c * C
    out[0, 0], out[1, 0], out[2, 0] = A / det, B / det, C / det
    out[0, 1] = -(b * i - c * h) / det
    out[1, 1] = (a * i - c * g) / det
    out[2, 1] = -(a * h - b * g) / det
    out[0, 2] = (b * f - c * e) / det
    out[1, 2] = -(a * f - c * d) / det
    out[2, 2] = (a * e - b * d) / det


@_jit
def ekf_update(x, P, H, y, R):
    """filterpy's EKF update (Joseph form) on x (n,), P (n, n) in place, for the innovation
    y = z - h(x) (m = 3), Jacobian H (3, n) and noise R (3, 3). Returns y^T S^-1 y.

    The products are written as loops: numba hands ``@`` on 2-D arrays to BLAS, whose call
    costs more than these 3x3 products."""
    n = x.shape[0]
    PHT = np.zeros((n, 3))  # P H^T
    for i in range(n):
        for j in range(3):
            for k in range(n):
                PHT[i, j] += P[i, k] * H[j, k]
    S = R.copy()  # H P H^T + R
    for i in range(3):
        for j in range(3):
            for k in range(n):
                S[i, j] += H[i, k] * PHT[k, j]
    SI = np.empty((3, 3))
    _inv3(S, SI)
    K = np.zeros((n, 3))  # P H^T S^-1
    for i in range(n):
        for j in range(3):
            for k in range(3):
                K[i, j] += PHT[i, k] * SI[k, j]
    for i in range(n):
        for k in range(3):
            x[i] += K[i, k] * y[k]
    IKH = np.eye(n)  # I - K H
    for i in range(n):
        for j in range(n):
            for k in range(3):
                IKH[i, j] -= K[i, k] * H[k, j]
    A = np.zeros((n, n))  # (I - K H) P
    for i in range(n):
        for j in range(n):
            for k in range(n):
                A[i, j] += IKH[i, k] * P[k, j]
    KR = np.zeros((n, 3))
    for i in range(n):
        for j in range(3):
            for k in range(3):
                KR[i, j] += K[i, k] * R[k, j]
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += A[i, k] * IKH[j, k]
            acc2 = 0.0
            for k in range(3):
                acc2 += KR[i, k] * K[j, k]
            P[i, j] = acc + acc2
    d2 = 0.0
    for i in range(3):
        for j in range(3):
            d2 += y[i] * SI[i, j] * y[j]
    return d2


@_jit
def _update_accel(mem, ax, ay, az, p, q, r, Va, O):
    """The roll/pitch EKF's accelerometer update with the gate (AttitudeEKF.update_accel)."""
    x = mem[OB_ATT_X:OB_ATT_X + 2].copy()
    P = mem[OB_ATT_P:OB_ATT_P + 4].copy().reshape(2, 2)
    g = O.g
    phi, theta = x[0], x[1]
    sph, cph = math.sin(phi), math.cos(phi)
    sth, cth = math.sin(theta), math.cos(theta)
    H = np.empty((3, 2))
    H[0, 0], H[0, 1] = 0.0, q * Va * cth + g * cth
    H[1, 0], H[1, 1] = -g * cph * cth, -r * Va * sth - p * Va * cth + g * sph * sth
    H[2, 0], H[2, 1] = g * sph * cth, (q * Va + g * cph) * sth
    y = np.empty(3)
    y[0] = ax - (q * Va * sth + g * sth)
    y[1] = ay - (r * Va * cth - p * Va * sth - g * cth * sph)
    y[2] = az - (-q * Va * cth - g * cth * cph)
    rv = O.att_r_accel
    if O.att_r_rate > 0.0:
        rv = O.att_r_accel + O.att_r_rate * (p * p + q * q + r * r) * Va * Va
    R = np.eye(3) * rv
    d2 = ekf_update(x, P, H, y, R)
    if d2 > O.att_gate:
        mem[OB_REJECTED] += 1.0  # the prior is kept
        return
    mem[OB_ATT_X:OB_ATT_X + 2] = x
    mem[OB_ATT_P:OB_ATT_P + 4] = P.ravel()


@_jit
def _propagate_attitude(mem, p, q, r, O):
    """AttitudeEKF.propagate: N Euler sub-steps of x and P (A P + P A^T + Q_c, a11 = 0)."""
    N = O.att_N
    h = O.dt / N
    phi, theta = mem[OB_ATT_X], mem[OB_ATT_X + 1]
    p00, p01, p10, p11 = mem[OB_ATT_P], mem[OB_ATT_P + 1], mem[OB_ATT_P + 2], mem[OB_ATT_P + 3]
    qm, gp = O.att_q_model, O.att_gyro_psd
    for _ in range(N):
        sph, cph, tth = math.sin(phi), math.cos(phi), math.tan(theta)
        phi, theta = phi + h * (p + q * sph * tth + r * cph * tth), \
            theta + h * (q * cph - r * sph)
        sph, cph = math.sin(phi), math.cos(phi)
        tth, cth = math.tan(theta), math.cos(theta)
        a00 = q * cph * tth - r * sph * tth
        a01 = (q * sph + r * cph) / (cth * cth)
        a10 = -q * sph - r * cph
        p00, p01, p10, p11 = (
            p00 + h * ((a00 * p00 + a01 * p10) + (p00 * a00 + p01 * a01)
                       + qm + gp / (cth * cth)),
            p01 + h * ((a00 * p01 + a01 * p11) + p00 * a10),
            p10 + h * (a10 * p00 + (p10 * a00 + p11 * a01)),
            p11 + h * (a10 * p01 + p10 * a10 + qm + gp),
        )
    mem[OB_ATT_X], mem[OB_ATT_X + 1] = phi, theta
    mem[OB_ATT_P], mem[OB_ATT_P + 1], mem[OB_ATT_P + 2], mem[OB_ATT_P + 3] = p00, p01, p10, p11


@_jit
def _update_gps(mem, pn, pe, chi, O):
    """GPSEKF.update_gps: C = I, R = diag of the GPS, the course innovation wrapped."""
    x = mem[OB_GPS_X:OB_GPS_X + 3].copy()
    P = mem[OB_GPS_P:OB_GPS_P + 9].copy().reshape(3, 3)
    y = np.empty(3)
    y[0], y[1], y[2] = pn - x[0], pe - x[1], _wrap(chi - x[2])
    R = np.zeros((3, 3))
    R[0, 0], R[1, 1], R[2, 2] = O.gps_R0, O.gps_R1, O.gps_R2
    ekf_update(x, P, np.eye(3), y, R)
    x[2] = _wrap(x[2])
    mem[OB_GPS_X:OB_GPS_X + 3] = x
    mem[OB_GPS_P:OB_GPS_P + 9] = P.ravel()


@_jit
def _propagate_gps(mem, Vg, q, r, phi, theta, O):
    """GPSEKF.propagate: N Euler sub-steps; A has only a02 = -Vg sin(chi), a12 = Vg cos(chi)."""
    N = O.gps_N
    h = O.dt / N
    pn, pe, chi = mem[OB_GPS_X], mem[OB_GPS_X + 1], mem[OB_GPS_X + 2]
    b = OB_GPS_P
    p00, p01, p02 = mem[b], mem[b + 1], mem[b + 2]
    p10, p11, p12 = mem[b + 3], mem[b + 4], mem[b + 5]
    p20, p21, p22 = mem[b + 6], mem[b + 7], mem[b + 8]
    cth = math.cos(theta)
    chi_dot = (q * math.sin(phi) + r * math.cos(phi)) / cth
    qp, qc = O.gps_q_pos, O.gps_q_chi + O.gps_gyro_psd / (cth * cth)
    for _ in range(N):
        pn, pe, chi = pn + h * Vg * math.cos(chi), pe + h * Vg * math.sin(chi), \
            chi + h * chi_dot
        a0, a1 = -Vg * math.sin(chi), Vg * math.cos(chi)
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
    mem[OB_GPS_X], mem[OB_GPS_X + 1], mem[OB_GPS_X + 2] = pn, pe, _wrap(chi)
    mem[b], mem[b + 1], mem[b + 2] = p00, p01, p02
    mem[b + 3], mem[b + 4], mem[b + 5] = p10, p11, p12
    mem[b + 6], mem[b + 7], mem[b + 8] = p20, p21, p22


@_jit
def _start(mem, y, O):
    """Observer._start: roll/pitch from the first accelerometer sample, position and course
    from the first fix, the EKFs' initial covariances."""
    mem[OB_STARTED] = 1.0
    if O.kind != 0:
        return
    phi = theta = 0.0
    if O.att_init_from_accel:
        s = y[3] / O.g
        theta = math.asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
        phi = math.atan2(-y[4], -y[5])
    mem[OB_ATT_X], mem[OB_ATT_X + 1] = phi, theta
    mem[OB_ATT_P:OB_ATT_P + 4] = 0.0
    mem[OB_ATT_P], mem[OB_ATT_P + 3] = O.att_p0, O.att_p0
    mem[OB_GPS_X], mem[OB_GPS_X + 1], mem[OB_GPS_X + 2] = y[8], y[9], y[12]
    mem[OB_GPS_P:OB_GPS_P + 9] = 0.0
    b = OB_GPS_P
    mem[b], mem[b + 4], mem[b + 8] = O.gps_p0_pos, O.gps_p0_pos, O.gps_p0_chi


@_jit
def observer_update(mem, y, truth, O, est):
    """Observer.update: take reading ``y`` (the kernel's reading order), write the estimate for
    the next step into ``est`` (Estimate field order). ``truth``: the true state, used by the
    "truth" kind only."""
    if O.kind == 2:
        est[:] = truth
        return
    first = mem[OB_STARTED] == 0.0
    if first:
        _start(mem, y, O)
    p = _lp(mem, OB_LP_GYRO, O.alpha_gyro, y[0], first)
    q = _lp(mem, OB_LP_GYRO + 1, O.alpha_gyro, y[1], first)
    r = _lp(mem, OB_LP_GYRO + 2, O.alpha_gyro, y[2], first)
    h = O.ground_altitude + _lp(mem, OB_LP_STATIC, O.alpha_static, y[6], first) / (O.rho * O.g)
    diff = _lp(mem, OB_LP_DIFF, O.alpha_diff, y[7], first)
    Va = math.sqrt(2.0 * diff / O.rho) if diff > 0.0 else 0.0
    gps_new = y[13] != 0.0
    if O.kind == 0:
        _update_accel(mem, y[3], y[4], y[5], y[0], y[1], y[2], Va, O)
        _propagate_attitude(mem, y[0], y[1], y[2], O)
        phi, theta = mem[OB_ATT_X], mem[OB_ATT_X + 1]
        if gps_new:
            _update_gps(mem, y[8], y[9], y[12], O)
        _propagate_gps(mem, y[11], y[1], y[2], phi, theta, O)
        pn, pe, chi = mem[OB_GPS_X], mem[OB_GPS_X + 1], mem[OB_GPS_X + 2]
    else:
        axf = _lp(mem, OB_LP_ACCEL, O.alpha_accel, y[3], first)
        ayf = _lp(mem, OB_LP_ACCEL + 1, O.alpha_accel, y[4], first)
        azf = _lp(mem, OB_LP_ACCEL + 2, O.alpha_accel, y[5], first)
        s = axf / O.g
        theta = math.asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
        phi = math.atan2(-ayf, -azf)
        if gps_new:
            gfirst = first
            _lp(mem, OB_LP_GPS, O.alpha_gps, y[8], gfirst)
            _lp(mem, OB_LP_GPS + 1, O.alpha_gps, y[9], gfirst)
            c = mem[OB_LP_COURSE]
            if gfirst:
                mem[OB_LP_COURSE] = y[12]
            else:
                d = _wrap(y[12] - c)
                mem[OB_LP_COURSE] = _wrap(c + (1.0 - O.alpha_gps) * d)
        pn, pe, chi = mem[OB_LP_GPS], mem[OB_LP_GPS + 1], mem[OB_LP_COURSE]
    est[0], est[1], est[2], est[3], est[4], est[5] = pn, pe, h, Va, 0.0, 0.0
    est[6], est[7], est[8] = phi, theta, chi
    est[9], est[10], est[11] = p, q, r
    est[12], est[13], est[14], est[15] = y[11], chi, 0.0, 0.0
