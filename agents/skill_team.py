"""The hybrid team: a learned policy that chooses each robot's skill at 5 Hz.

The skills are the scripted team's parts (``baselines/team_skills.py``: chase and shoot through
the ball planner, press, keep goal, defend, support a wing, mark an opponent; or the role the
scripted rules give). Every sixth camera frame (30 Hz / 6 = 5 Hz) the policy reads the team's
picture of the game and names one skill per robot; the frames between carry the choice out,
each robot's motion re-planned every frame by the GA planner through the latency, as the
scripted team does. The decision is the options framework's (Sutton, Precup and Singh 1999,
"Between MDPs and semi-MDPs"), with skills that stop after a fixed time.

One ``SkillChooser`` turns observations and actions for both the training wrapper
(``SkillTeamWrapper``, a ``gymnasium.Wrapper`` of ``OmniSoccer5v5-v0`` that RL Zoo3 trains
through) and the leaderboard player (``policy_agent.SkillTeamPlayer``), so they cannot drift apart.

- **observation** ``Box(-2, 2, (44,))``, team frame (attacking +x): the ball's position (per
  half length and half width) and velocity (per 3 m/s); each own robot's predicted position
  and the cos and sin of its heading; each opponent's position and velocity. These are the
  scripted team's own estimates from the camera, through the latency, never the truth.
- **action** ``Box(-1, 1, (5 x 6,))``: a score per robot and skill; each robot takes its
  best-scored skill, ``scripted`` with a head start of ``SCRIPTED_PRIOR``, so that a zero action
  (where PPO's policy starts) plays the scripted team exactly. A spec with ``formations``
  (``skill_formation``) chooses a formation instead, ``Discrete(K)``: the chosen one of the K
  names every robot's skill at once (formation 0 is the scripted team's own rules; PPO's
  categorical policy starts with every formation equally likely).
- **reward**: the game's goals (+1 scored, -1 conceded) over the decision's six frames, plus in
  training only ``ball_progress`` x the ball's advance towards the opponent goal (m).
- **episode**: one match (``match_seconds`` of the config's ``env_kwargs``) against the spec's
  ``opponent``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mavsoccer.baselines.scripted_team import TeamScene
from mavsoccer.baselines.team_skills import SKILLS, SkillTeamAgent
from mavsoccer.envs import OMNI_SOCCER_5V5

__all__ = ["FORMATIONS", "FRAMES_PER_DECISION", "SCRIPTED_PRIOR", "SKILL_TEAMS", "SkillChooser",
           "SkillTeamSpec", "SkillTeamWrapper"]

FRAMES_PER_DECISION = 6  # 30 Hz camera frames per choice: 5 Hz
# Head start of the ``scripted`` skill's score. PPO's Gaussian starts at mean 0 with standard
# deviation exp(log_std_init): with the config's -1.0 (0.37) a robot explores another skill
# about a third of the time, and the deterministic policy starts as the scripted team.
SCRIPTED_PRIOR = 0.5
BALL_SPEED_SCALE = 3.0  # m/s
N_FEATURES = 4 + 5 * 4 + 5 * 4


@dataclass(frozen=True)
class SkillTeamSpec:
    """A skill-choosing hybrid: on which team's machinery, against which training opponent,
    with which training-only shaping."""

    name: str
    env_id: str
    base: str
    opponent: str = "scripted_team"
    ball_progress: float = 0.0  # training reward per metre of ball advance
    eval_freq: int = 6000  # validation every this many decisions (summed over the envs)
    eval_episodes: int = 4  # matches against ``opponent`` on the validation seeds
    description: str = ""
    # Team-level choice: each formation names every robot's skill (SKILLS names, goalkeeper
    # first); empty: a score per robot and skill.
    formations: tuple[tuple[str, ...], ...] = ()

    def __post_init__(self) -> None:
        for formation in self.formations:
            if len(formation) != 5 or not set(formation) <= set(SKILLS):
                raise ValueError(f"{self.name}: a formation names 5 of {SKILLS}, "
                                 f"got {formation}")

    def built_on(self, algo: str) -> str:
        kind = "formation" if self.formations else "skill"
        return f"{algo} {kind} choice over {self.base}"


# Formations of skill_formation, goalkeeper first. Played as fixed teams against scripted_team
# (12 matches, 6 a side, seeds from 3,000,000; this stop's sweep): one or two extra pressers
# (``chase``) gained +0.67 to +0.92 goals a match, markers -0.25 to -0.08.
FORMATIONS: tuple[tuple[str, ...], ...] = (
    ("scripted",) * 5,
    ("scripted", "scripted", "scripted", "scripted", "chase"),
    ("scripted", "scripted", "scripted", "chase", "chase"),
    ("keep", "scripted", "chase", "chase", "support"),
    ("scripted", "scripted", "defend", "support", "chase"),
    ("keep", "chase", "chase", "chase", "chase"),
    ("scripted", "scripted", "scripted", "mark", "mark"),
    ("scripted", "scripted", "defend", "defend", "scripted"),
)


SKILL_TEAMS: dict[str, SkillTeamSpec] = {
    spec.name: spec
    for spec in (
        SkillTeamSpec("skill_team", OMNI_SOCCER_5V5, "scripted_team", "scripted_team",
                      ball_progress=0.05,
                      description="PPO choosing each robot's scripted skill at 5 Hz"),
        # A categorical choice: every formation starts equally likely, so that PPO's first
        # matches try them all.
        SkillTeamSpec("skill_formation", OMNI_SOCCER_5V5, "scripted_team", "scripted_team",
                      ball_progress=0.05, formations=FORMATIONS,
                      description="PPO choosing the team's formation of scripted skills at "
                                  "5 Hz"),
    )
}


class SkillChooser:
    """Features of a ``TeamScene`` and skills from an action, for a team of ``m`` robots."""

    def __init__(self, agent: SkillTeamAgent, spec: SkillTeamSpec | None = None) -> None:
        self.agent = agent
        self.m = agent.m
        if self.m != 5:
            raise ValueError(f"the skill team plays 5 a side, this game has {self.m}")
        spec = spec if spec is not None else SKILL_TEAMS["skill_team"]
        self.formations = np.array([[SKILLS.index(s) for s in f] for f in spec.formations],
                                   dtype=int).reshape(len(spec.formations), self.m)
        self.scale = np.array([agent.field.length / 2, agent.field.width / 2])
        self.observation_space = spaces.Box(-2.0, 2.0, (N_FEATURES,), np.float32)
        if len(self.formations):
            self.action_space: spaces.Space = spaces.Discrete(len(self.formations))
        else:
            self.action_space = spaces.Box(-1.0, 1.0, (self.m * len(SKILLS),), np.float32)

    def features(self, scene: TeamScene) -> np.ndarray:
        poses = scene.poses
        parts = [scene.ball / self.scale, scene.ball_vel / BALL_SPEED_SCALE,
                 (poses[:, 0:2] / self.scale).ravel(), np.cos(poses[:, 2]), np.sin(poses[:, 2]),
                 (scene.opponents / self.scale).ravel(),
                 (scene.opponent_vel / BALL_SPEED_SCALE).ravel()]
        out = np.concatenate(parts).astype(np.float32)
        return np.clip(np.nan_to_num(out, nan=0.0), -2.0, 2.0)

    def skills(self, action: np.ndarray | int) -> np.ndarray:
        if len(self.formations):
            choice = np.asarray(action, dtype=float).reshape(-1)
            if choice.size != 1 or not (0 <= choice[0] < len(self.formations)) or (
                    choice[0] != np.floor(choice[0])):  # NaN fails the range test
                raise ValueError(f"a formation is one of 0..{len(self.formations) - 1}, "
                                 f"got {action!r}")
            return self.formations[int(choice[0])].copy()
        scores = np.array(action, dtype=float).reshape(self.m, len(SKILLS))
        if not np.all(np.isfinite(scores)):
            raise ValueError("the skill scores are not finite")
        scores[:, 0] += SCRIPTED_PRIOR
        return np.argmax(scores, axis=1)


class SkillTeamWrapper(gym.Wrapper):
    """``OmniSoccer5v5-v0`` as the skill-choosing decision process (see the module table).

    The wrapped env's opponent is replaced by the spec's (a registered team agent built on this
    env); its ``team`` kwarg says which side the hybrid plays."""

    def __init__(self, env: gym.Env, name: str = "skill_team", shaping: bool = True) -> None:
        from mavsoccer.baselines import make_agent
        from mavsoccer.baselines.base import AsOpponent

        super().__init__(env)
        if name not in SKILL_TEAMS:
            raise ValueError(f"unknown skill team {name!r}; known: {', '.join(SKILL_TEAMS)}")
        self.spec_ = SKILL_TEAMS[name]
        base = env.unwrapped
        base.opponent = AsOpponent(make_agent(self.spec_.opponent, env))
        self.agent = SkillTeamAgent(env)
        self.chooser = SkillChooser(self.agent, self.spec_)
        self.observation_space = self.chooser.observation_space
        self.action_space = self.chooser.action_space
        self.shaping = shaping
        self._obs: Any = None
        self._info: dict[str, Any] = {}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.agent.reset(seed=seed)
        self._obs, self._info = obs, info
        return self.chooser.features(self.agent.perceive(info)), info

    def step(self, action: np.ndarray):
        self.agent.set_skills(self.chooser.skills(action))
        ball_before = self.agent.perceive(self._info).ball[0]
        reward, terminated, truncated = 0.0, False, False
        for _ in range(FRAMES_PER_DECISION):
            act = self.agent.act(self._obs, self._info)
            self._obs, r, terminated, truncated, self._info = self.env.step(act)
            reward += float(r)
            if terminated or truncated:
                break
        scene = self.agent.perceive(self._info)
        if self.shaping and self.spec_.ball_progress:
            reward += self.spec_.ball_progress * float(scene.ball[0] - ball_before)
        return self.chooser.features(scene), reward, terminated, truncated, self._info
