"""What the single-robot tasks (OmniDrive, OmniGoTo, OmniNavigate) share.

One controlled robot (index 0, blue) drives at 30 Hz through the full path: command line with
jitter, drive and slip, camera with noise and dropouts, vision line. There is no referee; the
ball rests in the +x goal, out of the way, and robots a task does not use stand parked in the
corners of the boundary margin.

Action: ``Box(-1, 1, (3,), float32)``: vx, vy in the robot's frame (x ``max_speed`` m/s, the
norm clipped to ``max_speed``) and omega (x ``max_angular_speed`` rad/s); values outside [-1, 1]
are clipped; a wrong shape or a non-finite value raises ``ValueError``.

Every observation starts with the robot's own part (H = 7 for the "paper" latency):

| part | size | content |
|---|---|---|
| ``self`` | 8 | camera x, y, sin h, cos h, vx, vy, omega (normalised), camera age |
| ``encoders`` | 3 | wheel speeds from the encoders over the last frame / max wheel speed |
| ``commands`` | 3 H | the last H actions sent (vx, vy, omega), oldest first |
| ``task`` | | the task's part (see each env) |

These are the first parts of every 5v5 observation too, with the same arithmetic
(``frame_kernels.own_frame``, normalised as ``observation.py`` says); ``env.unwrapped.
observation_layout`` gives the slices. The H commands are all those still in flight plus those
sent since the reported frame was taken.

``info`` on every step (new objects every step), SI units, world frame:

- ``vision``: what the camera last reported to the agent: ``pose`` (3,), ``velocity`` (3,),
  ``age_frames`` and ``capture_time_s`` of the robot; ``ball`` (2,), ``ball_age_frames``;
  ``others`` (k, 3) poses of the other robots and ``others_age_frames`` (k,); ``time_s`` now.
- ``encoders``: ``wheel_speeds`` (3,) rad/s over the last frame, ``ticks`` (3,) cumulative.
- ``commands_in_flight``: the commands sent that do not act yet, oldest first, in L fixed rows
  (``game.in_flight_rows``, 2 for the "paper" latency; fixed shapes, so vector envs batch
  them): ``body_velocity`` (L, 3) robot frame m/s and rad/s, ``kick_speed`` (L,),
  ``dribble`` (L,), ``time_to_act_s`` (L,) and ``count``, the rows in use (the rest are zero
  commands that never act: ``time_to_act_s`` inf).
- ``target``: the task's target (see each env).
- ``truth``: true ``pose``, ``velocity`` (world frame), ``wheel_speeds``, ``others`` — for
  analysis only; agents must not read it.

``env.unwrapped.config`` is the ``GameConfig`` (field, robot, variation, latency, vision,
rates); ``latency_frames`` the nominal transport delay in frames.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mavsoccer.envs.soccer.copying import CopyableEnv
from mavsoccer.envs.soccer.game import (
    ACTION_DIM,
    FRAME_HZ,
    PHYSICS_HZ,
    GameConfig,
    SoccerGame,
    make_game_config,
)
from mavsoccer.envs.soccer.observation import (
    OBS_BOUND,
    ObservationScales,
    layout_of,
    own_parts,
)

__all__ = ["SingleRobotEnv"]

_all = np.logical_and.reduce  # ndarray.all without its Python wrapper


class SingleRobotEnv(CopyableEnv, gym.Env):
    """Base class: subclasses define ``task_dim``, ``_task_reset``, ``_task_features`` and
    ``_task_step``, and fill ``self.target``."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": FRAME_HZ}
    task_dim = 0
    default_time_limit_s = 3.0
    n_active = 1  # robots the task moves (the controlled one and any obstacles)

    def __init__(
        self,
        field: str | Any = "paper",
        latency: str | Any = "paper",
        vision: str | Any = "paper",
        variation: str | Any = "default",
        robot: Any = None,
        physics_hz: int = PHYSICS_HZ,
        robot_seed: int | None = None,
        time_limit_s: float | None = None,
        n_per_team: int = 1,
        render_mode: str | None = None,
    ) -> None:
        super().__init__()
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.config: GameConfig = make_game_config(
            field=field,
            n_per_team=n_per_team,
            robot=robot,
            variation=variation,
            latency=latency,
            vision=vision,
            referee=None,  # a single-robot task has no referee (no goals, no kick-offs)
            physics_hz=physics_hz,
            frame_hz=self.metadata["render_fps"],
        )
        self.robot_seed = robot_seed
        limit = self.default_time_limit_s if time_limit_s is None else time_limit_s
        if not (isinstance(limit, (int, float)) and math.isfinite(limit) and limit > 0):
            raise ValueError(f"time_limit_s must be a finite number > 0, got {time_limit_s!r}")
        self.time_limit_s = float(limit)
        # The episode's length in frames (30 Hz): the env truncates itself there.
        self.max_steps = max(int(round(self.time_limit_s * self.metadata["render_fps"])), 1)
        self.render_mode = render_mode
        self.game = SoccerGame(self.config)
        self.n = self.game.n
        self.scales = ObservationScales.from_configs(self.config.field, self.config.robot)
        self._reciprocals = np.array(self.scales.reciprocals)
        from mavsoccer.envs.soccer.frame_kernels import own_frame

        self._own_frame = own_frame  # compiled on first use (numba's cache after)
        self.history = self.config.history_frames
        self.latency_frames = self.config.latency_frames
        self.observation_layout = layout_of([*own_parts(self.history), ("task", self.task_dim)])
        self.own_dim = self.observation_layout["task"].start
        self.observation_space = spaces.Box(
            -OBS_BOUND, OBS_BOUND, shape=(self.observation_layout["task"].stop,), dtype=np.float32
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self._actions = np.zeros((self.n, ACTION_DIM))
        self.steps = 0
        self.target: dict[str, Any] = {}
        self._last_metrics: dict[str, float] = {}
        self._renderer = None
        self._window = None
        self._closed = False
        f = self.config.field
        r = self.config.robot.radius
        corner_x = f.length / 2.0 + f.boundary_margin - r - 0.02
        corner_y = f.width / 2.0 + f.boundary_margin - r - 0.02
        self._park = np.array(
            [
                [corner_x, corner_y, 0.0],
                [corner_x, -corner_y, 0.0],
                [-corner_x, corner_y, 0.0],
                [-corner_x, -corner_y, 0.0],
            ]
        )
        self.ball_rest = np.array([f.length / 2.0 + f.goal_depth / 2.0, 0.0])

    # ------------------------------------------------------------------ helpers
    @property
    def frame_dt(self) -> float:
        return self.config.frame_dt

    def parked_poses(self) -> np.ndarray:
        """Poses of the robots the task does not use (corners of the boundary margin)."""
        spare = self.n - self.n_active
        if spare > len(self._park):
            raise ValueError(f"{spare} spare robots but only {len(self._park)} parking spots")
        return self._park[:spare]

    def field_limits(self, margin: float) -> np.ndarray:
        f = self.config.field
        return np.array([f.length / 2.0 - margin, f.width / 2.0 - margin])

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        rng = self.np_random
        poses = np.zeros((self.n, 3))
        poses[self.n_active :] = self.parked_poses()
        self._task_reset(rng, poses, options)
        variation_rng = None if self.robot_seed is None else np.random.default_rng(self.robot_seed)
        self.game.reset(rng, poses, self.ball_rest, variation_rng=variation_rng)
        self._actions.fill(0.0)
        self.steps = 0
        self._last_metrics = {}
        self._task_started()
        obs = self._observe()
        info = self._info()
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        value = np.asarray(action, dtype=np.float64)
        if value.shape != (3,):
            raise ValueError(f"action of agent 'robot' has shape {value.shape}; expected (3,)")
        if not _all(np.isfinite(value)):
            raise ValueError(f"action of agent 'robot' is not finite: {value}; expected (3,)")
        row = self._actions[0, 0:3]
        np.minimum(value, 1.0, out=row)
        np.maximum(row, -1.0, out=row)
        self._obstacle_actions(self._actions)
        self.game.step(self._actions)
        self.steps += 1
        reward, terminated = self._task_step()
        truncated = (not terminated) and self.steps >= self.max_steps
        obs = self._observe()
        info = self._info()
        if terminated or truncated:
            self._last_metrics = self._compute_metrics()
            info["episode_metrics"] = dict(self._last_metrics)
        if self.render_mode == "human":
            self.render()
        return obs, float(reward), bool(terminated), bool(truncated), info

    def episode_metrics(self) -> dict[str, float]:
        """The task's metrics over the episode that just ended (or the one running)."""
        return dict(self._last_metrics) if self._last_metrics else self._compute_metrics()

    # ------------------------------------------------------------------ observation
    def _observe(self) -> np.ndarray:
        game = self.game
        report = game.vision.delayed()
        obs = np.empty(self.observation_space.shape, dtype=np.float32)
        if self.task_dim:
            obs[self.own_dim :] = self._task_features(report)
        state = report.state[0]
        heading = state[2]
        line = game.commands
        self._own_frame(obs, state, np.sin(heading), np.cos(heading), game.encoder_speeds[0],
                        line.ring, line.frame, 0, self.history, self._reciprocals)
        return obs

    def _info(self) -> dict[str, Any]:
        game, world = self.game, self.game.world
        report = game.vision.delayed()
        delay = self.config.latency.vision_frames
        k = self.n_active
        # One fresh copy of the report; the info's arrays are views of it (nothing is shared
        # with earlier infos). The world's truth arrays are read-only and replaced after every
        # substep, so views of them are safe to hand out as they are.
        state = report.state.copy()
        ages = state[:, 6].astype(np.int64)
        ages += delay
        target = {
            key: (value.copy() if isinstance(value, np.ndarray) else value)
            for key, value in self.target.items()
        }
        poses = world.robot_poses
        return {
            "vision": {
                "pose": state[0, 0:3],
                "velocity": state[0, 3:6],
                "age_frames": int(ages[0]),
                "capture_time_s": report.frame * self.frame_dt,
                "ball": state[-1, 0:2],
                "ball_age_frames": int(ages[-1]),
                "others": state[1:k, 0:3],
                "others_velocity": state[1:k, 3:6],
                "others_age_frames": ages[1:k],
                "time_s": game.time_s,
            },
            "encoders": {
                "wheel_speeds": game.encoder_speeds[0].copy(),
                "ticks": world.encoder_ticks[0],
            },
            "commands_in_flight": game.commands_in_flight(0),
            "target": target,
            "truth": {
                "pose": poses[0],
                "velocity": world.robot_velocities[0],
                "wheel_speeds": world.wheel_speeds[0],
                "others": poses[1:k],
            },
        }

    # ------------------------------------------------------------------ render
    def render(self):
        if self.render_mode is None:
            return None
        from mavsoccer.envs.soccer.render import FieldRenderer, HumanWindow

        if self._renderer is None:
            self._renderer = FieldRenderer(
                self.config.field, self.config.robot.radius, self.config.n_per_team
            )
        game, world = self.game, self.game.world
        report = game.vision.delayed()
        parked = np.zeros(self.n, dtype=bool)
        parked[self.n_active :] = True
        frame = self._renderer.draw(
            world.robot_poses,
            world.ball_position,
            (0, 0),
            game.time_s,
            reported_robots=report.robots[: self.n_active],
            parked=parked,
        )
        self._draw_target(frame)
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            self._window = HumanWindow(self.metadata["render_fps"])
        self._window.show(frame)
        return None

    def _draw_target(self, frame: np.ndarray) -> None:
        """Mark the task's target point (``self.target["position"]`` if there is one)."""
        point = self.target.get("position")
        if point is None or self._renderer is None:
            return
        row, col = self._renderer.to_px(np.asarray(point)[:2])
        r0, r1 = max(int(row) - 6, 0), min(int(row) + 7, frame.shape[0])
        c0, c1 = max(int(col) - 6, 0), min(int(col) + 7, frame.shape[1])
        frame[r0:r1, int(np.clip(col, 0, frame.shape[1] - 1))] = (255, 0, 255)
        frame[int(np.clip(row, 0, frame.shape[0] - 1)), c0:c1] = (255, 0, 255)

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
        if not self._closed:
            self._closed = True
            self.game.close()

    # ------------------------------------------------------------------ task hooks
    def _task_reset(self, rng: np.random.Generator, poses: np.ndarray, options: dict) -> None:
        """Fill ``poses[:n_active]`` and ``self.target`` for a new episode."""
        raise NotImplementedError

    def _task_started(self) -> None:
        """Called after the world reset (truth is available)."""

    def _obstacle_actions(self, actions: np.ndarray) -> None:
        """Write the actions of robots 1 .. n_active-1 (obstacles), if any."""

    def _task_features(self, report) -> np.ndarray:
        raise NotImplementedError

    def _task_step(self) -> tuple[float, bool]:
        """Reward and termination of the frame that just ran."""
        raise NotImplementedError

    def _compute_metrics(self) -> dict[str, float]:
        raise NotImplementedError
