"""Autopilot gains from the book's formulas (Beard & McLain 2012, Ch. 6) and closed-loop
behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavsoccer.envs.mav.autopilot import AutopilotDesign, compute_gains
from mavsoccer.envs.mav.flight import FlightConfig, FlightSim
from mavsoccer.envs.mav.trim import transfer_functions

PUBLISHED_STATE = [0.0, 0.0, -100.0, 24.968743, 0.0, 1.249755, 0.999687, 0.0, 0.025003, 0.0,
                   0.0, 0.0, 0.0]
PUBLISHED_DELTA = (-0.124778, 0.001836, -0.000303, 0.676752)
USU = AutopilotDesign(wn_roll=10.0, W_course=20.0, wn_pitch=15.0, W_altitude=30.0,
                      wn_airspeed=1.5, zeta_airspeed=2.0)
PYUAVSIM = AutopilotDesign(wn_roll=7.0, W_course=20.0, wn_pitch=24.0, W_altitude=30.0,
                           wn_airspeed=3.0, zeta_airspeed=2.0)


@pytest.mark.parametrize(("design", "table"), [
    (USU, dict(roll_kp=0.7640, course_kp=2.5484, course_ki=0.6371, pitch_kp=-3.4629,
               pitch_kd=-0.4407, K_theta_DC=0.5558, altitude_kp=0.0720, altitude_ki=0.0180,
               airspeed_kp=0.6967, airspeed_ki=0.2741)),
    (PYUAVSIM, dict(roll_kp=0.3744, course_kp=1.7839, course_ki=0.3122, pitch_kp=-13.18,
                    pitch_kd=-0.793, K_theta_DC=0.8265, altitude_kp=0.0774, altitude_ki=0.0310,
                    airspeed_kp=1.4278, airspeed_ki=1.0966)),
])
def test_gains_match_the_derived_table(design, table):
    gains = compute_gains(transfer_functions(PUBLISHED_STATE, PUBLISHED_DELTA), design)
    for name, value in table.items():
        assert getattr(gains, name) == pytest.approx(value, rel=2e-3, abs=2e-4), name


def test_negative_roll_kd_is_clamped():
    """k_d = (2 zeta w - a_phi1)/a_phi2 is -0.0649 (USU) / -0.0973 (PyUAVSIM): clamped to 0;
    at w_phi >= a_phi1/(2 zeta) = 16 rad/s it is kept."""
    tf = transfer_functions(PUBLISHED_STATE, PUBLISHED_DELTA)
    for design in (USU, PYUAVSIM):
        gains = compute_gains(tf, design)
        assert gains.roll_kd == 0.0 and "roll_kd" in gains.clamped
    fast = compute_gains(tf, AutopilotDesign(wn_roll=20.0))
    assert fast.roll_kd == pytest.approx((2 * 0.707 * 20.0 - tf.a_phi1) / tf.a_phi2)
    assert fast.roll_kd > 0.0 and "roll_kd" not in fast.clamped


def test_autopilot_flies_course_altitude_and_airspeed_steps():
    sim = FlightSim(FlightConfig(wind="none", estimator="truth", control_on="truth"))
    sim.reset(np.random.default_rng(0))
    chi_c, h_c, Va_c = math.radians(90.0), 120.0, 28.0
    worst_roll = 0.0
    for _ in range(4000):
        sim.step_course(chi_c, h_c, Va_c)
        worst_roll = max(worst_roll, abs(sim.truth.phi))
    t = sim.truth
    assert math.degrees(abs(t.chi - chi_c)) < 1.0
    assert abs(t.h - h_c) < 1.0
    assert abs(t.Va - Va_c) < 0.3
    assert worst_roll <= sim.autopilot.design.phi_c_max + math.radians(5.0)
