"""Reproduction ``soccer-drift``: the systematic drift of open-loop driving, Pruter, Burchardt
and Salomon (2007), Sect. 2.2, Figs. 5-6 (in kind).

The chapter's experiment: a robot at the centre of a 1 m circle drives with the wheel speeds of
Eq. 1 (no feedback) in 12 directions phi. Stage 1 measures its change of orientation delta
alpha; stage 2 corrects the rear wheel by hand until the orientation stays constant (Fig. 5
plots that correction against phi) and measures the drift delta phi that remains (Fig. 6, at
four speeds V1-V4). We run both stages in the soccer world on the paper's field for several
robots (each robot seed draws the default per-robot variation: wheel radii and mounting angles,
motor gains, per-wheel grip and roller friction, CoM offset), stage 2 with the rear-wheel
correction found by the secant method instead of by hand, at four speeds. A robot's curve is
its own and repeats: each robot is driven again from two other start poses (elsewhere on the
field, turned), and the curves are compared.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mavsoccer.agents.reproduce import Reproduction, Row
from mavsoccer.envs.soccer.drive import RobotConfig, VariationConfig, drift_wheel_speeds
from mavsoccer.envs.soccer.field import field_preset
from mavsoccer.envs.soccer.open_loop import compensate_rotation, drive_open_loop
from mavsoccer.envs.soccer.world import SoccerWorld

__all__ = ["REPEAT_STARTS", "SPEEDS", "drift_tables", "run"]

N_DIRECTIONS = 12  # the chapter's 12 directions, 30 degrees apart
# Four speeds as the chapter's V1-V4 (not given in m/s; the robots drove at "moderate speed").
SPEEDS = (0.5, 0.75, 1.0, 1.25)
# The start poses of the repeat runs (x, y, heading): the first is the experiment's own.
REPEAT_STARTS = ((0.0, 0.0, 0.0), (0.4, -0.3, 1.2), (-0.3, 0.2, -2.5))
# Pruter et al. 2007, Fig. 6: drift with rotation compensation, about -10 ... 15 degrees (five
# times Fig. 11's -3.5 ... 2.5 after the map, Sect. 2.4); Fig. 5: the correction value, about
# -6 ... 5 (units not stated).
PAPER_FIG6 = (-10.0, 15.0)
PAPER_FIG5 = (-6.0, 5.0)


def drift_tables(seeds: range | tuple, speeds: tuple = SPEEDS, compensate: bool = True,
                 variation: VariationConfig | None = None,
                 start: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> dict[str, np.ndarray]:
    """For each robot seed, speed and direction: open-loop drift and heading change (degrees),
    and with the rear wheel corrected (stage 2) the correction (% of the largest nominal wheel
    speed) and the remaining drift. Arrays (len(seeds), len(speeds), 12)."""
    world = SoccerWorld(field_preset("paper"), RobotConfig(), variation or VariationConfig(),
                        n_per_team=1)
    shape = (len(seeds), len(speeds), N_DIRECTIONS)
    out = {key: np.full(shape, np.nan) for key in ("drift", "turn", "correction",
                                                    "compensated")}
    try:
        for i, seed in enumerate(seeds):
            for s, speed in enumerate(speeds):
                nominal = float(np.abs(drift_wheel_speeds(0.0, speed, world.robot)).max())
                for k in range(N_DIRECTIONS):
                    phi = 2 * math.pi * k / N_DIRECTIONS
                    open_loop = drive_open_loop(world, phi, speed, seed=seed, start=start)
                    out["drift"][i, s, k] = open_loop.drift_deg
                    out["turn"][i, s, k] = open_loop.heading_change_deg
                    if compensate:
                        correction, held = compensate_rotation(world, phi, speed, seed=seed,
                                                               start=start)
                        out["correction"][i, s, k] = 100.0 * correction / nominal
                        out["compensated"][i, s, k] = held.drift_deg
    finally:
        world.close()
    return out


def repeatability(seeds: range | tuple, speeds: tuple = SPEEDS,
                  variation: VariationConfig | None = None) -> dict[str, np.ndarray]:
    """Stage 2 from every start in ``REPEAT_STARTS``: ``curves`` (starts, robots, speeds, 12),
    ``amplitude`` (robots, speeds) the first start's peak abs(delta phi) and ``spread``
    (robots, speeds) the largest difference of a repeat from it, degrees."""
    curves = np.array([drift_tables(seeds, speeds, variation=variation,
                                    start=start)["compensated"] for start in REPEAT_STARTS])
    return {"curves": curves, "amplitude": np.abs(curves[0]).max(axis=-1),
            "spread": np.abs(curves[1:] - curves[0]).max(axis=(0, -1))}


def _plot(tables: dict[str, np.ndarray], ideal: dict[str, np.ndarray], repeats: np.ndarray,
          seeds, speeds: tuple, path: Path, note: str) -> None:
    from matplotlib.figure import Figure

    phi = np.arange(N_DIRECTIONS) * 360 / N_DIRECTIONS
    shown = min(len(seeds), 4)
    fig = Figure(figsize=(13, 4.2 * (1 + (shown + 1) // 2)))
    grid = fig.add_gridspec(1 + (shown + 1) // 2, 2)
    colours = ["#3060d0", "#40a040", "#d08020", "#c04030"]
    for r in range(shown):
        ax = fig.add_subplot(grid[1 + r // 2, r % 2])
        for s, speed in enumerate(speeds):
            ax.plot(phi, tables["compensated"][r, s], "-o", ms=3, color=colours[s % 4],
                    label=f"{speed:g} m/s")
            if r < repeats.shape[1]:
                for repeat in repeats[1:, r, s]:
                    ax.plot(phi, repeat, ":", lw=1, color=colours[s % 4])
        ax.axhspan(*PAPER_FIG6, color="0.92", zorder=0, label="the chapter's range")
        ax.axhline(0.0, color="grey", lw=0.5)
        ax.set_title(f"robot {seeds[r]}: drift delta phi, orientation held (Fig. 6 in kind;"
                     f" dotted: repeats from other starts){note}", fontsize=9)
        ax.set_xticks(phi)
        ax.set_xlabel("direction phi [deg]")
        ax.legend(fontsize=7, ncol=3)
    ax = fig.add_subplot(grid[0, 0])
    middle = len(speeds) // 2
    for r in range(len(seeds)):
        ax.plot(phi, tables["turn"][r, middle], "-o", ms=3, lw=1, alpha=0.8,
                label=f"robot {seeds[r]}")
    ax.plot(phi, ideal["turn"][0, middle], "k--", lw=1.5, label="identical robots")
    ax.set_title(f"stage 1: heading change delta alpha over 1 m at {speeds[middle]:g} m/s "
                 f"[deg]{note}", fontsize=9)
    ax.set_xticks(phi)
    ax.legend(fontsize=7, ncol=2)
    ax = fig.add_subplot(grid[0, 1])
    for r in range(len(seeds)):
        ax.plot(phi, tables["correction"][r, middle], "-o", ms=3, lw=1, alpha=0.8)
    ax.plot(phi, ideal["correction"][0, middle], "k--", lw=1.5)
    ax.axhspan(*PAPER_FIG5, color="0.92", zorder=0)
    ax.set_title("stage 2: rear-wheel correction [% of wheel speed] (Fig. 5 in kind)",
                 fontsize=9)
    ax.set_xticks(phi)
    fig.suptitle("Open-loop drift over 1 m, nominal wheel speeds (Eq. 1): soccer world, "
                 "paper field")
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def _range(values: np.ndarray) -> str:
    return f"{np.nanmin(values):+.1f} ... {np.nanmax(values):+.1f}"


def run(out_dir: Path, quick: bool = False) -> Reproduction:
    """Figs. 5-6 in kind; writes ``soccer_drift.png`` into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    seeds = (0,) if quick else tuple(range(6))
    speeds = SPEEDS[::3] if quick else SPEEDS
    tables = drift_tables(seeds, speeds)
    ideal = drift_tables((0,), speeds, variation=VariationConfig.none())
    repeats = repeatability(seeds[:2], speeds)
    note = " (quick)" if quick else ""
    path = out_dir / "soccer_drift.png"
    _plot(tables, ideal, repeats["curves"], seeds, speeds, path, note)
    rep = Reproduction("soccer-drift", "Systematic drift of open-loop driving "
                       "(Pruter et al. 2007, Sect. 2.2, Figs. 5-6 in kind)")
    rep.figures.append(path)
    peaks = np.nanmax(np.abs(tables["compensated"]), axis=2)  # (robots, speeds)
    spread = repeats["spread"] / repeats["amplitude"]
    by_speed = ", ".join(f"{v:g}: {np.median(peaks[:, s]):.1f}" for s, v in enumerate(speeds))
    n = len(seeds)
    rep.rows += [
        Row("peak abs(delta phi), orientation held, median over robots, by speed [m/s: deg]",
            by_speed + f" ({n} robots{note})", "up to about 15, four speeds (Fig. 6)",
            "rear wheel corrected by secant search until abs(delta alpha) < 0.05 deg"),
        Row("delta phi range, orientation held [deg]", _range(tables["compensated"]),
            "about -10 ... +15 (Fig. 6)", "all robots and speeds"),
        Row("repeat runs from other start poses: largest difference / the curve's peak",
            f"{np.nanmax(spread):.2f} (median {np.nanmedian(spread):.2f})",
            "the drift is systematic per robot",
            f"robots {', '.join(map(str, seeds[:2]))}, {len(REPEAT_STARTS) - 1} repeats each"),
        Row("delta phi range, open loop [deg]", _range(tables["drift"]), "",
            "without rotation compensation the turn dominates the drift"),
        Row("delta alpha range over 1 m [deg]", _range(tables["turn"]),
            "not given in degrees", "stage 1 of the chapter measures it with the camera"),
        Row("rear-wheel correction range [% of the wheel speed]", _range(tables["correction"]),
            "-6 ... +5 (Fig. 5, units not stated)", "Fig. 5's axis reads as a percentage"),
        Row("peak abs(delta phi) of identical robots, orientation held, by speed [deg]",
            ", ".join(f"{v:g}: {np.nanmax(np.abs(ideal['compensated'][0, s])):.1f}"
                      for s, v in enumerate(speeds)), "",
            "no variation: only where a start slips (faster), with the drive's symmetry"),
    ]
    return rep
