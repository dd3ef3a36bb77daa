"""The compiled EKF measurement update against filterpy's on the same inputs, and the compiled
cascade against ``Observer`` on the same readings."""

from __future__ import annotations

import numpy as np
import pytest

from mavsoccer.estimators import compiled as E
from mavsoccer.estimators.attitude_ekf import AttitudeEKF, accel_model
from mavsoccer.estimators.gps_ekf import GPSEKF
from mavsoccer.estimators.messages import ESTIMATE_FIELDS, SensorReading
from mavsoccer.estimators.observer import Observer

G = 9.81


def _spd(rng, n):
    A = rng.standard_normal((n, n))
    return A @ A.T * 0.01 + np.eye(n) * 1e-3


@pytest.mark.parametrize("seed", range(5))
def test_attitude_update_equals_filterpys(seed):
    rng = np.random.default_rng(seed)
    ekf = AttitudeEKF(0.01, 0.002, x0=rng.uniform(-0.5, 0.5, 2))
    ekf.P = _spd(rng, 2)
    p, q, r = rng.uniform(-0.3, 0.3, 3)
    Va = 25.0
    z = np.array(accel_model(*(ekf.x[:, 0] + rng.normal(0, 0.02, 2)), p, q, r, Va, G))
    x, P = ekf.x[:, 0].copy(), ekf.P.copy()
    mem = np.zeros(E.OB_SIZE)
    mem[E.OB_ATT_X:E.OB_ATT_X + 2] = x
    mem[E.OB_ATT_P:E.OB_ATT_P + 4] = P.ravel()
    O = E.observer_consts("ekf", 0.01, 0.002, (0.2, 0.2, 0.005), 1.2682, G)
    assert ekf.update_accel(z, p, q, r, Va)  # filterpy's update, inside the gate
    E._update_accel(mem, *z, p, q, r, Va, O)
    np.testing.assert_allclose(mem[E.OB_ATT_X:E.OB_ATT_X + 2], ekf.x[:, 0], rtol=1e-12,
                               atol=1e-15)
    np.testing.assert_allclose(mem[E.OB_ATT_P:E.OB_ATT_P + 4].reshape(2, 2), ekf.P,
                               rtol=1e-10, atol=1e-16)
    assert mem[E.OB_REJECTED] == 0.0


@pytest.mark.parametrize("seed", range(5))
def test_gps_update_equals_filterpys(seed):
    rng = np.random.default_rng(seed)
    gps = GPSEKF(0.01, (0.5, 0.4, 0.01), 0.002, x0=(*rng.normal(0, 10, 2), 3.0))
    gps.P = _spd(rng, 3) * 100.0
    mem = np.zeros(E.OB_SIZE)
    mem[E.OB_GPS_X:E.OB_GPS_X + 3] = gps.x[:, 0]
    mem[E.OB_GPS_P:E.OB_GPS_P + 9] = gps.P.ravel()
    O = E.observer_consts("ekf", 0.01, 0.002, (0.5, 0.4, 0.01), 1.2682, G)
    z = (*rng.normal(0, 10, 2), -3.0)  # the course innovation wraps through +-pi
    gps.update_gps(*z)
    E._update_gps(mem, *z, O)
    np.testing.assert_allclose(mem[E.OB_GPS_X:E.OB_GPS_X + 3], gps.x[:, 0], rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_allclose(mem[E.OB_GPS_P:E.OB_GPS_P + 9].reshape(3, 3), gps.P,
                               rtol=1e-10, atol=1e-14)


def test_gate_rejects_an_outlier_as_the_reference_does():
    ekf = AttitudeEKF(0.01, 0.002, x0=(0.0, 0.05))
    ekf.P = np.eye(2) * 1e-6
    mem = np.zeros(E.OB_SIZE)
    mem[E.OB_ATT_X:E.OB_ATT_X + 2] = ekf.x[:, 0]
    mem[E.OB_ATT_P:E.OB_ATT_P + 4] = ekf.P.ravel()
    before = mem.copy()
    O = E.observer_consts("ekf", 0.01, 0.002, (0.2, 0.2, 0.005), 1.2682, G)
    assert not ekf.update_accel((20.0, 15.0, -30.0), 0.0, 0.0, 0.0, 25.0)
    E._update_accel(mem, 20.0, 15.0, -30.0, 0.0, 0.0, 0.0, 25.0, O)
    np.testing.assert_array_equal(mem[:E.OB_REJECTED], before[:E.OB_REJECTED])
    assert mem[E.OB_REJECTED] == 1.0


@pytest.mark.parametrize("kind", ["ekf", "lpf"])
def test_compiled_cascade_equals_observer_on_the_same_readings(kind):
    rng = np.random.default_rng(2)
    args = (kind, 0.01, 0.002, (0.21, 0.21, 0.005), 1.2682, G)
    ref = Observer(*args)
    O = E.observer_consts(*args)
    mem, est, y = np.zeros(E.OB_SIZE), np.zeros(16), np.zeros(14)
    theta = 0.04
    for k in range(500):
        phi = 0.3 * np.sin(k / 80)
        gyro = rng.normal(0, 0.05, 3)
        acc = np.array(accel_model(phi, theta, *gyro, 25.0, G)) + rng.normal(0, 0.3, 3)
        gps = (0.25 * k + rng.normal(0, 1), rng.normal(0, 1), 100.0, 25.0, rng.normal(0, 0.01))
        reading = SensorReading(0.01 * k, *gyro, *acc, 1.2682 * G * 100 + rng.normal(0, 10),
                                0.5 * 1.2682 * 625 + rng.normal(0, 2), *gps, k % 100 == 0)
        y[:] = [*gyro, *acc, reading.static_pressure, reading.diff_pressure, *gps,
                1.0 if reading.gps_new else 0.0]
        e_ref = ref.update(reading)
        E.observer_update(mem, y, est, O, est)
        np.testing.assert_allclose(est, [getattr(e_ref, f) for f in ESTIMATE_FIELDS],
                                   rtol=1e-10, atol=1e-10)
