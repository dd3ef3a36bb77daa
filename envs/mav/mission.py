"""Seeded waypoint missions spaced for the Aerosonde's turn radius.

A mission starts at ``start`` (north, east, altitude) with heading ``start_heading`` and lists
4–6 waypoints (north, east, altitude). Legs are 350–600 m long and turn by at most 80°, so a
fillet of the planner's minimum radius R_min = Va²/(g tan 25°) = 136.6 m (mavsim
``parameters/planner_parameters.py``) fits on every leg (each end needs
R/tan(ϱ/2) ≤ 115 m) and passes within R(1/sin(ϱ/2) − 1) ≤ 42 m of the corner, inside the 75 m
capture radius. Altitudes change by up to ±25 m a leg (at most 4° of climb at 350 m) within
60–140 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Mission", "MissionConfig", "generate_mission", "segment_distance"]


@dataclass(frozen=True)
class MissionConfig:
    """How missions are drawn and when a waypoint counts as reached."""

    n_waypoints: tuple[int, int] = (4, 6)  # inclusive range
    leg_length: tuple[float, float] = (350.0, 600.0)  # m
    first_leg_offset: float = math.radians(30.0)  # first leg within ± this of the start heading
    max_turn: float = math.radians(80.0)
    altitude_start: float = 100.0
    altitude_step: float = 25.0  # m, |change| per leg at most
    altitude_range: tuple[float, float] = (60.0, 140.0)
    capture_radius: float = 75.0  # m, horizontal distance that reaches a waypoint
    capture_altitude: float = 15.0  # m, and the altitude difference
    turn_radius: float = 25.0**2 / (9.81 * math.tan(math.radians(25.0)))  # R_min, 136.6 m

    def __post_init__(self) -> None:
        lo, hi = self.n_waypoints
        if not 1 <= lo <= hi:
            raise ValueError(f"n_waypoints must be 1 <= lo <= hi, got {self.n_waypoints}")
        if not 0.0 < self.leg_length[0] <= self.leg_length[1]:
            raise ValueError(f"leg_length must be 0 < lo <= hi, got {self.leg_length}")
        if not 0.0 <= self.max_turn < math.pi:
            raise ValueError(f"max_turn must be in [0, pi), got {self.max_turn}")
        if not self.altitude_range[0] <= self.altitude_start <= self.altitude_range[1]:
            raise ValueError("altitude_start must lie in altitude_range")
        need = 2.0 * self.turn_radius * math.tan(0.5 * self.max_turn)
        if self.leg_length[0] < need:
            raise ValueError(
                f"legs of {self.leg_length[0]} m cannot fit fillets of radius "
                f"{self.turn_radius:.1f} m at turns of {math.degrees(self.max_turn):.0f} deg "
                f"(need >= {need:.1f} m)")


@dataclass(frozen=True)
class Mission:
    """Start pose and waypoints; ``waypoints`` has shape (k, 3): north, east, altitude (m)."""

    start: tuple[float, float, float]
    start_heading: float
    waypoints: np.ndarray

    def __post_init__(self) -> None:
        wp = np.asarray(self.waypoints, dtype=float)
        if wp.ndim != 2 or wp.shape[1] != 3 or len(wp) < 1 or not np.all(np.isfinite(wp)):
            raise ValueError(f"waypoints must be a finite (k >= 1, 3) array, got {wp.shape}")
        object.__setattr__(self, "waypoints", wp)

    @property
    def path(self) -> np.ndarray:
        """The start followed by the waypoints, (k + 1, 3)."""
        return np.vstack([np.asarray(self.start, dtype=float)[None, :], self.waypoints])


def generate_mission(rng: np.random.Generator, config: MissionConfig = MissionConfig()) -> Mission:
    """Draw a mission from ``rng``: random start heading, then legs and turns as configured."""
    c = config
    heading0 = float(rng.uniform(-math.pi, math.pi))
    n = int(rng.integers(c.n_waypoints[0], c.n_waypoints[1] + 1))
    start = (0.0, 0.0, c.altitude_start)
    pn, pe, h = start
    course = heading0 + float(rng.uniform(-c.first_leg_offset, c.first_leg_offset))
    lo, hi = c.altitude_range
    points = []
    for i in range(n):
        if i > 0:
            course += float(rng.uniform(-c.max_turn, c.max_turn))
        leg = float(rng.uniform(*c.leg_length))
        pn += leg * math.cos(course)
        pe += leg * math.sin(course)
        h = min(hi, max(lo, h + float(rng.uniform(-c.altitude_step, c.altitude_step))))
        points.append((pn, pe, h))
    return Mission(start=start, start_heading=heading0, waypoints=np.array(points))


def segment_distance(pn: float, pe: float, a: np.ndarray, b: np.ndarray) -> float:
    """Horizontal distance of (pn, pe) from the segment a→b (north, east, ... arrays)."""
    dn, de = b[0] - a[0], b[1] - a[1]
    length2 = dn * dn + de * de
    s = 0.0 if length2 == 0.0 else ((pn - a[0]) * dn + (pe - a[1]) * de) / length2
    s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
    return math.hypot(pn - a[0] - s * dn, pe - a[1] - s * de)
