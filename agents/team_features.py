"""Egocentric features for a learned 5v5 robot: its observation seen from where it will be.

A robot's 5v5 observation (``envs/soccer/observation.py``) is world-scaled: positions are
divided by the half field (2.8 m), so the kicker's zone, 3 cm deep and 8 cm wide (issue 11's
diagnosis), is +-0.014 of an observation unit, and every pose in it is the camera's, 234 ms old
(Pruter et al. 2007, Sect. 3). A policy has to undo both before it can aim. These features do
that arithmetic once, from the observation row alone, so that a learned policy sees the ball at
the kicker's scale:

1. **Own pose where the newest command acts**: the camera pose carried forward by dead
   reckoning over the commands the row lists (``commands``: everything in flight and everything
   sent since the picture was taken, oldest first), one frame each, midpoint rule -- the
   chapter's command-based prediction (Sect. 3) without the encoders or slip.
2. **Ball carried forward** over the same time along its camera velocity.
3. The ball, the staging point behind it on the line to the opponent goal's centre, the two
   goals and the nearest opponent, in the predicted robot frame; near things at a fine scale
   (``NEAR_M``) and far things at the field's.
4. The shot line's direction in the robot frame and the heading error to it; how far the robot
   stands behind the ball along that line and across it; how many team-mates are nearer the
   ball; the robot's slot (one-hot, index 0 keeps goal in the kick-off formation).

Every value is a deterministic function of the row and the robot's slot, so the leaderboard
computes the same features from the same observation (``PolicyAgent``); the policy is still
the only thing that decides. Everything is in the team frame (the observation's mirroring:
every team attacks +x).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np

__all__ = ["EGOCENTRIC", "EGOCENTRIC_OWN", "FEATURE_NAMES", "FEATURE_SETS", "EgocentricFeatures",
           "feature_transform"]

EGOCENTRIC = "egocentric"
# The same features, with the row's raw team-mate and opponent parts left out: the policy sees
# the others only through the features (the nearest opponent, how many mates are nearer the
# ball). A fit on the teacher's matches generalised better to other matches without those
# 63 columns (docs/training.md, "The others' raw rows").
EGOCENTRIC_OWN = "egocentric_own"
FEATURE_SETS = ("none", EGOCENTRIC, EGOCENTRIC_OWN)
OTHERS_PARTS = ("teammates", "opponents")

NEAR_M = 0.4  # m: the fine scale (the kicker's zone is a few cm; staging is 0.2 m behind)
FAR_M = 2.8  # m: the coarse scale (the observation's half field)
STAGING_BEHIND_M = 0.08  # behind ball contact, as scripted_team's chaser stages (TeamConfig)

# The appended columns, in order (then the slot, one-hot). "_f"/"_l": forward/left in the
# predicted robot frame; "near" values are divided by NEAR_M and clipped to +-2, the others by
# FAR_M. "stage": ball contact + STAGING_BEHIND_M behind the ball on the shot line (the line from
# the carried ball to the opponent goal's centre); "line": that line's direction; "behind",
# "across": the robot's place along and across it from the ball (behind < 0: behind the ball).
FEATURE_NAMES = (
    "ball_near_f", "ball_near_l", "ball_f", "ball_l", "ball_distance",
    "stage_near_f", "stage_near_l", "stage_f", "stage_l",
    "line_f", "line_l", "heading_error", "behind_near", "behind", "across_near", "across",
    "ball_vf", "ball_vl", "goal_f", "goal_l", "own_goal_f", "own_goal_l",
    "opponent_near_f", "opponent_near_l", "opponent_distance", "mates_nearer",
    "x", "y", "sin_heading", "cos_heading",
)


@dataclass(frozen=True)
class EgocentricFeatures:
    """The constants the features need, from the game's configuration."""

    n_per_team: int
    history: int  # commands per row
    half_x: float  # observation scales (ObservationScales)
    half_y: float
    max_speed: float
    max_angular_speed: float
    frame_dt: float
    field_half_length: float
    contact_m: float  # robot radius + ball radius
    layout: tuple[tuple[str, int, int], ...]  # (part, start, stop) of the observation row
    dropped: tuple[str, ...] = ()  # parts of the row the output leaves out (OTHERS_PARTS)

    @classmethod
    def from_env(cls, env: Any) -> EgocentricFeatures:
        from mavsoccer.envs.soccer.field import BALL_RADIUS
        from mavsoccer.envs.soccer.observation import ObservationScales

        unwrapped = env.unwrapped
        config = unwrapped.config
        layout = unwrapped.observation_layout
        field = config.field
        scales = ObservationScales.from_configs(field, config.robot)
        return cls(
            n_per_team=int(config.n_per_team),
            history=(layout["commands"].stop - layout["commands"].start) // 3,
            half_x=scales.half_x,
            half_y=scales.half_y,
            max_speed=scales.max_speed,
            max_angular_speed=scales.max_angular_speed,
            frame_dt=float(config.frame_dt),
            field_half_length=field.length / 2,
            contact_m=float(config.robot.radius) + BALL_RADIUS,
            layout=tuple((name, s.start, s.stop) for name, s in layout.items()),
        )

    @property
    def size(self) -> int:
        """The appended feature columns (the named ones, then the slot one-hot)."""
        return len(FEATURE_NAMES) + self.n_per_team

    @property
    def width_change(self) -> int:
        """Output row width minus input row width: the features added, the dropped parts'
        columns taken away."""
        return self.size - sum(stop - start for part, start, stop in self.layout
                               if part in self.dropped)

    @cached_property
    def _kept_columns(self) -> np.ndarray:
        """The row's columns the output keeps (computed once: the transform runs every frame)."""
        keep = np.ones(max(stop for _, _, stop in self.layout), dtype=bool)
        for part, start, stop in self.layout:
            if part in self.dropped:
                keep[start:stop] = False
        return np.flatnonzero(keep)

    def part(self, rows: np.ndarray, name: str) -> np.ndarray:
        for part, start, stop in self.layout:
            if part == name:
                return rows[:, start:stop]
        raise KeyError(name)

    def __call__(self, rows: np.ndarray, slots: np.ndarray) -> np.ndarray:
        """(k, obs_dim) observation rows and their robots' slots (k,) -> (k, obs_dim +
        width_change) float32: each row (without its ``dropped`` parts) with its features
        appended."""
        rows = np.asarray(rows, dtype=np.float64)
        own = self.part(rows, "self")
        x, y = own[:, 0] * self.half_x, own[:, 1] * self.half_y
        heading = np.arctan2(own[:, 2], own[:, 3])
        commands = self.part(rows, "commands").reshape(len(rows), self.history, 3)
        dt = self.frame_dt
        # Dead reckoning over the commands, oldest first: kinematics.integrate_steps' midpoint
        # rule, over all rows at once.
        for k in range(self.history):
            # The game caps the (vx, vy) norm at max_speed (game.py); the row lists the action.
            cap = self.max_speed / np.maximum(np.hypot(commands[:, k, 0], commands[:, k, 1]), 1.0)
            vx = commands[:, k, 0] * cap
            vy = commands[:, k, 1] * cap
            turn = commands[:, k, 2] * self.max_angular_speed * dt
            mid = heading + 0.5 * turn
            c, s = np.cos(mid), np.sin(mid)
            x = x + (c * vx - s * vy) * dt
            y = y + (s * vx + c * vy) * dt
            heading = heading + turn
        c, s = np.cos(heading), np.sin(heading)

        def local(px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            dx, dy = px - x, py - y
            return c * dx + s * dy, -s * dx + c * dy

        ball = self.part(rows, "ball")
        lead = self.history * dt
        ball_vx, ball_vy = ball[:, 2] * self.max_speed, ball[:, 3] * self.max_speed
        bx = np.clip(ball[:, 0] * self.half_x + ball_vx * lead, -self.half_x, self.half_x)
        by = np.clip(ball[:, 1] * self.half_y + ball_vy * lead, -self.half_y, self.half_y)
        goal_x = self.field_half_length
        to_goal_x, to_goal_y = goal_x - bx, -by
        norm = np.maximum(np.hypot(to_goal_x, to_goal_y), 1e-6)
        ux, uy = to_goal_x / norm, to_goal_y / norm  # the shot line, world (team) frame
        stage = self.contact_m + STAGING_BEHIND_M
        ball_f, ball_l = local(bx, by)
        stage_f, stage_l = local(bx - ux * stage, by - uy * stage)
        goal_f, goal_l = local(np.full_like(x, goal_x), np.zeros_like(x))
        own_goal_f, own_goal_l = local(np.full_like(x, -goal_x), np.zeros_like(x))
        line_f, line_l = c * ux + s * uy, -s * ux + c * uy
        behind = (x - bx) * ux + (y - by) * uy  # < 0: behind the ball on the shot line
        across = -(x - bx) * uy + (y - by) * ux
        ball_vf, ball_vl = c * ball_vx + s * ball_vy, -s * ball_vx + c * ball_vy
        # Nearest opponent (camera positions) and team-mates nearer the ball.
        opponents = self.part(rows, "opponents").reshape(len(rows), -1, 7)
        ox, oy = opponents[:, :, 0] * self.half_x, opponents[:, :, 1] * self.half_y
        odist = np.hypot(ox - x[:, None], oy - y[:, None])
        nearest = np.argmin(odist, axis=1)
        pick = np.arange(len(rows))
        opp_f, opp_l = local(ox[pick, nearest], oy[pick, nearest])
        mates = self.part(rows, "teammates").reshape(len(rows), -1, 7)
        mdist = np.hypot(mates[:, :, 0] * self.half_x - bx[:, None],
                         mates[:, :, 1] * self.half_y - by[:, None])
        own_dist = np.hypot(bx - x, by - y)
        nearer = (mdist < own_dist[:, None]).sum(axis=1) / max(self.n_per_team - 1, 1)
        heading_error = np.arctan2(line_l, line_f)

        def near(v: np.ndarray) -> np.ndarray:
            return np.clip(v / NEAR_M, -2.0, 2.0)

        columns = {
            "ball_near_f": near(ball_f), "ball_near_l": near(ball_l),
            "ball_f": ball_f / FAR_M, "ball_l": ball_l / FAR_M,
            "ball_distance": np.minimum(own_dist, FAR_M) / FAR_M,
            "stage_near_f": near(stage_f), "stage_near_l": near(stage_l),
            "stage_f": stage_f / FAR_M, "stage_l": stage_l / FAR_M,
            "line_f": line_f, "line_l": line_l, "heading_error": heading_error / np.pi,
            "behind_near": near(behind), "behind": behind / FAR_M,
            "across_near": near(across), "across": across / FAR_M,
            "ball_vf": np.clip(ball_vf / self.max_speed, -2.0, 2.0),
            "ball_vl": np.clip(ball_vl / self.max_speed, -2.0, 2.0),
            "goal_f": goal_f / FAR_M, "goal_l": goal_l / FAR_M,
            "own_goal_f": own_goal_f / FAR_M, "own_goal_l": own_goal_l / FAR_M,
            "opponent_near_f": near(opp_f), "opponent_near_l": near(opp_l),
            "opponent_distance": np.minimum(odist[pick, nearest], FAR_M) / FAR_M,
            "mates_nearer": nearer,
            "x": x / self.half_x, "y": y / self.half_y,
            "sin_heading": np.sin(heading), "cos_heading": np.cos(heading),
        }
        slot = np.zeros((len(rows), self.n_per_team))
        slot[pick, np.asarray(slots) % self.n_per_team] = 1.0
        features = np.column_stack([*(columns[name] for name in FEATURE_NAMES), slot])
        if self.dropped:
            rows = rows[:, self._kept_columns]
        return np.concatenate([rows, features], axis=1).astype(np.float32)


def feature_transform(name: str, env: Any) -> EgocentricFeatures | None:
    """The transform of feature set ``name`` for ``env`` (``None`` for ``"none"``)."""
    if name not in FEATURE_SETS:
        raise ValueError(f"observation features must be one of {FEATURE_SETS}, got {name!r}")
    if name == "none":
        return None
    features = EgocentricFeatures.from_env(env)
    return replace(features, dropped=OTHERS_PARTS) if name == EGOCENTRIC_OWN else features
