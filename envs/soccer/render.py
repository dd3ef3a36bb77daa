"""Top-down rendering of the soccer field in plain numpy.

``FieldRenderer.draw`` paints one RGB frame (uint8, H x W x 3) from a cached field background:
robots as filled discs in team colours with a heading line and their id, the ball, the score and
the match clock, and optionally the camera's (delayed, noisy) reports as rings so that the
latency is visible. No figure is created per frame; "human" mode shows the frames in one cached
matplotlib window. (A GIF of a whole match is ``agents/demo.record_match_gif``: playing a match
is an agent's business, and this module stays below the envs that draw with it.)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mavsoccer.envs.soccer.field import BALL_RADIUS

__all__ = ["FieldRenderer", "HumanWindow"]

GRASS = np.array([34, 120, 50], dtype=np.uint8)
GRASS_OUT = np.array([26, 96, 40], dtype=np.uint8)
LINE = np.array([235, 235, 235], dtype=np.uint8)
WALL = np.array([60, 60, 60], dtype=np.uint8)
BLUE = np.array([40, 90, 230], dtype=np.uint8)
YELLOW = np.array([240, 210, 40], dtype=np.uint8)
BALL = np.array([255, 140, 0], dtype=np.uint8)
BLACK = np.array([0, 0, 0], dtype=np.uint8)
WHITE = np.array([255, 255, 255], dtype=np.uint8)
GOAL_NET = np.array([200, 200, 200], dtype=np.uint8)

# 3 x 5 bitmap font: each glyph is five rows of three bits.
_GLYPHS = {
    "0": ("111", "101", "101", "101", "111"),
    "1": ("010", "110", "010", "010", "111"),
    "2": ("111", "001", "111", "100", "111"),
    "3": ("111", "001", "111", "001", "111"),
    "4": ("101", "101", "111", "001", "001"),
    "5": ("111", "100", "111", "001", "111"),
    "6": ("111", "100", "111", "101", "111"),
    "7": ("111", "001", "010", "010", "010"),
    "8": ("111", "101", "111", "101", "111"),
    "9": ("111", "101", "111", "001", "111"),
    ":": ("000", "010", "000", "010", "000"),
    ".": ("000", "000", "000", "000", "010"),
    "-": ("000", "000", "111", "000", "000"),
    "s": ("000", "011", "110", "011", "110"),
    " ": ("000", "000", "000", "000", "000"),
}
_GLYPH_MASKS = {
    ch: np.array([[c == "1" for c in row] for row in rows], dtype=bool)
    for ch, rows in _GLYPHS.items()
}


def _disk_offsets(radius_px: float) -> tuple[np.ndarray, np.ndarray]:
    r = max(int(math.ceil(radius_px)), 1)
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    inside = xx**2 + yy**2 <= radius_px**2 + 0.25
    return yy[inside], xx[inside]


def _ring_offsets(radius_px: float, width: float = 1.2) -> tuple[np.ndarray, np.ndarray]:
    r = max(int(math.ceil(radius_px)), 1)
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    d = np.sqrt(xx**2 + yy**2)
    ring = (d <= radius_px + 0.5) & (d >= radius_px - width)
    return yy[ring], xx[ring]


class FieldRenderer:
    """Paints frames of one field geometry at ``pixels_per_m``."""

    def __init__(
        self, field: Any, robot_radius: float, n_per_team: int, pixels_per_m: float = 100.0
    ) -> None:
        self.field, self.n_per_team = field, int(n_per_team)
        self.ppm = float(pixels_per_m)
        self.half_x = field.length / 2.0 + field.boundary_margin
        self.half_y = field.width / 2.0 + field.boundary_margin
        # Room for the goals behind the boundary and a status bar on top.
        self.pad = int(round(max(field.goal_depth - field.boundary_margin, 0.0) * self.ppm)) + 4
        self.bar = 22
        self.width = int(round(2 * self.half_x * self.ppm)) + 2 * self.pad
        self.height = int(round(2 * self.half_y * self.ppm)) + 2 * self.pad + self.bar
        self.robot_radius_px = robot_radius * self.ppm
        self._robot_disk = _disk_offsets(self.robot_radius_px)
        self._report_ring = _ring_offsets(self.robot_radius_px)
        self._ball_disk = _disk_offsets(max(BALL_RADIUS * self.ppm * 1.4, 2.5))
        self._ball_ring = _ring_offsets(max(BALL_RADIUS * self.ppm * 1.4, 2.5) + 1.5, 1.0)
        self._background = self._paint_background()

    # -------------------------------------------------------------- geometry
    def to_px(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World metres -> (row, col) pixel indices (x to the right, y up)."""
        xy = np.asarray(xy, dtype=float)
        col = np.rint((xy[..., 0] + self.half_x) * self.ppm).astype(np.intp) + self.pad
        row = np.rint((self.half_y - xy[..., 1]) * self.ppm).astype(np.intp) + self.pad + self.bar
        return row, col

    def _rect(
        self,
        img: np.ndarray,
        x0: float,
        y0: float,
        x1: float,
        y1: float,
        colour,
        fill: bool = False,
        thick: int = 2,
    ) -> None:
        (r0, c0), (r1, c1) = self.to_px(np.array([x0, y1])), self.to_px(np.array([x1, y0]))
        r0, r1 = sorted((int(r0), int(r1)))
        c0, c1 = sorted((int(c0), int(c1)))
        r0, c0 = max(r0, 0), max(c0, 0)
        r1, c1 = min(r1, img.shape[0] - 1), min(c1, img.shape[1] - 1)
        if fill:
            img[r0 : r1 + 1, c0 : c1 + 1] = colour
            return
        img[r0 : r0 + thick, c0 : c1 + 1] = colour
        img[r1 - thick + 1 : r1 + 1, c0 : c1 + 1] = colour
        img[r0 : r1 + 1, c0 : c0 + thick] = colour
        img[r0 : r1 + 1, c1 - thick + 1 : c1 + 1] = colour

    def _paint_background(self) -> np.ndarray:
        f = self.field
        img = np.empty((self.height, self.width, 3), dtype=np.uint8)
        img[:] = WALL
        hx, hy = f.length / 2.0, f.width / 2.0
        self._rect(img, -self.half_x, -self.half_y, self.half_x, self.half_y, GRASS_OUT, fill=True)
        self._rect(img, -hx, -hy, hx, hy, GRASS, fill=True)
        gw = f.goal_width / 2.0
        for side, colour in ((-1.0, BLUE), (1.0, YELLOW)):
            x_line, x_back = side * hx, side * (hx + f.goal_depth)
            self._rect(img, min(x_line, x_back), -gw, max(x_line, x_back), gw, GOAL_NET, fill=True)
            self._rect(img, min(x_line, x_back), -gw, max(x_line, x_back), gw, colour, thick=3)
            dx = side * f.defense_area_depth
            dw = f.defense_area_width / 2.0
            self._rect(img, min(x_line, x_line - dx), -dw, max(x_line, x_line - dx), dw, LINE)
        self._rect(img, -hx, -hy, hx, hy, LINE)
        r, c = self.to_px(np.array([[0.0, -hy], [0.0, hy]]))
        img[r[1] : r[0] + 1, c[0] - 1 : c[0] + 1] = LINE
        ring = _ring_offsets(f.centre_circle_radius * self.ppm, 2.0)
        r0, c0 = self.to_px(np.zeros(2))
        img[np.clip(r0 + ring[0], 0, self.height - 1), np.clip(c0 + ring[1], 0, self.width - 1)] = (
            LINE
        )
        img[: self.bar] = BLACK
        return img

    # -------------------------------------------------------------- drawing
    def _stamp(self, img: np.ndarray, row, col, offsets, colour) -> None:
        rr = np.clip(np.asarray(row)[..., None] + offsets[0], 0, self.height - 1)
        cc = np.clip(np.asarray(col)[..., None] + offsets[1], 0, self.width - 1)
        img[rr, cc] = colour

    def text(self, img: np.ndarray, row: int, col: int, text: str, colour, scale: int = 2) -> int:
        """Paint ``text`` (digits and ``:.-s``) at (row, col); returns the column after it."""
        for ch in text:
            mask = _GLYPH_MASKS.get(ch, _GLYPH_MASKS[" "])
            big = np.kron(mask, np.ones((scale, scale), dtype=bool))
            h, w = big.shape
            if row + h <= img.shape[0] and col + w <= img.shape[1]:
                img[row : row + h, col : col + w][big] = colour
            col += w + scale
        return col

    def draw(
        self,
        robot_poses: np.ndarray,
        ball_xy: np.ndarray,
        score: tuple[int, int] = (0, 0),
        time_s: float = 0.0,
        reported_robots: np.ndarray | None = None,
        reported_ball: np.ndarray | None = None,
        parked: np.ndarray | None = None,
    ) -> np.ndarray:
        """One frame: true robots (n, 3) and ball; camera reports as rings if given."""
        img = self._background.copy()
        n = robot_poses.shape[0]
        m = self.n_per_team
        rows, cols = self.to_px(robot_poses[:, :2])
        if reported_robots is not None:
            rr, rc = self.to_px(reported_robots[:, :2])
            self._stamp(img, rr, rc, self._report_ring, WHITE)
        if reported_ball is not None:
            br, bc = self.to_px(reported_ball[:2])
            self._stamp(img, br, bc, self._ball_ring, WHITE)
        for i in range(n):
            if parked is not None and parked[i]:
                continue
            colour = BLUE if i < m else YELLOW
            self._stamp(img, rows[i], cols[i], self._robot_disk, colour)
            h = robot_poses[i, 2]
            t = np.linspace(0.0, 1.0, max(int(self.robot_radius_px), 2))
            hr = np.rint(rows[i] - np.sin(h) * t * self.robot_radius_px).astype(np.intp)
            hc = np.rint(cols[i] + np.cos(h) * t * self.robot_radius_px).astype(np.intp)
            ink = WHITE if i < m else BLACK
            img[np.clip(hr, 0, self.height - 1), np.clip(hc, 0, self.width - 1)] = ink
            scale = 1 if self.robot_radius_px < 8 else 2
            self.text(
                img, int(rows[i]) - 2 * scale, int(cols[i]) - scale - 1, str(i % m), ink, scale
            )
        brow, bcol = self.to_px(np.asarray(ball_xy)[:2])
        self._stamp(img, brow, bcol, self._ball_disk, BALL)
        col = self.text(img, 4, 6, f"{int(score[0])}", BLUE)
        col = self.text(img, 4, col, ":", WHITE)
        col = self.text(img, 4, col, f"{int(score[1])}", YELLOW)
        self.text(img, 4, col + 16, f"{time_s:5.1f}s".strip(), WHITE)
        return img


class HumanWindow:
    """One cached matplotlib window that shows frames (``render_mode="human"``)."""

    def __init__(self, fps: float) -> None:
        self.fps = fps
        self._fig = None
        self._image = None

    def show(self, frame: np.ndarray) -> None:
        import matplotlib
        import matplotlib.pyplot as plt

        if self._fig is None:
            self._fig, ax = plt.subplots(figsize=(frame.shape[1] / 100, frame.shape[0] / 100))
            ax.set_axis_off()
            self._fig.subplots_adjust(0, 0, 1, 1)
            self._image = ax.imshow(frame)
        else:
            self._image.set_data(frame)
        interactive = matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo")
        if interactive:
            plt.pause(1.0 / self.fps)
        else:
            self._fig.canvas.draw_idle()

    def close(self) -> None:
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig, self._image = None, None
