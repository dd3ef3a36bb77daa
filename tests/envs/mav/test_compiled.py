"""The compiled flight loop against the pure-Python reference: forces at the published check
values, 60 s of open-loop dynamics, whole closed-loop flights with sensors, EKF and autopilot,
and the env's two engines over a mission."""

from __future__ import annotations

import numpy as np
import pytest

from mavsoccer.envs.mav import compiled as C
from mavsoccer.envs.mav import dynamics as D
from mavsoccer.envs.mav.batch import MODE_ATTITUDE, MODE_COURSE, MODE_SURFACES, FlightBatch
from mavsoccer.envs.mav.flight import FlightConfig, FlightSim, nominal_trim
from mavsoccer.envs.mav.waypoint_env import MAVWaypointEnv
from mavsoccer.estimators.messages import ESTIMATE_FIELDS
from tests.envs.mav.test_dynamics import (
    CASE1_DELTA,
    CASE1_FM,
    CASE1_STATE,
    CASE1_XDOT,
    CASE2_DELTA,
    CASE2_FM,
    CASE2_STATE,
    CASE2_XDOT,
    WIND,
    WIND_AIR,
    WIND_FM,
)

P = C.aero_consts()


def _fm(state, delta, Va, alpha, beta):
    return C.forces_moments(np.array(state), *delta, Va, alpha, beta, P)


@pytest.mark.parametrize(("state", "delta", "fm_ref", "xdot_ref"), [
    (CASE1_STATE, CASE1_DELTA, CASE1_FM, CASE1_XDOT),
])
def test_compiled_forces_and_derivatives_match_the_published_check(state, delta, fm_ref,
                                                                   xdot_ref):
    fm = _fm(state, delta, 25.0, 0.0, 0.0)
    np.testing.assert_allclose(fm, fm_ref, rtol=1e-6, atol=1e-12)
    out = np.empty(13)
    C.derivatives(np.array(state), *fm[:6], P, out)
    np.testing.assert_allclose(out, xdot_ref, rtol=1e-6, atol=1e-12)


def test_compiled_case2_stale_air_data_and_wind_case():
    # Case 2 is evaluated with case 1's air data (mavsim's check; see test_dynamics.py).
    fm = _fm(CASE2_STATE, CASE2_DELTA, 25.0, 0.0, 0.0)
    np.testing.assert_allclose(fm, CASE2_FM, rtol=1e-6, atol=1e-12)
    out = np.empty(13)
    C.derivatives(np.array(CASE2_STATE), *fm[:6], P, out)
    np.testing.assert_allclose(out, CASE2_XDOT, rtol=1e-6, atol=1e-12)
    air = C.air_data(np.array(CASE2_STATE), np.array(WIND))
    np.testing.assert_allclose(air[:3], WIND_AIR, rtol=1e-6)
    np.testing.assert_allclose(_fm(CASE2_STATE, CASE2_DELTA, *air[:3]), WIND_FM, rtol=1e-6,
                               atol=1e-12)


def test_compiled_dynamics_track_the_reference_over_a_60_s_flight():
    """Open loop: the same surfaces and gusts into both RK4s for 6000 steps of 10 ms."""
    trim, _ = nominal_trim()
    rng = np.random.default_rng(4)
    x_ref = list(trim.state)
    x = np.array(trim.state)
    k1 = np.empty(13)
    for k in range(6000):
        t = 0.01 * k
        # Small sinusoids about trim in a gusty wind: open loop, the spiral mode takes over and
        # the aircraft rolls past 50 degrees and descends in a turn.
        delta = (trim.delta[0] + 0.01 * np.sin(0.7 * t), trim.delta[1] + 0.002 * np.sin(0.3 * t),
                 trim.delta[2], trim.delta[3])
        wind = (2.0, -1.0, 0.0, *(rng.standard_normal(3) * 0.5).tolist())
        x_ref = D.rk4_step(x_ref, delta, wind, 0.01)
        C.state_derivative(x, np.array(delta), np.array(wind), P, k1)
        C.rk4_step(x, np.array(delta), np.array(wind), 0.01, P, k1)
    ref = np.array(x_ref)
    assert np.hypot(ref[0], ref[1]) > 400.0
    assert abs(D.quaternion_to_euler(*ref[6:10])[0]) > 0.9
    np.testing.assert_allclose(x, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


def _fly_both(config: FlightConfig, mode: int, seconds: float, seed: int = 5):
    sim = FlightSim(config)
    sim.reset(np.random.default_rng(seed), 0.0, 0.0, 100.0, 0.3)
    batch = FlightBatch(1, config)
    batch.reset_one(0, np.random.default_rng(seed), 0.0, 0.0, 100.0, 0.3)
    trim = sim.trim
    worst = 0.0
    for m in range(round(seconds * 10)):
        if mode == MODE_ATTITUDE:
            cmd = (0.4 * np.sin(m / 50), trim.theta + 0.05 * np.cos(m / 30),
                   25 + 2 * np.sin(m / 70))
        elif mode == MODE_COURSE:
            cmd = (np.pi * np.sin(m / 90), 100 + 20 * np.sin(m / 60), 25.0)
        else:
            cmd = (trim.delta[0] + 0.01 * np.sin(m / 20), trim.delta[1], trim.delta[2],
                   trim.delta[3])
        batch.fly(mode, np.array([cmd], dtype=float), 10)
        for _ in range(10):
            if mode == MODE_ATTITUDE:
                sim.step_attitude(*cmd)
            elif mode == MODE_COURSE:
                sim.step_course(*cmd)
            else:
                sim.step(cmd)
        ref = np.array(sim.state)
        worst = max(worst, float(np.max(np.abs(batch.x[0] - ref) / np.maximum(np.abs(ref), 1.0))))
    est = np.array([getattr(sim.estimate, k) for k in ESTIMATE_FIELDS])
    truth = np.array([getattr(sim.truth, k) for k in ESTIMATE_FIELDS])
    return worst, est, batch.est[0], truth, batch.truth[0], sim


@pytest.mark.parametrize(("estimator", "wind", "mode", "seconds"), [
    ("ekf", "moderate", MODE_ATTITUDE, 60.0),
    ("ekf", "light", MODE_COURSE, 30.0),
    ("lpf", "light", MODE_SURFACES, 10.0),
    ("truth", "light", MODE_ATTITUDE, 20.0),
])
def test_compiled_closed_loop_flight_matches_flightsim(estimator, wind, mode, seconds):
    """Sensors, estimator and autopilot in the loop: the same flight to rounding."""
    cfg = FlightConfig(wind=wind, estimator=estimator)
    worst, est_ref, est, truth_ref, truth, sim = _fly_both(cfg, mode, seconds)
    assert sim.state[2] < 0.0  # still airborne: the whole flight was compared
    assert worst < 1e-9
    np.testing.assert_allclose(truth, truth_ref, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(est, est_ref, rtol=1e-8, atol=1e-8)


def test_compiled_and_reference_engines_fly_the_same_mission():
    from mavsoccer.baselines.mav_guidance import GuidanceAgent

    fast, ref = MAVWaypointEnv(engine="compiled"), MAVWaypointEnv(engine="reference")
    agent = GuidanceAgent(ref)
    of, info_f = fast.reset(seed=21)
    orf, info_r = ref.reset(seed=21)
    agent.reset(21)
    np.testing.assert_array_equal(of, orf)
    n = 0
    while True:
        a = agent.act(orf, info_r)
        of, rf, tf, trf, info_f = fast.step(a)
        orf, rr, tr, trr, info_r = ref.step(a)
        n += 1
        np.testing.assert_allclose(of, orf, rtol=1e-6, atol=1e-6)
        assert rf == pytest.approx(rr, rel=1e-9, abs=1e-9)
        assert (tf, trf) == (tr, trr)
        if tf or trf:
            break
    assert info_r["episode_metrics"]["completed"] == 1.0 and n > 300
    for k, v in info_r["episode_metrics"].items():
        assert info_f["episode_metrics"][k] == pytest.approx(v, rel=1e-9, abs=1e-9), k
