"""The kicker, the dribbler and the ball's rolling resistance (the world's ball handling).

Plain Python on floats: few robots kick or dribble at a time, and for a handful of robots
Python arithmetic is cheaper than numpy's per-call overhead.

* Kicker: fires when the robot asks, its kicker is charged (``RobotConfig.kicker_recharge``
  after its last kick) and the ball's centre lies in the kick zone -- in front of the robot,
  from ``KICK_ZONE_INSIDE`` inside contact to ``kicker_reach`` beyond it, within
  ``kicker_half_width`` of the heading line. The ball leaves at the robot's surface velocity
  under the ball plus the kick speed along the heading, capped at ``kick_max_speed``
  (6.5 m/s); the robot gets the opposite momentum (at the ball's contact, so it also turns).
* Dribbler: with the ball in the same zone, an impulse pulls the ball to the robot's front
  within ``dribbler_time_constant``, bounded by ``dribbler_max_force`` per step -- a force,
  never a joint, so a hard turn or a fast ball escapes it. The robot gets the reaction.
* Rolling resistance: grSim's two-phase model (bodies.BallConfig): a kicked ball slides at
  ``sliding_deceleration`` until its speed falls to ``slide_to_roll`` of the kick, then rolls
  at ``rolling_deceleration``.
"""

from __future__ import annotations

import math

import numpy as np

from mavsoccer.envs.soccer.bodies import BallConfig
from mavsoccer.envs.soccer.drive import RobotConfig
from mavsoccer.envs.soccer.traction import HEAD_C, HEAD_S, X, Y

__all__ = ["KICK_ZONE_INSIDE", "BallHandling"]

# How far inside contact (m) the ball's centre may be and still count as at the kicker (the
# contact solver lets a pushed ball sink in a little).
KICK_ZONE_INSIDE = 0.01


class BallHandling:
    """Kicker and dribbler state of ``n`` robots, and the ball's friction phase."""

    def __init__(self, robot: RobotConfig, ball: BallConfig, n: int, dt: float) -> None:
        self.robot = robot
        self.ball = ball
        self.dt = dt
        self.contact_distance = robot.radius + ball.radius
        half = (KICK_ZONE_INSIDE + robot.kicker_reach) / 2
        self.zone_centre = self.contact_distance + robot.kicker_reach - half
        self.zone_half_depth = half
        self.near_sq = (self.zone_centre + half) ** 2 + robot.kicker_half_width**2
        self.ready_at = np.zeros(n)  # time each kicker is charged again
        self.last_kicker = -1
        self.sliding = False  # the ball slides (after a kick) rather than rolls
        self.roll_speed = 0.0  # the speed at which a sliding ball starts to roll
        self.slide_step = ball.sliding_deceleration * dt
        self.roll_step = ball.rolling_deceleration * dt

    def friction_scale(self, vx: float, vy: float) -> float:
        """The factor this step's rolling resistance leaves of a moving ball's velocity."""
        speed = math.sqrt(vx * vx + vy * vy)
        if self.sliding:
            new_speed = speed - self.slide_step
            if new_speed <= self.roll_speed:
                self.sliding = False
        else:
            new_speed = speed - self.roll_step
        return new_speed / speed if new_speed > 0.0 else 0.0

    def act(self, requests, body: np.ndarray, ball_position, velocities: list, vx: float,
            vy: float, now: float, reacted: list[int]):
        """Kicker and dribbler for ``requests`` (robot, kick speed, dribbler on), with the
        robots' state ``body`` (traction.TractionModel.body: position and heading at the start
        of the step) and the ball at ``ball_position`` moving at (vx, vy). Returns the ball's
        new planar velocity, whether it changed and whether it was kicked; the robots'
        velocities in ``velocities`` (vx0, vy0, omega0, vx1, ...) get the reaction, and their
        indices go into ``reacted``."""
        robot = self.robot
        bx, by = ball_position[0], ball_position[1]
        near_sq = self.near_sq
        centre, half_depth = self.zone_centre, self.zone_half_depth
        half_width = robot.kicker_half_width
        ball_mass = self.ball.mass
        mass, inertia = robot.mass, robot.inertia
        hold = self.contact_distance
        touched = False
        kicked = -1
        for i, kick_speed, wants_dribble in requests:
            x, y = float(body[i, X]), float(body[i, Y])
            dx, dy = bx - x, by - y
            if dx * dx + dy * dy > near_sq:
                continue
            c, s = float(body[i, HEAD_C]), float(body[i, HEAD_S])
            front, side = c * dx + s * dy, c * dy - s * dx
            if abs(front - centre) > half_depth or abs(side) > half_width:
                continue
            # Velocity of the robot's surface point under the ball.
            spin = velocities[3 * i + 2]
            point_vx = velocities[3 * i] - spin * dy
            point_vy = velocities[3 * i + 1] + spin * dx
            if kick_speed > 0.0 and kicked < 0 and self.ready_at[i] <= now + 1e-12:
                new_vx = point_vx + kick_speed * c
                new_vy = point_vy + kick_speed * s
                speed = math.hypot(new_vx, new_vy)
                if speed > robot.kick_max_speed:
                    new_vx *= robot.kick_max_speed / speed
                    new_vy *= robot.kick_max_speed / speed
                    speed = robot.kick_max_speed
                self.ready_at[i] = now + robot.kicker_recharge
                self.last_kicker = kicked = i
                self.sliding = True
                self.roll_speed = self.ball.slide_to_roll * speed
            elif wants_dribble:
                # Pull the ball to the front of the robot within the time constant, with at
                # most the dribbler's force.
                tau = robot.dribbler_time_constant
                target_vx = point_vx - (bx - (x + hold * c)) / tau
                target_vy = point_vy - (by - (y + hold * s)) / tau
                jx, jy = ball_mass * (target_vx - vx), ball_mass * (target_vy - vy)
                size = math.hypot(jx, jy)
                cap = robot.dribbler_max_force * self.dt
                if size > cap:
                    jx, jy = jx * cap / size, jy * cap / size
                new_vx, new_vy = vx + jx / ball_mass, vy + jy / ball_mass
                self.sliding = False
            else:
                continue
            # The reaction on the robot, at the ball's contact.
            px, py = ball_mass * (new_vx - vx), ball_mass * (new_vy - vy)
            velocities[3 * i] -= px / mass
            velocities[3 * i + 1] -= py / mass
            velocities[3 * i + 2] -= (dx * py - dy * px) / inertia
            reacted.append(i)
            vx, vy = new_vx, new_vy
            touched = True
        return vx, vy, touched, kicked >= 0
