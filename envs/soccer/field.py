"""Field geometry of the soccer world: presets, and the wall boxes that enclose the field.

World frame: origin at the centre spot, x along the field's length (goal to goal), y across,
z up. Blue defends the -x goal. The playing area is ``length x width``; the boundary walls
stand ``boundary_margin`` outside the field lines; each goal is a pocket behind its goal line,
open towards the field, closed by a back wall and two side walls, and stands inside the
boundary (so a ball that enters a goal stays in it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "BALL_RADIUS",
    "FIELD_PRESETS",
    "WALL_THICKNESS",
    "FieldGeometry",
    "WallBox",
    "field_preset",
    "line_up_poses",
    "wall_boxes",
]

# SSL rules (RoboCup-SSL/ssl-rules): goal and boundary walls are 0.02 m thick. The boxes the
# physics collides with are thicker outwards (COLLISION_WALL_THICKNESS in wall_boxes) so that a
# 6.5 m/s ball, which moves 5.4 cm per 120 Hz step, can never tunnel through them; the inner
# faces stand exactly where the rules put them.
WALL_THICKNESS = 0.02
COLLISION_WALL_THICKNESS = 0.10
# RoboCup SSL rules (github.com/RoboCup-SSL/ssl-rules, "Ball"): a standard orange golf ball,
# 43 mm across. The referee's lines, the planners' contact distances and the drawing use it.
BALL_RADIUS = 0.0215


@dataclass(frozen=True)
class FieldGeometry:
    """One field: playing area, goals, defense areas, boundary, team size. Lengths in m."""

    name: str
    length: float  # playing area along x, m
    width: float  # along y, m
    goal_width: float
    goal_depth: float
    wall_height: float
    boundary_margin: float  # field line to boundary wall, m
    defense_area_depth: float
    defense_area_width: float
    centre_circle_radius: float
    robots_per_team: int

    def __post_init__(self) -> None:
        positive = ("length", "width", "goal_width", "goal_depth", "wall_height",
                    "boundary_margin", "defense_area_depth", "defense_area_width",
                    "centre_circle_radius")
        for key in positive:
            if not getattr(self, key) > 0:
                raise ValueError(f"FieldGeometry {self.name!r}: {key} must be > 0, "
                                 f"got {getattr(self, key)!r}")
        if self.robots_per_team < 1:
            raise ValueError(f"FieldGeometry {self.name!r}: robots_per_team must be >= 1")
        if self.goal_width >= self.width:
            raise ValueError(f"FieldGeometry {self.name!r}: goal_width {self.goal_width} must "
                             f"be below the field width {self.width}")
        if self.boundary_margin < self.goal_depth + WALL_THICKNESS:
            raise ValueError(
                f"FieldGeometry {self.name!r}: boundary_margin {self.boundary_margin} m must "
                f"hold the goal (goal_depth {self.goal_depth} + wall {WALL_THICKNESS} m)")
        if self.defense_area_width >= self.width or self.defense_area_depth >= self.length / 2:
            raise ValueError(f"FieldGeometry {self.name!r}: the defense area does not fit")

    @property
    def half_length(self) -> float:
        return self.length / 2

    @property
    def half_width(self) -> float:
        return self.width / 2

    @property
    def boundary_half_length(self) -> float:
        """x of the inner face of the end boundary walls."""
        return self.length / 2 + self.boundary_margin

    @property
    def boundary_half_width(self) -> float:
        """y of the inner face of the side boundary walls."""
        return self.width / 2 + self.boundary_margin


# Division B: RoboCup-SSL/ssl-rules: 9 x 6 m, 0.3 m margin, defense
# area 2 x 1 m, goal 1 m wide, 0.18 m deep, walls 0.16 m high, centre circle 1 m across, up to 6
# robots a side.
#
# "paper": Pruter et al. 2007, p. 202: a 5 m x 4 m field, 5 robots a side.
# The chapter gives no goal or defense-area sizes; we take those of the SSL's smallest
# simulated field, rSim field_type 2 (robocin/rSim src/robosim/sslconfig.h: 6 x 4 m, goal 0.7 m,
# defense area 2.0 x 0.8 m, goal depth 0.18, height 0.16, margin 0.3 m), and the rules' 1 m centre
# circle.
FIELD_PRESETS: dict[str, FieldGeometry] = {
    "paper": FieldGeometry(
        name="paper", length=5.0, width=4.0, goal_width=0.7, goal_depth=0.18,
        wall_height=0.16, boundary_margin=0.3, defense_area_depth=0.8,
        defense_area_width=2.0, centre_circle_radius=0.5, robots_per_team=5),
    "ssl-b": FieldGeometry(
        name="ssl-b", length=9.0, width=6.0, goal_width=1.0, goal_depth=0.18,
        wall_height=0.16, boundary_margin=0.3, defense_area_depth=1.0,
        defense_area_width=2.0, centre_circle_radius=0.5, robots_per_team=6),
}


def field_preset(name: str) -> FieldGeometry:
    """The preset ``name``; ValueError naming the presets."""
    try:
        return FIELD_PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown field preset {name!r}; presets: "
                         f"{', '.join(FIELD_PRESETS)}") from None


@dataclass(frozen=True)
class WallBox:
    """An axis-aligned wall box: centre (x, y, z) and half extents, and whether it is a goal
    wall (goal walls get a low restitution, so that a ball that enters a goal stays in it)."""

    centre: tuple[float, float, float]
    half_extents: tuple[float, float, float]
    goal: bool


def wall_boxes(field: FieldGeometry) -> list[WallBox]:
    """The boundary walls (4) and the goal walls (3 per goal) of ``field``.

    Inner faces: boundary at |x| = boundary_half_length, |y| = boundary_half_width; goal back
    walls at |x| = length/2 + goal_depth, goal side walls at |y| = goal_width/2, from the goal
    line to the back wall. Each box extends outwards from its inner face.
    """
    t = COLLISION_WALL_THICKNESS
    h = field.wall_height / 2
    bx, by = field.boundary_half_length, field.boundary_half_width
    boxes = [
        WallBox((bx + t / 2, 0.0, h), (t / 2, by + t, h), False),
        WallBox((-bx - t / 2, 0.0, h), (t / 2, by + t, h), False),
        WallBox((0.0, by + t / 2, h), (bx + t, t / 2, h), False),
        WallBox((0.0, -by - t / 2, h), (bx + t, t / 2, h), False),
    ]
    gx = field.length / 2
    gy = field.goal_width / 2
    d = field.goal_depth
    # Goal walls are the rules' 0.02 m thick outwards in y (beside the goal lies open floor
    # behind the goal line); the back wall may be thicker, up to the boundary wall.
    tg = WALL_THICKNESS
    back_t = min(t, field.boundary_margin - d)
    for sign in (1.0, -1.0):
        boxes.append(WallBox((sign * (gx + d + back_t / 2), 0.0, h),
                             (back_t / 2, gy + tg, h), True))
        for side in (1.0, -1.0):
            boxes.append(WallBox((sign * (gx + d / 2), side * (gy + tg / 2), h),
                                 (d / 2, tg / 2, h), True))
    return boxes


def line_up_poses(field: FieldGeometry, n_per_team: int) -> np.ndarray:
    """A plain formation, (2 n, 3) poses x, y, heading: blue in a column pattern in its own
    (-x) half facing +x, yellow mirrored facing -x. Robots stand 0.5 m apart at least."""
    columns = max(1, int(np.ceil(n_per_team / 3)))
    poses = []
    for k in range(n_per_team):
        col, row = divmod(k, 3)
        rows_here = min(3, n_per_team - 3 * col)
        x = -field.length / 2 * (0.25 + 0.5 * (col + 0.5) / columns)
        y = (row - (rows_here - 1) / 2) * min(0.8, field.width / 4)
        poses.append((x, y, 0.0))
    blue = np.array(poses, dtype=float)
    yellow = blue * np.array([-1.0, -1.0, 1.0]) + np.array([0.0, 0.0, np.pi])
    return np.vstack([blue, yellow])
