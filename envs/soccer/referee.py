"""The referee: goals and score, ball out of the field placed back in, kick-off, time limit.

It watches the simulator's truth (a human referee sees the real ball, not the camera), once per
frame, and tells the game loop what to do; the game loop moves the bodies.

Rules (simplified from the SSL rules, RoboCup-SSL/ssl-rules):

- **Goal**: the whole ball has crossed the goal line between the posts (|y| < goal_width / 2).
  Blue attacks +x, yellow attacks -x. After a goal, both teams take the kick-off formation and the
  team that conceded kicks off (ball on the centre spot).
- **Out**: the whole ball has crossed a touch line, or a goal line outside the posts. The ball is
  placed back ``placement_margin_m`` inside the field near where it left (SSL free kicks are taken
  0.2 m from the lines), at rest, moved towards the centre if a robot stands on that spot.
- **Time**: the match ends after ``match_seconds`` (``None``: never; the env's step limit rules).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mavsoccer.envs.soccer.field import BALL_RADIUS

if TYPE_CHECKING:  # pragma: no cover
    from mavsoccer.envs.soccer.field import FieldGeometry

__all__ = [
    "BALL_RADIUS",
    "NO_EVENT",
    "BALL_OUT",
    "GOAL_BLUE",
    "GOAL_YELLOW",
    "Referee",
    "RefereeConfig",
    "kickoff_poses",
]

NO_EVENT, GOAL_BLUE, GOAL_YELLOW, BALL_OUT = 0, 1, 2, 3
EVENT_NAMES = {
    NO_EVENT: "none",
    GOAL_BLUE: "goal_blue",
    GOAL_YELLOW: "goal_yellow",
    BALL_OUT: "out",
}


@dataclass(frozen=True)
class RefereeConfig:
    """What the referee enforces."""

    match_seconds: float | None = 60.0  # 1800 frames at 30 Hz, the registered 5v5 step limit
    kickoff_after_goal: bool = True
    placement_margin_m: float = 0.2  # SSL rules: free kicks 0.2 m from the field lines
    robot_clearance_m: float = 0.05  # free space between a placed ball and any robot

    def __post_init__(self) -> None:
        if self.match_seconds is not None and not (
            math.isfinite(self.match_seconds) and self.match_seconds > 0
        ):
            raise ValueError(f"match_seconds must be > 0 or None, got {self.match_seconds}")
        if not self.placement_margin_m >= 0.0:
            raise ValueError(f"placement_margin_m must be >= 0, got {self.placement_margin_m}")


def kickoff_poses(
    field: FieldGeometry, n_per_team: int, kicking_team: int, robot_radius: float = 0.09
) -> np.ndarray:
    """(2 n_per_team, 3) kick-off formation: blue in the -x half facing +x, yellow mirrored.

    The goalkeeper stands in front of its goal, the others in two rows spread across the field,
    all outside the centre circle; the kicking team (0 blue, 1 yellow) puts its last robot just
    behind the ball on the centre spot.
    """
    half_l, half_w = field.length / 2.0, field.width / 2.0
    team = np.zeros((n_per_team, 3))
    team[0] = (-0.9 * half_l, 0.0, 0.0)
    others = n_per_team - 1
    rows = ((-0.6, []), (-0.3, []))
    for i in range(others):
        rows[i % 2][1].append(i + 1)
    for fx, members in rows:
        m = len(members)
        for j, index in enumerate(members):
            fy = (2.0 * (j + 1) / (m + 1) - 1.0) * 0.75
            team[index] = (fx * half_l, fy * half_w, 0.0)
    # Nobody inside the centre circle but the kicker.
    clear = field.centre_circle_radius + robot_radius + 0.05
    for index in range(n_per_team):
        if math.hypot(team[index, 0], team[index, 1]) < clear:
            team[index, 0] = -math.sqrt(max(clear**2 - team[index, 1] ** 2, 0.0)) - 1e-3
    blue, yellow = team.copy(), team.copy()
    yellow[:, 0:2] *= -1.0
    yellow[:, 2] = np.pi
    kicker_x = robot_radius + BALL_RADIUS + 0.05
    if n_per_team > 1:
        if kicking_team == 0:
            blue[-1] = (-kicker_x, 0.0, 0.0)
        else:
            yellow[-1] = (kicker_x, 0.0, np.pi)
    return np.concatenate([blue, yellow])


class Referee:
    """Score keeper and rule checker for one match."""

    def __init__(
        self, field: FieldGeometry, config: RefereeConfig, robot_radius: float = 0.09
    ) -> None:
        self.field, self.config, self.robot_radius = field, config, float(robot_radius)
        self._goal_x = field.length / 2.0 + BALL_RADIUS
        self._touch_y = field.width / 2.0 + BALL_RADIUS
        self._post_y = field.goal_width / 2.0
        self.score = np.zeros(2, dtype=np.int64)  # goals of blue, yellow
        self.events = 0

    def reset(self) -> None:
        self.score[:] = 0
        self.events = 0

    def check(self, ball_xy: np.ndarray) -> int:
        """The event the ball's true position makes now (one of the module constants)."""
        x, y = float(ball_xy[0]), float(ball_xy[1])
        ax, ay = abs(x), abs(y)
        if ax > self._goal_x:
            if ay < self._post_y:
                if x > 0:
                    self.score[0] += 1
                    return GOAL_BLUE
                self.score[1] += 1
                return GOAL_YELLOW
            return BALL_OUT
        if ay > self._touch_y:
            return BALL_OUT
        return NO_EVENT

    def placement(self, ball_xy: np.ndarray, robot_xy: np.ndarray) -> np.ndarray:
        """Where a ball that went out is put back: near the exit, inside, clear of robots."""
        margin = self.config.placement_margin_m
        lim = np.array([self.field.length / 2.0 - margin, self.field.width / 2.0 - margin])
        spot = np.clip(np.asarray(ball_xy[:2], dtype=float), -lim, lim)
        need = self.robot_radius + BALL_RADIUS + self.config.robot_clearance_m
        step = 0.05
        for _ in range(200):
            if robot_xy.shape[0] == 0:
                break
            d = np.hypot(robot_xy[:, 0] - spot[0], robot_xy[:, 1] - spot[1])
            if d.min() >= need:
                break
            norm = math.hypot(spot[0], spot[1])
            if norm < step:
                # At the centre: step sideways, away from the nearest robot.
                nearest = robot_xy[int(np.argmin(d))]
                away = spot - nearest
                spot = spot + step * away / max(float(np.hypot(*away)), 1e-9)
            else:
                spot = spot - step * spot / norm
        return spot

    def time_up(self, time_s: float) -> bool:
        limit = self.config.match_seconds
        return limit is not None and time_s >= limit - 1e-9
