"""Pose predictors through the camera-to-wheel latency.

Pruter et al. (2007) meet the 7-frame (234 ms) latency of their system twice: on the PC, a
feed-forward network predicts the robot's pose 7 frames ahead from the last camera poses and the
target (Sect. 3.3, Figs. 15-16); on the robot, wheel odometry is added to the camera pose
(Sect. 4.1, Fig. 17). This module makes both reusable predictors, for one robot or for each
robot of a team (one ``PoseHistory`` per robot, one predictor for all).

What a predictor predicts. The latest camera report was captured ``age`` frames ago (the vision
line's 4 frames on the "paper" profile, more after a dropout); a command sent now starts to act
about ``command`` frames from now (the command line: 2.65 frames on "paper"). A predictor
returns the pose ``horizon`` frames after the latest capture, ``horizon`` by default the env's
``latency_frames`` rounded (7 on "paper", the chapter's 7 frames): for a fresh report that is
when a command sent now takes effect. The kinds that integrate (``constant_velocity``,
``odometry``) also take a fractional horizon: ``command_horizon`` (vision frames plus the
nominal command delay, 6.4 on "paper") is the moment the command sent now reaches the wheels,
the instant the scripted team plans from. Kinds (``make_pose_predictor``):

| kind | uses | prediction |
|---|---|---|
| ``none`` | camera | the latest camera pose |
| ``constant_velocity`` | camera | the camera velocity over the last 3 poses, held |
| ``odometry`` | camera, encoders, commands | camera pose + encoder displacement since the capture |
|  |  | (dead reckoning, Sect. 4.1), then the commands in flight |
| ``mlp`` | camera, target | the chapter's 9-3-3 network (Sect. 3.3) |
| ``mlp_commands`` | camera, target, commands | the same, with the last H commands sent as inputs |

Dead reckoning integrates the encoders' wheel speeds frame by frame through the nominal
kinematics, each frame as a constant body velocity (``kinematics.py``): by the exact SE(2) arc
(``step_rule="arc"``, the default), so the prediction is exact when the wheels do not slip and
wrong by exactly the slip when they do, or by the midpoint rule (``"midpoint"``, the scripted
team's, 7e-4 short on a frame turning at 4 rad/s). The chapter sums wheel-tick displacements
over "the latency"; here the encoders cover the frames since the capture (they are read without
delay), and the frames until the predicted instant are covered by the commands already in
flight, assumed to act as commanded.

The networks (``mlp_predictor.MLPPredictor``) are trained on patterns from ``OmniGoTo-v0`` runs;
collecting those runs and training on them is ``mlp_training.py``, which sits above the agents
that drive the runs (this module is imported by them, and imports none of them).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.baselines.kinematics import (
    TWO_PI,
    integrate_body_velocity,
    integrate_steps,
    is_midpoint,
    wheel_to_body_matrix,
    world_to_body,
)
from mavsoccer.baselines.mlp_predictor import (
    MLPPredictor,
    decode_prediction,
    encode_input,
    load_mlp,
)

__all__ = [
    "PREDICTOR_KINDS",
    "ConstantVelocityPredictor",
    "MLPPosePredictor",
    "NoPrediction",
    "OdometryPredictor",
    "PoseHistory",
    "PosePredictor",
    "command_horizon",
    "default_horizon",
    "make_pose_predictor",
]

PREDICTOR_KINDS = ("none", "constant_velocity", "odometry", "mlp", "mlp_commands")


# --------------------------------------------------------------------------------- histories
class PoseHistory:
    """What one robot's predictor needs, gathered frame by frame (one per robot in 5v5).

    Call ``push`` once per frame with the info's fields for this robot, and ``record_command``
    with the body command (robot frame, SI) actually sent; then ``predictor.predict_from(history,
    target_pose)``. ``camera_poses`` (k, 3) and ``encoder_speeds`` (k, 3), k <= ``length``, are
    oldest first (fresh arrays); ``recent_commands`` (``n_commands``, 3) starts at zeros.
    """

    def __init__(self, length: int = 16, n_commands: int = 7) -> None:
        if length < 3 or n_commands < 0:
            raise ValueError("PoseHistory needs length >= 3 and n_commands >= 0")
        self.length, self.n_commands = int(length), int(n_commands)
        self.reset()

    def reset(self) -> None:
        # Ring buffers as numpy rows, newest last: shifting a few rows is cheaper than turning
        # a deque of arrays into an array on every prediction.
        self._poses = np.zeros((self.length, 3))
        self._speeds = np.zeros((self.length, 3))
        self._commands = np.zeros((self.n_commands, 3))
        self._n_poses = self._n_speeds = 0
        self.camera_age_frames: int | None = None
        self.commands_in_flight: dict[str, np.ndarray] | None = None

    @staticmethod
    def _append(rows: np.ndarray, row: np.ndarray) -> None:
        rows[:-1] = rows[1:]
        rows[-1] = row

    def push(self, camera_pose: np.ndarray, camera_age_frames: int, wheel_speeds: np.ndarray,
             commands_in_flight: dict[str, np.ndarray] | None = None) -> None:
        pose = np.asarray(camera_pose, dtype=float).reshape(3)
        if not self._n_poses:  # the first report stands for the frames before it
            self._poses[-2:] = pose
            self._n_poses = 2
        self._append(self._poses, pose)
        self._append(self._speeds, np.asarray(wheel_speeds, dtype=float).reshape(3))
        self._n_poses = min(self._n_poses + 1, self.length)
        self._n_speeds = min(self._n_speeds + 1, self.length)
        self.camera_age_frames = int(camera_age_frames)
        self.commands_in_flight = commands_in_flight

    def push_info(self, info: dict[str, Any]) -> None:
        """``push`` from a single-robot env's info."""
        self.push(info["vision"]["pose"], info["vision"]["age_frames"],
                  info["encoders"]["wheel_speeds"], info["commands_in_flight"])

    def record_command(self, body_command: np.ndarray) -> None:
        if self.n_commands:
            self._append(self._commands, np.asarray(body_command, dtype=float).reshape(3))

    @property
    def camera_poses(self) -> np.ndarray:
        return self._poses[self.length - self._n_poses:].copy()

    @property
    def encoder_speeds(self) -> np.ndarray:
        return self._speeds[self.length - self._n_speeds:].copy()

    @property
    def recent_commands(self) -> np.ndarray:
        return self._commands.copy()


# --------------------------------------------------------------------------------- predictors
class PosePredictor:
    """Predicts a robot's pose from what the camera reported (delayed) and what it knows.

    ``predict(camera_pose_history, commands_in_flight, encoder_speeds, target_pose,
    camera_age_frames=None, recent_commands=None) -> (3,)`` world-frame (x, y, heading), the pose
    ``horizon`` frames after the latest capture (see the module docstring). Arguments, world
    frame and SI unless said:

    * ``camera_pose_history`` (k, 3): camera poses, one per frame, oldest first; the last row is
      the latest report (``info["vision"]["pose"]``; 5v5: ``info["vision"]["robots"][i]``).
      ``mlp`` kinds and ``constant_velocity`` need k >= 3.
    * ``commands_in_flight``: ``info["commands_in_flight"]`` for this robot (a dict with
      ``body_velocity`` (m, 3) robot frame and ``time_to_act_s`` (m,)), or None.
    * ``encoder_speeds`` (j, 3): wheel speeds (rad/s) of the last j frames, oldest first, the
      last row the frame that just ended (``info["encoders"]["wheel_speeds"]``); ``odometry``
      uses the last ``camera_age_frames`` rows.
    * ``target_pose`` (3,): where the robot is being sent (``mlp`` kinds; others ignore it).
    * ``camera_age_frames``: frames since the latest report was captured (``age_frames``;
      5v5: ``robot_age[i]``), default the vision line's delay.
    * ``recent_commands`` (H, 3): the last H body commands sent, robot frame, oldest first
      (``mlp_commands`` only).
    """

    kind = "base"

    def __init__(self, robot: Any, frame_dt: float, vision_frames: int, horizon: float,
                 step_rule: str = "arc") -> None:
        if horizon < 0 or vision_frames < 0:
            raise ValueError("horizon and vision_frames must be >= 0")
        is_midpoint(step_rule)
        self.robot, self.frame_dt = robot, float(frame_dt)
        self.vision_frames = int(vision_frames)
        self.horizon = int(horizon) if float(horizon).is_integer() else float(horizon)
        self.step_rule = step_rule

    def reset(self) -> None:
        return None

    def predict(self, camera_pose_history: np.ndarray, commands_in_flight: Any,
                encoder_speeds: np.ndarray, target_pose: np.ndarray | None,
                camera_age_frames: int | None = None,
                recent_commands: np.ndarray | None = None) -> np.ndarray:
        raise NotImplementedError

    def predict_from(self, history: PoseHistory, target_pose: np.ndarray | None) -> np.ndarray:
        return self.predict(history.camera_poses, history.commands_in_flight,
                            history.encoder_speeds, target_pose, history.camera_age_frames,
                            history.recent_commands)

    def _lead_frames(self, age: int | None) -> float:
        """Frames from the capture to the predicted instant, for predictors that can use the
        report's age: ``horizon`` for a fresh report; a report held ``age - vision_frames``
        frames longer (a dropout) is extrapolated that much further, to the same instant."""
        age = self.vision_frames if age is None else int(age)
        return max(self.horizon + age - self.vision_frames, 0)


class NoPrediction(PosePredictor):
    kind = "none"

    def predict(self, camera_pose_history, commands_in_flight, encoder_speeds, target_pose,
                camera_age_frames=None, recent_commands=None) -> np.ndarray:
        return np.asarray(camera_pose_history, dtype=float).reshape(-1, 3)[-1].copy()


class ConstantVelocityPredictor(PosePredictor):
    """The camera's body velocity over the last three poses (the MLP's inputs), held."""

    kind = "constant_velocity"

    def predict(self, camera_pose_history, commands_in_flight, encoder_speeds, target_pose,
                camera_age_frames=None, recent_commands=None) -> np.ndarray:
        poses = np.asarray(camera_pose_history, dtype=float).reshape(-1, 3)
        if poses.shape[0] < 3:
            raise ValueError("constant_velocity needs at least 3 camera poses")
        now, old = poses[-1], poses[-3]
        span = 2.0 * self.frame_dt
        velocity = ((now[0] - old[0]) / span, (now[1] - old[1]) / span)
        omega = math.remainder(now[2] - old[2], TWO_PI) / span
        body = (*world_to_body(velocity, now[2]), omega)
        return integrate_body_velocity(now, body, self._lead_frames(camera_age_frames)
                                       * self.frame_dt, self.step_rule)


class OdometryPredictor(PosePredictor):
    """Dead reckoning from the camera pose over the frames since the capture, then the commands
    in flight (each from when it acts) until the predicted instant."""

    kind = "odometry"

    def __init__(self, robot: Any, frame_dt: float, vision_frames: int, horizon: float,
                 step_rule: str = "arc") -> None:
        super().__init__(robot, frame_dt, vision_frames, horizon, step_rule)
        self.wheel_to_body = wheel_to_body_matrix(robot)

    def predict(self, camera_pose_history, commands_in_flight, encoder_speeds, target_pose,
                camera_age_frames=None, recent_commands=None) -> np.ndarray:
        pose = np.asarray(camera_pose_history, dtype=float).reshape(-1, 3)[-1]
        speeds = np.asarray(encoder_speeds, dtype=float).reshape(-1, 3)
        age = self.vision_frames if camera_age_frames is None else int(camera_age_frames)
        lead = self._lead_frames(age)
        dt = self.frame_dt
        # The encoders cover the ``age`` frames since the capture (fewer if the history is
        # shorter): dead-reckon the first ``min(lead, age)`` of them. One product gives their
        # body velocities and the last frame's.
        k = speeds.shape[0]
        since = min(max(age, 0), k)
        bodies = (speeds[k - max(since, 1):] @ self.wheel_to_body.T).tolist() if k else []
        steps = [(vx, vy, w, dt) for vx, vy, w in bodies[:min(since, math.floor(lead))]]
        ahead = (lead - age) * dt
        if ahead <= 0.0:
            return integrate_steps(pose, steps, self.step_rule)
        # Until the first command in flight acts, the robot keeps the velocity the encoders
        # measured over the last frame; then each command acts as commanded.
        velocity = bodies[-1] if k else [0.0, 0.0, 0.0]
        t = 0.0
        if commands_in_flight is not None:
            commands = np.asarray(commands_in_flight["body_velocity"], dtype=float).reshape(-1, 3)
            times = np.asarray(commands_in_flight["time_to_act_s"], dtype=float).reshape(-1)
            for body, when in zip(commands.tolist(), times.tolist(), strict=True):
                when = min(max(when, t), ahead)
                steps.append((*velocity, when - t))
                t, velocity = when, body
        steps.append((*velocity, ahead - t))
        return integrate_steps(pose, steps, self.step_rule)


class MLPPosePredictor(PosePredictor):
    """The chapter's network: poses t-1, t-2 and the target relative to the pose t (9 inputs),
    optionally the last H commands sent (``mlp_commands``), -> the pose ``horizon`` ahead."""

    def __init__(self, robot: Any, frame_dt: float, vision_frames: int, horizon: int,
                 model: MLPPredictor, n_commands: int = 0) -> None:
        super().__init__(robot, frame_dt, vision_frames, horizon)
        if not isinstance(self.horizon, int):
            raise ValueError(f"the network predicts whole frames; horizon {horizon} is not one")
        expected = 9 + 3 * n_commands
        if model.n_inputs != expected:
            raise ValueError(f"the network has {model.n_inputs} inputs; {expected} expected "
                             f"(9 + 3 x {n_commands} commands)")
        self.model, self.n_commands = model, int(n_commands)
        self.kind = "mlp_commands" if n_commands else "mlp"

    def predict(self, camera_pose_history, commands_in_flight, encoder_speeds, target_pose,
                camera_age_frames=None, recent_commands=None) -> np.ndarray:
        poses = np.asarray(camera_pose_history, dtype=float).reshape(-1, 3)
        if poses.shape[0] < 3:
            raise ValueError(f"{self.kind} needs at least 3 camera poses")
        if target_pose is None:
            raise ValueError(f"{self.kind} needs the target pose")
        extra = None
        if self.n_commands:
            if recent_commands is None:
                raise ValueError("mlp_commands needs recent_commands (H, 3)")
            extra = np.asarray(recent_commands, dtype=float).reshape(-1, 3)[-self.n_commands:]
            extra = extra.reshape(-1)
        x = encode_input(poses[-3:-1], poses[-1], np.asarray(target_pose, dtype=float), extra)
        return decode_prediction(self.model.predict(x), poses[-1])


# --------------------------------------------------------------------------------- factory
def default_horizon(env_or_config: Any) -> int:
    """The env's mean transport delay in frames, rounded (7 on the "paper" profile)."""
    frames = getattr(env_or_config, "latency_frames", None)
    if frames is None:
        frames = env_or_config.config.latency_frames
    return int(round(float(frames)))


def command_horizon(env: Any) -> float:
    """Frames from a capture to the moment a command sent with its report reaches the wheels:
    the vision frames plus the nominal command delay (6.4 on "paper"; the radio jitter and the
    robot's response left out)."""
    config = getattr(env, "unwrapped", env).config
    return config.latency.vision_frames + config.latency.command_delay_s / config.frame_dt


def make_pose_predictor(kind: str, env: Any, horizon: float | None = None,
                        model: MLPPredictor | str | Path | None = None,
                        step_rule: str = "arc") -> PosePredictor:
    """A predictor of ``kind`` (``PREDICTOR_KINDS``) for robots of ``env`` (a single-robot or
    5v5 env, wrapped or not: its ``config`` gives the kinematics, the frame time and the vision
    delay). ``horizon`` defaults to ``default_horizon`` (the integrating kinds take a fraction,
    e.g. ``command_horizon``); ``step_rule`` (``STEP_RULES``) is how they integrate a frame.
    The ``mlp`` kinds take a trained ``model`` (an ``MLPPredictor`` or a ``.npz`` path from
    ``mlp_predictor.save_mlp``); ``mlp_training.train_mlp_predictor`` trains one."""
    if kind not in PREDICTOR_KINDS:
        raise ValueError(f"unknown predictor kind {kind!r}; known: {', '.join(PREDICTOR_KINDS)}")
    u = getattr(env, "unwrapped", env)
    config = u.config
    horizon = default_horizon(config) if horizon is None else horizon
    args = (config.robot, config.frame_dt, config.latency.vision_frames, horizon)
    if kind == "none":
        return NoPrediction(*args, step_rule)
    if kind == "constant_velocity":
        return ConstantVelocityPredictor(*args, step_rule)
    if kind == "odometry":
        return OdometryPredictor(*args, step_rule)
    with_commands = kind == "mlp_commands"
    n_commands = config.history_frames if with_commands else 0
    if model is None:
        raise ValueError(f"the {kind!r} predictor needs a trained model (an MLPPredictor or a .npz"
                         " path); mlp_training.train_mlp_predictor trains one")
    if not isinstance(model, MLPPredictor):
        model = load_mlp(model)
    return MLPPosePredictor(*args, model=model, n_commands=n_commands)
