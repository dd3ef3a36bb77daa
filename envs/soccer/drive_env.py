"""``mavsoccer/OmniDrive-v0``: drive a commanded direction and speed despite wheel slip.

The chapter's drift experiment as a task (Pruter et al. 2007, Sect. 2.2, Figs. 4-6, 9-11): a
three-wheeled omni robot driven open loop drifts off the commanded direction, differently for
every direction and every robot; the Kohonen map of Sect. 2.3 learns the wheel speeds that cancel
the drift. ``robot_seed`` fixes the robot (its wheel radii, motor gains, per-wheel friction,
centre of mass) independently of the episode seed, so that a calibration on one robot can be
tested on held-out robots (``robot_seed=None``: a new robot every episode, drawn from the
episode seed).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mavsoccer.envs.soccer.single_robot import SingleRobotEnv
from mavsoccer.envs.soccer.vision import wrap_angle, wrap_scalar

__all__ = ["OmniDriveEnv"]

HEADING_WEIGHT = 0.25  # per rad of heading error, per episode (ours)
# The chapter's drift measurement: the robot starts at the centre of a circle of 1 m radius and
# its drift is the angle between the commanded direction and where it crosses the circle
# (Pruter et al. 2007, Sect. 2.2, Fig. 5: "the robot moves 1 m"). Slow runs whose commanded
# 3 s cover less than 2 m use half the commanded run instead, so that every run crosses it.
CIRCLE_RADIUS_M = 1.0


class OmniDriveEnv(SingleRobotEnv):
    """Drive in a commanded world direction at a commanded speed, keeping the heading.

    ### Action space
    ``Box(-1, 1, (3,), float32)``: vx, vy in the robot frame (x ``max_speed``, norm clipped to
    it) and omega (x ``max_angular_speed``); values outside the bounds are clipped.

    ### Observation space
    ``Box(-2, 2, (own + 7,), float32)``:

    | part | size | content |
    |---|---|---|
    | own | 11 + 3 H | camera pose and velocity, age, encoders, last H actions |
    | direction | 2 | cos, sin of the commanded direction, world frame |
    | direction_body | 2 | cos, sin of it in the robot frame (by the camera heading) |
    | speed | 1 | commanded speed / max_speed |
    | start heading | 2 | sin, cos of the start heading |

    (own: see ``single_robot.py``; H = 7 for the "paper" latency, so 39 values in all.)

    ### Reward
    Per frame, with d the true displacement over the frame, u the commanded unit direction,
    v T the commanded step, N = max_steps (the frames in ``time_limit_s``) and e the true heading
    error from the start heading (rad):
    ``(min(d.u, v T) - |d x u|) / (v T N) - | |d| / T - v | / (v N) - 0.25 |e| / N``. An ideal
    run earns about 1 (less the start from rest); driving faster than commanded never pays.

    ### Starting state
    The robot at rest, heading ``heading`` (default 0), placed so that the commanded run of
    ``time_limit_s`` is centred on the centre spot. Direction uniform in [0, 2 pi), speed
    uniform in ``speed_range`` (m/s), both from the episode seed.

    ### Episode end
    No termination; truncation at ``time_limit_s`` (3 s = 90 frames).

    ``reset(options={"direction": rad, "speed": m/s, "heading": rad})`` sets any of them (a
    calibration run drives chosen directions). ``info["target"]``: ``direction`` (world, rad),
    ``direction_body`` (relative to the start heading), ``speed`` (m/s), ``heading`` (start
    heading, rad), ``velocity`` (commanded world-frame velocity, (2,)).

    Metrics (``episode_metrics()``): ``drift_deg``, the mean absolute angle between the commanded
    direction and the true motion over the frames in which the robot moved at least a quarter of
    the commanded step (180 if it never did), start included; ``circle_drift_deg``, the
    chapter's measurement (Sect. 2.2, Fig. 5): the angle between the commanded direction and
    the point where the robot first got 1 m from its start (half the commanded run if that
    is shorter), start included (180 if it never did); ``final_drift_deg`` (direction of the
    whole displacement); ``heading_change_deg`` (the chapter's orientation error, signed);
    ``speed_ratio`` (mean true speed over the moving frames / commanded speed); ``distance_m``.
    """

    task_dim = 7
    default_time_limit_s = 3.0

    def __init__(
        self,
        speed_range: tuple[float, float] = (0.3, 1.2),
        heading: float = 0.0,
        robot_seed: int | None = 0,
        **kwargs: Any,
    ) -> None:
        super().__init__(robot_seed=robot_seed, **kwargs)
        low, high = float(speed_range[0]), float(speed_range[1])
        if not 0.0 < low <= high <= self.config.robot.max_speed:
            raise ValueError(
                f"speed_range must satisfy 0 < low <= high <= max_speed "
                f"({self.config.robot.max_speed:.2f} m/s), got {speed_range}"
            )
        self.speed_range = (low, high)
        self.heading = float(heading)

    def _task_reset(self, rng: np.random.Generator, poses: np.ndarray, options: dict) -> None:
        direction = float(options.get("direction", rng.uniform(0.0, 2.0 * math.pi)))
        speed = float(options.get("speed", rng.uniform(*self.speed_range)))
        heading = float(options.get("heading", self.heading))
        for name, value in (("direction", direction), ("speed", speed), ("heading", heading)):
            if not math.isfinite(value):
                raise ValueError(f"option {name!r} must be finite, got {value}")
        if not 0.0 < speed <= self.config.robot.max_speed:
            raise ValueError(f"speed must lie in (0, {self.config.robot.max_speed:.2f}] m/s")
        u = np.array([math.cos(direction), math.sin(direction)])
        run = speed * self.max_steps * self.frame_dt
        start = -0.5 * run * u
        start = np.clip(start, -self.field_limits(0.3), self.field_limits(0.3))
        poses[0] = (start[0], start[1], heading)
        self._u = u
        self._ux, self._uy = float(u[0]), float(u[1])
        self._speed = speed
        self.target = {
            "direction": float(wrap_angle(np.array(direction))),
            "direction_body": float(wrap_angle(np.array(direction - heading))),
            "speed": speed,
            "heading": heading,
            "velocity": speed * u,
        }
        self._target_features = np.array(
            [
                u[0],
                u[1],
                0.0,
                0.0,
                speed / self.config.robot.max_speed,
                math.sin(heading),
                math.cos(heading),
            ]
        )

    def _task_started(self) -> None:
        world = self.game.world
        self._start_pose = world.robot_poses[0].copy()
        self._prev_x, self._prev_y, self._start_heading = world.robot_poses[0].tolist()
        self._errors: list[float] = []
        self._speeds: list[float] = []
        self._circle_error = math.pi
        run = self._speed * self.max_steps * self.frame_dt
        self._circle_radius = min(CIRCLE_RADIUS_M, 0.5 * run)
        self._circle_crossed = False

    def _task_features(self, report) -> np.ndarray:
        feats = self._target_features
        rel = math.atan2(self._u[1], self._u[0]) - float(report.robots[0, 2])
        feats[2], feats[3] = math.cos(rel), math.sin(rel)
        return feats

    def _task_step(self) -> tuple[float, bool]:
        # Python floats: the same IEEE operations as on numpy scalars, without their overhead.
        x, y, heading = self.game.world.robot_poses[0].tolist()
        dx, dy = x - self._prev_x, y - self._prev_y
        self._prev_x, self._prev_y = x, y
        step = self._speed * self.frame_dt
        ux, uy = self._ux, self._uy
        along = dx * ux + dy * uy
        lateral = dy * ux - dx * uy
        moved = math.hypot(dx, dy)
        if moved >= 0.25 * step:
            self._errors.append(abs(math.atan2(lateral, along)))
            self._speeds.append(moved / self.frame_dt)
        if not self._circle_crossed:
            rx, ry = x - float(self._start_pose[0]), y - float(self._start_pose[1])
            if math.hypot(rx, ry) >= self._circle_radius:
                self._circle_crossed = True
                self._circle_error = abs(math.atan2(ry * ux - rx * uy, rx * ux + ry * uy))
        n = self.max_steps
        # The along-track term is capped at the commanded step and the speed error weighs as much
        # as the progress, so driving faster than commanded never pays.
        heading_error = abs(wrap_scalar(heading - self._start_heading))
        reward = (
            (min(along, step) - abs(lateral)) / (step * n)
            - abs(moved / self.frame_dt - self._speed) / (self._speed * n)
            - HEADING_WEIGHT * heading_error / n
        )
        return reward, False

    def _compute_metrics(self) -> dict[str, float]:
        world = self.game.world
        total = world.robot_poses[0, 0:2] - self._start_pose[0:2]
        distance = float(np.hypot(*total))
        if distance > 1e-6:
            final = abs(
                math.atan2(
                    total[1] * self._u[0] - total[0] * self._u[1],
                    total[0] * self._u[0] + total[1] * self._u[1],
                )
            )
        else:
            final = math.pi
        heading_change = float(wrap_angle(np.array(world.robot_poses[0, 2] - self._start_pose[2])))
        return {
            "drift_deg": math.degrees(float(np.mean(self._errors))) if self._errors else 180.0,
            "circle_drift_deg": math.degrees(self._circle_error),
            "final_drift_deg": math.degrees(final),
            "heading_change_deg": math.degrees(heading_change),
            "speed_ratio": float(np.mean(self._speeds)) / self._speed if self._speeds else 0.0,
            "distance_m": distance,
        }
