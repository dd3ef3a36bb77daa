"""The shared game loop: world + command line + camera + vision line + referee.

One ``SoccerGame.step(actions)`` is one camera frame (1/30 s by default):

1. the frame's actions (one row per robot, normalised, see below) enter the command line;
2. for each physics substep the command line says which command acts on each robot; the acting
   body velocities go through the drive's inverse kinematics to wheel set-points, and the world
   steps (motor loops, traction and slip, contacts);
3. the camera measures the truth at the end of the frame (noise, dropouts) and its report enters
   the vision line; the encoders' wheel speeds over the frame are read;
4. the referee checks the true ball: goals (score, kick-off), ball out (placed back in).

Action row of one robot (all in [-1, 1]; values outside are clipped):

| index | meaning | mapping |
|---|---|---|
| 0 | vx, robot frame (forward) | x ``max_speed`` m/s |
| 1 | vy, robot frame (left) | x ``max_speed`` m/s |
| 2 | omega (counter-clockwise) | x ``max_angular_speed`` rad/s |
| 3 | kick | > 0: kick at value x 6.5 m/s; <= 0: no kick |
| 4 | dribble | > 0: dribbler on |

The (vx, vy) norm is clipped to ``max_speed``. A kick acts if the ball is at the kicker (and
the kicker charged) while the command acts; the dribbler holds while its command acts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mavsoccer.envs.soccer.clock import FRAME_HZ, PHYSICS_HZ
from mavsoccer.envs.soccer.drive import RobotConfig, VariationConfig, wheel_jacobian
from mavsoccer.envs.soccer.field import FieldGeometry, field_preset
from mavsoccer.envs.soccer.latency import CommandLine, LatencyConfig, latency_profile
from mavsoccer.envs.soccer.referee import (
    BALL_OUT,
    GOAL_BLUE,
    GOAL_YELLOW,
    NO_EVENT,
    Referee,
    RefereeConfig,
    kickoff_poses,
)
from mavsoccer.envs.soccer.vision import Camera, VisionConfig, VisionLine, vision_preset

__all__ = ["ACTION_DIM", "FRAME_HZ", "PHYSICS_HZ", "GameConfig", "SoccerGame", "make_game_config"]

ACTION_DIM = 5
# A row on the command line: the normalised action (5), then what it means in SI, computed once
# when it is sent: body velocity (3, robot frame, norm clipped), wheel set-points (3, rad/s),
# kick speed (m/s) and dribble (> 0: on).
_BODY, _WHEELS, _KICK, _DRIBBLE = slice(5, 8), slice(8, 11), 11, 12
ROW_WIDTH = 13
MAX_KICK_SPEED = 6.5  # m/s, SSL rules: robots must not kick faster
_DEFAULT_REFEREE = RefereeConfig()


@dataclass(frozen=True)
class GameConfig:
    """Everything that defines a game: geometry, robots, delays, camera, rules, timing."""

    field: FieldGeometry
    n_per_team: int
    robot: RobotConfig = field(default_factory=RobotConfig)
    variation: VariationConfig = field(default_factory=VariationConfig)
    latency: LatencyConfig = field(default_factory=lambda: latency_profile("paper"))
    vision: VisionConfig = field(default_factory=lambda: vision_preset("paper"))
    referee: RefereeConfig | None = field(default_factory=RefereeConfig)
    physics_hz: int = PHYSICS_HZ
    frame_hz: int = FRAME_HZ

    def __post_init__(self) -> None:
        if self.n_per_team < 1:
            raise ValueError(f"n_per_team must be >= 1, got {self.n_per_team}")
        if self.physics_hz % self.frame_hz:
            raise ValueError(
                f"physics_hz ({self.physics_hz}) must be a multiple of frame_hz ({self.frame_hz})"
            )

    @property
    def frame_dt(self) -> float:
        return 1.0 / self.frame_hz

    @property
    def physics_dt(self) -> float:
        return 1.0 / self.physics_hz

    @property
    def substeps_per_frame(self) -> int:
        return self.physics_hz // self.frame_hz

    @property
    def history_frames(self) -> int:
        return self.latency.history_frames(self.physics_dt, self.substeps_per_frame)

    @property
    def latency_frames(self) -> float:
        """Mean transport delay in frames, vision plus command line (6.65 for "paper"); the
        robot's own response adds about 0.35 frames, so the camera-to-wheel total the
        ``soccer-latency`` experiment identifies is 7."""
        return self.latency.transport_frames(self.physics_dt, self.substeps_per_frame)


def make_game_config(
    field: str | FieldGeometry = "paper",
    n_per_team: int | None = None,
    robot: RobotConfig | None = None,
    variation: str | VariationConfig = "default",
    latency: str | LatencyConfig = "paper",
    vision: str | VisionConfig = "paper",
    referee: RefereeConfig | None = _DEFAULT_REFEREE,
    physics_hz: int = PHYSICS_HZ,
    frame_hz: int = FRAME_HZ,
) -> GameConfig:
    """A ``GameConfig`` from the env keyword arguments (names of presets or configs);
    ``referee=None`` plays without one (single-robot tasks)."""
    geometry = field_preset(field) if isinstance(field, str) else field
    if isinstance(variation, str):
        if variation not in ("default", "none"):
            raise ValueError(f"unknown variation {variation!r}; use 'default', 'none' or a config")
        variation = VariationConfig() if variation == "default" else VariationConfig.none()
    return GameConfig(
        field=geometry,
        n_per_team=geometry.robots_per_team if n_per_team is None else int(n_per_team),
        robot=RobotConfig() if robot is None else robot,
        variation=variation,
        latency=latency_profile(latency),
        vision=vision_preset(vision),
        referee=referee,
        physics_hz=physics_hz,
        frame_hz=frame_hz,
    )


class SoccerGame:
    """World, delay lines, camera and referee for one match (or one single-robot task)."""

    def __init__(self, config: GameConfig) -> None:
        from mavsoccer.envs.soccer.frame_kernels import encoder_speeds
        from mavsoccer.envs.soccer.world import SoccerWorld

        self._encoder_kernel = encoder_speeds

        self.config = config
        self.world = SoccerWorld(
            config.field,
            config.robot,
            config.variation,
            n_per_team=config.n_per_team,
            physics_hz=config.physics_hz,
            frame_hz=config.frame_hz,
        )
        self.n = self.world.n_robots
        self.n_per_team = self.n // 2
        self.substeps = self.world.substeps_per_frame
        self.frame_dt = config.frame_dt
        self.history_frames = config.history_frames
        self.commands = CommandLine(
            self.n,
            ROW_WIDTH,
            config.latency,
            self.world.physics_dt,
            self.substeps,
            min_capacity=self.history_frames,
        )
        # Rows of ``commands_in_flight``: the most commands that can wait at a frame's start.
        self.in_flight_rows = self.commands.max_in_flight
        self.camera = Camera(self.n, config.vision, config.frame_hz)
        self.vision = VisionLine(self.n, config.latency.vision_frames)
        self.referee = (
            Referee(config.field, config.referee, config.robot.radius)
            if (config.referee is not None)
            else None
        )
        robot = config.robot
        self.max_speed = float(robot.max_speed)
        self._scale = np.array([robot.max_speed, robot.max_speed, robot.max_angular_speed])
        self.max_kick_speed = min(float(robot.kick_max_speed), MAX_KICK_SPEED)
        # drive.body_to_wheel_speeds as one precomputed matrix (the same nominal kinematics).
        self._ik = wheel_jacobian(robot).T / robot.wheel_radius
        self._ik_normalised = self._scale[:, None] * self._ik
        row_map = np.zeros((ACTION_DIM, ROW_WIDTH))
        row_map[:, 0:5] = np.eye(ACTION_DIM)
        row_map[0:3, _BODY] = np.diag(self._scale)
        row_map[0:3, _WHEELS] = self._ik_normalised
        row_map[3, _KICK] = self.max_kick_speed
        row_map[4, _DRIBBLE] = 1.0  # > 0: on
        self._row_map = row_map
        # The largest wheel set-point an action can ask for: |t_i . v| + R |omega| over r,
        # with |v| <= max_speed (the norm clip) -- beyond the wheels' top speed the world's
        # clip must act (a margin for the norm clip's round-off).
        reach = (robot.max_speed + robot.wheel_distance * robot.max_angular_speed) / (
            robot.wheel_radius
        )
        self._wheel_max = float(robot.max_wheel_speed)
        self._clip_wheels = reach * (1.0 + 1e-9) >= self._wheel_max
        self._tick_to_rad = 2.0 * math.pi / float(robot.encoder_ticks_per_rev)
        self.encoder_speeds = np.zeros((self.n, 3))
        self._tick_speed = self._tick_to_rad / self.frame_dt
        self._prev_ticks = np.zeros((self.n, 3), dtype=np.int64)
        self.rng: np.random.Generator = np.random.default_rng(0)
        self.frame = 0
        self.time_s = 0.0
        self.last_event = NO_EVENT
        self.last_scorer = -1  # 0 blue, 1 yellow: the team that scored the last goal
        self._closed = False

    # ------------------------------------------------------------------ episode
    def reset(
        self,
        rng: np.random.Generator,
        robot_poses: np.ndarray,
        ball_position: np.ndarray,
        ball_velocity: np.ndarray | None = None,
        variation_rng: np.random.Generator | None = None,
    ) -> None:
        """Start from the given truth; empties every line and fills the vision line."""
        self.rng = rng
        ball = np.zeros(3)
        ball[: len(ball_position)] = ball_position
        self.world.reset(
            rng,
            np.asarray(robot_poses, dtype=float),
            ball,
            ball_velocity,
            variation_rng=variation_rng,
        )
        self.commands.reset()
        self.camera.reset(rng, self.world.robot_poses, self.world.ball_position)
        self.vision.reset(self.camera)
        if self.referee is not None:
            self.referee.reset()
        self._prev_ticks = self.world.encoder_ticks  # read-only, replaced, never changed
        self.encoder_speeds.fill(0.0)
        self.frame = 0
        self.time_s = 0.0
        self.last_event = NO_EVENT
        self.last_scorer = -1

    def kickoff(self, kicking_team: int) -> None:
        """Both teams to the kick-off formation, ball at rest on the centre spot."""
        poses = kickoff_poses(
            self.config.field, self.n_per_team, kicking_team, self.config.robot.radius
        )
        for index in range(self.n):
            self.world.set_robot_pose(index, poses[index])
        self.world.set_ball(np.array([0.0, 0.0, self.world.ball_position[2]]), np.zeros(3))
        self.camera.restart_tracks(slice(None))

    # ------------------------------------------------------------------ actions
    def _command_rows(self, actions: np.ndarray) -> np.ndarray:
        """(n, ROW_WIDTH) command-line rows for normalised actions (n, 5)
        (``frame_kernels.action_rows``: the product with the constant map action -> action,
        body velocity, wheel set-points, kick, dribble; the (vx, vy) norm clipped to max_speed,
        negative kicks to 0). ``step`` makes them inside the command line's send."""
        from mavsoccer.envs.soccer.frame_kernels import action_rows

        rows = np.empty((actions.shape[0], ROW_WIDTH))
        action_rows(np.ascontiguousarray(actions, dtype=np.float64), self._row_map, rows)
        return rows

    def step(self, actions: np.ndarray) -> int:
        """One frame with ``actions`` (n, 5), already validated and clipped; the referee event."""
        world, line = self.world, self.commands
        # The rows are valid by construction (finite actions in [-1, 1] through a fixed map),
        # so the world's input checks are skipped: its unchecked path, with the clip of the
        # wheel set-points only where this robot's commands could exceed its wheels' top speed
        # (kicks are within [0, kick_max_speed] by the map).
        setpoints, kick, dribble, requested = line.send(
            actions, self.rng, self._wheel_max if self._clip_wheels else None, self._row_map)
        if requested:
            world.run_frame(setpoints, kick, dribble)
        else:
            world.run_frame(setpoints, None, None)
        line.end_frame()
        self.frame += 1
        self.time_s = self.frame * self.frame_dt
        ticks = world.encoder_ticks
        self._encoder_kernel(ticks, self._prev_ticks, self.encoder_speeds, self._tick_speed)
        self._prev_ticks = ticks
        self.camera.capture(self.rng, world.robot_poses, world.ball_position)
        self.vision.push(self.camera)
        event = NO_EVENT
        if self.referee is not None:
            event = self.referee.check(world.ball_position)
            if event in (GOAL_BLUE, GOAL_YELLOW):
                self.last_scorer = 0 if event == GOAL_BLUE else 1
                if self.referee.config.kickoff_after_goal:
                    self.kickoff(kicking_team=1 - self.last_scorer)
            elif event == BALL_OUT:
                spot = self.referee.placement(world.ball_position, world.robot_poses[:, :2])
                world.set_ball(np.array([spot[0], spot[1], world.ball_position[2]]), np.zeros(3))
                self.camera.restart_tracks(self.n)
        self.last_event = event
        return event

    # ------------------------------------------------------------------ views
    def time_left_fraction(self) -> float:
        if self.referee is None or self.referee.config.match_seconds is None:
            return 1.0
        return max(0.0, 1.0 - self.time_s / self.referee.config.match_seconds)

    def time_up(self) -> bool:
        return self.referee is not None and self.referee.time_up(self.time_s)

    def commands_in_flight(
        self, robot: int | None = None
    ) -> list[dict[str, Any]] | dict[str, Any]:
        """What each robot has been sent but does not execute yet, one dict per robot (or
        robot ``robot``'s only), oldest first, in SI, in ``in_flight_rows`` (L) fixed rows
        (fixed shapes: vector envs batch infos): ``body_velocity`` (L, 3) robot frame (m/s,
        rad/s), ``kick_speed`` (L,) m/s, ``dribble`` (L,) bool, ``time_to_act_s`` (L,) and
        ``count``, the rows in use. The rows from ``count`` on are empty: a zero command that
        never acts (``time_to_act_s`` inf), so a reader that integrates every row until it
        acts gets the same answer. New arrays on every call (the dicts hold views of them)."""
        body, kick, dribble, wait, count = self.commands.waiting_parts(self.in_flight_rows, robot)
        if robot is not None:
            return {"body_velocity": body[0], "kick_speed": kick[0], "dribble": dribble[0],
                    "time_to_act_s": wait[0], "count": count[0]}
        # Iterating an array gives its rows as views: one pass for all robots.
        return [
            {
                "body_velocity": velocity,
                "kick_speed": speed,
                "dribble": on,
                "time_to_act_s": time_to_act,
                "count": k,
            }
            for velocity, speed, on, time_to_act, k in zip(body, kick, dribble, wait, count,
                                                         strict=True)
        ]

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.world.close()

