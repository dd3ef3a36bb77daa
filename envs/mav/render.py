"""Pictures of a flight: map (path, waypoints, truth vs estimate), attitude and altitude.

Used by the env's ``render()`` (rgb_array and human) and by ``mavsoccer demo``. matplotlib is
imported only when a picture is drawn, so ``import mavsoccer.envs`` stays light.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["FlightHistory", "draw_flight", "figure_to_rgb", "save_figure"]

_ROW_FIELDS = [0, 1, 2, 6, 7, 13]  # pn, pe, h, phi, theta, chi in Estimate field order


class FlightHistory:
    """Truth and estimate samples at the agent rate: t, pn, pe, h, phi, theta, chi (each)."""

    FIELDS = ("t", "pn", "pe", "h", "phi", "theta", "chi")

    def __init__(self) -> None:
        self.truth: list[tuple[float, ...]] = []
        self.estimate: list[tuple[float, ...]] = []

    def clear(self) -> None:
        self.truth.clear()
        self.estimate.clear()

    def append(self, t: float, truth: Any, estimate: Any) -> None:
        self.truth.append((t, truth.pn, truth.pe, truth.h, truth.phi, truth.theta, truth.chi))
        self.estimate.append((t, estimate.pn, estimate.pe, estimate.h, estimate.phi,
                              estimate.theta, estimate.chi))

    def append_rows(self, t: float, truth: np.ndarray, estimate: np.ndarray) -> None:
        """``append`` from rows in ``Estimate`` field order (the compiled flight's arrays)."""
        self.truth.append((t, *truth[_ROW_FIELDS].tolist()))
        self.estimate.append((t, *estimate[_ROW_FIELDS].tolist()))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        n = len(self.FIELDS)
        return (np.array(self.truth, dtype=float).reshape(-1, n),
                np.array(self.estimate, dtype=float).reshape(-1, n))


def draw_flight(
    history: FlightHistory, path: np.ndarray, active: int | None = None,
    title: str = "", size: tuple[float, float] = (9.0, 6.0), dpi: int = 80,
):
    """A matplotlib Figure (Agg canvas): map on the left, roll/pitch and altitude on the right.

    ``path`` is the mission's (k + 1, 3) array of start and waypoints (north, east, altitude).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    truth, est = history.arrays()
    fig = Figure(figsize=size, dpi=dpi)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.3, 1.0))
    ax_map = fig.add_subplot(grid[:, 0])
    ax_att = fig.add_subplot(grid[0, 1])
    ax_alt = fig.add_subplot(grid[1, 1], sharex=ax_att)

    # Map: east to the right, north up.
    ax_map.plot(path[:, 1], path[:, 0], "k--", lw=0.8, label="waypoint legs")
    ax_map.plot(path[1:, 1], path[1:, 0], "ks", ms=5, mfc="none")
    if active is not None and 0 <= active < len(path) - 1:
        ax_map.plot(path[active + 1, 1], path[active + 1, 0], "rs", ms=7, label="active")
    ax_map.plot(path[0, 1], path[0, 0], "g^", ms=7, label="start")
    if len(truth):
        ax_map.plot(truth[:, 2], truth[:, 1], "b-", lw=1.2, label="truth")
        ax_map.plot(est[:, 2], est[:, 1], "r:", lw=1.2, label="estimate")
    ax_map.set_xlabel("east (m)")
    ax_map.set_ylabel("north (m)")
    ax_map.set_aspect("equal", adjustable="datalim")
    ax_map.legend(loc="best", fontsize=7)
    ax_map.set_title(title or "waypoint flight", fontsize=9)

    if len(truth):
        t = truth[:, 0]
        ax_att.plot(t, np.degrees(truth[:, 4]), "b-", lw=1.0, label="roll")
        ax_att.plot(t, np.degrees(est[:, 4]), "b:", lw=1.0, label="roll est.")
        ax_att.plot(t, np.degrees(truth[:, 5]), "g-", lw=1.0, label="pitch")
        ax_att.plot(t, np.degrees(est[:, 5]), "g:", lw=1.0, label="pitch est.")
        ax_alt.plot(t, truth[:, 3], "b-", lw=1.0, label="truth")
        ax_alt.plot(t, est[:, 3], "r:", lw=1.0, label="estimate")
    ax_att.set_ylabel("attitude (deg)")
    ax_att.legend(loc="best", fontsize=6, ncol=2)
    ax_alt.set_ylabel("altitude (m)")
    ax_alt.set_xlabel("time (s)")
    ax_alt.legend(loc="best", fontsize=6)
    fig.tight_layout()
    return fig


def figure_to_rgb(fig) -> np.ndarray:
    """The figure's pixels as an (H, W, 3) uint8 array."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def save_figure(fig, out: Path | str) -> Path:
    """Write a figure to ``out`` (parents created)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    return out

