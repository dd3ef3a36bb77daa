"""Paired comparisons for the leaderboard: every learned or hybrid entry minus the task's best
hand-built entry, episode by episode on the same held-out seeds.

Two entries that play the same seeds meet the same missions, robots and wind, so their
difference seed by seed removes most of the between-seed spread that separate intervals carry
(a paired design; Agarwal et al. 2021 recommend intervals on the quantity compared). For each
metric the difference is (entry − best hand-built) per held-out seed, and its estimate and 95 %
bootstrap interval use the metric's own statistic (mean or IQM). An entry with several training
seeds contributes one difference per (training seed, held-out seed), resampled within each
training seed. Where a metric counts only some episodes (a mission time given completion),
only the seeds where both entries qualify are paired.

"Best hand-built" is the hand-built entry with the best estimate of the task's primary metric,
ties broken by the task's next metrics in order (on OmniNavigate every planner reaches the goal,
so collisions decide); ``random`` is hand-built too but never the best.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["paired_markdown", "paired_rows", "plot_paired"]

LEARNED_ORIGINS = ("learned", "hybrid")


def _by_seed(episodes: list[dict[str, Any]], metric: str, given: str | None
             ) -> dict[tuple[Any, int], float]:
    return {(ep.get("training_seed"), int(ep["seed"])): float(ep[metric]) for ep in episodes
            if given is None or ep.get(given) == 1}


def paired_rows(task: Any, rows: list[dict[str, Any]],
                raw: dict[str, list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """One row per learned/hybrid entry of ``task``: its differences to the best hand-built
    entry on every metric (``rows`` are ``summarise_task``'s, ranked; ``raw`` its episodes)."""
    primary = task.primary
    hand_built = [r for r in rows if r.get("origin") == "hand-built" and "error" not in r
                  and np.isfinite(r["metrics"][primary.name]["estimate"])]
    if not hand_built:
        return []

    def rank(row: dict[str, Any]) -> tuple[float, ...]:
        # The primary metric first; ties (every planner reaches the goal) go to the next metric.
        key = []
        for metric in task.metrics:
            value = row["metrics"][metric.name]["estimate"]
            value = value if np.isfinite(value) else (-np.inf if metric.higher_is_better
                                                      else np.inf)
            key.append(-value if metric.higher_is_better else value)
        return tuple(key)

    best = min(hand_built, key=rank)
    out = []
    for row in rows:
        if row.get("origin") not in LEARNED_ORIGINS or "error" in row:
            continue
        entry = {"entry": row["entry"], "origin": row["origin"],
                 "built_on": row.get("built_on", ""), "versus": best["entry"], "metrics": {}}
        for metric in task.metrics:
            ours = _by_seed(raw[row["entry"]], metric.name, metric.given)
            theirs = {seed: v for (_, seed), v in
                      _by_seed(raw[best["entry"]], metric.name, metric.given).items()}
            keys = sorted((k for k in ours if k[1] in theirs),
                          key=lambda k: (k[0] is None, k[0] or 0, k[1]))
            diffs = np.array([ours[k] - theirs[k[1]] for k in keys])
            training = sorted({k[0] for k in keys}, key=lambda s: (s is None, s or 0))
            strata = (np.array([training.index(k[0]) for k in keys]) if len(training) > 1
                      else None)
            interval = metric.estimate(diffs, strata).as_dict()
            better = (interval["low"] > 0) if metric.higher_is_better else (interval["high"] < 0)
            worse = (interval["high"] < 0) if metric.higher_is_better else (interval["low"] > 0)
            entry["metrics"][metric.name] = {**interval, "verdict": "better" if better else
                                             "worse" if worse else "level"}
        out.append(entry)
    return out


def paired_markdown(task: Any, paired: list[dict[str, Any]]) -> str:
    if not paired:
        return ""
    header = " | ".join(f"Δ {m.name}" + (" (IQM)" if m.statistic == "iqm" else "")
                        for m in task.metrics)
    lines = [f"Paired by seed against the best hand-built entry (**{paired[0]['versus']}**): "
             "entry − hand-built, estimate [95 % interval]; ✔ the interval excludes zero in the "
             "entry's favour, ✘ against it.", "",
             f"| entry | kind | {header} |", "|---" * (len(task.metrics) + 2) + "|"]
    marks = {"better": " ✔", "worse": " ✘", "level": ""}
    for row in paired:
        cells = []
        for m in task.metrics:
            d = row["metrics"][m.name]
            text = "—" if not np.isfinite(d["estimate"]) else (
                f"{d['estimate']:+.3g} [{d['low']:+.3g}, {d['high']:+.3g}]")
            cells.append(text + marks[d["verdict"]])
        kind = row["origin"] + (f" ({row['built_on']})" if row["built_on"] else "")
        lines.append(f"| {row['entry']} | {kind} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_paired(tasks: list[Any], paired_by_task: dict[str, list[dict[str, Any]]],
                out: Path) -> Path | None:
    """One panel per task: the headline metric's paired difference of every learned/hybrid
    entry, with its interval and the zero line (the best hand-built entry)."""
    shown = [t for t in tasks if paired_by_task.get(t.env_id)]
    if not shown:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(shown), figsize=(4.2 * len(shown), 2.8), dpi=100,
                             squeeze=False)
    colours = {"better": "tab:green", "worse": "tab:red", "level": "0.4"}
    for ax, task in zip(axes[0], shown, strict=True):
        rows = paired_by_task[task.env_id]
        metric = task.headline_metric
        name = metric.name
        y = np.arange(len(rows))
        for k, row in enumerate(rows):
            d = row["metrics"][name]
            if not np.isfinite(d["estimate"]):
                continue
            ax.errorbar([d["estimate"]], [k], xerr=[[d["estimate"] - d["low"]],
                                                    [d["high"] - d["estimate"]]],
                        fmt="o", color=colours[d["verdict"]], capsize=3)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_yticks(y)
        ax.set_yticklabels([r["entry"] for r in rows], fontsize=8)
        ax.invert_yaxis()
        better = "right" if metric.higher_is_better else "left"
        ax.set_title(f"{task.env_id.split('/')[-1]}: Δ {name}\nvs {rows[0]['versus']} "
                     f"(better to the {better})", fontsize=9)
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle("learned and hybrid entries minus the best hand-built entry, paired by seed",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
