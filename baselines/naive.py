"""The naive agents the chapter's methods improve on, each the simplest thing that could work.

* ``NaiveDriveAgent`` (``OmniDrive-v0``): inverse kinematics only. It commands the body
  velocity that the commanded world direction and speed imply, rotated into the robot frame by
  the heading the camera last reported, with no rotation (omega = 0). Whatever the wheels do
  differently from the nominal kinematics (radius, motor and grip differences, slip) shows up as
  drift: the "before" of Pruter et al.'s Figs. 6 and 11.
* ``NaiveGoToAgent`` (``OmniGoTo-v0``): the position controller ``GoToController`` on
  the camera pose as if it were the present pose. The camera pose is about 7 frames old when the
  command acts, so the robot overshoots and rings around the target: the chapter's stopping
  problem (Fig. 13). The latency agents (``baselines/latency.py``) run the same controller on a
  predicted pose.
* ``StraightNavigateAgent`` (``OmniNavigate-v0``): see its docstring.

Agents read only ``info["vision"]``, ``info["encoders"]``, ``info["commands_in_flight"]``,
``info["target"]`` and the env's configuration, never ``info["truth"]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mavsoccer.baselines.kinematics import world_to_body
from mavsoccer.baselines.navigation import NavigateAgentBase, heading_rate, stopping_speed

__all__ = [
    "DRIVE_HEADING_SOURCES",
    "GoToController",
    "GoToGains",
    "HeadingFilter",
    "NaiveDriveAgent",
    "NaiveGoToAgent",
    "StraightNavigateAgent",
    "body_velocity_to_action",
    "drive_heading",
    "world_to_body",
]


def body_velocity_to_action(body_velocity: np.ndarray, max_speed: float,
                            max_angular_speed: float) -> np.ndarray:
    """Robot-frame (vx, vy, omega) in m/s and rad/s -> the env's normalised action (float32).

    The (vx, vy) norm is limited to ``max_speed`` (keeping the direction) and omega to
    ``max_angular_speed``, as the env would clip them."""
    vx, vy, omega = (float(v) for v in body_velocity)
    norm = math.hypot(vx, vy)
    shrink = 1.0 if norm <= max_speed else max_speed / norm
    return np.array(
        [vx * shrink / max_speed, vy * shrink / max_speed,
         min(max(omega / max_angular_speed, -1.0), 1.0)],
        dtype=np.float32,
    )


class HeadingFilter:
    """A first-order low-pass of the camera heading: h <- h + gain * wrap(h_cam - h), started at
    a known heading (the task's start heading). The "paper" camera's heading noise is 2 deg per
    frame; a gain of 0.1 per frame leaves about 0.46 deg (sigma sqrt(g / (2 - g))) at a lag of
    about 10 frames to a heading change -- the trade that suits a robot whose heading should not
    change (OmniDrive). Ours, not the chapter's."""

    def __init__(self, gain: float = 0.1) -> None:
        if not 0.0 < gain <= 1.0:
            raise ValueError(f"HeadingFilter gain must lie in (0, 1], got {gain}")
        self.gain = float(gain)
        self.estimate: float | None = None

    def reset(self, heading: float | None = None) -> None:
        self.estimate = None if heading is None else float(heading)

    def update(self, camera_heading: float) -> float:
        if self.estimate is None:
            self.estimate = float(camera_heading)
        else:
            self.estimate += self.gain * math.remainder(camera_heading - self.estimate,
                                                        2.0 * math.pi)
        return self.estimate


DRIVE_HEADING_SOURCES = ("camera", "filtered", "start")


def drive_heading(source: str, info: dict[str, Any], heading_filter: HeadingFilter) -> float:
    """The heading an OmniDrive agent rotates its command by: the camera's (``"camera"``), the
    camera's through ``heading_filter`` started at the task's start heading (``"filtered"``), or
    the start heading the task asks the robot to keep (``"start"``: open loop, no camera)."""
    if source == "camera":
        return float(info["vision"]["pose"][2])
    if source == "start":
        return float(info["target"]["heading"])
    if heading_filter.estimate is None:
        heading_filter.reset(float(info["target"]["heading"]))
    return heading_filter.update(float(info["vision"]["pose"][2]))


class NaiveDriveAgent:
    """``OmniDrive-v0``: nominal inverse kinematics of the commanded world velocity.

    Body command = R(-h) (v cos phi, v sin phi), omega = 0, with phi the commanded world
    direction, v the commanded speed and h the camera's (delayed, noisy) heading. ``heading``
    picks another heading source for ablations (see ``drive_heading``); the registered
    ``naive_drive`` uses the camera's.
    """

    def __init__(self, env: Any, heading: str = "camera", heading_filter_gain: float = 0.1
                 ) -> None:
        if heading not in DRIVE_HEADING_SOURCES:
            raise ValueError(f"heading must be one of {DRIVE_HEADING_SOURCES}, got {heading!r}")
        robot = env.unwrapped.config.robot
        self.max_speed = float(robot.max_speed)
        self.max_angular_speed = float(robot.max_angular_speed)
        self.heading_source = heading
        self.heading_filter = HeadingFilter(heading_filter_gain)

    def reset(self, seed: int | None = None) -> None:
        self.heading_filter.reset()

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        target = info["target"]
        heading = drive_heading(self.heading_source, info, self.heading_filter)
        direction, speed = float(target["direction"]), float(target["speed"])
        body = speed * np.array([math.cos(direction - heading), math.sin(direction - heading)])
        return body_velocity_to_action(np.array([body[0], body[1], 0.0]), self.max_speed,
                                       self.max_angular_speed)


@dataclass(frozen=True)
class GoToGains:
    """The position controller's gains and limits (ours; the chapter gives none).

    ``position_gain`` 3 /s: the speed command is 3 x the distance, so that without latency the
    robot would close the distance with a 0.33 s time constant -- brisk beside the 8 s episode,
    and well inside what the robot can follow. With the 0.23 s camera-to-wheel delay a loop gain
    of 3 /s is past the no-overshoot limit of a delayed integrator (1 / (e tau) = 1.6 /s) and
    short of its stability limit (pi / (2 tau) = 6.7 /s): the naive loop overshoots and rings,
    a predicting one need not. ``max_speed`` 1.5 m/s (half the robot's top speed) and
    ``deceleration`` 2.5 m/s^2 (below the robot's traction limit): the speed command never
    exceeds sqrt(2 a d), so the robot can always stop in the distance it has. ``heading_gain``
    3 /s and ``max_angular_speed`` 3 rad/s likewise for the heading.
    """

    position_gain: float = 3.0
    max_speed: float = 1.5
    deceleration: float = 2.5
    heading_gain: float = 3.0
    max_angular_speed: float = 3.0

    def __post_init__(self) -> None:
        for name in ("position_gain", "max_speed", "deceleration", "heading_gain",
                     "max_angular_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"GoToGains.{name} must be finite and > 0, got {value!r}")


class GoToController:
    """Drive to a target pose: a proportional speed law with a braking limit.

    World velocity command v = u min(max_speed, k_p d, sqrt(2 a d)) towards the target (d the
    distance, u its direction) and omega = clip(k_h heading error), both from the pose the caller
    passes (the camera pose for the naive agent, a predicted pose for the latency agents).
    ``body_command`` returns the robot-frame (vx, vy, omega) in SI units.
    """

    def __init__(self, gains: GoToGains | None = None) -> None:
        self.gains = gains or GoToGains()

    def body_command(self, pose: np.ndarray, target: np.ndarray,
                     gains: GoToGains | None = None) -> np.ndarray:
        """The command towards ``target`` from ``pose``, with ``gains`` for this call only
        (default: the controller's own)."""
        g = self.gains if gains is None else gains
        dx, dy = float(target[0] - pose[0]), float(target[1] - pose[1])
        distance = math.hypot(dx, dy)
        speed = min(stopping_speed(distance, g.max_speed, g.deceleration),
                    g.position_gain * distance)
        world = np.array([dx, dy]) * (speed / distance) if distance > 1e-9 else np.zeros(2)
        body = world_to_body(world, float(pose[2]))
        omega = heading_rate(float(target[2]), float(pose[2]), g.heading_gain,
                             g.max_angular_speed)
        return np.array([body[0], body[1], omega])


class NaiveGoToAgent:
    """``OmniGoTo-v0``: ``GoToController`` on the camera pose, trusted as the present pose."""

    def __init__(self, env: Any, gains: GoToGains | None = None) -> None:
        robot = env.unwrapped.config.robot
        self.max_speed = float(robot.max_speed)
        self.max_angular_speed = float(robot.max_angular_speed)
        self.controller = GoToController(gains)

    def reset(self, seed: int | None = None) -> None:
        return None

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        pose = np.asarray(info["vision"]["pose"], dtype=float)
        target = np.asarray(info["target"]["pose"], dtype=float)
        return body_velocity_to_action(self.controller.body_command(pose, target),
                                       self.max_speed, self.max_angular_speed)


# ---------------------------------------------------------------------------------------------
# Room B: OmniNavigate-v0.


class StraightNavigateAgent(NavigateAgentBase):
    """``straight_navigate`` (OmniNavigate): drive straight at the goal and stop there, blind to
    the obstacles.

    It shares the own-pose prediction, speed profile and heading hold of the other navigation
    agents (``navigation.NavigateAgentBase``), so that the comparison with them measures
    the route alone.
    """

    def __init__(self, env: Any, **kwargs: Any) -> None:
        super().__init__(env, **kwargs)

    def velocity(self, position: np.ndarray, goal: np.ndarray,
                 obstacles: np.ndarray) -> np.ndarray:
        delta = goal - position
        distance = float(np.hypot(delta[0], delta[1]))
        if distance < 1e-9:
            return np.zeros(2)
        return delta * (self.speed_limit(distance) / distance)
