"""Successive-loop-closure autopilot (book Ch. 6; mavsim ``controllers/autopilot.py``;
Beard & McLain 2012, Ch. 6), with gains computed from the transfer-function coefficients at trim.

Loops: roll from aileron (PD on the rate), yaw damper (washout on r to rudder), course from roll
(PI), pitch from elevator (PD on the rate), altitude from pitch (PI), airspeed from throttle
(PI). The inner loops add the trim surface deflections as feed-forward, so that a zero error
holds the trim; integrators stop while their output saturates (anti-windup).

**Negative-gain pitfall** (Beard & McLain 2012, Ch. 6): k_d = (2 ζ ω_φ − a_φ1)/a_φ2 is negative for
every ω_φ < a_φ1/(2ζ) = 16 rad/s at the Aerosonde's trim — the controller would cancel part of the
airframe's own roll damping and depend on an exact a_φ1. We clamp k_d at 0 (and likewise any
other derivative gain whose sign comes out opposite to its plant gain) and accept the extra
damping; ``AutopilotGains.clamped`` names the gains that were clamped. The negative pitch gains
are *not* a pitfall: a_θ3 < 0 is the elevator-sign convention.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mavsoccer.envs.mav.trim import TransferFunctions
from mavsoccer.estimators.cd_ekf import wrap_angle
from mavsoccer.estimators.messages import Estimate

__all__ = ["Autopilot", "AutopilotDesign", "AutopilotGains", "compute_gains"]


@dataclass(frozen=True)
class AutopilotDesign:
    """Closed-loop design targets. Defaults: PyUAVSIM roll/course, USU pitch/altitude/airspeed
    and yaw damper (Beard & McLain 2012, Ch. 6), with the altitude loop slowed from ω_θ/30 to ω_θ/60
    so that a waypoint's altitude step does not saturate the pitch command at once."""

    wn_roll: float = 7.0
    zeta_roll: float = 0.707
    W_course: float = 20.0  # ω_χ = ω_φ / W
    zeta_course: float = 1.0
    wn_pitch: float = 15.0
    zeta_pitch: float = 0.707
    W_altitude: float = 60.0  # ω_h = ω_θ / W
    zeta_altitude: float = 1.0
    wn_airspeed: float = 1.5
    zeta_airspeed: float = 2.0
    yaw_damper_kr: float = 0.2
    yaw_damper_p_wo: float = 0.45
    # Output limits (mavsim table): surfaces ±45°, commanded roll ±30°, commanded pitch ±30°.
    delta_max: float = math.radians(45.0)
    phi_c_max: float = math.radians(30.0)
    theta_c_max: float = math.radians(20.0)  # ours: 30° at 25 m/s bleeds the airspeed fast


@dataclass(frozen=True)
class AutopilotGains:
    """Loop gains; ``clamped`` lists derivative gains that the formulas made negative."""

    roll_kp: float
    roll_kd: float
    course_kp: float
    course_ki: float
    pitch_kp: float
    pitch_kd: float
    K_theta_DC: float
    altitude_kp: float
    altitude_ki: float
    airspeed_kp: float
    airspeed_ki: float
    yaw_damper_kr: float
    yaw_damper_p_wo: float
    clamped: tuple[str, ...]


def compute_gains(
    tf: TransferFunctions, design: AutopilotDesign = AutopilotDesign(), g: float = 9.81
) -> AutopilotGains:
    """The book's gain formulas (Beard & McLain 2012, Ch. 6) at the trim of ``tf`` (Va = Vg =
    Va_trim)."""
    d = design
    Va = tf.Va_trim
    clamped: list[str] = []
    roll_kp = d.wn_roll**2 / tf.a_phi2
    roll_kd = (2.0 * d.zeta_roll * d.wn_roll - tf.a_phi1) / tf.a_phi2
    if roll_kd < 0.0:
        roll_kd = 0.0
        clamped.append("roll_kd")
    wn_chi = d.wn_roll / d.W_course
    course_kp = 2.0 * d.zeta_course * wn_chi * Va / g
    course_ki = wn_chi**2 * Va / g
    pitch_kp = (d.wn_pitch**2 - tf.a_theta2) / tf.a_theta3
    pitch_kd = (2.0 * d.zeta_pitch * d.wn_pitch - tf.a_theta1) / tf.a_theta3
    if pitch_kd * tf.a_theta3 < 0.0:  # the rate gain would undo the airframe's pitch damping
        pitch_kd = 0.0
        clamped.append("pitch_kd")
    K_theta_DC = pitch_kp * tf.a_theta3 / (tf.a_theta2 + pitch_kp * tf.a_theta3)
    wn_h = d.wn_pitch / d.W_altitude
    altitude_kp = 2.0 * d.zeta_altitude * wn_h / (K_theta_DC * Va)
    altitude_ki = wn_h**2 / (K_theta_DC * Va)
    airspeed_kp = (2.0 * d.zeta_airspeed * d.wn_airspeed - tf.a_V1) / tf.a_V2
    airspeed_ki = d.wn_airspeed**2 / tf.a_V2
    return AutopilotGains(
        roll_kp, roll_kd, course_kp, course_ki, pitch_kp, pitch_kd, K_theta_DC,
        altitude_kp, altitude_ki, airspeed_kp, airspeed_ki,
        d.yaw_damper_kr, d.yaw_damper_p_wo, tuple(clamped),
    )


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else (hi if x > hi else x)


class Autopilot:
    """The loops above, stepped every ``dt`` seconds on an estimate of the state.

    ``trim_delta`` (δe, δa, δr, δt) and ``theta_trim`` are the feed-forward terms.
    """

    def __init__(
        self, gains: AutopilotGains, dt: float, trim_delta: tuple[float, float, float, float],
        theta_trim: float, design: AutopilotDesign = AutopilotDesign(),
    ) -> None:
        self.gains = gains
        self.dt = dt
        self.trim_delta = trim_delta
        self.theta_trim = theta_trim
        self.design = design
        self.reset()

    def reset(self) -> None:
        self._int_course = 0.0
        self._int_altitude = 0.0
        self._int_airspeed = 0.0
        self._washout = 0.0  # low-passed r, subtracted to wash out the steady turn rate
        self.phi_c = 0.0
        self.theta_c = self.theta_trim

    # --- inner loops: roll, pitch, airspeed --------------------------------------------------

    def attitude(self, phi_c: float, theta_c: float, Va_c: float,
                 est: Estimate) -> tuple[float, float, float, float]:
        """Surfaces (δe, δa, δr, δt) that hold commanded roll, pitch and airspeed."""
        g, d, dt = self.gains, self.design, self.dt
        de0, da0, dr0, dt0 = self.trim_delta
        dmax = d.delta_max
        self.phi_c, self.theta_c = phi_c, theta_c
        delta_a = _clip(da0 + g.roll_kp * (phi_c - est.phi) - g.roll_kd * est.p, -dmax, dmax)
        delta_e = _clip(de0 + g.pitch_kp * (theta_c - est.theta) - g.pitch_kd * est.q,
                        -dmax, dmax)
        # Yaw damper k_r s/(s + p_wo) on r: r minus its low-passed value.
        self._washout += dt * g.yaw_damper_p_wo * (est.r - self._washout)
        delta_r = _clip(dr0 + g.yaw_damper_kr * (est.r - self._washout), -dmax, dmax)
        e_V = Va_c - est.Va
        u = dt0 + g.airspeed_kp * e_V + g.airspeed_ki * (self._int_airspeed + dt * e_V)
        delta_t = _clip(u, 0.0, 1.0)
        if u == delta_t or (u > 1.0 and e_V < 0.0) or (u < 0.0 and e_V > 0.0):
            self._int_airspeed += dt * e_V
        return delta_e, delta_a, delta_r, delta_t

    # --- outer loops: course and altitude ----------------------------------------------------

    def course_loop(self, chi_c: float, est: Estimate, phi_ff: float = 0.0) -> float:
        """Commanded roll from the course error (PI, wrapped error, anti-windup)."""
        g, d, dt = self.gains, self.design, self.dt
        e = wrap_angle(chi_c - est.chi)
        u = phi_ff + g.course_kp * e + g.course_ki * (self._int_course + dt * e)
        phi_c = _clip(u, -d.phi_c_max, d.phi_c_max)
        if u == phi_c or (u > phi_c and e < 0.0) or (u < phi_c and e > 0.0):
            self._int_course += dt * e
        return phi_c

    def altitude_loop(self, h_c: float, est: Estimate) -> float:
        """Commanded pitch from the altitude error (PI about theta_trim, anti-windup)."""
        g, d, dt = self.gains, self.design, self.dt
        e = h_c - est.h
        u = self.theta_trim + g.altitude_kp * e + g.altitude_ki * (self._int_altitude + dt * e)
        theta_c = _clip(u, -d.theta_c_max, d.theta_c_max)
        if u == theta_c or (u > theta_c and e < 0.0) or (u < theta_c and e > 0.0):
            self._int_altitude += dt * e
        return theta_c

    def course(self, chi_c: float, h_c: float, Va_c: float, est: Estimate,
               phi_ff: float = 0.0) -> tuple[float, float, float, float]:
        """Surfaces that fly commanded course, altitude and airspeed (the whole autopilot)."""
        return self.attitude(self.course_loop(chi_c, est, phi_ff), self.altitude_loop(h_c, est),
                             Va_c, est)
