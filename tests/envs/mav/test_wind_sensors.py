"""Dryden gusts and the sensor models: statistics and the readings of known states."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavsoccer.envs.mav.dynamics import state_derivative
from mavsoccer.envs.mav.flight import nominal_trim
from mavsoccer.envs.mav.params import AEROSONDE
from mavsoccer.envs.mav.sensors import N_NOISE_PER_STEP, SensorParams, Sensors
from mavsoccer.envs.mav.wind import WIND_LEVELS, DrydenGusts, draw_steady_wind


def test_dryden_gusts_have_the_tabled_standard_deviations():
    level = WIND_LEVELS["moderate"]
    gusts = DrydenGusts(level, 0.01)
    noise = np.random.default_rng(3).standard_normal((200_000, 5)).tolist()
    samples = np.array([gusts.step(n) for n in noise])[20_000:]
    sd = samples.std(axis=0)
    # sigma_u = sigma_v = 2.12, sigma_w = 1.4 (book Table 4.1); long correlation times make the
    # sample std wander by a few per cent over 1,800 s of gusts.
    assert sd[0] == pytest.approx(level.sigma_u, rel=0.1)
    assert sd[1] == pytest.approx(level.sigma_u, rel=0.1)
    assert sd[2] == pytest.approx(level.sigma_w, rel=0.1)
    # u has the 1/(s + Va/Lu) spectrum: lag-one correlation exp(-Va dt / Lu).
    u = samples[:, 0] - samples[:, 0].mean()
    rho1 = float(np.dot(u[1:], u[:-1]) / np.dot(u, u))
    assert rho1 == pytest.approx(math.exp(-25.0 * 0.01 / level.L_u), abs=1e-3)


def test_no_wind_is_calm():
    level = WIND_LEVELS["none"]
    gusts = DrydenGusts(level, 0.01)
    assert gusts.step([1.0] * 5) == (0.0, 0.0, 0.0)
    assert draw_steady_wind(level, np.random.default_rng(0)) == (0.0, 0.0, 0.0)
    speeds = [math.hypot(*draw_steady_wind(WIND_LEVELS["light"], np.random.default_rng(s))[:2])
              for s in range(50)]
    assert 0.0 <= min(speeds) and max(speeds) <= WIND_LEVELS["light"].steady_speed_max


def _trim_sample(params: SensorParams, noise_row, rng_seed=0, steps=1):
    trim, _ = nominal_trim()
    sensors = Sensors(params, 0.01)
    sensors.reset(np.random.default_rng(rng_seed))
    state = list(trim.state)
    k1, air, fm = state_derivative(state, trim.delta, (0.0,) * 6)
    return [sensors.sample(0.01 * i, state, air[0], fm, k1, noise_row) for i in range(steps)], \
        trim


def test_noiseless_sensors_read_the_trim_state():
    """In trim the specific force is minus gravity: (g sin theta, 0, -g cos theta)."""
    quiet = SensorParams().scaled(0.0)
    (y,), trim = _trim_sample(quiet, [0.0] * N_NOISE_PER_STEP)
    g = AEROSONDE.gravity
    theta = trim.theta
    assert y.accel_x == pytest.approx(g * math.sin(theta), abs=2e-5)
    assert y.accel_y == pytest.approx(0.0, abs=2e-3)  # the 1.6e-3 m/s^2 lateral trim residual
    assert y.accel_z == pytest.approx(-g * math.cos(theta), abs=2e-5)
    assert (y.gyro_x, y.gyro_y, y.gyro_z) == (0.0, 0.0, 0.0)
    assert y.static_pressure == pytest.approx(AEROSONDE.rho * g * 100.0)
    assert y.diff_pressure == pytest.approx(0.5 * AEROSONDE.rho * 25.0**2, rel=1e-6)
    assert y.gps_Vg == pytest.approx(25.0, rel=1e-6)
    assert y.gps_new


def test_white_noise_uses_the_configured_sigmas_and_gps_comes_at_1_hz():
    params = SensorParams()
    row = [1.0] * N_NOISE_PER_STEP
    quiet_y, _ = _trim_sample(params.scaled(0.0), row)
    (noisy,), _ = _trim_sample(params, row)
    assert noisy.gyro_x - quiet_y[0].gyro_x == pytest.approx(params.gyro_sigma)
    assert noisy.accel_z - quiet_y[0].accel_z == pytest.approx(params.accel_sigma)
    assert noisy.static_pressure - quiet_y[0].static_pressure == \
        pytest.approx(params.static_pres_sigma)
    ys, _ = _trim_sample(params, row, steps=250)
    fixes = [i for i, y in enumerate(ys) if y.gps_new]
    assert fixes == [0, 100, 200]
    assert ys[150].gps_n == ys[100].gps_n  # held between fixes


def test_gps_bias_is_a_slow_gauss_markov_process():
    params = SensorParams()
    sensors = Sensors(params, 0.01)
    sensors.reset(np.random.default_rng(1))
    trim, _ = nominal_trim()
    state = list(trim.state)
    k1, air, fm = state_derivative(state, trim.delta, (0.0,) * 6)
    biases = []
    rng = np.random.default_rng(1)
    for _ in range(400):  # 400 fixes of 1 s
        for _ in range(100):
            # White noise off; the fix's five normals (the row's last five) drawn.
            row = [0.0] * (N_NOISE_PER_STEP - 5) + rng.standard_normal(5).tolist()
            sensors.sample(0.0, state, air[0], fm, k1, row)
        biases.append(sensors.gps_bias[0])
    steps = np.diff(biases)
    # Increments are the 0.21 m driving noise; the bias itself wanders far wider.
    assert steps.std() == pytest.approx(0.21, rel=0.15)
    assert np.abs(biases).max() > 1.0


def test_bad_sensor_params_raise():
    with pytest.raises(ValueError):
        SensorParams(gyro_sigma=-1.0)
    with pytest.raises(ValueError):
        SensorParams().scaled(float("nan"))
