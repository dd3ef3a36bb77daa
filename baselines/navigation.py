"""What the three ``OmniNavigate-v0`` agents share, and the helpers the scripted team shares
with them.

The agents (straight line, ``naive.StraightNavigateAgent``; potential field,
``potential_field.PotentialNavigateAgent``; GA planner, ``ga_planner.GANavigateAgent``) differ
only in the route: :class:`NavigateAgentBase` gives them the same own pose predicted through the
latency (``prediction.make_pose_predictor``, the chapter's dead reckoning by default), the same
camera obstacles carried forward (:func:`extrapolate_obstacles`), the same stopping speed profile
(:func:`stopping_speed`), the same heading hold (:func:`heading_rate`) and the same robot-frame
action. The scripted 5v5 team (``scripted_team.py``) uses the same helpers for its five robots.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from mavsoccer.baselines.kinematics import world_to_body
from mavsoccer.baselines.prediction import PoseHistory, make_pose_predictor

__all__ = [
    "NAVIGATION_PREDICTORS",
    "NavigateAgentBase",
    "extrapolate_obstacles",
    "heading_rate",
    "scaled_gains",
    "stopping_speed",
]

CRUISE_SPEED = 1.5  # m/s: the chapter's robot moves 5 px/step, 1.5 m/s at 1 cm/px (B.6, ours)
DECELERATION = 2.0  # m/s^2: the speed profile that stops at the goal (half of max_acceleration)
HEADING_GAIN = 3.0  # 1/s: heading hold (the robot is omnidirectional; it keeps its heading)
MAX_TURN_RATE = 2.0  # rad/s: the heading hold's limit (ours)
# The predictor kinds that need no trained model and no target (``prediction.PREDICTOR_KINDS``).
NAVIGATION_PREDICTORS = ("odometry", "constant_velocity", "none")


def stopping_speed(remaining_m: float, cruise_speed: float, deceleration: float) -> float:
    """``cruise_speed``, or the speed from which ``deceleration`` stops in ``remaining_m``."""
    return min(cruise_speed, math.sqrt(2.0 * deceleration * max(remaining_m, 0.0)))


def heading_rate(heading_ref: float, heading: float, gain: float, limit: float) -> float:
    """The heading hold: omega = gain x (heading_ref - heading, wrapped), clipped to +-limit."""
    error = math.remainder(heading_ref - heading, 2.0 * math.pi)
    return min(max(gain * error, -limit), limit)


def scaled_gains(source: Any, groups: Sequence[Sequence[str]],
                 multipliers: Sequence[float]) -> dict[str, float]:
    """Each attribute of ``source`` named in ``groups`` times its group's entry of
    ``multipliers`` (a gain schedule's one frame: ``agents/hybrids.py``, ``acts_on="gains"``)."""
    if len(multipliers) != len(groups):
        raise ValueError(f"{len(groups)} gain multipliers expected (one per gain group), "
                         f"got {len(multipliers)}")
    return {name: getattr(source, name) * float(m)
            for group, m in zip(groups, multipliers, strict=True) for name in group}


def extrapolate_obstacles(positions: np.ndarray, velocities: np.ndarray | None,
                          ages_frames: np.ndarray, frame_dt: float,
                          lead_s: float) -> np.ndarray:
    """Camera positions (k, 2) of moving bodies carried forward by their camera velocities
    (k, >= 2) to ``lead_s`` after now (their age, in frames, is how old the picture is).
    ``positions`` are (k, 2) points or (k, 3) poses."""
    positions = np.asarray(positions, dtype=float)
    xy = positions.reshape(-1, positions.shape[-1])[:, 0:2]
    if velocities is None or xy.shape[0] == 0:
        return xy.copy()
    lead = np.asarray(ages_frames, dtype=float) * frame_dt + lead_s
    return xy + np.asarray(velocities, dtype=float)[:, 0:2] * lead[:, None]


class NavigateAgentBase:
    """The plumbing of the OmniNavigate agents; a subclass supplies :meth:`velocity`.

    Every frame: the own pose is predicted through the latency by the ``predictor`` kind
    (``NAVIGATION_PREDICTORS``; ``"odometry"``: the camera pose dead-reckoned by the encoders
    and the commands in flight to ``horizon`` = 7 frames after a fresh capture, when a command
    sent now takes effect), the obstacles (``info["vision"]["others"]``, never the truth) are
    extrapolated by their camera velocities to when the new command acts, the subclass returns
    a world-frame velocity, and it is sent in the robot frame of the predicted heading with a
    heading hold on omega.
    """

    # The attributes a gain-scheduling hybrid may scale, one multiplier per group (a subclass
    # that has gains to schedule names them), and how many schedule features it adds.
    gain_groups: tuple[tuple[str, ...], ...] = (("cruise_speed",),)
    n_schedule_features = 6

    def __init__(self, env: Any, cruise_speed: float = CRUISE_SPEED,
                 deceleration: float = DECELERATION, predictor: str = "odometry",
                 heading_gain: float = HEADING_GAIN) -> None:
        unwrapped = env.unwrapped
        config = unwrapped.config
        self.frame_dt = float(config.frame_dt)
        self.command_delay_s = float(config.latency.command_delay_s)
        self.max_speed = float(config.robot.max_speed)
        self.max_angular_speed = float(config.robot.max_angular_speed)
        self.robot_radius = float(config.robot.radius)
        if not 0.0 < cruise_speed <= self.max_speed:
            raise ValueError(f"cruise_speed must lie in (0, {self.max_speed}], got {cruise_speed}")
        if deceleration <= 0 or heading_gain < 0:
            raise ValueError("deceleration must be > 0 and heading_gain >= 0")
        if predictor not in NAVIGATION_PREDICTORS:
            raise ValueError(f"predictor must be one of {NAVIGATION_PREDICTORS} (the mlp kinds "
                             f"need a trained model and the target), got {predictor!r}")
        self.cruise_speed = float(cruise_speed)
        self.deceleration = float(deceleration)
        self.heading_gain = float(heading_gain)
        self.predictor = make_pose_predictor(predictor, env)
        self.history = PoseHistory()
        self._heading_ref: float | None = None
        self.last_goal: np.ndarray | None = None
        self.last_pose = np.zeros(3)
        self.last_obstacles = np.zeros((0, 2))
        self.last_obstacle_velocities = np.zeros((0, 2))

    def reset(self, seed: int | None = None) -> None:
        self.predictor.reset()
        self.history.reset()
        self._heading_ref = None
        self.last_goal = None

    def speed_limit(self, remaining_m: float) -> float:
        """Cruise speed, or the speed from which ``deceleration`` stops in ``remaining_m``."""
        return stopping_speed(remaining_m, self.cruise_speed, self.deceleration)

    def velocity(self, position: np.ndarray, goal: np.ndarray,
                 obstacles: np.ndarray) -> np.ndarray:
        """World-frame (vx, vy), m/s, at the predicted ``position`` (2,)."""
        raise NotImplementedError

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        self.observe(info)
        return self.command()

    # ``act`` in two halves, so that a gain-scheduling hybrid (``agents/hybrids.py``,
    # ``ResidualSpec.acts_on="gains"``) can see the prediction before it picks the gains.
    def observe(self, info: dict[str, Any]) -> None:
        """Take in this frame's reports: predict the own pose, carry the obstacles forward."""
        vision = info["vision"]
        self.history.push(vision["pose"], int(vision["age_frames"]),
                          info["encoders"]["wheel_speeds"], info["commands_in_flight"])
        pose = self.predictor.predict_from(self.history, None)
        velocities = vision.get("others_velocity")
        obstacles = extrapolate_obstacles(vision["others"], velocities,
                                          vision["others_age_frames"], self.frame_dt,
                                          self.command_delay_s)
        self.last_pose, self.last_obstacles = pose, obstacles
        self.last_obstacle_velocities = (np.zeros_like(obstacles) if velocities is None
                                         else np.asarray(velocities, dtype=float)[:, 0:2])
        self.last_goal = np.asarray(info["target"]["goal"], dtype=float)
        if self._heading_ref is None:
            self._heading_ref = float(pose[2])

    def command(self, gain_multipliers: Sequence[float] | None = None) -> np.ndarray:
        """The action from the last ``observe``; with ``gain_multipliers``, each attribute
        group of ``gain_groups`` multiplied by its entry for this frame only."""
        if self.last_goal is None:
            raise RuntimeError("command needs observe(info) first")
        scaled = ({} if gain_multipliers is None
                  else scaled_gains(self, self.gain_groups, gain_multipliers))
        if "cruise_speed" in scaled:  # never past the robot's top speed
            scaled["cruise_speed"] = min(scaled["cruise_speed"], self.max_speed)
        own = {name: getattr(self, name) for name in scaled}
        for name, value in scaled.items():
            setattr(self, name, value)
        try:
            v = np.asarray(self.velocity(self.last_pose[0:2], self.last_goal,
                                         self.last_obstacles), dtype=float)
        finally:
            for name, value in own.items():
                setattr(self, name, value)
        return self.action(self.last_pose[2], v, self._heading_ref)

    def schedule_features(self) -> np.ndarray:
        """What a gain schedule sees beside the observation: the goal and the two nearest
        obstacles (carried forward to when the command acts) relative to the predicted
        position, over 4 m, clipped to [-2, 2] (after ``observe``; zeros for a missing one)."""
        if self.last_goal is None:
            raise RuntimeError("schedule_features needs observe(info) first")
        position = self.last_pose[0:2]
        rows = [self.last_goal - position]
        offsets = self.last_obstacles - position
        nearest = np.argsort(np.hypot(offsets[:, 0], offsets[:, 1]))[:2]
        rows += [offsets[i] for i in nearest]
        rows += [np.zeros(2)] * (3 - len(rows))
        return np.clip(np.concatenate(rows) / 4.0, -2.0, 2.0)

    def action(self, heading: float, world_velocity: np.ndarray,
               heading_ref: float) -> np.ndarray:
        """The normalised (vx, vy, omega) that drives ``world_velocity`` at ``heading`` and
        turns back to ``heading_ref``."""
        body = world_to_body(world_velocity, heading)
        omega = heading_rate(heading_ref, heading, self.heading_gain, MAX_TURN_RATE)
        return np.array([body[0] / self.max_speed, body[1] / self.max_speed,
                         omega / self.max_angular_speed], dtype=np.float32)
