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

from typing import Any

import numpy as np

from mavsoccer.baselines.naive import GoToController, GoToGains, body_velocity_to_action
from mavsoccer.baselines.prediction import PoseHistory, PosePredictor, make_pose_predictor

__all__ = ["OdometryGoToAgent", "PredictorGoToAgent"]


class PredictorGoToAgent:
    """``OmniGoTo-v0``: ``GoToController`` on the pose a ``PosePredictor`` predicts. The history
    keeps the last ``n_commands`` commands sent (default: the env's ``history_frames``)."""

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

    def reset(self, seed: int | None = None) -> None:
        self.history.reset()
        self.predictor.reset()

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        self.history.push_info(info)
        target = np.asarray(info["target"]["pose"], dtype=float)
        pose = self.predictor.predict_from(self.history, target)
        action = body_velocity_to_action(self.controller.body_command(pose, target),
                                         self.max_speed, self.max_angular_speed)
        # The body command (SI) the already-limited normalised action stands for.
        self.history.record_command(np.asarray(action, dtype=float) * self._scale)
        return action


class OdometryGoToAgent(PredictorGoToAgent):
    """``odometry_goto``: the controller on the dead-reckoned pose (Sect. 4.1)."""

    def __init__(self, env: Any, gains: GoToGains | None = None) -> None:
        super().__init__(env, make_pose_predictor("odometry", env), gains)
