"""The full 5v5 game as a PettingZoo ParallelEnv: ``mavsoccer.envs.soccer.parallel_env()``.

Agents ``blue_0 .. blue_{n-1}`` and ``yellow_0 .. yellow_{n-1}`` (5 a side on the "paper"
field; ``field="ssl-b"`` gives Division B's 6 a side). Every agent has the same spaces, built
once in ``__init__``; the observation is mirrored so that each team attacks +x (see
``observation.py`` for the table of its parts), so one policy can play either side.

- **action**: ``Box(-1, 1, (5,), float32)``: vx, vy (robot frame, x ``max_speed``, norm
  clipped), omega (x ``max_angular_speed``), kick (> 0: kick at value x 6.5 m/s), dribble
  (> 0: on); values outside [-1, 1] are clipped; a wrong shape or a non-finite value raises
  ``ValueError`` naming the agent (``game.py`` tables the mapping).
- **observation**: ``Box(-2, 2, (obs_dim,), float32)``, obs_dim = 82 + 3 H (H = commands
  kept, 7 for the "paper" latency: 103); ``observation.py`` tables its parts.
- **reward**: a team reward, the same for every robot of a team: +``goal`` when the team
  scores, -``goal`` when it concedes (zero-sum); optional shaping terms (``RewardConfig``),
  all off by default.
- **start**: the kick-off formation (``referee.kickoff_poses``), the kicking team drawn from
  the seed, positions jittered by up to ``start_jitter_m``; every delay line empty, the
  camera's first report everywhere in the vision line.
- **termination**: after a goal only if ``end_on_goal`` (default False: kick-off, play on).
- **truncation**: match time ``match_seconds`` (default 60 s = 1800 frames) or
  ``max_cycles`` steps.

Robot variation (wheel radius, motor gain, per-wheel friction, centre of mass) comes from
``robot_seed`` when given (the same robots every episode), else from the episode seed.

``info[agent]`` (new objects every step) holds ``team``, ``index``, the robot's own
``encoders`` (``wheel_speeds`` (3,) rad/s over the last frame, ``ticks`` (3,) cumulative) and
``commands_in_flight`` (what it was sent that does not act yet, as in the single-robot tasks:
``body_velocity`` (L, 3), ``kick_speed``, ``dribble``, ``time_to_act_s`` (L,) and ``count``,
the rows in use), and the ``game`` dict that all agents of a step share: ``score`` (blue,
yellow), ``event`` ("none", "goal_blue", "goal_yellow", "out"), ``time_s``, ``vision`` (the
camera report the agents see: world-frame ``robots`` (n, 3), ``robot_age_frames`` (n,),
``ball`` (2,), ``ball_age_frames``, ``time_s``) and ``truth`` (true ``robot_poses`` (n, 3),
``robot_velocities``, ``ball``, for analysis only). Ages count the frames since the object was
last detected, the vision line's delay included, as the single-robot tasks' ``age_frames``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from mavsoccer.envs.soccer.copying import CopyableEnv
from mavsoccer.envs.soccer.game import (
    ACTION_DIM,
    FRAME_HZ,
    PHYSICS_HZ,
    SoccerGame,
    make_game_config,
)
from mavsoccer.envs.soccer.observation import ObservationScales, SoccerObservation
from mavsoccer.envs.soccer.referee import (
    EVENT_NAMES,
    GOAL_BLUE,
    GOAL_YELLOW,
    RefereeConfig,
    kickoff_poses,
)
from mavsoccer.envs.soccer.rewards import RobotRewardTerms

__all__ = ["RewardConfig", "SoccerParallelEnv", "validate_actions"]


@dataclass(frozen=True)
class RewardConfig:
    """Team reward terms. Only the goal term is on by default.

    ``goal``: +goal to the scoring team, -goal to the other (zero-sum).
    ``ball_progress``: weight x the ball's true progress towards the opponent goal this frame,
    in field half-lengths (zero-sum; skipped on frames where the referee moved the ball).
    ``ball_approach``: weight x the decrease of the team's nearest true robot-to-ball distance
    this frame, in field half-lengths (not zero-sum).
    ``energy``: -weight x the team's mean |true wheel speed| / max wheel speed (not zero-sum).

    Per-robot terms (each robot its own; ``rewards.py`` says exactly what each pays; not
    zero-sum): ``own_approach`` (its own approach to the ball), ``ball_credit`` (the ball's
    progress towards the opponent goal while the robot is its last toucher), ``spacing``
    (-weight per frame when a team-mate is nearer than ``spacing_m``).
    """

    goal: float = 1.0
    ball_progress: float = 0.0
    ball_approach: float = 0.0
    energy: float = 0.0
    own_approach: float = 0.0
    ball_credit: float = 0.0
    spacing: float = 0.0
    spacing_m: float = 0.5  # a design choice, not a source's: about 3 robot diameters

    @property
    def zero_sum(self) -> bool:
        return (self.ball_approach == 0.0 and self.energy == 0.0
                and not RobotRewardTerms.wanted(self))


def validate_actions(
    actions: Any, names: list[str], out: np.ndarray, rows: np.ndarray | None = None
) -> None:
    """Copy ``actions[name]`` for every name into ``out[rows]`` (clipped to [-1, 1]; default
    rows: the first ``len(names)``).

    Raises ValueError naming the first agent whose action is missing, has the wrong shape or is
    not finite.
    """
    from mavsoccer.envs.soccer.frame_kernels import clip_actions

    try:
        stacked = np.array([actions[name] for name in names], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        stacked = None
    if stacked is not None and stacked.shape == (len(names), ACTION_DIM):
        # The kernel writes ``out`` itself only where it is exactly the stacked actions' shape
        # and type; anything else goes through numpy's assignment, which checks it.
        whole = (rows is None and type(out) is np.ndarray and out.shape == stacked.shape
                 and out.dtype == stacked.dtype and out.flags.writeable)
        target = out if whole else stacked
        if clip_actions(stacked, target):  # finite: clipped into ``target``
            if whole:
                return
            if rows is None:
                out[: len(names)] = stacked
            else:
                out[rows] = stacked
            return
    for name in names:
        if name not in actions:
            raise ValueError(f"no action for agent {name!r}; expected shape ({ACTION_DIM},)")
        try:
            value = np.asarray(actions[name], dtype=np.float64)
        except (TypeError, ValueError) as err:
            raise ValueError(
                f"action of agent {name!r} is not numeric; expected shape ({ACTION_DIM},)"
            ) from err
        if value.shape != (ACTION_DIM,):
            raise ValueError(
                f"action of agent {name!r} has shape {value.shape}; expected ({ACTION_DIM},)"
            )
        if not np.isfinite(value).all():
            raise ValueError(
                f"action of agent {name!r} is not finite: {value}; expected shape "
                f"({ACTION_DIM},) in [-1, 1]"
            )
    raise ValueError(f"actions must map each agent to shape ({ACTION_DIM},)")


class SoccerParallelEnv(CopyableEnv, ParallelEnv):
    """Five against five (by default), ten agents acting at 30 Hz."""

    metadata = {
        "render_modes": ["human", "rgb_array"],
        "name": "soccer5v5_v0",
        "render_fps": FRAME_HZ,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        field: str | Any = "paper",
        n_per_team: int | None = None,
        latency: str | Any = "paper",
        vision: str | Any = "paper",
        variation: str | Any = "default",
        robot: Any = None,
        physics_hz: int = PHYSICS_HZ,
        match_seconds: float | None = 60.0,
        max_cycles: int | None = None,
        end_on_goal: bool = False,
        reward: RewardConfig | dict | None = None,
        robot_seed: int | None = None,
        start_jitter_m: float = 0.05,
        render_mode: str | None = None,
        render_pixels_per_m: float = 100.0,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.config = make_game_config(
            field=field,
            n_per_team=n_per_team,
            robot=robot,
            variation=variation,
            latency=latency,
            vision=vision,
            referee=RefereeConfig(match_seconds=match_seconds),
            physics_hz=physics_hz,
            frame_hz=self.metadata["render_fps"],
        )
        if isinstance(reward, dict):  # from YAML or --env-kwargs JSON
            reward = RewardConfig(**reward)
        self.reward_config = RewardConfig() if reward is None else reward
        self.max_cycles = max_cycles
        self.end_on_goal = bool(end_on_goal)
        self.robot_seed = robot_seed
        self.start_jitter_m = float(start_jitter_m)
        self.render_mode = render_mode
        self.render_pixels_per_m = float(render_pixels_per_m)
        m = self.config.n_per_team
        self.possible_agents = [f"blue_{i}" for i in range(m)] + [f"yellow_{i}" for i in range(m)]
        self.agents: list[str] = []
        self.scales = ObservationScales.from_configs(self.config.field, self.config.robot)
        self.game = SoccerGame(self.config)
        self._robot_terms = (RobotRewardTerms(self.reward_config, m, self.config.field.length / 2)
                             if RobotRewardTerms.wanted(self.reward_config) else None)
        self.builder = SoccerObservation(m, self.config.history_frames, self.scales)
        self.observation_layout = self.builder.layout
        self.latency_frames = self.config.latency_frames
        obs_space = self.builder.space
        act_space = spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)
        self.observation_spaces = dict.fromkeys(self.possible_agents, obs_space)
        self.action_spaces = dict.fromkeys(self.possible_agents, act_space)
        self._index = {name: i for i, name in enumerate(self.possible_agents)}
        self._actions = np.zeros((2 * m, ACTION_DIM))
        self._team_sign = np.array([1.0, -1.0])
        self.np_random: np.random.Generator | None = None
        self.steps = 0
        self.renderer = None
        self._window = None
        self._closed = False

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    # ------------------------------------------------------------------ episode
    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        if seed is not None or self.np_random is None:
            self.np_random, _ = seeding.np_random(seed)
        rng = self.np_random
        kicking = int(rng.integers(2))
        poses = kickoff_poses(
            self.config.field, self.config.n_per_team, kicking, self.config.robot.radius
        )
        if self.start_jitter_m > 0:
            poses[:, 0:2] += rng.uniform(
                -self.start_jitter_m, self.start_jitter_m, size=(poses.shape[0], 2)
            )
        variation_rng = None if self.robot_seed is None else np.random.default_rng(self.robot_seed)
        self.game.reset(rng, poses, np.array([0.0, 0.0]), variation_rng=variation_rng)
        self.agents = self.possible_agents[:]
        self.steps = 0
        self._actions.fill(0.0)
        truth = self.game.world
        self._prev_ball_x = float(truth.ball_position[0])
        self._prev_near = self._nearest_to_ball()
        if self._robot_terms is not None:
            self._robot_terms.reset(truth)
        observations = self._observe()
        infos = self._infos()
        if self.render_mode == "human":
            self.render()
        return observations, infos

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        validate_actions(actions, self.agents, self._actions)
        game = self.game
        event = game.step(self._actions)
        self.steps += 1
        team_reward = self._team_rewards(event)
        goal = event in (GOAL_BLUE, GOAL_YELLOW)
        terminated = goal and self.end_on_goal
        truncated = (not terminated) and (
            game.time_up() or (self.max_cycles is not None and self.steps >= self.max_cycles)
        )
        observations = self._observe()
        infos = self._infos()
        m = self.config.n_per_team
        names = self.agents
        rb, ry = float(team_reward[0]), float(team_reward[1])
        rewards = {name: (rb if i < m else ry) for i, name in enumerate(names)}
        if self._robot_terms is not None:
            own = self._robot_terms.step(game.world, moved_by_referee=event != 0)
            for name in names:
                rewards[name] += float(own[self._index[name]])
        terminations = dict.fromkeys(names, terminated)
        truncations = dict.fromkeys(names, truncated)
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    # ------------------------------------------------------------------ pieces
    def _nearest_to_ball(self) -> np.ndarray:
        world, m = self.game.world, self.config.n_per_team
        d = np.hypot(
            world.robot_poses[:, 0] - world.ball_position[0],
            world.robot_poses[:, 1] - world.ball_position[1],
        )
        return np.array([d[:m].min(), d[m:].min()])

    def _team_rewards(self, event: int) -> np.ndarray:
        cfg = self.reward_config
        reward = np.zeros(2)
        if event == GOAL_BLUE:
            reward += (cfg.goal, -cfg.goal)
        elif event == GOAL_YELLOW:
            reward += (-cfg.goal, cfg.goal)
        world = self.game.world
        half = self.config.field.length / 2.0
        ball_x = float(world.ball_position[0])
        moved_by_referee = event != 0
        if cfg.ball_progress and not moved_by_referee:
            progress = (ball_x - self._prev_ball_x) / half
            reward += (cfg.ball_progress * progress, -cfg.ball_progress * progress)
        self._prev_ball_x = ball_x
        if cfg.ball_approach:
            near = self._nearest_to_ball()
            if not moved_by_referee:
                reward += cfg.ball_approach * (self._prev_near - near) / half
            self._prev_near = near
        if cfg.energy:
            m = self.config.n_per_team
            wheel = np.abs(world.wheel_speeds) / self.config.robot.max_wheel_speed
            reward -= cfg.energy * np.array([wheel[:m].mean(), wheel[m:].mean()])
        return reward

    def _observe(self) -> dict[str, np.ndarray]:
        game = self.game
        line = game.commands
        obs = self.builder.build_compiled(
            game.vision.delayed().state,
            game.encoder_speeds,
            line.ring,
            line.frame,
            game.time_left_fraction(),
        )
        return {name: obs[self._index[name]] for name in self.agents}

    def _infos(self) -> dict[str, dict]:
        game, world = self.game, self.game.world
        report = game.vision.delayed()
        delay = self.config.latency.vision_frames
        # New objects every step (a user may keep any of them); the ``game`` dict is one per
        # step, shared by the agents' infos.
        shared = {
            "score": (int(game.referee.score[0]), int(game.referee.score[1])),
            "event": EVENT_NAMES[game.last_event],
            "time_s": game.time_s,
            "vision": {
                "robots": report.robots.copy(),
                "robot_age_frames": report.robot_age.astype(np.int64) + delay,
                "ball": report.ball.copy(),
                "ball_age_frames": int(report.ball_age[0]) + delay,
                "time_s": game.time_s,
            },
            "truth": {
                "robot_poses": world.robot_poses.copy(),
                "robot_velocities": world.robot_velocities.copy(),
                "ball": world.ball_position.copy(),
            },
        }
        # Each robot's rows: views of this step's new arrays (``list`` splits them at once).
        wheel_speeds = list(game.encoder_speeds.copy())
        ticks = list(world.encoder_ticks.copy())
        flight = game.commands_in_flight()
        m = self.config.n_per_team
        infos = {}
        for name in self.agents:
            i = self._index[name]
            infos[name] = {
                "team": "blue" if i < m else "yellow",
                "index": i % m,
                "game": shared,
                "encoders": {"wheel_speeds": wheel_speeds[i], "ticks": ticks[i]},
                "commands_in_flight": flight[i],
            }
        return infos

    def state(self) -> np.ndarray:
        """The true world state (robot poses and velocities, ball), for centralised critics."""
        world = self.game.world
        return np.concatenate(
            [
                world.robot_poses.ravel(),
                world.robot_velocities.ravel(),
                world.ball_position,
                world.ball_velocity,
            ]
        ).astype(np.float32)

    # ------------------------------------------------------------------ render
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        from mavsoccer.envs.soccer.render import FieldRenderer, HumanWindow

        if self.renderer is None:
            self.renderer = FieldRenderer(
                self.config.field,
                self.config.robot.radius,
                self.config.n_per_team,
                self.render_pixels_per_m,
            )
        game, world = self.game, self.game.world
        report = game.vision.delayed()
        frame = self.renderer.draw(
            world.robot_poses,
            world.ball_position,
            (int(game.referee.score[0]), int(game.referee.score[1])),
            game.time_s,
            reported_robots=report.robots,
            reported_ball=report.ball,
        )
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            self._window = HumanWindow(self.metadata["render_fps"])
        self._window.show(frame)
        return None

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
        if not self._closed:
            self._closed = True
            self.game.close()
