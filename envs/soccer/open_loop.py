"""The chapter's drift experiment (Pruter et al. 2007, Sect. 2.2, Figs. 4-6): a robot starts at
rest at the centre of a 1 m circle and drives open loop -- the nominal wheel speeds of Eq. 1,
no feedback -- in direction phi until it crosses the circle. The drift delta phi is the angle
between the direction it arrived in and phi; delta alpha is its change of heading.

Used by the ``soccer-drift`` reproduction and by the world's tests. Pure world use: no env.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mavsoccer.envs.soccer.drive import RobotConfig, VariationConfig, body_to_wheel_speeds
from mavsoccer.envs.soccer.field import field_preset
from mavsoccer.envs.soccer.world import SoccerWorld

__all__ = ["DriftResult", "compensate_rotation", "drift_directions", "drive_open_loop"]

# Where the idle second robot and the ball wait, far from the 1 m circle round the origin.
_PARKED_ROBOT = (-2.2, -1.6, 0.0)
_PARKED_BALL = (2.2, 1.7)


@dataclass(frozen=True)
class DriftResult:
    """One run. Angles in degrees."""

    phi_deg: float
    drift_deg: float  # delta phi: arrival direction minus commanded direction
    heading_change_deg: float  # delta alpha
    time_s: float  # time to cross the circle
    reached: bool  # False: the robot never crossed the circle within the time limit


def _wrap_deg(angle_rad: float) -> float:
    return math.degrees(math.atan2(math.sin(angle_rad), math.cos(angle_rad)))


def drive_open_loop(world: SoccerWorld, phi: float, speed: float = 1.0, radius: float = 1.0,
                    seed: int = 0, time_limit: float = 4.0,
                    rear_correction: float = 0.0,
                    start: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> DriftResult:
    """Reset ``world`` (robot 0 at ``start`` = x, y, heading, default the origin and heading 0;
    its variation drawn from ``seed``), drive robot 0 open loop in robot-frame direction
    ``phi`` (rad) at ``speed`` (m/s, nominal inverse kinematics, plus ``rear_correction`` rad/s
    on the rear wheel 3) and return where it crosses the circle of ``radius`` round its start
    (directions and headings relative to the start pose). The world needs at least 2 robots
    (n_per_team >= 1); the others stand idle."""
    n = world.n_robots
    poses = np.zeros((n, 3))
    poses[0] = start
    x0, y0, h0 = start
    for k in range(1, n):
        poses[k] = (_PARKED_ROBOT[0] + 0.3 * k, _PARKED_ROBOT[1], 0.0)
    world.reset(np.random.default_rng(seed), poses, np.array(_PARKED_BALL))
    setpoints = np.zeros((n, 3))
    setpoints[0] = body_to_wheel_speeds(
        np.array([speed * math.cos(phi), speed * math.sin(phi), 0.0]), world.robot)
    setpoints[0, 2] += rear_correction
    turn = np.array([[math.cos(h0), math.sin(h0)], [-math.sin(h0), math.cos(h0)]])
    previous = np.zeros(2)
    previous_heading = 0.0
    steps = int(round(time_limit / world.physics_dt))
    for _ in range(steps):
        world.step_substep(setpoints)
        pose = world.robot_poses[0]
        position = turn @ (pose[:2] - (x0, y0))  # in the start pose's frame
        heading_now = _wrap_deg_rad(pose[2] - h0)
        distance = math.hypot(position[0], position[1])
        if distance >= radius:
            # Interpolate the crossing between the last two substeps.
            d0 = math.hypot(previous[0], previous[1])
            w = (radius - d0) / max(distance - d0, 1e-12)
            crossing = previous + w * (position - previous)
            heading = previous_heading + w * _wrap_deg_rad(heading_now - previous_heading)
            return DriftResult(
                phi_deg=math.degrees(phi),
                drift_deg=_wrap_deg(math.atan2(crossing[1], crossing[0]) - phi),
                heading_change_deg=_wrap_deg(heading),
                time_s=world.time, reached=True)
        previous = position.copy()
        previous_heading = heading_now
    pose = world.robot_poses[0]
    position = turn @ (pose[:2] - (x0, y0))
    return DriftResult(math.degrees(phi), _wrap_deg(math.atan2(position[1], position[0]) - phi),
                       _wrap_deg(pose[2] - h0), world.time, False)


def _wrap_deg_rad(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def compensate_rotation(world: SoccerWorld, phi: float, speed: float = 1.0, seed: int = 0,
                        iterations: int = 4, tolerance_deg: float = 0.05,
                        start: tuple[float, float, float] = (0.0, 0.0, 0.0)
                        ) -> tuple[float, DriftResult]:
    """The chapter's stage 2: correct the rear wheel's speed (by hand there; by the secant
    method here) until the robot keeps its orientation (delta alpha = 0) over the 1 m, and
    measure the drift that remains. Returns (the correction in rad/s, the run with it)."""
    runs = [(0.0, drive_open_loop(world, phi, speed, seed=seed, start=start))]
    step = 0.5  # rad/s, a first probe
    runs.append((step, drive_open_loop(world, phi, speed, seed=seed, rear_correction=step,
                                       start=start)))
    for _ in range(iterations):
        (c0, r0), (c1, r1) = runs[-2], runs[-1]
        if abs(r1.heading_change_deg) <= tolerance_deg:
            break
        slope = (r1.heading_change_deg - r0.heading_change_deg) / (c1 - c0)
        if slope == 0.0:
            break
        c2 = c1 - r1.heading_change_deg / slope
        runs.append((c2, drive_open_loop(world, phi, speed, seed=seed, rear_correction=c2,
                                         start=start)))
    return min(runs, key=lambda run: abs(run[1].heading_change_deg))


def drift_directions(seed: int, n_directions: int = 12, speed: float = 1.0,
                     robot: RobotConfig | None = None,
                     variation: VariationConfig | None = None,
                     physics_hz: int = 120) -> list[DriftResult]:
    """The experiment over ``n_directions`` evenly spaced directions (the chapter: 12) for the
    robot drawn from ``seed``, on the paper's field."""
    world = SoccerWorld(field_preset("paper"), robot or RobotConfig(),
                        variation or VariationConfig(), n_per_team=1, physics_hz=physics_hz)
    try:
        return [drive_open_loop(world, 2 * math.pi * k / n_directions, speed=speed, seed=seed)
                for k in range(n_directions)]
    finally:
        world.close()
