"""Hybrid agents: a learned residual on a hand-built agent's action, or a schedule of its gains.

A residual policy (Johannink et al. 2019, "Residual Reinforcement Learning for Robot Control",
ICRA; Silver et al. 2018, "Residual Policy Learning") keeps what a hand-built controller already
does well and learns only a bounded correction::

    env action = clip(base action + scale * policy action, action space)

or, for a planar velocity command (``ResidualSpec.planar="rotate"``), the base's (vx, vy)
turned by ``scale[0] * r[0]`` radians and stretched by ``1 + scale[1] * r[1]``, and the rest added
as above: a correction of the direction that is the same at every speed, as slip drift is.
``planar="stretch"`` turns and stretches (vx, vy) the same way and multiplies each further
component by ``1 + scale[i] * r[i]``: a zero base command stays zero, so the hybrid stops where
its base does.

and it sees the env's observation with the base action appended, so that it knows what it
corrects. With a zero policy output the hybrid plays exactly as its base, so training starts
from the baseline's score (SB3's policies start near zero: their action layer is initialised
with gain 0.01).

A gain-scheduling hybrid (``ResidualSpec.acts_on="gains"``) acts on the base controller's gains
instead of its action: each policy output ``r_i`` multiplies one group of the base's gains by
``2 ** (scale[i] * r_i)``, and the base computes the command from its own prediction with those
gains. The policy then sees the env's observation and the base's ``schedule_features()`` (for
the odometry go-to controller, the target as seen from the predicted pose), not a base action:
it chooses how the controller closes in, and the controller's laws (the braking profile, the
speed cap) keep holding. A zero output is the base with its own gains.

A run residual (``ResidualSpec.decides="run"``) is chosen once, from the episode's first
observation, and held for the whole episode: for OmniDrive, whose commanded direction and speed
are fixed for the run and whose Kohonen map drives open loop, the correction the map misses is a
fixed function of the run's task, so the decision is a contextual bandit (one observation, one
action, the episode's return) rather than a per-frame control problem. Gains can be chosen per
run too: the base controller's tuning for this run's scene. Training then sees one step per
episode (``ResidualWrapper`` plays the whole run inside its ``step``), and the return it
learns from is undiscounted over the run.

One ``ResidualCore`` turns observations and actions in both places that need it: the training
wrapper (``ResidualWrapper``, a ``gymnasium.Wrapper`` that RL Zoo3 or SB3 can train through)
and the leaderboard player (``ResidualAgent``), so the two cannot drift apart. The base agent
acts on the env's own observation and info, exactly as it does alone; it is called once per
step, on the step's observation.

Training may add shaping to the env's reward (``ResidualSpec.shaping``); the leaderboard scores
the env's metrics only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mavsoccer.envs import MAV_WAYPOINT, OMNI_DRIVE, OMNI_GOTO, OMNI_NAVIGATE

__all__ = [
    "HYBRIDS",
    "hybrid_spec",
    "hybrid_wrapper",
    "DriveDriftShaping",
    "GoToSettleShaping",
    "NavigateCollisionShaping",
    "ResidualAgent",
    "ResidualCore",
    "ResidualSpec",
    "ResidualWrapper",
    "mav_cross_track_shaping",
]


PLANAR_MODES = ("add", "rotate", "stretch")
ACTS_ON = ("action", "gains")
DECIDES = ("frame", "run")


@dataclass(frozen=True)
class ResidualSpec:
    """A hybrid: which baseline it corrects, by how much at most, and its training shaping.

    ``scale`` is the largest correction per action dimension, in the env's action units (a
    residual of 1 moves the action by ``scale``); with ``planar="rotate"`` its first two are
    the largest turn (rad) and relative stretch of the base's (vx, vy) instead, and with
    ``planar="stretch"`` every further one is a largest relative stretch too. ``shaping``
    names a reward term added during training only (``_SHAPING``: a factory, called at every
    reset, of a function of the unwrapped env and the step's info). ``acts_on="gains"``: the
    residual scales the base's gain groups instead (the module docstring); ``scale`` is then
    each group's largest multiplier as a power of two, and ``planar`` is unused.
    ``decides="run"``: the residual (or the gain multipliers) is chosen on the episode's first
    observation and held to its end (the module docstring). ``base_kwargs``: (name, value)
    pairs passed to the base agent's constructor, so that a hybrid keeps the base it was
    trained on when that baseline's defaults change.
    """

    name: str
    env_id: str
    base: str
    scale: tuple[float, ...]
    shaping: str | None = None
    shaping_weight: float = 0.0
    description: str = ""
    planar: str = "add"
    acts_on: str = "action"
    decides: str = "frame"
    base_kwargs: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.planar not in PLANAR_MODES:
            raise ValueError(f"{self.name}: planar must be one of {PLANAR_MODES}, "
                             f"got {self.planar!r}")
        if self.acts_on not in ACTS_ON:
            raise ValueError(f"{self.name}: acts_on must be one of {ACTS_ON}, "
                             f"got {self.acts_on!r}")
        if self.decides not in DECIDES:
            raise ValueError(f"{self.name}: decides must be one of {DECIDES}, "
                             f"got {self.decides!r}")

    @property
    def per_run(self) -> bool:
        return self.decides == "run"

    def built_on(self, algo: str) -> str:
        base = self.base
        if self.base_kwargs:  # a base other than the baseline's defaults says which
            base += " with " + ", ".join(f"{key}={value!r}" for key, value in self.base_kwargs)
        if self.acts_on == "gains":
            return f"{algo} {'gains per run' if self.per_run else 'gain schedule'} on {base}"
        if self.per_run:
            return f"{algo} residual per run on {base}"
        return f"{algo} residual on {base}"


def mav_cross_track_shaping(env: Any, info: dict[str, Any]) -> float:
    """Minus the true horizontal distance to the active leg, per 100 m (one agent step).

    The leaderboard's MAVWaypoint metric is the mean of this distance over the flight, so the
    shaping pays for what is scored; the env's own reward pays for progress along the mission.
    Training reads the truth here as a privileged reward signal; the policy never sees it.
    """
    from mavsoccer.envs.mav.mission import segment_distance

    mission = info["mission"]
    path = np.vstack([np.asarray(mission["start"], dtype=float)[None, :],
                      np.asarray(mission["waypoints"], dtype=float)])
    active = min(int(mission["active_index"]), len(path) - 2)
    truth = info["truth"]
    return -segment_distance(truth["pn"], truth["pe"], path[active], path[active + 1]) / 100.0


class DriveDriftShaping:
    """OmniDrive's ``drift_deg`` as a reward: minus each counted frame's drift angle (rad) / N.

    The leaderboard's ``drift_deg`` is the mean of the angle between the commanded direction and
    the frame's true motion over the frames in which the robot moved at least a quarter of the
    commanded step (the env's ``_errors``); this pays exactly those angles, so an episode's sum
    is minus its mean drift in radians times the fraction of frames counted. The env's own
    reward weighs drift by the displacement and adds the speed and heading errors, which at the
    Kohonen map's half a degree outweigh the drift that is scored. A new instance per episode.
    """

    def __init__(self) -> None:
        self._counted = 0

    def __call__(self, env: Any, info: dict[str, Any]) -> float:
        errors = env._errors
        new = errors[self._counted:]
        self._counted = len(errors)
        return -float(sum(new)) / env.max_steps


class GoToSettleShaping:
    """OmniGoTo's settle time and overshoot as a reward (one episode; a new one per reset).

    Per frame: minus ``time_weight`` while the robot is outside the target tolerance (the
    leaderboard's ``settle_time_s`` is when it entered the tolerance for good), and minus
    ``overshoot_weight`` per metre by which the episode's overshoot past the target grew (its
    ``overshoot_m``). The env's own reward pays for closing the distance; with 240 frames and a
    settle near 1.6 s the time term is worth about as much as the whole approach.
    """

    def __init__(self, time_weight: float = 1.0 / 60.0, overshoot_weight: float = 10.0) -> None:
        self.time_weight = time_weight
        self.overshoot_weight = overshoot_weight
        self._overshoot = 0.0

    def __call__(self, env: Any, info: dict[str, Any]) -> float:
        overshoot = float(env._overshoot)
        grew, self._overshoot = max(overshoot - self._overshoot, 0.0), overshoot
        outside = env._inside == 0
        return -self.time_weight * outside - self.overshoot_weight * grew


class NavigateCollisionShaping:
    """OmniNavigate's collisions as a reward: minus ``weight`` for every new contact.

    The env already charges 0.1 a contact (``collision_penalty``); this makes a contact cost
    about as much as the whole run's progress, so that dodging pays even at the price of a
    detour. With ``near_weight`` it also charges, every frame, ``near_weight x (1 - gap /
    near_gap_m)`` for each moving robot whose hull is within ``near_gap_m`` of ours (the true
    gap, a privileged training signal): a dense warning before the rare contact. A new instance
    per episode.
    """

    def __init__(self, weight: float = 1.0, near_weight: float = 0.0,
                 near_gap_m: float = 0.2) -> None:
        self.weight = weight
        self.near_weight, self.near_gap_m = near_weight, near_gap_m
        self._count = 0

    def __call__(self, env: Any, info: dict[str, Any]) -> float:
        count = int(env._collisions)
        new, self._count = count - self._count, count
        term = -self.weight * new
        if self.near_weight and env.n_active > 1:
            poses = env.game.world.robot_poses
            offsets = poses[1:env.n_active, 0:2] - poses[0, 0:2]
            gaps = np.hypot(offsets[:, 0], offsets[:, 1]) - 2.0 * env.config.robot.radius
            closeness = np.clip(1.0 - gaps / self.near_gap_m, 0.0, 1.0)
            term -= self.near_weight * float(closeness.sum())
        return term


_SHAPING: dict[str, Callable[[], Callable[[Any, dict[str, Any]], float]]] = {
    "mav_cross_track": lambda: mav_cross_track_shaping,
    "drive_drift": DriveDriftShaping,
    "goto_settle": GoToSettleShaping,
    "navigate_collisions": NavigateCollisionShaping,
    "navigate_near": lambda: NavigateCollisionShaping(near_weight=0.1),
}

MAV = MAV_WAYPOINT
# The Kohonen map residual_som was trained on: the chord calibration and a neighbourhood held
# at 0.5 (the som baseline's defaults until they changed to the steady calibration and a
# shrinking neighbourhood, baselines/som.py); its residual corrects that map's drift.
# (run_residual_som was retrained on the current defaults.)
SOM_TRAINED_ON = (("measure", "circle"), ("shrink_neighbourhood", False))

HYBRIDS: dict[str, ResidualSpec] = {
    spec.name: spec
    for spec in (
        # Attitude mode: corrections of at most 15 deg roll, 5 deg pitch and 2.1 m/s airspeed on
        # the guidance law's commands (a residual of 1 is 1/3, 1/5 and 0.3 of the full range).
        ResidualSpec("residual_guidance", MAV, "guidance", (1.0 / 3.0, 0.2, 0.3),
                     shaping="mav_cross_track", shaping_weight=1.0,
                     description="PPO residual on the guidance law's roll/pitch/airspeed"),
        # The Kohonen map's open-loop wheel command, corrected by at most 0.06 m/s per body
        # axis (a residual of 1 is 0.02 of the 3 m/s range) and 0.12 rad/s. On robot 0 the map
        # drives open loop, so its drift is a fixed function of the commanded direction and
        # speed (the same to 0.01 deg over 8 episode seeds): a steady 0.57 deg on average (up
        # to 2.4 deg), after a start transient of 1-2 deg over frames 3-9 (40 validation runs;
        # the circle calibration aims through the start, so its steady direction is off); 2 deg
        # at 1.2 m/s is 0.04 m/s sideways. Trained on the scored drift angle (DriveDriftShaping,
        # weight 10) beside the env's reward. The other recipes tried (a turning residual,
        # planar "rotate"; gSDE exploration) are in ppo_hybrids.yml. All of this is the map it
        # was trained on, which it keeps (SOM_TRAINED_ON): som's calibration and training have
        # changed since.
        ResidualSpec("residual_som", OMNI_DRIVE, "som", (0.02, 0.02, 0.02),
                     shaping="drive_drift", shaping_weight=10.0, base_kwargs=SOM_TRAINED_ON,
                     description="PPO residual on the Kohonen map's slip-compensated command"),
        # The same correction of the map's (vx, vy), at most 0.09 m/s per axis, chosen once
        # per run from the run's first observation (its commanded direction and speed) and
        # held: the map drives open loop, so the drift it leaves is a fixed function of the
        # run's task, and the policy learns that function (a contextual bandit) instead of a
        # per-frame correction whose exploration noise the robot's inertia averages away. On
        # 12 validation runs (3000-3011) the best constant (vx, vy) correction, found by a
        # simplex search on each run's drift, cuts the map's 0.35 deg to 0.07 deg: the room
        # there is (0.59 to 0.07 deg on the previous map, the chord calibration with a held
        # neighbourhood). The turn is left to the map (zero scale). Trained with SAC on the
        # current map (sac_hybrids.yml).
        ResidualSpec("run_residual_som", OMNI_DRIVE, "som", (0.03, 0.03, 0.0),
                     shaping="drive_drift", shaping_weight=10.0, decides="run",
                     description="SAC residual on the Kohonen map's command, chosen per run"),
        # The odometry-predicted go-to controller (Pruter et al. 2007, Sect. 4.1), its velocity
        # command turned by at most 0.15 rad and stretched by 0.4-1.6x, its omega by 0.5-1.5x
        # (planar "stretch"): room to drive faster than the controller's 1.5 m/s cap and to
        # brake later or harder than its 2.5 m/s^2 profile, while a zero command stays zero, so
        # the hybrid stops where the controller does; shaped by settle time and overshoot
        # (GoToSettleShaping). Tried: an additive correction of at most 0.6 m/s per axis and
        # 0.6 rad/s settled no sooner and ended farther from the target (ppo_hybrids.yml).
        ResidualSpec("residual_odometry", OMNI_GOTO, "odometry_goto", (0.15, 0.6, 0.5),
                     shaping="goto_settle", shaping_weight=1.0, planar="stretch",
                     description="PPO residual on the odometry-predicted go-to controller"),
        # The same controller with the policy choosing, every frame, its position gain (x 1/2.8
        # to 2.8), braking deceleration (x 1/2 to 2) and heading gain and rate limit (x 1/2 to
        # 2) from the target as seen from the predicted pose: the controller's laws still hold
        # (the speed never exceeds what the chosen deceleration can stop from), the policy
        # picks how briskly it closes in. On 30 validation seeds a constant position gain of 6
        # settles 0.14 s sooner than the controller's 3 but overshoots 1.2 cm on average (up to
        # 9.7 cm); with a braking deceleration of 1.5 as well, 0.10 s sooner without overshoot.
        # Shaped by settle time and overshoot, 6x the residual's weight (0.1 a frame outside
        # the tolerance, 60 a metre of overshoot).
        ResidualSpec("gains_odometry", OMNI_GOTO, "odometry_goto", (1.5, 1.0, 1.0),
                     shaping="goto_settle", shaping_weight=6.0, acts_on="gains",
                     description="PPO gain schedule of the odometry-predicted go-to controller"),
        # The GA planner's way-point follower (Pruter et al. 2007, Sect. 5), corrected by at
        # most 0.6 m/s per body axis (a sidestep) and 0.3 rad/s; contacts cost 1 each in
        # training (NavigateCollisionShaping), the planner already reaches every goal.
        ResidualSpec("residual_ga", OMNI_NAVIGATE, "ga_navigate", (0.2, 0.2, 0.05),
                     shaping="navigate_collisions", shaping_weight=1.0,
                     description="PPO residual on the genetic-algorithm path planner"),
        # The GA planner's agent with the policy choosing, every frame, its cruise speed (x 1/2
        # to 2, at most the robot's top speed), the clearance the planner keeps around each
        # obstacle (x 1/1.4 to 1.4 of 0.30 m) and how far ahead it places the obstacles' second
        # discs (x 1/2 to 2 of 0.4 s), from the goal and the two nearest obstacles as seen from
        # the predicted pose. On 100 validation seeds a constant 0.42 m clearance at 1.0 m/s
        # collides 0.06 times an episode against the planner's 0.39, but takes 5.9 s against
        # 4.2 s; a schedule can slow down only near an obstacle. Contacts cost 5 each and
        # coming within 0.2 m 0.5 a frame at most (NavigateCollisionShaping, "navigate_near");
        # on contacts alone (1 or 5 each) two seeds learned to drive faster instead (4.0-4.1 s)
        # and collided as often as the planner (ppo_gains.yml).
        ResidualSpec("gains_ga", OMNI_NAVIGATE, "ga_navigate", (1.0, 0.5, 1.0),
                     shaping="navigate_near", shaping_weight=5.0, acts_on="gains",
                     description="PPO gain schedule of the genetic-algorithm path planner"),
        # The same three gains chosen once per run, from the run's first observation (the
        # goal and where the obstacles start) and held: the return a run residual learns from
        # is undiscounted, so it is paid for reaching the goal and charged 5 a contact, and it
        # is not paid for hurrying, which the per-frame schedules above learned instead.
        ResidualSpec("run_gains_ga", OMNI_NAVIGATE, "ga_navigate", (1.0, 0.5, 1.0),
                     shaping="navigate_collisions", shaping_weight=5.0, acts_on="gains",
                     decides="run",
                     description="SAC choice of the genetic-algorithm planner's gains per run"),
    )
}


def hybrid_spec(name: str) -> Any:
    """The spec of hybrid ``name``: a ``ResidualSpec`` here, or a skill team's
    (``skill_team.SKILL_TEAMS``: a policy choosing each robot's skill). Unknown: ValueError."""
    from mavsoccer.agents.skill_team import SKILL_TEAMS

    if name in HYBRIDS:
        return HYBRIDS[name]
    if name in SKILL_TEAMS:
        return SKILL_TEAMS[name]
    known = ", ".join(sorted([*HYBRIDS, *SKILL_TEAMS]))
    raise ValueError(f"unknown hybrid {name!r}; known: {known}")


def hybrid_wrapper(name: str) -> Callable[[gym.Env], gym.Env]:
    """The training wrapper of hybrid ``name`` (what RL Zoo3 gets as its ``env_wrapper``)."""
    from functools import partial

    from mavsoccer.agents.skill_team import SKILL_TEAMS, SkillTeamWrapper

    hybrid_spec(name)
    return partial(SkillTeamWrapper if name in SKILL_TEAMS else ResidualWrapper, name=name)


class ResidualCore:
    """Observation and action maps of a residual hybrid around one base agent."""

    def __init__(self, env: gym.Env, spec: ResidualSpec, base_agent: Any | None = None) -> None:
        from mavsoccer.baselines import make_agent

        space = env.action_space
        if not isinstance(space, spaces.Box) or len(space.shape) != 1:
            raise ValueError(f"residual hybrids need a flat Box action space, got {space}")
        obs_space = env.observation_space
        if not isinstance(obs_space, spaces.Box) or len(obs_space.shape) != 1:
            raise ValueError(f"residual hybrids need a flat Box observation, got {obs_space}")
        self.spec = spec
        self.base = (base_agent if base_agent is not None
                     else make_agent(spec.base, env, **dict(spec.base_kwargs)))
        self.low = space.low.astype(np.float64)
        self.high = space.high.astype(np.float64)
        self.scale = np.asarray(spec.scale, dtype=np.float64)
        self.schedules_gains = spec.acts_on == "gains"
        if self.schedules_gains:
            groups = getattr(self.base, "gain_groups", None)
            if groups is None:
                raise ValueError(f"{spec.name}: base {spec.base!r} has no gains to schedule")
            if len(spec.scale) != len(groups):
                raise ValueError(f"{spec.name}: scale has {len(spec.scale)} entries, the base "
                                 f"has {len(groups)} gain groups")
            n_out = len(groups)
            extra_low = np.full(self.base.n_schedule_features, -2.0)
            extra_high = -extra_low
        else:
            if len(spec.scale) != space.shape[0]:
                raise ValueError(f"{spec.name}: scale has {len(spec.scale)} entries, the "
                                 f"env's action has {space.shape[0]}")
            n_out = space.shape[0]
            extra_low, extra_high = self.low, self.high
        self.observation_space = spaces.Box(
            low=np.concatenate([obs_space.low, extra_low]).astype(np.float32),
            high=np.concatenate([obs_space.high, extra_high]).astype(np.float32),
            shape=(obs_space.shape[0] + extra_low.shape[0],), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n_out,), dtype=np.float32)
        self._base_action = np.zeros(space.shape[0])

    def reset(self, seed: int | None = None) -> None:
        self.base.reset(seed=seed)

    def observe(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The policy's observation; asks the base agent for this step's action (or, when
        scheduling gains, for its prediction)."""
        if self.schedules_gains:
            self.base.observe(info)
            return np.concatenate([np.asarray(observation, dtype=np.float32),
                                   self.base.schedule_features().astype(np.float32)])
        base = np.asarray(self.base.act(observation, info), dtype=np.float64).reshape(-1)
        self._base_action = np.clip(base, self.low, self.high)
        return np.concatenate([np.asarray(observation, dtype=np.float32),
                               self._base_action.astype(np.float32)])

    def action(self, residual: np.ndarray) -> np.ndarray:
        """The env action for the policy's ``residual`` (clipped to [-1, 1] first)."""
        r = np.asarray(residual, dtype=np.float64).reshape(-1)
        if r.shape != self.scale.shape or not np.all(np.isfinite(r)):
            raise ValueError(f"{self.spec.name}: residual must be a finite array of shape "
                             f"{self.scale.shape}, got {np.shape(residual)}")
        r = np.clip(r, -1.0, 1.0)
        if self.schedules_gains:
            multipliers = np.exp2(self.scale * r)
            action = np.asarray(self.base.command(multipliers), dtype=np.float64)
        elif self.spec.planar == "add":
            action = self._base_action + self.scale * r
        else:
            action = self._planar_action(r)
        return np.clip(action, self.low, self.high).astype(np.float32)

    def _planar_action(self, r: np.ndarray) -> np.ndarray:
        """The base's (vx, vy) turned and stretched; the rest added ("rotate") or stretched."""
        if self.spec.planar == "stretch":
            action = self._base_action * (1.0 + self.scale * r)
        else:
            action = self._base_action + self.scale * r
        turn = float(self.scale[0] * r[0])
        stretch = 1.0 + float(self.scale[1] * r[1])
        c, s = math.cos(turn) * stretch, math.sin(turn) * stretch
        vx, vy = float(self._base_action[0]), float(self._base_action[1])
        action[0], action[1] = c * vx - s * vy, s * vx + c * vy
        return action


class ResidualWrapper(gym.Wrapper):
    """The env as a residual policy sees it during training (``HYBRIDS[name]``).

    ``gym.make(spec.env_id, ...)`` wrapped in this is what RL Zoo3's ``env_wrapper`` or SB3's
    ``make_vec_env(wrapper_class=...)`` train on. For a run residual (``decides="run"``) one
    ``step`` plays the env's whole episode and terminates: an episode of one step.
    """

    def __init__(self, env: gym.Env, name: str = "residual_guidance",
                 shaping: bool = True) -> None:
        super().__init__(env)
        if name not in HYBRIDS:
            raise ValueError(f"unknown hybrid {name!r}; known: {', '.join(sorted(HYBRIDS))}")
        self.spec_ = spec = HYBRIDS[name]
        self.core = ResidualCore(env, spec)
        self.observation_space = self.core.observation_space
        self.action_space = self.core.action_space
        self._make_shaping = _SHAPING[spec.shaping] if (shaping and spec.shaping) else None
        self._shaping = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.core.reset(seed=seed)
        self._shaping = self._make_shaping() if self._make_shaping is not None else None
        return self.core.observe(obs, info), info

    def step(self, action: np.ndarray):
        if self.spec_.per_run:
            return self._play_run(action)
        obs, reward, terminated, truncated, info = self.env.step(self.core.action(action))
        return self.core.observe(obs, info), self._shaped(reward, info), terminated, truncated, info

    def _shaped(self, reward: float, info: dict[str, Any]) -> float:
        if self._shaping is not None:
            term = self.spec_.shaping_weight * self._shaping(self.env.unwrapped, info)
            if math.isfinite(term):
                return float(reward) + term
        return reward

    def _play_run(self, action: np.ndarray):
        """A run residual's one step: ``action`` held over the env's whole episode; the reward
        is the episode's (shaped) return, the info its last step's."""
        total = 0.0
        while True:
            obs, reward, terminated, truncated, info = self.env.step(self.core.action(action))
            total += float(self._shaped(reward, info))
            if terminated or truncated:
                break
            self.core.observe(obs, info)
        # Every consequence of the decision is in ``total``: the one-step episode terminates
        # even where the env's own episode was cut by its time limit, so that nothing is
        # bootstrapped past it.
        return self.core.observe(obs, info), total, True, False, info


class ResidualAgent:
    """A trained residual policy on its base agent, as a leaderboard player (``base_agent``:
    an already built base instead of the spec's default one)."""

    def __init__(self, env: gym.Env, name: str, policy_act: Callable[[np.ndarray], np.ndarray],
                 base_agent: Any | None = None):
        if name not in HYBRIDS:
            raise ValueError(f"unknown hybrid {name!r}; known: {', '.join(sorted(HYBRIDS))}")
        self.core = ResidualCore(env, HYBRIDS[name], base_agent)
        self._policy_act = policy_act
        self._held: np.ndarray | None = None

    def reset(self, seed: int | None = None) -> None:
        self.core.reset(seed=seed)
        self._held = None

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        # The base acts every frame (``observe`` asks it), also while a run's choice is held.
        policy_observation = self.core.observe(observation, info)
        if self._held is not None:
            return self.core.action(self._held)
        residual = self._policy_act(policy_observation)
        if self.core.spec.per_run:
            self._held = np.array(residual, dtype=np.float64)
        return self.core.action(residual)
