"""Seeing through the camera-to-wheel latency: the OmniGoTo agents.

Pruter et al. (2007) meet the 7-frame (234 ms) latency of their system twice: on the PC, a
feed-forward network predicts the robot's pose 7 frames ahead (Sect. 3.3, Figs. 15-16); on the
robot, wheel odometry is added to the camera pose (Sect. 4.1, Fig. 17). The predictors are in
``prediction.py``; this module runs the same position controller (``naive.GoToController``) on
each prediction, so that the agents differ only in the pose they trust:

* ``PredictorGoToAgent``: the controller on any ``prediction.PosePredictor``;
* ``OdometryGoToAgent`` (``odometry_goto``): on the dead-reckoned pose (Sect. 4.1);
* ``mlp_training.MLPGoToAgent`` (``mlp_goto``): on the network's prediction (Sect. 3.3); it
  lives beside the network's training, which this module's agents drive.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from mavsoccer.baselines.kinematics import world_to_body
from mavsoccer.baselines.naive import GoToController, GoToGains, body_velocity_to_action
from mavsoccer.baselines.navigation import scaled_gains
from mavsoccer.baselines.prediction import PoseHistory, PosePredictor, make_pose_predictor

__all__ = ["GAIN_GROUPS", "OdometryGoToAgent", "PredictorGoToAgent"]

# The controller's gains a scheduling hybrid scales, one multiplier per group: how fast the
# speed command falls with the distance, how hard the braking profile brakes, and how fast and
# how hard the heading hold turns.
GAIN_GROUPS: tuple[tuple[str, ...], ...] = (("position_gain",), ("deceleration",),
                                            ("heading_gain", "max_angular_speed"))


class PredictorGoToAgent:
    """``OmniGoTo-v0``: ``GoToController`` on the pose a ``PosePredictor`` predicts. The history
    keeps the last ``n_commands`` commands sent (default: the env's ``history_frames``)."""

    # What a gain-scheduling hybrid needs to know before the first frame.
    gain_groups = GAIN_GROUPS
    n_schedule_features = 3

    def __init__(self, env: Any, predictor: PosePredictor, gains: GoToGains | None = None,
                 n_commands: int | None = None) -> None:
        u = env.unwrapped
        robot = u.config.robot
        self.predictor = predictor
        self.controller = GoToController(gains)
        n_commands = u.config.history_frames if n_commands is None else int(n_commands)
        self.history = PoseHistory(n_commands=n_commands)
        self._scale = np.array([robot.max_speed, robot.max_speed, robot.max_angular_speed])
        self.max_speed, self.max_angular_speed = robot.max_speed, robot.max_angular_speed
        self._pose: np.ndarray | None = None
        self._target: np.ndarray | None = None

    def reset(self, seed: int | None = None) -> None:
        self.history.reset()
        self.predictor.reset()
        self._pose = self._target = None

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        self.observe(info)
        return self.command()

    # ``act`` in two halves, so that a gain-scheduling hybrid (``agents/hybrids.py``,
    # ``ResidualSpec.acts_on="gains"``) can see the prediction before it picks the gains.
    def observe(self, info: dict[str, Any]) -> None:
        """Take in this frame's reports and predict the pose the next command acts from."""
        self.history.push_info(info)
        self._target = np.asarray(info["target"]["pose"], dtype=float)
        self._pose = self.predictor.predict_from(self.history, self._target)

    def schedule_features(self) -> np.ndarray:
        """The target seen from the predicted pose: (dx, dy) in its body frame / 2 m and the
        heading error / pi, clipped to [-2, 2] (after ``observe``)."""
        if self._pose is None:
            raise RuntimeError("schedule_features needs observe(info) first")
        dx, dy = world_to_body(self._target[0:2] - self._pose[0:2], float(self._pose[2]))
        heading = math.remainder(float(self._target[2] - self._pose[2]), 2.0 * math.pi)
        features = np.array([dx / 2.0, dy / 2.0, heading / math.pi])
        return np.clip(features, -2.0, 2.0)

    def command(self, gain_multipliers: Sequence[float] | None = None) -> np.ndarray:
        """The action from the last ``observe``: the controller's command with each group of
        ``gain_groups`` multiplied by its entry of ``gain_multipliers`` (default: none)."""
        if self._pose is None:
            raise RuntimeError("command needs observe(info) first")
        own = self.controller.gains
        gains = (None if gain_multipliers is None
                 else replace(own, **scaled_gains(own, self.gain_groups, gain_multipliers)))
        body = self.controller.body_command(self._pose, self._target, gains)
        action = body_velocity_to_action(body, self.max_speed, self.max_angular_speed)
        # The body command (SI) the already-limited normalised action stands for.
        self.history.record_command(np.asarray(action, dtype=float) * self._scale)
        return action


class OdometryGoToAgent(PredictorGoToAgent):
    """``odometry_goto``: the controller on the dead-reckoned pose (Sect. 4.1)."""

    def __init__(self, env: Any, gains: GoToGains | None = None) -> None:
        super().__init__(env, make_pose_predictor("odometry", env), gains)
