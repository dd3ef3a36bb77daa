"""Trim and transfer-function coefficients against mavsim's
``launch_files/chap05/chap5_check.py``."""

from __future__ import annotations

import math

import pytest

from mavsoccer.envs.mav.dynamics import (
    euler_to_quaternion,
    quaternion_to_euler,
    rk4_step,
    state_derivative,
)
from mavsoccer.envs.mav.trim import compute_trim, transfer_functions

# The trim that chap5_check.py hard-codes and prints (rounded to 6 decimals).
PUBLISHED_STATE = [0.0, 0.0, -100.0, 24.968743, 0.0, 1.249755, 0.999687, 0.0, 0.025003, 0.0,
                   0.0, 0.0, 0.0]
PUBLISHED_DELTA = (-0.124778, 0.001836, -0.000303, 0.676752)
PUBLISHED_TF = {
    "Va_trim": 25.000000291201477, "alpha_trim": 0.05001104395214544,
    "theta_trim": 0.05001119284259128, "a_phi1": 22.62885095683996,
    "a_phi2": 130.88368124853207, "a_theta1": 5.294738359662443,
    "a_theta2": 99.94742395724161, "a_theta3": -36.11239040790846,
    "a_V1": 0.2817100013494505, "a_V2": 8.20722086381344, "a_V3": 9.809999999999892,
    "dT_dVa": -2.3521982958853327, "dT_ddelta_t": 90.27942950194785,
}
# mavsim's f_euler at that state (printed): u', v', w', p', q', r'.
PUBLISHED_F = (-5.12768098e-04, 1.58782607e-03, 9.98742522e-03,
               -4.98388573e-05, -1.47473075e-06, 2.51707628e-04)
NO_WIND = (0.0,) * 6


def test_transfer_function_coefficients_match_chap5_check():
    tf = transfer_functions(PUBLISHED_STATE, PUBLISHED_DELTA)
    for name, value in PUBLISHED_TF.items():
        assert getattr(tf, name) == pytest.approx(value, rel=1e-6), name


def test_model_at_published_trim_matches_mavsims_f():
    """The published trim is not an equilibrium: mavsim's own f shows w' = 0.01 m/s^2 there.
    Our model gives the same residual as printed (9 significant digits). mavsim's f_euler
    rebuilds a unit quaternion from the Euler angles of the rounded one; so do we."""
    state = list(PUBLISHED_STATE)
    state[6:10] = euler_to_quaternion(*quaternion_to_euler(*PUBLISHED_STATE[6:10]))
    xdot = state_derivative(state, PUBLISHED_DELTA, NO_WIND)[0]
    ours = (*xdot[3:6], *xdot[10:13])
    for a, b in zip(ours, PUBLISHED_F, strict=True):
        assert a == pytest.approx(b, rel=1e-6)


def test_trim_solver_converges_at_25_mps():
    trim = compute_trim(25.0)
    s = trim.state
    assert math.sqrt(s[3] ** 2 + s[4] ** 2 + s[5] ** 2) == pytest.approx(25.0, rel=1e-9)
    assert s[4] == 0.0 and s[7] == 0.0 and s[9] == 0.0
    xdot = state_derivative(s, trim.delta, NO_WIND)[0]
    # Longitudinal accelerations and the pitch acceleration vanish, 30,000x below the
    # published trim's w' residual; the side force of the aileron/rudder trim is what mavsim's
    # constraints (v = phi = 0) leave over, the same 1.59e-3 m/s^2 in both.
    assert abs(xdot[2]) < 1e-5 and abs(xdot[3]) < 1e-5 and abs(xdot[5]) < 1e-5
    assert abs(xdot[11]) < 1e-5
    assert xdot[4] == pytest.approx(PUBLISHED_F[1], rel=0.01)
    # Close to the published trim: the difference is mavsim's unconverged w' (9.6e-5 rad).
    assert trim.alpha == pytest.approx(PUBLISHED_TF["alpha_trim"], abs=2e-4)
    for ours, theirs in zip(trim.delta, PUBLISHED_DELTA, strict=True):
        assert ours == pytest.approx(theirs, abs=5e-4)


def test_trimmed_flight_holds_altitude_for_30_s():
    trim = compute_trim(25.0)
    state = list(trim.state)
    worst = 0.0
    for _ in range(3000):
        state = rk4_step(state, trim.delta, NO_WIND, 0.01)
        worst = max(worst, abs(-state[2] - 100.0))
    assert worst < 1.0
