"""The EKFs' Jacobians, their unrolled propagation, and filterpy's update contract."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavsoccer.estimators.attitude_ekf import AttitudeEKF, accel_jacobian, accel_model
from mavsoccer.estimators.cd_ekf import ContinuousDiscreteEKF, wrap_angle
from mavsoccer.estimators.gps_ekf import GPSEKF, course_residual

G = 9.81


def _fd(fun, x, eps=1e-6):
    x = np.asarray(x, dtype=float)
    cols = []
    for i in range(len(x)):
        d = np.zeros_like(x)
        d[i] = eps
        cols.append((np.asarray(fun(x + d)) - np.asarray(fun(x - d))) / (2 * eps))
    return np.array(cols).T


@pytest.mark.parametrize("seed", range(5))
def test_attitude_jacobians_match_finite_differences(seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform([-1.0, -0.6], [1.0, 0.6])
    p, q, r = rng.uniform(-1.0, 1.0, 3)
    Va = rng.uniform(15.0, 35.0)
    ekf = AttitudeEKF(0.01, 0.002)
    u = (p, q, r, Va)
    np.testing.assert_allclose(ekf.jacobian_f(x, u), _fd(lambda z: ekf.f(z, u), x),
                               rtol=1e-6, atol=1e-8)
    H = np.array(accel_jacobian(*x, p, q, r, Va, G))
    H_fd = _fd(lambda z: accel_model(*z, p, q, r, Va, G), x)
    np.testing.assert_allclose(H, H_fd, rtol=1e-6, atol=1e-7)


def test_seed_sign_of_df_dx_is_corrected():
    """Beard 2007, p. 196 prints (q sin(phi) - r cos(phi))/cos^2(theta); d/dtheta of
    q sin(phi) tan(theta) + r cos(phi) tan(theta) has a plus."""
    ekf = AttitudeEKF(0.01, 0.002)
    phi, theta, q, r = 0.4, 0.3, 0.2, 0.5
    a01 = ekf.jacobian_f(np.array([phi, theta]), (0.0, q, r, 25.0))[0, 1]
    assert a01 == pytest.approx((q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta) ** 2)
    assert a01 != pytest.approx((q * math.sin(phi) - r * math.cos(phi)) / math.cos(theta) ** 2)


@pytest.mark.parametrize("seed", range(3))
def test_gps_jacobian_matches_finite_differences(seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform([-100.0, -100.0, -3.0], [100.0, 100.0, 3.0])
    u = (rng.uniform(15, 35), *rng.uniform(-0.5, 0.5, 2), *rng.uniform(-0.5, 0.5, 2))
    ekf = GPSEKF(0.01, (0.2, 0.2, 0.005), 0.002)
    np.testing.assert_allclose(ekf.jacobian_f(x, u), _fd(lambda z: ekf.f(z, u), x),
                               rtol=1e-6, atol=1e-6)


def test_unrolled_propagation_equals_algorithm_2_reference():
    """The float-unrolled propagate of each filter is the generic numpy Algorithm 2."""
    rng = np.random.default_rng(0)
    for N in (1, 2, 5):
        att = AttitudeEKF(0.01, 0.002)
        att.N = N
        att.x = np.array([[0.3], [-0.2]])
        att.P = np.array([[2e-3, 3e-4], [3e-4, 1e-3]])
        ref = AttitudeEKF(0.01, 0.002)
        ref.N, ref.x, ref.P = N, att.x.copy(), att.P.copy()
        gps = GPSEKF(0.01, (0.2, 0.2, 0.005), 0.002)
        gps.N = N
        gps.x = np.array([[10.0], [-5.0], [3.1]])
        gps.P = np.diag([4.0, 3.0, 1e-3]) + 1e-4
        gref = GPSEKF(0.01, (0.2, 0.2, 0.005), 0.002)
        gref.N, gref.x, gref.P = N, gps.x.copy(), gps.P.copy()
        for _ in range(50):
            u = (*rng.uniform(-0.5, 0.5, 3), 25.0)
            att.propagate(u)
            ContinuousDiscreteEKF.propagate(ref, u)
            ug = (25.0, u[1], u[2], 0.3, -0.2)
            gps.propagate(ug)
            ContinuousDiscreteEKF.propagate(gref, ug)
            gref.x[2, 0] = wrap_angle(gref.x[2, 0])
        np.testing.assert_allclose(att.x, ref.x, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(att.P, ref.P, rtol=1e-12, atol=1e-16)
        np.testing.assert_allclose(gps.x, gref.x, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(gps.P, gref.P, rtol=1e-12, atol=1e-14)


def test_measurement_update_is_filterpys_joseph_form_and_checks_shapes():
    gps = GPSEKF(0.01, (0.5, 0.5, 0.01), 0.002, x0=(0.0, 0.0, 3.1))
    P0 = gps.P.copy()
    z = np.array([[1.0], [2.0], [-3.1]])
    gps.update_gps(1.0, 2.0, -3.1)
    # Course innovation wrapped: -3.1 - 3.1 is +0.083 rad, not -6.2.
    assert gps.y[2, 0] == pytest.approx(2 * math.pi - 6.2, abs=1e-12)
    K = P0 @ np.linalg.inv(P0 + gps.R)
    I_KH = np.eye(3) - K
    np.testing.assert_allclose(gps.P, I_KH @ P0 @ I_KH.T + K @ gps.R @ K.T, rtol=1e-10)
    with pytest.raises(ValueError, match=r"\(m, 1\)"):
        gps.correct(z.ravel(), lambda x: np.eye(3), lambda x: x, gps.R)
    np.testing.assert_allclose(course_residual(z, np.array([[0.0], [0.0], [3.1]]))[2, 0],
                               2 * math.pi - 6.2)


def test_accel_gate_rejects_an_outlier_and_keeps_the_prior():
    ekf = AttitudeEKF(0.01, 0.002, x0=(0.0, 0.05))
    ekf.P = np.eye(2) * 1e-6
    x0, P0 = ekf.x.copy(), ekf.P.copy()
    assert not ekf.update_accel((20.0, 15.0, -30.0), 0.0, 0.0, 0.0, 25.0)
    np.testing.assert_array_equal(ekf.x, x0)
    np.testing.assert_array_equal(ekf.P, P0)
    assert ekf.rejected == 1
    good = accel_model(0.0, 0.05, 0.0, 0.0, 0.0, 25.0, G)
    assert ekf.update_accel(good, 0.0, 0.0, 0.0, 25.0)
