"""The chapter's test manoeuvre (Beard 2007 Sect. 3, pp. 181–182).

Pitch and roll commands held by the autopilot, airspeed constant:

| time (s)  | pitch | roll |
|-----------|-------|------|
| 0–2.5     | +20°  | +30° |
| 2.5–5     | −20°  |   0° |
| 5–8       | +20°  | −30° |
| 8–10      | −20°  |   0° |
| 10–13     | +20°  | +30° |
| 13–30     |   0°  |   0° |

The chapter flies it at 10 m/s in the Aviones simulator; the Aerosonde stalls there
(C_L would need 3.1 at 10 m/s), so we fly it at the Aerosonde's trim speed of 25 m/s. As in the
chapter ("full state feedback"), the autopilot flies on the true state, so the estimators under
comparison all see the same flight; each of them is fed every sensor reading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mavsoccer.envs.mav.flight import FlightConfig, FlightSim
from mavsoccer.estimators.cd_ekf import wrap_angle
from mavsoccer.estimators.messages import ESTIMATE_FIELDS, Estimate

__all__ = ["FlightRecord", "chapter_schedule", "fly_test_manoeuvre", "rms_errors"]

_SCHEDULE = (  # (end time s, pitch deg, roll deg)
    (2.5, 20.0, 30.0),
    (5.0, -20.0, 0.0),
    (8.0, 20.0, -30.0),
    (10.0, -20.0, 0.0),
    (13.0, 20.0, 30.0),
)


def chapter_schedule(t: float) -> tuple[float, float]:
    """(pitch command, roll command) in radians at time ``t`` (0 after 13 s)."""
    for end, pitch, roll in _SCHEDULE:
        if t < end:
            return math.radians(pitch), math.radians(roll)
    return 0.0, 0.0


@dataclass
class FlightRecord:
    """Per-physics-step samples of the truth and of each estimator, as arrays per field."""

    t: np.ndarray
    truth: dict[str, np.ndarray]
    estimates: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)


def _stack(samples: list[Estimate]) -> dict[str, np.ndarray]:
    return {name: np.array([getattr(s, name) for s in samples]) for name in ESTIMATE_FIELDS}


def fly_test_manoeuvre(
    seed: int = 0, duration: float = 30.0, wind: str = "none", Va: float = 25.0,
    kinds: tuple[str, ...] = ("ekf", "lpf"), noise_scale: float = 1.0,
) -> FlightRecord:
    """Fly the schedule on the truth; record truth and the estimators in ``kinds``."""
    sim = FlightSim(FlightConfig(wind=wind, estimator="truth", control_on="truth",
                                 noise_scale=noise_scale))
    observers = {kind: sim.add_shadow_observer(kind) for kind in kinds}
    sim.reset(np.random.default_rng(seed))
    n = round(duration / sim.config.dt)
    times, truth = [], []
    est: dict[str, list[Estimate]] = {kind: [] for kind in kinds}
    theta_trim = sim.trim.theta
    for k in range(n):
        theta_c, phi_c = chapter_schedule(k * sim.config.dt)
        # Level flight is held at the trim pitch; the ±20° commands are about level.
        sim.step_attitude(phi_c, theta_c if theta_c != 0.0 else theta_trim, Va)
        times.append(sim.t)
        truth.append(sim.truth)
        for kind, obs in observers.items():
            est[kind].append(obs.estimate)
    return FlightRecord(np.array(times), _stack(truth), {k: _stack(v) for k, v in est.items()})


def rms_errors(truth: dict[str, np.ndarray], est: dict[str, np.ndarray],
               t0_index: int = 0) -> dict[str, float]:
    """RMS estimate − truth from sample ``t0_index`` on: roll, pitch, course (deg), position
    (horizontal, m), altitude (m), airspeed (m/s)."""
    s = slice(t0_index, None)

    def rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(x[s] ** 2)))

    chi_err = np.array([wrap_angle(v) for v in (est["chi"] - truth["chi"])])
    pos = np.hypot(est["pn"] - truth["pn"], est["pe"] - truth["pe"])
    return {
        "roll_rms_deg": math.degrees(rms(est["phi"] - truth["phi"])),
        "pitch_rms_deg": math.degrees(rms(est["theta"] - truth["theta"])),
        "course_rms_deg": math.degrees(rms(chi_err)),
        "position_rms_m": rms(pos),
        "pn_rms_m": rms(est["pn"] - truth["pn"]),
        "pe_rms_m": rms(est["pe"] - truth["pe"]),
        "altitude_rms_m": rms(est["h"] - truth["h"]),
        "airspeed_rms_mps": rms(est["Va"] - truth["Va"]),
    }
