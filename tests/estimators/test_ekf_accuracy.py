"""EKF accuracy against the truth, and the covariance's health over long flights.

The chapter's test manoeuvre (Beard 2007, Sect. 3) is flown at the Aerosonde's 25 m/s, not the
chapter's 10 m/s (the Aerosonde stalls there), by the autopilot on the true state, in no wind
(the chapter names none). The mission is flown by the guidance baseline on the EKF's estimate in
light wind. Both compare the EKF with the chapter's model inversion on the same sensor data.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavsoccer.baselines.mav_guidance import GuidanceAgent
from mavsoccer.envs.mav.flight import FlightConfig, FlightSim
from mavsoccer.envs.mav.manoeuvre import fly_test_manoeuvre, rms_errors
from mavsoccer.envs.mav.waypoint_env import MAVWaypointEnv
from mavsoccer.estimators.cd_ekf import wrap_angle


@pytest.mark.parametrize("seed", [0, 1])
def test_ekf_beats_inversion_on_the_chapter_manoeuvre(seed):
    rec = fly_test_manoeuvre(seed=seed, duration=30.0, wind="none")
    ekf = rms_errors(rec.truth, rec.estimates["ekf"])
    inv = rms_errors(rec.truth, rec.estimates["lpf"])
    assert ekf["roll_rms_deg"] <= 2.0 and ekf["pitch_rms_deg"] <= 2.0
    assert ekf["roll_rms_deg"] < inv["roll_rms_deg"]
    assert ekf["pitch_rms_deg"] < inv["pitch_rms_deg"]
    assert ekf["course_rms_deg"] <= 5.0
    # The flight really is the manoeuvre: +-30 deg of roll and +-20 deg of pitch were flown.
    assert np.degrees(rec.truth["phi"]).max() > 25.0 and np.degrees(rec.truth["phi"]).min() < -25
    assert np.degrees(rec.truth["theta"]).max() > 15.0
    assert np.degrees(rec.truth["theta"]).min() < -15.0


def test_ekf_beats_inversion_on_a_waypoint_mission_and_keeps_p_spd():
    # The reference engine (FlightSim) carries a shadow observer; the compiled engine flies the
    # same flight (tests/envs/mav/test_compiled.py).
    env = MAVWaypointEnv(wind="light", engine="reference")
    shadow = env.sim.add_shadow_observer("lpf")
    agent = GuidanceAgent(env)
    obs, info = env.reset(seed=11)
    agent.reset(11)
    err = {"ekf": [], "lpf": []}
    while True:
        obs, _, term, trunc, info = env.step(agent.act(obs, info))
        truth = env.sim.truth
        for name, est in (("ekf", env.sim.estimate), ("lpf", shadow.estimate)):
            err[name].append((est.phi - truth.phi, est.theta - truth.theta,
                              wrap_angle(est.chi - truth.chi)))
        for P in env.sim.observer.covariances:
            assert np.allclose(P, P.T, rtol=0.0, atol=1e-12 * np.abs(P).max())
            assert np.linalg.eigvalsh(P).min() > 0.0
        if term or trunc:
            break
    assert info["episode_metrics"]["completed"] == 1.0
    rms = {k: np.degrees(np.sqrt(np.mean(np.square(v), axis=0))) for k, v in err.items()}
    assert rms["ekf"][0] <= 2.0 and rms["ekf"][1] <= 2.0 and rms["ekf"][2] <= 5.0
    assert rms["ekf"][0] < rms["lpf"][0] and rms["ekf"][1] < rms["lpf"][1]
    m = info["episode_metrics"]
    assert m["roll_rms_deg"] == pytest.approx(rms["ekf"][0], rel=1e-9)


@pytest.mark.slow
def test_covariances_stay_symmetric_positive_definite_for_10_minutes():
    sim = FlightSim(FlightConfig(wind="moderate", estimator="ekf"))
    sim.reset(np.random.default_rng(5))
    worst_asym, worst_min_eig, worst_max = 0.0, math.inf, 0.0
    for k in range(60_000):  # 600 s at 100 Hz
        t = k * 0.01
        chi_c = math.radians(90.0) * math.floor(t / 40.0)  # a right turn every 40 s
        h_c = 100.0 + 20.0 * math.sin(2 * math.pi * t / 120.0)
        sim.step_course(wrap_angle(chi_c), h_c, 25.0)
        if k % 10 == 0:
            for P in sim.observer.covariances:
                scale = np.abs(P).max()
                worst_asym = max(worst_asym, np.abs(P - P.T).max() / scale)
                worst_min_eig = min(worst_min_eig, np.linalg.eigvalsh(0.5 * (P + P.T)).min())
                worst_max = max(worst_max, scale)
    assert worst_asym < 1e-9
    assert worst_min_eig > 0.0
    assert worst_max < 1e3  # no blow-up (the GPS position variance stays at m^2 scale)
    assert abs(sim.truth.h - sim.estimate.h) < 5.0
