"""Per-robot reward terms of the 5v5 parallel env: each robot's own credit beside the team's.

The team terms of ``parallel.RewardConfig`` (goals, ball progress, the team's nearest approach)
pay all robots of a team the same, so no robot can tell what its own actions did. These terms
pay each robot for its own doing (``RewardConfig`` fields, all off by default, so a config
without them means what it meant before):

- ``own_approach``: robot i gets weight x the decrease of its own true distance to the ball
  this frame, in field half-lengths;
- ``ball_credit``: weight x the ball's true progress this frame towards i's opponent goal, in
  field half-lengths (signed: back towards its own goal costs), while i is the ball's last
  toucher;
- ``spacing``: -weight x max(0, 1 - d / ``spacing_m``) every frame, d the distance from i to its
  nearest team-mate.

The last toucher is the robot (or robots) touching the ball at the end of a frame
(``SoccerWorld.ball_contacts``) or whose kicker fired in it (charged at the frame's start, not
at its end; kicks are detected this way because a kicked ball leaves the kicker within the
frame); it keeps the credit until another robot touches the ball or the referee moves it
(goal, ball out, kick-off), so a kick is paid for the whole flight it causes. Frames on which
the referee moved the ball pay no ``own_approach`` or ``ball_credit`` (the jump is not a
robot's doing), as the team's ``ball_progress`` does. These terms are not zero-sum.

The credit-per-robot design follows the diagnosis of issue 11 (a robot's own approach to the
ball correlated negatively with the team-shared reward it received).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["RobotRewardTerms", "approach_terms", "ball_credit_terms", "spacing_terms"]


def approach_terms(previous: np.ndarray, current: np.ndarray, half_length: float) -> np.ndarray:
    """(n,) decrease of each robot's distance to the ball, in field half-lengths."""
    return (np.asarray(previous, float) - np.asarray(current, float)) / half_length


def ball_credit_terms(owners: np.ndarray, ball_dx: float, n_per_team: int,
                      half_length: float) -> np.ndarray:
    """(2 m,) the ball's progress ``ball_dx`` (world x, m) towards each owner's opponent goal,
    in half-lengths; zero for robots that are not owners. Blue attacks +x, yellow -x."""
    out = np.zeros(2 * n_per_team)
    owners = np.asarray(owners, dtype=np.int64)
    if owners.size:
        sign = np.where(owners < n_per_team, 1.0, -1.0)
        out[owners] = sign * ball_dx / half_length
    return out


def spacing_terms(positions: np.ndarray, n_per_team: int, spacing_m: float) -> np.ndarray:
    """(2 m,) -max(0, 1 - d / spacing_m), d each robot's distance to its nearest team-mate."""
    if spacing_m <= 0:
        raise ValueError(f"spacing_m must be > 0, got {spacing_m}")
    xy = np.asarray(positions, dtype=float)[:, :2]
    out = np.zeros(len(xy))
    for team in (slice(0, n_per_team), slice(n_per_team, 2 * n_per_team)):
        team_xy = xy[team]
        if len(team_xy) < 2:
            continue
        d = np.hypot(*(team_xy[:, None, :] - team_xy[None, :, :]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        out[team] = -np.maximum(0.0, 1.0 - d.min(axis=1) / spacing_m)
    return out


class RobotRewardTerms:
    """The per-robot terms of one match (state: last distances, ball x, kickers, owners)."""

    def __init__(self, config: Any, n_per_team: int, half_length: float) -> None:
        if config.spacing and config.spacing_m <= 0:
            raise ValueError(f"spacing_m must be > 0, got {config.spacing_m}")
        self.config = config
        self.m = int(n_per_team)
        self.half = float(half_length)
        self.owners = np.zeros(0, dtype=np.int64)

    @staticmethod
    def wanted(config: Any) -> bool:
        return bool(config.own_approach or config.ball_credit or config.spacing)

    def _distances(self, world: Any) -> np.ndarray:
        poses, ball = world.robot_poses, world.ball_position
        return np.hypot(poses[:, 0] - ball[0], poses[:, 1] - ball[1])

    def reset(self, world: Any) -> None:
        """Start of a match (or after the ball or robots were placed by hand)."""
        self._distance = self._distances(world)
        self._ball_x = float(world.ball_position[0])
        self._ready = np.array(world.kick_ready, dtype=bool)
        self.owners = np.zeros(0, dtype=np.int64)

    def step(self, world: Any, moved_by_referee: bool) -> np.ndarray:
        """(2 m,) this frame's per-robot terms, weighted; call once per frame, after it."""
        cfg = self.config
        out = np.zeros(2 * self.m)
        distance = self._distances(world)
        ball_x = float(world.ball_position[0])
        ready = np.array(world.kick_ready, dtype=bool)
        if cfg.ball_credit:
            if moved_by_referee:
                self.owners = np.zeros(0, dtype=np.int64)
            else:
                kicked = np.flatnonzero(self._ready & ~ready)
                touched = np.union1d(np.asarray(world.ball_contacts(), dtype=np.int64), kicked)
                if touched.size:
                    self.owners = touched.astype(np.int64)
                out += cfg.ball_credit * ball_credit_terms(self.owners, ball_x - self._ball_x,
                                                           self.m, self.half)
        if cfg.own_approach and not moved_by_referee:
            out += cfg.own_approach * approach_terms(self._distance, distance, self.half)
        if cfg.spacing:
            out += cfg.spacing * spacing_terms(world.robot_poses, self.m, cfg.spacing_m)
        self._distance, self._ball_x, self._ready = distance, ball_x, ready
        return out
