"""Force/moment model and kinematics vs mavsim's ``launch_files/chap04/chap4_check.py`` check
values."""

from __future__ import annotations

import math

import pytest

from mavsoccer.envs.mav.dynamics import (
    air_data,
    derivatives,
    euler_to_quaternion,
    forces_moments,
    quaternion_to_euler,
    rk4_step,
    rotation_body_to_ned,
    state_derivative,
)

REL = 1e-6

CASE1_STATE = [0.0, 0.0, -100.0, 25.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
CASE1_DELTA = (-0.2, 0.0, 0.005, 0.5)
CASE2_STATE = [61.9506532, 22.2940203, -110.837551, 27.3465947, 0.619628233, 1.42257772,
               0.938688796, 0.247421558, 0.0656821468, 0.230936730,
               0.00498772167, 0.168736005, 0.171797313]
CASE2_DELTA = (-0.15705144, 0.01788999, 0.01084654, 1.0)
WIND = (0.0, 0.0, 0.0, -0.00165177, -0.00475441, -0.01717199)

# (fx, fy, fz, Mx, My, Mz, T_p, Q_p) and the 13 state derivatives, as printed by mavsim.
CASE1_FM = (-12.109717001006562, 0.20707328125000002, 63.44373750624077, 0.5063701133123779,
            8.75643373378125, -0.21774997963125006, -12.43072534597213, -0.49879620097737787)
CASE1_XDOT = (25.0, 0.0, 0.0, -1.1008833637278692, 0.01882484375, 5.767612500567343,
              0.0, 0.0, 0.0, 0.0, 0.6021690003674433, 7.714919589234582, -0.08257466286924951)
CASE2_FM = (36.99938467421735, 54.13991070468528, 46.97294443218653, 1.6030203500067555,
            5.982053219886495, -1.1805441645292776, 37.7794805541605, 1.8098467397878482)
CASE2_XDOT = (24.283238643486627, 12.605130052025968, 1.2957327060769266, 3.2299908091423797,
              0.2308339966235602, 8.881532282520418, -0.025995661302161892,
              -0.011500703223228347, 0.05851804333262313, 0.10134276693843723,
              1.8427420637214973, 5.2743652738342774, -0.5471458931221012)
WIND_AIR = (27.39323489287441, 0.05259649205640062, 0.022801214339060967)
WIND_FM = (36.22803068339798, 48.44092504137796, -39.39246596662818, 0.10867448074086083,
           0.1249623335264915, -0.09481002421995177, 31.31315544701058, 1.58778287798956)
WIND_XDOT_UVW_PQR = (3.1598677190678917, -0.28725560913165094, 1.0301313371736245,
                     0.10284849278240359, 0.11393277483867911, -0.04899299126408019)


def _close(ours, theirs, rel=REL, abs_=1e-12):
    assert len(ours) == len(theirs)
    for i, (a, b) in enumerate(zip(ours, theirs, strict=True)):
        assert a == pytest.approx(b, rel=rel, abs=abs_), f"entry {i}: {a} vs {b}"


def test_case1_forces_moments_and_derivatives():
    fm = forces_moments(CASE1_STATE, CASE1_DELTA, 25.0, 0.0, 0.0)
    _close(fm, CASE1_FM)
    _close(derivatives(CASE1_STATE, fm), CASE1_XDOT)


def test_case2_uses_stale_air_data():
    """mavsim sets the case-2 state without refreshing Va, alpha, beta (25, 0, 0)."""
    fm = forces_moments(CASE2_STATE, CASE2_DELTA, 25.0, 0.0, 0.0)
    _close(fm, CASE2_FM)
    _close(derivatives(CASE2_STATE, fm), CASE2_XDOT)
    # With fresh air data the forces differ by far more than the tolerance.
    Va, alpha, beta = air_data(CASE2_STATE, (0.0,) * 6)[:3]
    fresh = forces_moments(CASE2_STATE, CASE2_DELTA, Va, alpha, beta)
    assert abs(fresh[2] - CASE2_FM[2]) > 1.0


def test_wind_case_air_data_forces_and_derivatives():
    air = air_data(CASE2_STATE, WIND)
    _close(air[:3], WIND_AIR)
    xdot, air2, fm = state_derivative(CASE2_STATE, CASE2_DELTA, WIND)
    assert air2 == air
    _close(fm, WIND_FM)
    _close(xdot[3:6] + xdot[10:13], WIND_XDOT_UVW_PQR)
    _close(xdot[:3], CASE2_XDOT[:3])


def test_textbook_beta_would_miss_the_check():
    """The check's beta is asin(v_r / sqrt(u_r^2 + w_r^2)); asin(v_r / Va) gives 0.0227953."""
    Va, _, beta, ur, vr, wr = air_data(CASE2_STATE, WIND)
    assert math.asin(vr / Va) == pytest.approx(0.0227953, abs=1e-7)
    assert beta == pytest.approx(WIND_AIR[2], rel=1e-9)


def test_quaternion_round_trip_and_rotation_is_orthonormal():
    for angles in [(0.3, -0.2, 2.5), (-1.2, 0.7, -3.0), (0.0, 0.0, 0.0)]:
        e = euler_to_quaternion(*angles)
        assert math.fsum(v * v for v in e) == pytest.approx(1.0, abs=1e-14)
        assert quaternion_to_euler(*e) == pytest.approx(angles, abs=1e-12)
        R = rotation_body_to_ned(*e)
        for i in range(3):
            for j in range(3):
                dot = sum(R[i][k] * R[j][k] for k in range(3))
                assert dot == pytest.approx(1.0 if i == j else 0.0, abs=1e-14)


def test_rk4_is_fourth_order_and_keeps_a_unit_quaternion():
    """Halving the step shrinks the 2-s error ~16x (RK4), in a manoeuvring flight."""
    state0 = list(CASE2_STATE)
    delta = (-0.1, 0.02, 0.0, 0.7)
    wind = (2.0, -1.0, 0.0, 0.0, 0.0, 0.0)

    def fly(dt: float) -> list[float]:
        s = list(state0)
        for _ in range(round(2.0 / dt)):
            s = rk4_step(s, delta, wind, dt)
        return s

    ref = fly(0.0025)
    err = [max(abs(a - b) for a, b in zip(fly(dt)[3:6], ref[3:6], strict=True))
           for dt in (0.02, 0.01)]
    assert 10.0 < err[0] / err[1] < 22.0
    s = fly(0.01)
    assert math.fsum(v * v for v in s[6:10]) == pytest.approx(1.0, abs=1e-12)
