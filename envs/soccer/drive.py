"""The three-wheel omni drive: robot parameters, per-robot variation, and the wheel kinematics.

Pure numpy, vectorised over robots. The robot frame has x forward (the heading, where the
kicker is), y to the left, z up. Wheel i sits at angle ``wheel_angles[i]`` from x, at
``wheel_distance`` from the centre; its rolling direction is t_i = (-sin a_i, cos a_i) (a
positive wheel speed turns the robot counter-clockwise), and its rollers are free along
d_i = (cos a_i, sin a_i).

The default wheel angles (60, -60, 180 degrees) are the chapter's Eq. 1 read as in
Pruter et al. 2007, Sect. 2 (our reading: Eq. 1 prints pi where the direction angle is
meant): for travel in direction phi at speed v (no spin) the nominal
rim speeds are r1 = v sin(phi - 60), r2 = v sin(phi + 60), r3 = v sin(phi + 180), which are
t_i . (cos phi, sin phi) for exactly these angles; wheel 3 is the rear wheel.

Nominal inverse kinematics (``body_to_wheel_speeds``): with G the 3 x 3 matrix of rows
[t_ix, t_iy, R], wheel angular speeds = G @ [vx, vy, omega] / r. Three wheels make G square
and invertible, so ``wheel_to_body_velocity`` is its exact inverse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

__all__ = [
    "RobotConfig",
    "RobotVariation",
    "VariationConfig",
    "body_to_wheel_speeds",
    "draw_variation",
    "drift_wheel_speeds",
    "wheel_jacobian",
    "wheel_normal_loads",
    "wheel_to_body_velocity",
]

GRAVITY = 9.81


@dataclass(frozen=True)
class RobotConfig:
    """One robot type. SI units; each default names its source.

    The motor's speed loop is a PI loop on the wheel speed (the chapter's robots run "PID servo
    loops on encoder ticks", Pruter et al. 2007, pp. 201–204; a P term on tick position is an I term
    on speed), with back-calculation anti-windup and a torque limit.
    """

    # SSL rules (RoboCup-SSL/ssl-rules): a robot fits a 0.18 m x 0.15 m cylinder.
    radius: float = 0.09
    height: float = 0.15
    # ER-Force (robotics-erlangen/framework config/robots/generation_2020.txt): 1.5 kg.
    mass: float = 1.5
    # TIGERs Mannheim team description paper, RoboCup 2014: 51 mm wheels.
    wheel_radius: float = 0.0255
    # Pruter et al. 2007, Eq. 1, as we read it (see the module docstring).
    wheel_angles: tuple[float, float, float] = (math.pi / 3, -math.pi / 3, math.pi)
    # derived: the wheel contact patch a little inside the 0.09 m body radius.
    wheel_distance: float = 0.08
    # robocin/rSim src/robosim/sslconfig.h: 1557 rpm at the wheel = 163 rad/s, which is
    # also the maxon EC 45 flat 50 W nominal speed 5170 rpm through rSim's 18:60 gear.
    max_wheel_speed: float = 163.0
    # Wheel + reflected rotor inertia, kg m^2: maxon EC 45 flat 50 W rotor 135 g cm^2 (maxon
    # catalogue) x (60/18)^2 (rSim's gear) = 1.50e-4, plus a 50 g wheel of radius 25.5 mm
    # (rSim wheel mass 0.05 kg) 1.6e-5.
    wheel_inertia: float = 1.66e-4
    # Speed-loop gains (derived), a PI loop (the chapter's PID on encoder ticks, whose P term
    # on tick position is an I term on speed): with the wheel's share of the robot's mass the
    # loaded wheel has about 8e-4 kg m^2, so kp gives a time constant of about 10 ms (a 16 Hz
    # loop, stiff beside the 0.2-0.3 s of a ramp to speed), and ki an integral time of 50 ms.
    # The P term is integrated implicitly, so any physics rate is stable.
    motor_gain: float = 0.08  # kp, N m s / rad
    motor_integral_gain: float = 0.4  # ki, N m / rad
    # derived: the wheel torque that would give ER-Force's 7 m/s^2 forward hardware
    # acceleration without slip (robotics-erlangen/framework config/robots/generation_2020.txt):
    # 0.16 N m of traction plus 0.04 N m for the rotor. It is also about the EC 45 flat 50 W nominal
    # torque 91 mN m x 60/18 x 0.7 gear efficiency. Above the carpet's mu N r = 0.1 N m, so a
    # full-speed step slips.
    motor_torque_limit: float = 0.2
    # The firmware's setpoint ramp, m/s^2: the wheel-speed command vector moves towards the
    # setpoints at most this fast (as rim acceleration of the wheel that changes most), keeping
    # the wheels' ratio, so that a ramped command keeps its direction. derived: between
    # ER-Force's strategy (3 m/s^2) and hardware (6-7 m/s^2) accelerations
    # (robotics-erlangen/framework config/robots/generation_2020.txt), just above this robot's
    # forward traction limit with load transfer (about 3.5 m/s^2 on mu 0.8), so that a full-power
    # start slips, as the chapter's robots did ("slip happens when a wheel accelerates ... with too
    # little ground friction",
    # Pruter et al. 2007, Sect. 2), while a symmetric robot still drives straight in most
    # directions.
    max_acceleration: float = 4.0
    # grSim / rSim WheelTangentFriction 0.8 (rSim src/robosim/sslconfig.h; grSim
    # src/configwidget.cpp).
    carpet_mu: float = 0.8
    # The passive rollers' friction across the wheel (the chapter: omni wheels have "almost-
    # vanishing friction perpendicular" to their rolling direction, Pruter et al. 2007, Sect.
    # 2.1): Coulomb, mu_r N per wheel, with grSim/rSim's WheelPerpendicularFriction 0.05
    # (rSim sslconfig.h; grSim uses the same value), plus a viscous part from the rollers'
    # bearings, N s/m per wheel (derived: the Coulomb part's force on a 4.9 N load at 1 m/s).
    roller_friction: float = 0.05
    roller_damping: float = 0.25
    # derived: low-slung motors and battery; used for the load transfer under acceleration.
    com_height: float = 0.05
    # derived: a 512-count quadrature encoder (2048 ticks per motor turn, a common option of
    # the EC 45 flat) through the 60:18 gear.
    encoder_ticks_per_rev: float = 2048 * 60 / 18
    # SSL rules: the ball may not leave a kick faster than 6.5 m/s.
    kick_max_speed: float = 6.5
    # rSim kicker box: 0.08 m wide in front of the robot (robocin/rSim src/robosim/sslconfig.h).
    kicker_half_width: float = 0.04
    # derived: the ball counts as "at the kicker" with its surface within 2 cm of the front.
    kicker_reach: float = 0.02
    # ER-Force realism profiles: kicker recharge 0.1 s (robotics-erlangen/framework
    # config/simulator-realism/).
    kicker_recharge: float = 0.1
    # derived: the dribbler holds a 46 g ball through 11 m/s^2 of relative acceleration,
    # above the robot's traction limit, but a bump or a hard turn can still take the ball.
    dribbler_max_force: float = 0.5
    # derived: the time the dribbler needs to pull the ball back to the robot's front.
    dribbler_time_constant: float = 0.05
    # ER-Force generation_2020 v_max 3 m/s and omega_max 6 rad/s (robotics-erlangen/framework
    # config/robots/generation_2020.txt): the speeds an action of 1 maps to.
    max_speed: float = 3.0
    max_angular_speed: float = 6.0

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "wheel_angles":
                continue
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"RobotConfig.{f.name} must be finite and > 0, got {value!r}")
        if len(self.wheel_angles) != 3:
            raise ValueError("RobotConfig.wheel_angles must hold 3 angles (a 3-wheel drive)")
        if abs(np.linalg.det(_jacobian(self.wheel_angles, self.wheel_distance))) < 1e-6:
            raise ValueError(f"RobotConfig.wheel_angles {self.wheel_angles} give a singular "
                             "drive (the wheels cannot move the robot in every direction)")
        if self.wheel_distance >= self.radius:
            raise ValueError("RobotConfig.wheel_distance must be inside the robot radius")
        if self.max_speed > self.max_wheel_speed * self.wheel_radius:
            raise ValueError(
                f"RobotConfig.max_speed {self.max_speed} m/s exceeds the rim speed "
                f"{self.max_wheel_speed * self.wheel_radius:.2f} m/s of the fastest wheel")

    @property
    def inertia(self) -> float:
        """Yaw inertia, kg m^2: a uniform cylinder, m r^2 / 2 (derived)."""
        return 0.5 * self.mass * self.radius**2


@dataclass(frozen=True)
class VariationConfig:
    """Spreads of the per-robot (and per-wheel) differences drawn at each reset.

    Each draw is a standard normal scaled by its spread and clipped at 3 spreads. The chapter
    reports the drift of its robots (peak |delta phi| up to about 15 degrees, Fig. 6)
    but not their parts; the spreads are our estimates of how such parts
    differ, chosen so that this model's robots drift as much as the chapter's: over robot
    seeds 0-5, driving 1 m in 12 directions with the orientation held by the rear wheel (the
    chapter's stage 2, Fig. 6), the median peak |delta phi| is 2.0 degrees at 0.5 m/s, 4.3
    at 0.75 m/s and 8.0 at 1 m/s (``mavsoccer reproduce soccer-drift``; faster starts slip
    and drift more; tests/envs/soccer/test_world_drift.py checks seeds 0-2).

    * ``wheel_radius_std`` 0.5 %: 0.13 mm on a 25.5 mm omni wheel (rubber rollers, wear). A
      1 % difference between two wheels turns the robot by about 5 degrees per metre.
    * ``motor_gain_std`` 5 %: spread of the torque constant and of the amplifier's current
      limit between motors of one type; scales the loop gains and the torque limit together.
    * ``mu_std`` 4 %: per-wheel grip (roller rubber, dust, wear; the chapter: "changing
      friction values"). Under hard acceleration the wheel with the least grip slips first.
    * ``com_offset_std`` 0.5 mm per axis: battery and electronics placement. Each mm moves
      2.5 % of the load between wheels, which acts like a grip difference under hard
      acceleration (as does the load transfer of the acceleration itself, RobotConfig
      .com_height). This model is very sensitive to it: with offsets of a few mm, robots spin
      out in some directions under a full-power start, which the chapter's robots did not.
    * ``wheel_angle_std`` 2 degrees: the direction each wheel drives in, off the nominal
      120-degree layout (the motor mount's angle on a hand-built frame, 2.7 mm across a 76 mm
      flange, and the wheel's own wobble on its hub). The chapter's drive is three wheels "at an
      angle of 120 degrees to one another" whose "specific orientation ... requires advanced
      controllers" (Pruter et al. 2007, Sect. 2.1, Fig. 2); a wheel off that angle drives the
      robot off the commanded direction and turns it, at rates that are repeatable functions
      of phi and proportional to the speed: the systematic drift of the chapter's Fig. 6,
      which its hand-made rotation compensation and its Kohonen map cancel. Derived:
      kinematically, 2 degrees gives a median turn of about 13 deg/s at 1 m/s and a median
      peak direction error of 1.8 degrees; larger spreads (2.5, 3 degrees, tried) make the
      latency's overshoot of the naive go-to controller and the scripted team's play depend
      on the robot more than the chapter's robots did.
    * ``roller_friction_std`` 30 %: the rollers' friction across each wheel (bearings, dirt,
      wear) differs more between wheels than the rubber's grip. It acts while a wheel slides
      (a hard start), so that the drift of a start grows with speed.
    """

    wheel_radius_std: float = 0.005
    motor_gain_std: float = 0.05
    mu_std: float = 0.04
    com_offset_std: float = 0.0005
    wheel_angle_std: float = math.radians(2.0)
    roller_friction_std: float = 0.3

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"VariationConfig.{f.name} must be finite and >= 0")
        for key in ("wheel_radius_std", "motor_gain_std", "mu_std", "roller_friction_std"):
            if 3 * getattr(self, key) >= 0.9:
                raise ValueError(f"VariationConfig.{key} must be below 0.3 (factors stay > 0)")

    @classmethod
    def none(cls) -> VariationConfig:
        """Ideal, identical robots: every factor 1, no CoM offset."""
        return cls(wheel_radius_std=0.0, motor_gain_std=0.0, mu_std=0.0, com_offset_std=0.0,
                   wheel_angle_std=0.0, roller_friction_std=0.0)


@dataclass(frozen=True)
class RobotVariation:
    """The drawn differences of n robots: factors on the nominal values, per wheel (n, 3),
    the centre-of-mass offset in the robot frame (n, 2), m, and each wheel's mounting-angle
    error (n, 3), rad (positive: the axle turned counter-clockwise)."""

    wheel_radius: np.ndarray = field(repr=False)
    motor_gain: np.ndarray = field(repr=False)
    mu: np.ndarray = field(repr=False)
    com_offset: np.ndarray = field(repr=False)
    wheel_angle: np.ndarray = field(default=None, repr=False)
    roller_friction: np.ndarray = field(default=None, repr=False)

    def __post_init__(self) -> None:
        n = self.wheel_radius.shape[0]
        if self.wheel_angle is None:
            object.__setattr__(self, "wheel_angle", np.zeros((n, 3)))
        if self.roller_friction is None:
            object.__setattr__(self, "roller_friction", np.ones((n, 3)))

    @classmethod
    def identical(cls, n: int) -> RobotVariation:
        ones = np.ones((n, 3))
        return cls(ones, ones.copy(), ones.copy(), np.zeros((n, 2)), np.zeros((n, 3)),
                   ones.copy())


def draw_variation(variation: VariationConfig, n: int, rng: np.random.Generator,
                   config: RobotConfig | None = None) -> RobotVariation:
    """Draw ``n`` robots' differences. Always consumes 17 n standard normals from ``rng`` in
    the same order, so that the spreads scale the same draws (a robot stays "the same robot"
    when only a spread changes): 11 n for radii, gains, grip and CoM, then 6 n for the
    mounting angles and the rollers' friction."""
    z = np.clip(rng.standard_normal((n, 11)), -3.0, 3.0)
    extra = np.clip(rng.standard_normal((n, 6)), -3.0, 3.0)
    offset = variation.com_offset_std * z[:, 9:11]
    if config is not None:
        # The CoM must stay inside the wheel triangle's inscribed circle (radius R/2), or a
        # wheel would lift off at rest.
        limit = 0.4 * config.wheel_distance
        norm = np.hypot(offset[:, 0], offset[:, 1])
        offset = offset * np.minimum(1.0, limit / np.maximum(norm, 1e-12))[:, None]
    return RobotVariation(
        wheel_radius=1.0 + variation.wheel_radius_std * z[:, 0:3],
        motor_gain=1.0 + variation.motor_gain_std * z[:, 3:6],
        mu=1.0 + variation.mu_std * z[:, 6:9],
        com_offset=offset,
        wheel_angle=variation.wheel_angle_std * extra[:, 0:3],
        roller_friction=1.0 + variation.roller_friction_std * extra[:, 3:6],
    )


def _jacobian(angles: tuple[float, float, float], distance: float) -> np.ndarray:
    a = np.asarray(angles, dtype=float)
    return np.stack([-np.sin(a), np.cos(a), np.full(3, distance)], axis=1)


def wheel_jacobian(config: RobotConfig) -> np.ndarray:
    """G (3, 3): rows [t_ix, t_iy, R]; G @ [vx, vy, omega] are the contact speeds along the
    wheels' rolling directions (m/s)."""
    return _jacobian(config.wheel_angles, config.wheel_distance)


def _check_rows(name: str, array: np.ndarray) -> np.ndarray:
    array = np.asarray(array, dtype=float)
    if array.ndim not in (1, 2) or array.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (n, 3), got {array.shape}")
    return array


def body_to_wheel_speeds(body_velocity: np.ndarray, config: RobotConfig) -> np.ndarray:
    """(n, 3) robot-frame [vx, vy, omega] -> (n, 3) nominal wheel angular speeds, rad/s.

    Nominal: the configured wheel radius and geometry, no slip (a (3,) input gives (3,))."""
    body_velocity = _check_rows("body_velocity", body_velocity)
    return body_velocity @ (wheel_jacobian(config).T / config.wheel_radius)


def wheel_to_body_velocity(wheel_speeds: np.ndarray, config: RobotConfig) -> np.ndarray:
    """The exact inverse of ``body_to_wheel_speeds``: (n, 3) wheel speeds, rad/s -> (n, 3)
    robot-frame [vx, vy, omega] (what wheel odometry reads)."""
    wheel_speeds = _check_rows("wheel_speeds", wheel_speeds)
    inverse = np.linalg.inv(wheel_jacobian(config)) * config.wheel_radius
    return wheel_speeds @ inverse.T


def drift_wheel_speeds(phi: float, speed: float, config: RobotConfig) -> np.ndarray:
    """The chapter's Eq. 1 (Pruter et al. 2007, Sect. 2, as we read it): rim speeds v sin(phi - 60),
    v sin(phi + 60), v sin(phi + 180) for travel in robot-frame direction ``phi`` (rad), as
    wheel angular speeds (3,). Equal to ``body_to_wheel_speeds`` for the default angles."""
    rims = speed * np.sin(phi + np.array([-math.pi / 3, math.pi / 3, math.pi]))
    return rims / config.wheel_radius


def wheel_normal_loads(config: RobotConfig, com_offset: np.ndarray,
                       acceleration: np.ndarray | None = None) -> np.ndarray:
    """Static normal load of each wheel (n, 3), N, for CoM offsets (n, 2) in the robot frame,
    including the load transfer from a horizontal acceleration (n, 2), m/s^2 (robot frame).

    Three wheels at radius R carry N_i = (m g / 3) (1 + (2 / R) d_i . c_eff), the unique split
    with sum m g and moment m g c_eff about the centre; c_eff = c - (h / g) a moves the load
    towards the rear when the robot accelerates forwards (h the CoM height). Clipped at 0
    (a wheel cannot pull).
    """
    c = np.atleast_2d(np.asarray(com_offset, dtype=float))
    if acceleration is not None:
        c = c - (config.com_height / GRAVITY) * np.atleast_2d(acceleration)
    a = np.asarray(config.wheel_angles)
    d = np.stack([np.cos(a), np.sin(a)], axis=1)  # (3, 2)
    loads = config.mass * GRAVITY / 3 * (1.0 + (2.0 / config.wheel_distance) * (c @ d.T))
    return np.maximum(loads, 0.0)
