"""Team skills: the scripted team's parts, assignable robot by robot.

``scripted_team`` gives every robot its role by fixed rules (index 0 keeps goal, the field
player that reaches the ball soonest chases it, the others defend or support by index). Here a
caller -- a learned policy at a few hertz (``agents/skill_team.py``) or a fixed list -- names
each robot's *skill* instead, and the scripted team's own machinery carries it out: the GA
path planner, the pose prediction through the latency, the ball planner's shots and the
online slip map (Pruter et al. 2007, Sects. 2, 3 and 5, as ``scripted_team.py`` uses them).

Skills (``SKILLS``):

- ``scripted``: the role the scripted team's rules give the robot;
- ``chase``: play the ball. Of the robots that chase (or are scripted and may), the one that
  reaches the ball soonest attacks it through the ball planner; the others press, 0.5 m behind
  the ball on its line to the own goal;
- ``keep``: on the own goal line at the ball's predicted crossing (keepers side by side);
- ``defend``: on the line from the own goal to the ball, side by side across it;
- ``support``: out on its wing (by index), level with the ball;
- ``mark``: between an opponent (the one nearest the own goal that no team-mate marks yet)
  and the own goal, 0.35 m from it.

With every robot on ``scripted`` the team plays exactly as ``scripted_team`` (tested).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from mavsoccer.baselines.scripted_team import ScriptedTeamAgent, TeamConfig

__all__ = ["SKILLS", "SkillTeamAgent"]

SKILLS = ("scripted", "chase", "keep", "defend", "support", "mark")
SCRIPTED, CHASE, KEEP, DEFEND, SUPPORT, MARK = range(len(SKILLS))
PRESS_BEHIND_M = 0.5  # ours: a second robot ready for the ball that comes back
MARK_DISTANCE_M = 0.35  # ours: just outside two robot radii (0.18 m each) of the opponent
KEEPER_SPACING_M = 0.25  # ours: side by side on the goal line


class SkillTeamAgent(ScriptedTeamAgent):
    """``scripted_team`` whose roles are chosen per robot: ``skills`` (one ``SKILLS`` index per
    robot; default all ``scripted``) is read at every frame and may change between frames."""

    def __init__(self, env: Any, config: TeamConfig | None = None, predictor: str = "odometry",
                 skills: Sequence[int] | None = None) -> None:
        super().__init__(env, config, predictor)
        self.skills = np.zeros(self.m, dtype=np.int64)
        if skills is not None:
            self.set_skills(skills)

    def set_skills(self, skills: Sequence[int]) -> None:
        """Every robot's skill (``SKILLS`` indices, length ``m``)."""
        chosen = np.asarray(skills, dtype=np.int64).reshape(-1)
        if chosen.shape != (self.m,) or chosen.min() < 0 or chosen.max() >= len(SKILLS):
            raise ValueError(f"skills must be {self.m} indices into {SKILLS}, got {list(skills)}")
        self.skills = chosen

    # -- hooks of the scripted team -----------------------------------------------------------
    def _chaser_candidates(self, in_box: bool) -> np.ndarray:
        rules = set(super()._chaser_candidates(in_box).tolist())
        chosen = [i for i in range(self.m)
                  if self.skills[i] == CHASE or (self.skills[i] == SCRIPTED and i in rules)]
        return np.array(chosen) if chosen else super()._chaser_candidates(in_box)

    def _ball_blockers(self) -> list[int]:
        keepers = [i for i in range(self.m) if self.skills[i] == KEEP]
        if self.skills[0] == SCRIPTED:
            keepers += super()._ball_blockers()
        return keepers

    def _roles(self, poses: np.ndarray, opponents: np.ndarray, ball: np.ndarray,
               ball_vel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                              np.ndarray]:
        targets, headings, kicks, dribble, direct = super()._roles(poses, opponents, ball,
                                                                   ball_vel)
        chaser, skills = self._chaser, self.skills
        attacker = chaser if skills[chaser] in (SCRIPTED, CHASE) else -1
        own_goal = np.array([-self.field.length / 2, 0.0])
        groups: dict[int, list[int]] = {s: [] for s in range(1, len(SKILLS))}
        for i in range(self.m):
            if skills[i] != SCRIPTED and i != attacker:
                groups[int(skills[i])].append(i)
        marked: set[int] = set()
        for skill, robots in groups.items():
            for rank, i in enumerate(robots):
                if skill == CHASE:
                    back = own_goal - ball
                    back /= max(float(np.hypot(*back)), 1e-9)
                    targets[i] = ball + back * PRESS_BEHIND_M
                elif skill == KEEP:
                    offset = (rank - (len(robots) - 1) / 2) * KEEPER_SPACING_M
                    targets[i] = self.keeper_spot(ball, ball_vel) + (0.0, offset)
                elif skill == DEFEND:
                    targets[i] = self.defender_spot(ball, rank, len(robots))
                elif skill == SUPPORT:
                    targets[i] = self.support_spot(ball, i)
                else:  # MARK
                    free = [k for k in np.argsort(np.hypot(*(opponents - own_goal).T))
                            if int(k) not in marked]
                    k = int(free[0]) if free else 0
                    marked.add(k)
                    to_goal = own_goal - opponents[k]
                    to_goal /= max(float(np.hypot(*to_goal)), 1e-9)
                    targets[i] = opponents[k] + to_goal * MARK_DISTANCE_M
                kicks[i], dribble[i], direct[i] = 0.0, False, np.nan
                to_ball = ball - poses[i, 0:2]
                headings[i] = float(np.arctan2(to_ball[1], to_ball[0]))
                self.roles[i] = SKILLS[skill] if skill != CHASE else "press"
        self._keep_on_field(targets)
        return targets, headings, kicks, dribble, direct
