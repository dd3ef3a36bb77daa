"""Reproduction ``soccer-drift``: the direction-dependent drift of open-loop driving, Pruter,
Burchardt and Salomon (2007), Sect. 2.2, Figs. 5-6 (in kind).

The chapter's experiment: a robot at the centre of a 1 m circle drives with the wheel speeds of
Eq. 1 (no feedback) in 12 directions phi. Stage 1 measures its change of orientation delta
alpha; stage 2 corrects the rear wheel by hand until the orientation stays constant (Fig. 5
plots that correction against phi) and measures the drift delta phi that remains (Fig. 6,
about -10 ... 15 degrees). We run both stages in the soccer world on the paper's field, for
several robots (each robot seed draws the default per-robot variation: wheel radii, motor gains,
per-wheel grip, CoM offset): stage 1 as is, stage 2 with the rear-wheel correction found by the
secant method instead of by hand. The chapter drove at "moderate speed"; we drive at 1 m/s.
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

__all__ = ["drift_tables", "run"]

N_DIRECTIONS = 12  # the chapter's 12 directions, 30 degrees apart
SPEED = 1.0  # m/s
# Pruter et al. 2007, Fig. 6: drift with rotation compensation, about
# -10 ... 15 degrees; Fig. 5: the correction value, about -6 ... 5 (units not stated).
PAPER_FIG6 = (-10.0, 15.0)
PAPER_FIG5 = (-6.0, 5.0)


def drift_tables(seeds: range, compensate: bool = True,
                 variation: VariationConfig | None = None) -> dict[str, np.ndarray]:
    """For each robot seed and direction: open-loop drift and heading change (degrees), and
    with the rear wheel corrected (stage 2) the correction (% of the largest nominal wheel
    speed) and the remaining drift. Arrays (len(seeds), 12)."""
    world = SoccerWorld(field_preset("paper"), RobotConfig(), variation or VariationConfig(),
                        n_per_team=1)
    nominal = float(np.abs(drift_wheel_speeds(0.0, SPEED, world.robot)).max())
    shape = (len(seeds), N_DIRECTIONS)
    out = {key: np.full(shape, np.nan) for key in ("drift", "turn", "correction",
                                                    "compensated")}
    try:
        for i, seed in enumerate(seeds):
            for k in range(N_DIRECTIONS):
                phi = 2 * math.pi * k / N_DIRECTIONS
                open_loop = drive_open_loop(world, phi, SPEED, seed=seed)
                out["drift"][i, k] = open_loop.drift_deg
                out["turn"][i, k] = open_loop.heading_change_deg
                if compensate:
                    correction, run = compensate_rotation(world, phi, SPEED, seed=seed)
                    out["correction"][i, k] = 100.0 * correction / nominal
                    out["compensated"][i, k] = run.drift_deg
    finally:
        world.close()
    return out


def _plot(tables: dict[str, np.ndarray], ideal: dict[str, np.ndarray], seeds: range,
          path: Path, note: str) -> None:
    from matplotlib.figure import Figure

    phi = np.arange(N_DIRECTIONS) * 360 / N_DIRECTIONS
    fig = Figure(figsize=(12, 8))
    axes = fig.subplots(2, 2, sharex=True)
    panels = [
        (axes[0, 0], "turn", "stage 1: heading change delta alpha [deg]", None),
        (axes[0, 1], "correction", "stage 2: rear-wheel correction [% of wheel speed]"
         " (Fig. 5 in kind)", PAPER_FIG5),
        (axes[1, 0], "drift", "open-loop drift delta phi [deg]", PAPER_FIG6),
        (axes[1, 1], "compensated", "stage 2: drift delta phi, orientation held [deg]"
         " (Fig. 6 in kind)", PAPER_FIG6),
    ]
    for ax, key, title, paper in panels:
        for i, seed in enumerate(seeds):
            ax.plot(phi, tables[key][i], "-o", ms=3, lw=1, alpha=0.8, label=f"robot {seed}")
        ax.plot(phi, ideal[key][0], "k--", lw=1.5, label="identical robots (no variation)")
        if paper is not None:
            ax.axhspan(*paper, color="0.9", zorder=0, label="the chapter's range")
        ax.axhline(0.0, color="grey", lw=0.5)
        ax.set_title(title + note, fontsize=10)
        ax.set_xticks(phi)
    for ax in axes[1]:
        ax.set_xlabel("direction phi [deg]")
    axes[0, 0].legend(fontsize=7, ncol=2)
    fig.suptitle(f"Open-loop drift, 1 m at {SPEED:g} m/s, nominal wheel speeds (Eq. 1): "
                 "soccer world, paper field")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _range(values: np.ndarray) -> str:
    return f"{np.nanmin(values):+.1f} ... {np.nanmax(values):+.1f}"


def run(out_dir: Path, quick: bool = False) -> Reproduction:
    """Figs. 5-6 in kind; writes ``soccer_drift.png`` into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    seeds = range(1) if quick else range(8)
    tables = drift_tables(seeds)
    ideal = drift_tables(range(1), variation=VariationConfig.none())
    note = " (quick)" if quick else ""
    path = out_dir / "soccer_drift.png"
    _plot(tables, ideal, seeds, path, note)
    rep = Reproduction("soccer-drift", "Direction-dependent drift of open-loop driving "
                       "(Pruter et al. 2007, Sect. 2.2, Figs. 5-6 in kind)")
    rep.figures.append(path)
    peaks = np.nanmax(np.abs(tables["drift"]), axis=1)
    n = len(seeds)
    rep.rows += [
        Row("peak abs(delta phi), open loop, per robot [deg]",
            f"median {np.median(peaks):.1f}, range {peaks.min():.1f}-{peaks.max():.1f} "
            f"({n} robots{note})", "about 15 (Fig. 6 peak)",
            "the chapter's Fig. 6 is with the orientation held; see the stage 2 row"),
        Row("delta phi range, open loop [deg]", _range(tables["drift"]), "-10 ... +15 (Fig. 6)",
            "without rotation compensation the turn dominates the drift"),
        Row("delta alpha range over 1 m [deg]", _range(tables["turn"]),
            "not given in degrees", "stage 1 of the chapter measures it with the camera"),
        Row("delta phi range, rear wheel corrected so that delta alpha = 0 [deg]",
            _range(tables["compensated"]), "-10 ... +15 (Fig. 6)",
            "secant search on the rear wheel's speed, abs(delta alpha) < 0.05 deg"),
        Row("rear-wheel correction range [% of the wheel speed]", _range(tables["correction"]),
            "-6 ... +5 (Fig. 5, units not stated)", "Fig. 5's axis reads as a percentage"),
        Row("peak abs(delta phi) of identical robots, open loop [deg]",
            f"{np.nanmax(np.abs(ideal['drift'])):.1f}", "",
            "where one wheel carries the start it slips first; 120-degree symmetric"),
    ]
    return rep
