"""Observation builder: every robot's view of the delayed camera report, mirrored per team.

Each team sees the field rotated so that it attacks +x: yellow's view is the world turned by
180 degrees about the centre spot (x, y -> -x, -y; heading + pi), which keeps the frame
right-handed, so one policy can play either side. Robot-frame quantities (wheel speeds, commands)
need no mirroring.

Normalisation (the conventions of robocin/rSoccer rsoccer_gym/ssl/ssl_gym_base.py, without its
deg/rad bug): positions by the half extent of the area inside the walls (field + boundary margin),
headings as (sin, cos), linear velocities by the robot's ``max_speed``, angular velocity by its
``max_angular_speed`` (both rad/s), wheel speeds by the maximum wheel speed; every value is
clipped to ``[-OBS_BOUND, OBS_BOUND]``.

The 5v5 observation of one robot, in order (``SoccerObservation.layout`` gives the slices):

| part | size | content |
|---|---|---|
| ``self`` | 8 | x, y, sin h, cos h, vx, vy, omega, camera age |
| ``encoders`` | 3 | own wheel speeds from the encoders over the last frame |
| ``commands`` | 3 H | own last H actions (vx, vy, omega), oldest first |
| ``ball`` | 5 | x, y, vx, vy, camera age |
| ``ball_local`` | 2 | ball relative to the robot, in the robot's frame |
| ``teammates`` | 7 (n-1) | x, y, sin h, cos h, vx, vy, omega of each, index order |
| ``opponents`` | 7 n | the same for each opponent, index order |
| ``time`` | 1 | fraction of match time left (1 if no limit) |

- *camera age*: frames since the object was last really detected, / 10, at most 1.
- *encoders* are fresh (on-board), not delayed by the vision line.
- *commands* are actions in [-1, 1] in the robot frame: every command still in flight plus
  every command sent since the reported frame was taken (H = ``LatencyConfig.history_frames``,
  7 for the "paper" latency, so obs_dim = 82 + 3 H = 103 for 5 a side).

Positions, headings and velocities are the camera's (noisy, delayed, held through dropouts);
never the simulator's truth.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

__all__ = [
    "AGE_SCALE",
    "OBS_BOUND",
    "ObservationScales",
    "SoccerObservation",
    "layout_of",
    "own_parts",
    "pose_features",
]

OBS_BOUND = 2.0
AGE_SCALE = 10.0  # frames of camera age that map to 1.0


@dataclass(frozen=True)
class ObservationScales:
    """The divisors that normalise an observation."""

    half_x: float  # m: field length / 2 + boundary margin
    half_y: float  # m: field width / 2 + boundary margin
    max_speed: float  # m/s
    max_angular_speed: float  # rad/s
    max_wheel_speed: float  # rad/s

    @functools.cached_property
    def reciprocals(self) -> tuple[float, float, float, float, float]:
        """1 / half_x, 1 / half_y, 1 / max_speed, 1 / max_angular_speed, 1 / max_wheel_speed
        (computed once: the observations multiply by them)."""
        return (
            1.0 / self.half_x,
            1.0 / self.half_y,
            1.0 / self.max_speed,
            1.0 / self.max_angular_speed,
            1.0 / self.max_wheel_speed,
        )

    @classmethod
    def from_configs(cls, field, robot) -> ObservationScales:
        return cls(
            half_x=field.length / 2.0 + field.boundary_margin,
            half_y=field.width / 2.0 + field.boundary_margin,
            max_speed=float(robot.max_speed),
            max_angular_speed=float(robot.max_angular_speed),
            max_wheel_speed=float(robot.max_wheel_speed),
        )


def own_parts(history_frames: int) -> list[tuple[str, int]]:
    """The parts every robot's observation starts with, in order, with their sizes: the whole
    robot part of the single-robot tasks and the first parts of the 5v5 observation."""
    return [("self", 8), ("encoders", 3), ("commands", 3 * int(history_frames))]


def layout_of(parts: list[tuple[str, int]]) -> dict[str, slice]:
    """Consecutive slices for ``(name, size)`` parts, in order."""
    layout: dict[str, slice] = {}
    start = 0
    for name, size in parts:
        layout[name] = slice(start, start + size)
        start += size
    return layout


def pose_features(
    poses: np.ndarray, velocities: np.ndarray, scales: ObservationScales, mirror: bool = False
) -> np.ndarray:
    """(n, 7): x, y, sin h, cos h, vx, vy, omega normalised; ``mirror`` turns the view by pi.

    The arithmetic of ``SoccerObservation.build`` (products with the reciprocal scales)."""
    sign = -1.0 if mirror else 1.0
    out = np.empty((poses.shape[0], 7))
    out[:, 0] = poses[:, 0] * (1.0 / scales.half_x) * sign
    out[:, 1] = poses[:, 1] * (1.0 / scales.half_y) * sign
    out[:, 2] = np.sin(poses[:, 2]) * sign
    out[:, 3] = np.cos(poses[:, 2]) * sign
    out[:, 4:6] = velocities[:, 0:2] * (1.0 / scales.max_speed) * sign
    out[:, 6] = velocities[:, 2] * (1.0 / scales.max_angular_speed)
    return out


class SoccerObservation:
    """Builds all robots' observations as one (n_robots, obs_dim) array per frame."""

    def __init__(self, n_per_team: int, history_frames: int, scales: ObservationScales) -> None:
        self.n_per_team, self.history = int(n_per_team), int(history_frames)
        self.n = 2 * self.n_per_team
        self.scales = scales
        n, m = self.n, self.n_per_team
        sizes = [
            *own_parts(self.history),
            ("ball", 5),
            ("ball_local", 2),
            ("teammates", 7 * (m - 1)),
            ("opponents", 7 * m),
            ("time", 1),
        ]
        self.layout: dict[str, slice] = layout_of(sizes)
        self.dim = self.layout["time"].stop
        self.space = spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(self.dim,), dtype=np.float32)
        robots = np.arange(n)
        self.team = robots // m  # 0 blue, 1 yellow
        # Every value any robot sees, once per team view, in one (2, size) table; each robot's
        # observation is then a single gather from its team's row (``_index``).
        hist = 3 * self.history
        parts = [
            ("pose", 7 * n),
            ("age", n),
            ("enc", 3 * n),
            ("hist", hist * n),
            ("ball", 5),
            ("local", 2 * n),
            ("time", 1),
        ]
        self._part: dict[str, slice] = layout_of(parts)
        start = self._size = self._part["time"].stop
        self._table = np.zeros((2, start))
        pp = self._part
        self._pose_view = self._table[0, pp["pose"]].reshape(n, 7)
        self._flip = np.tile([-1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 1.0], n)
        index = np.empty((n, self.dim), dtype=np.intp)
        lay = self.layout
        for i in range(n):
            t = int(self.team[i])
            row = t * start

            def pose(j: int, row: int = row) -> np.ndarray:
                return row + pp["pose"].start + 7 * j + np.arange(7)

            index[i, 0:7] = pose(i)
            index[i, 7] = row + pp["age"].start + i
            index[i, lay["encoders"]] = row + pp["enc"].start + 3 * i + np.arange(3)
            index[i, lay["commands"]] = row + pp["hist"].start + hist * i + np.arange(hist)
            index[i, lay["ball"]] = row + pp["ball"].start + np.arange(5)
            index[i, lay["ball_local"]] = row + pp["local"].start + 2 * i + np.arange(2)
            mates = [j for j in range(t * m, (t + 1) * m) if j != i]
            opps = list(range((1 - t) * m, (2 - t) * m))
            index[i, lay["teammates"]] = np.concatenate([pose(j) for j in mates] or [[]])
            index[i, lay["opponents"]] = np.concatenate([pose(j) for j in opps])
            index[i, lay["time"]] = row + pp["time"].start
        self._index = index
        self._pose_scale = np.array(
            [
                1.0 / scales.half_x,
                1.0 / scales.half_y,
                1.0,
                1.0,
                1.0 / scales.max_speed,
                1.0 / scales.max_speed,
                1.0 / scales.max_angular_speed,
            ]
        )
        # Views and constants for ``build`` (it runs every frame; the values are the same as
        # the scalar arithmetic they replace).
        self._pose_blue, self._pose_yellow = self._table[0, pp["pose"]], self._table[1, pp["pose"]]
        self._age_part, self._enc_part = self._table[:, pp["age"]], self._table[:, pp["enc"]]
        self._hist_blue = self._table[0, pp["hist"]].reshape(n, self.history, 3)
        self._hist_yellow = self._table[1, pp["hist"]]
        self._hist_blue_flat = self._table[0, pp["hist"]]
        self._ball_blue, self._ball_yellow = self._table[0, pp["ball"]], self._table[1, pp["ball"]]
        self._local_part = self._table[:, pp["local"]]
        self._time_index = pp["time"].start
        self._local = np.empty((n, 2))
        self._products = np.empty((4, n))
        self._age_cap = np.full(n, AGE_SCALE)
        self._age_scale = np.full(n, 1.0 / AGE_SCALE)
        self._wheel_scale = np.full(3 * n, 1.0 / scales.max_wheel_speed)
        self._local_scale = np.full((n, 2), 1.0 / scales.half_x)
        self._bound = np.full(self._table.shape, OBS_BOUND)
        self._neg_bound = -self._bound
        # For ``build_compiled``: where the table's parts start, the scales, sin/cos buffers.
        self._parts = np.array([pp["pose"].start, pp["age"].start, pp["enc"].start,
                                pp["hist"].start, pp["ball"].start, pp["local"].start,
                                pp["time"].start, self.history], dtype=np.int64)
        self._scale = np.array([*scales.reciprocals, scales.half_x, scales.half_y,
                                scales.max_speed])
        self._sin, self._cos = np.empty(n), np.empty(n)

    def build_compiled(
        self, state: np.ndarray, wheel_speeds: np.ndarray, ring: np.ndarray, frame: int,
        time_left: float,
    ) -> np.ndarray:
        """``build`` from a camera report's ``state`` (n + 1, 7) (``VisionReport.state``) and
        the command line's ``ring`` (cap, n, width) at frame ``frame`` (``CommandLine.ring``,
        ``CommandLine.frame``: the history is its ``history`` newest commands, as
        ``CommandLine.history`` gives them), compiled (``frame_kernels.observation_frame``):
        the same values, bit for bit."""
        from mavsoccer.envs.soccer.frame_kernels import observation_frame

        if self.history > ring.shape[0]:
            raise ValueError(f"history of {self.history} frames exceeds the ring's "
                             f"{ring.shape[0]}")
        heading = state[: self.n, 2]
        np.sin(heading, self._sin)
        np.cos(heading, self._cos)
        out = np.empty((self.n, self.dim), dtype=np.float32)
        observation_frame(state, self._sin, self._cos, wheel_speeds, ring, frame, time_left,
                          self._parts, self._scale, self._table, self._index, out)
        return out

    def build(
        self,
        robots: np.ndarray,
        robot_velocities: np.ndarray,
        robot_age: np.ndarray,
        ball: np.ndarray,
        ball_velocity: np.ndarray,
        ball_age: float,
        wheel_speeds: np.ndarray,
        history: np.ndarray,
        time_left: float,
    ) -> np.ndarray:
        """The (n, obs_dim) float32 observations (a new array each call).

        ``robots``/``robot_velocities`` (n, 3) world frame from the camera, ``robot_age`` (n,)
        frames, ``ball``/``ball_velocity`` (2,), ``wheel_speeds`` (n, 3) rad/s, ``history``
        (H, n, >= 3) normalised actions oldest first, ``time_left`` in [0, 1].
        """
        sc, table = self.scales, self._table
        pose = self._pose_view
        pose[:, 0:2] = robots[:, 0:2]
        heading = robots[:, 2]
        sin, cos = self._products[0], self._products[1]
        np.sin(heading, sin)
        np.cos(heading, cos)
        pose[:, 2] = sin
        pose[:, 3] = cos
        pose[:, 4:7] = robot_velocities
        np.multiply(pose, self._pose_scale, pose)
        # Yellow's view: the world turned by pi (x, y, sin, cos, vx, vy flip; omega stays).
        np.multiply(self._pose_blue, self._flip, self._pose_yellow)
        age = np.minimum(robot_age, self._age_cap, out=self._age_part[0])
        np.multiply(age, self._age_scale, age)
        self._age_part[1] = age
        enc = self._enc_part
        np.multiply(wheel_speeds.reshape(-1), self._wheel_scale, enc[0])
        enc[1] = enc[0]
        if self.history:
            self._hist_blue[...] = history[:, :, 0:3].transpose(1, 0, 2)
            self._hist_yellow[...] = self._hist_blue_flat
        bx, by = float(ball[0]), float(ball[1])
        bvx, bvy = float(ball_velocity[0]), float(ball_velocity[1])
        b = (
            bx / sc.half_x,
            by / sc.half_y,
            bvx / sc.max_speed,
            bvy / sc.max_speed,
            min(ball_age / AGE_SCALE, 1.0),
        )
        self._ball_blue[...] = b
        self._ball_yellow[...] = (-b[0], -b[1], -b[2], -b[3], b[4])
        # Ball relative to each robot, in the robot's frame (the same in both views).
        dx, dy = self._products[2], self._products[3]
        first, second = self._local[:, 0], self._local[:, 1]
        np.subtract(bx, robots[:, 0], dx)
        np.subtract(by, robots[:, 1], dy)
        np.multiply(cos, dx, first)
        first += sin * dy
        np.multiply(cos, dy, second)
        second -= sin * dx
        local = np.multiply(self._local, self._local_scale, self._local)
        self._local_part[0] = local.reshape(-1)
        self._local_part[1] = self._local_part[0]
        table[:, self._time_index] = time_left
        # Clip before the gather and the cast (the same values: the cast is monotone).
        np.minimum(table, self._bound, out=table)
        np.maximum(table, self._neg_bound, out=table)
        return table.astype(np.float32).reshape(-1)[self._index]
