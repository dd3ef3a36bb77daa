"""``mavsoccer/OmniGoTo-v0``: reach a target pose and stop, despite the camera-to-wheel latency.

The chapter's stopping problem (Pruter et al. 2007, Sect. 3, Figs. 12-13): a controller that
trusts the camera acts on a pose 7 frames old, overshoots the target and oscillates around it.
Its baselines predict the present pose (back-propagation network, Sect. 3.3) or dead-reckon it
from wheel ticks (Sect. 4.1).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mavsoccer.envs.soccer.single_robot import SingleRobotEnv
from mavsoccer.envs.soccer.vision import wrap_scalar

__all__ = ["OmniGoToEnv"]


class OmniGoToEnv(SingleRobotEnv):
    """Drive to a target pose (x, y, heading) and stay there.

    ### Action space
    ``Box(-1, 1, (3,), float32)``: vx, vy in the robot frame (x ``max_speed``, norm clipped to
    it) and omega (x ``max_angular_speed``); values outside the bounds are clipped.

    ### Observation space
    ``Box(-2, 2, (own + 9,), float32)``:

    | part | size | content |
    |---|---|---|
    | own | 11 + 3 H | camera pose and velocity, age, encoders, last H actions |
    | target | 4 | target x, y (normalised), sin, cos of its heading |
    | target_body | 4 | target minus camera pose in the robot frame: dx, dy, sin, cos |
    | time | 1 | fraction of the episode left |

    ### Reward
    Per frame, potential-based on the truth: ``(e_prev - e) / e_0`` with
    ``e = distance + heading_weight * |heading error|`` (m, rad), plus ``settle_bonus`` once.

    ### Starting state
    The robot at rest at a random pose at least 0.5 m inside the field lines; the target at a
    distance uniform in ``distance_range`` (0.5..2.0 m) in a random direction, inside the
    field, with a random heading; all from the episode seed.

    ### Episode end
    Termination when settled: truly within ``position_tolerance_m`` (5 cm) and
    ``heading_tolerance_rad`` (5 deg) for ``hold_s`` (0.5 s) in a row, if
    ``terminate_on_settle``. Truncation at ``time_limit_s`` (8 s = 240 frames).

    ``reset(options={"start": (x, y, h), "target": (x, y, h)})`` sets either pose.
    ``info["target"]``: ``pose`` (3,), ``position`` (2,), tolerances.

    Metrics: ``settle_time_s`` (when the robot entered the tolerance for good; the episode's
    duration if it never settled), ``overshoot_m`` (how far the true position went past the
    target along the start-to-target line, 0 if never), ``final_error_m`` (true distance at the
    end), ``final_heading_error_deg``, ``settled`` (1 or 0).
    """

    task_dim = 9
    default_time_limit_s = 8.0

    def __init__(
        self,
        distance_range: tuple[float, float] = (0.5, 2.0),
        position_tolerance_m: float = 0.05,
        heading_tolerance_rad: float = math.radians(5.0),
        hold_s: float = 0.5,
        terminate_on_settle: bool = True,
        heading_weight: float = 0.1,
        settle_bonus: float = 1.0,
        **kwargs: Any,
    ) -> None:
        super().__init__(**kwargs)
        low, high = float(distance_range[0]), float(distance_range[1])
        if not 0.0 < low <= high:
            raise ValueError(f"distance_range must satisfy 0 < low <= high, got {distance_range}")
        if position_tolerance_m <= 0 or heading_tolerance_rad <= 0 or hold_s < 0:
            raise ValueError("tolerances must be > 0 and hold_s >= 0")
        self.distance_range = (low, high)
        self.position_tolerance_m = float(position_tolerance_m)
        self.heading_tolerance_rad = float(heading_tolerance_rad)
        self.hold_frames = max(int(round(hold_s / self.frame_dt)), 1)
        self.terminate_on_settle = bool(terminate_on_settle)
        self.heading_weight = float(heading_weight)
        self.settle_bonus = float(settle_bonus)

    def _task_reset(self, rng: np.random.Generator, poses: np.ndarray, options: dict) -> None:
        lim = self.field_limits(0.5)
        if "start" in options:
            start = np.asarray(options["start"], dtype=float).reshape(3)
        else:
            start = np.array(
                [
                    rng.uniform(-lim[0], lim[0]),
                    rng.uniform(-lim[1], lim[1]),
                    rng.uniform(-math.pi, math.pi),
                ]
            )
        if "target" in options:
            target = np.asarray(options["target"], dtype=float).reshape(3)
        else:
            target = None
            for _ in range(100):
                dist = rng.uniform(*self.distance_range)
                ang = rng.uniform(-math.pi, math.pi)
                xy = start[0:2] + dist * np.array([math.cos(ang), math.sin(ang)])
                if np.all(np.abs(xy) <= lim):
                    target = np.array([xy[0], xy[1], rng.uniform(-math.pi, math.pi)])
                    break
            if target is None:  # the start is in a corner: go towards the centre instead
                direction = -start[0:2] / max(float(np.hypot(*start[0:2])), 1e-9)
                xy = start[0:2] + self.distance_range[0] * direction
                target = np.array([xy[0], xy[1], rng.uniform(-math.pi, math.pi)])
        if not (np.isfinite(start).all() and np.isfinite(target).all()):
            raise ValueError("start and target poses must be finite")
        poses[0] = start
        self._goal = target
        self._goal_floats = tuple(target.tolist())
        self.target = {
            "pose": target.copy(),
            "position": target[0:2].copy(),
            "position_tolerance_m": self.position_tolerance_m,
            "heading_tolerance_rad": self.heading_tolerance_rad,
        }
        sc = self.scales
        self._target_static = np.array(
            [target[0] / sc.half_x, target[1] / sc.half_y, math.sin(target[2]), math.cos(target[2])]
        )

    def _errors(self) -> tuple[float, float]:
        x, y, h = self.game.world.robot_poses[0].tolist()
        gx, gy, gh = self._goal_floats
        dist = math.hypot(x - gx, y - gy)
        heading = abs(wrap_scalar(h - gh))
        return dist, heading

    def _task_started(self) -> None:
        dist, heading = self._errors()
        self._start_xy = self.game.world.robot_poses[0, 0:2].copy()
        line = self._goal[0:2] - self._start_xy
        self._line = line / max(float(np.hypot(*line)), 1e-9)
        self._e0 = max(dist + self.heading_weight * heading, 1e-3)
        self._e_prev = dist + self.heading_weight * heading
        self._inside = 0
        self._entered_step = -1
        self._overshoot = 0.0
        self._settled = False

    def _task_features(self, report) -> np.ndarray:
        pose = report.robots[0]
        dx, dy = self._goal[0] - pose[0], self._goal[1] - pose[1]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        err = self._goal[2] - pose[2]
        left = 1.0 - self.steps / self.max_steps
        half = self.scales.half_x
        return np.concatenate(
            [
                self._target_static,
                [
                    (c * dx + s * dy) / half,
                    (c * dy - s * dx) / half,
                    math.sin(err),
                    math.cos(err),
                    left,
                ],
            ]
        )

    def _task_step(self) -> tuple[float, bool]:
        dist, heading = self._errors()
        e = dist + self.heading_weight * heading
        reward = (self._e_prev - e) / self._e0
        self._e_prev = e
        past = float((self.game.world.robot_poses[0, 0:2] - self._goal[0:2]) @ self._line)
        self._overshoot = max(self._overshoot, past)
        inside = dist <= self.position_tolerance_m and heading <= self.heading_tolerance_rad
        if inside:
            if self._inside == 0:
                self._entered_step = self.steps
            self._inside += 1
        else:
            self._inside = 0
        done = self._inside >= self.hold_frames
        if done and not self._settled:
            self._settled = True
            reward += self.settle_bonus
        return reward, done and self.terminate_on_settle

    def _compute_metrics(self) -> dict[str, float]:
        dist, heading = self._errors()
        # Settled for good: inside the tolerance at the end, for at least hold_frames.
        settled = self._inside >= self.hold_frames
        end = self.steps * self.frame_dt
        settle_time = self._entered_step * self.frame_dt if settled else end
        return {
            "settle_time_s": float(max(settle_time, 0.0)),
            "overshoot_m": float(self._overshoot),
            "final_error_m": float(dist),
            "final_heading_error_deg": math.degrees(heading),
            "settled": float(settled),
        }
