"""The leaderboard: every entry on every task it can play, on fixed held-out seeds.

Protocol (one for all entries):

- seeds ``HELD_OUT_SEED_BASE + i`` for ``i < episodes`` — never used by training or model
  selection (``agents/evaluate.py``);
- deterministic actions; each task's env with the task's keyword arguments; an entry whose
  checkpoint was trained with other env kwargs is not silently played on a different task;
- per metric, a point estimate (mean, or IQM where a few outlying episodes would dominate the
  mean) with a 95 % percentile-bootstrap interval (``agents/stats.py``);
- 5v5: a round robin between the team entries, every pairing played from both sides, with a
  cross table of goal differences and openskill/Elo ratings (``agents/ratings.py``).

Outputs: ``leaderboard.md``, ``leaderboard.json`` and one PNG per task in the output folder.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.evaluate import HELD_OUT_SEED_BASE, evaluate_agent, map_jobs
from mavsoccer.agents.stats import Interval, bootstrap_interval, iqm, mean

__all__ = ["Entry", "MetricSpec", "TASKS", "TaskSpec", "run_leaderboard"]

MAV = "mavsoccer/MAVWaypoint-v0"
DRIVE = "mavsoccer/OmniDrive-v0"
GOTO = "mavsoccer/OmniGoTo-v0"
NAVIGATE = "mavsoccer/OmniNavigate-v0"
SOCCER = "mavsoccer/OmniSoccer5v5-v0"


@dataclass(frozen=True)
class MetricSpec:
    name: str
    higher_is_better: bool
    statistic: str = "mean"  # "mean" for rates and counts, "iqm" for heavy-tailed errors/times
    # Count only the episodes where this 0/1 metric is 1: a mission time means something only
    # for completed missions (a crash after 5 s is not a fast mission).
    given: str | None = None

    def estimate(self, values: np.ndarray, strata: np.ndarray | None = None) -> Interval:
        stat = iqm if self.statistic == "iqm" else mean
        return bootstrap_interval(values, statistic=stat, strata=strata)


@dataclass(frozen=True)
class TaskSpec:
    env_id: str
    metrics: tuple[MetricSpec, ...]
    episodes: int  # default budget
    full_episodes: int  # --full
    env_kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def primary(self) -> MetricSpec:
        return self.metrics[0]


TASKS: dict[str, TaskSpec] = {
    MAV: TaskSpec(MAV, (
        MetricSpec("completed", True), MetricSpec("time_s", False, "iqm", given="completed"),
        MetricSpec("cross_track_m", False, "iqm"), MetricSpec("roll_rms_deg", False, "iqm"),
        MetricSpec("pitch_rms_deg", False, "iqm"), MetricSpec("course_rms_deg", False, "iqm"),
        MetricSpec("position_rms_m", False, "iqm"),
    ), episodes=20, full_episodes=50),
    DRIVE: TaskSpec(DRIVE, (MetricSpec("drift_deg", False, "iqm"),), episodes=50,
                    full_episodes=100),
    GOTO: TaskSpec(GOTO, (
        MetricSpec("final_error_m", False, "iqm"), MetricSpec("overshoot_m", False, "iqm"),
        MetricSpec("settle_time_s", False, "iqm"),
    ), episodes=50, full_episodes=100),
    NAVIGATE: TaskSpec(NAVIGATE, (
        MetricSpec("success", True), MetricSpec("collisions", False),
        MetricSpec("time_s", False, "iqm", given="success"),
    ), episodes=50, full_episodes=100),
}


@dataclass(frozen=True)
class Entry:
    """A leaderboard entry: a registered agent name or a checkpoint path (picklable)."""

    name: str
    kind: str  # "baseline" or "checkpoint"
    source: str  # the agent name or the checkpoint path
    env_id: str | None = None  # a checkpoint's training env
    env_kwargs: dict[str, Any] = field(default_factory=dict)  # ... and its kwargs
    origin: str = "hand-built"  # hand-built / learned / hybrid (agents/zoo.py Provenance)
    built_on: str = ""  # e.g. "ppo", "ppo residual on guidance"

    def factory(self):
        if self.kind == "baseline":
            from mavsoccer.baselines import make_agent

            return lambda env: make_agent(self.source, env)
        from mavsoccer.agents.policy_agent import checkpoint_agent

        return lambda env: checkpoint_agent(env, self.source)


def entries_for_task(task: TaskSpec, checkpoints: Sequence[Entry]) -> tuple[list[Entry], list[str]]:
    """The registered agents for the task plus the checkpoints trained on it; and skip notes."""
    from mavsoccer.baselines import AGENTS, agents_for_env

    entries = [Entry(name, "baseline", name, origin=AGENTS[name].kind)
               for name in agents_for_env(task.env_id)]
    notes = []
    for entry in checkpoints:
        if entry.env_id != task.env_id:
            continue
        if entry.env_kwargs != task.env_kwargs:
            notes.append(f"{entry.name} skipped on {task.env_id}: trained with env kwargs "
                         f"{entry.env_kwargs}, the task uses {task.env_kwargs}")
            continue
        entries.append(entry)
    return entries, notes


def _evaluate_job(job: tuple[TaskSpec, Entry, int]) -> dict[str, Any]:
    task, entry, episodes = job
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    result = evaluate_agent(task.env_id, entry.factory(), entry.name, episodes,
                            HELD_OUT_SEED_BASE, task.env_kwargs, progress=False)
    return {"task": task.env_id, "entry": entry.name, "kind": entry.kind,
            "origin": entry.origin, "built_on": entry.built_on, **result}


def summarise_task(task: TaskSpec, results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for result in results:
        row = {"entry": result["entry"], "kind": result["kind"], "metrics": {},
               "origin": result.get("origin", ""), "built_on": result.get("built_on", "")}
        for metric in task.metrics:
            episodes = [ep for ep in result["episodes"]
                        if metric.given is None or ep.get(metric.given) == 1]
            values = np.array([ep[metric.name] for ep in episodes], dtype=float)
            row["metrics"][metric.name] = metric.estimate(values).as_dict()
        rows.append(row)
    primary = task.primary
    sign = -1.0 if primary.higher_is_better else 1.0

    def key(row: dict[str, Any]) -> float:
        value = row["metrics"][primary.name]["estimate"]
        return sign * value if np.isfinite(value) else np.inf

    return sorted(rows, key=key)


def _interval_text(d: dict[str, float]) -> str:
    return Interval(d["estimate"], d["low"], d["high"], int(d["n"])).format()


def task_markdown(task: TaskSpec, rows: list[dict[str, Any]], episodes: int) -> str:
    names = [m.name + (" (IQM)" if m.statistic == "iqm" else "")
             + (f" if {m.given}" if m.given else "") for m in task.metrics]
    arrows = ["↑" if m.higher_is_better else "↓" for m in task.metrics]
    header = " | ".join(f"{n} {a}" for n, a in zip(names, arrows, strict=True))
    lines = [f"### {task.env_id}", "",
             f"{episodes} held-out episodes per entry; estimate [95 % bootstrap interval].", "",
             f"| entry | {header} |", "|---" * (len(names) + 1) + "|"]
    for row in rows:
        cells = [_interval_text(row["metrics"][m.name]) for m in task.metrics]
        lines.append(f"| {row['entry']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_task(task: TaskSpec, rows: list[dict[str, Any]], out: Path) -> Path:
    """Dot-and-whisker plot of every metric of the task, one panel per metric."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(task.metrics)
    cols = min(n, 4)
    grid_rows = -(-n // cols)
    fig, axes = plt.subplots(grid_rows, cols, figsize=(3.3 * cols + 1.5,
                             grid_rows * (0.4 * len(rows) + 1.3)), dpi=100, squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    labels = [row["entry"] for row in rows]
    y = np.arange(len(rows))
    for k, (ax, metric) in enumerate(zip(axes.ravel(), task.metrics, strict=False)):
        est = np.array([row["metrics"][metric.name]["estimate"] for row in rows])
        low = np.array([row["metrics"][metric.name]["low"] for row in rows])
        high = np.array([row["metrics"][metric.name]["high"] for row in rows])
        colors = ["tab:orange" if row["kind"] == "checkpoint" else "tab:blue" for row in rows]
        ok = np.isfinite(est)
        ax.errorbar(est[ok], y[ok], xerr=[est[ok] - low[ok], high[ok] - est[ok]], fmt="none",
                    ecolor="0.4", capsize=3)
        ax.scatter(est[ok], y[ok], c=[c for c, k in zip(colors, ok, strict=True) if k], zorder=3)
        arrow = "higher is better" if metric.higher_is_better else "lower is better"
        stat = "IQM" if metric.statistic == "iqm" else "mean"
        given = f", {metric.given} only" if metric.given else ""
        ax.set_title(f"{metric.name} ({stat}{given})\n{arrow}", fontsize=9)
        ax.set_yticks(y)
        ax.set_yticklabels(labels if k % cols == 0 else [])
        ax.invert_yaxis()
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle(f"{task.env_id} (blue: hand-built / random, orange: trained)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def run_leaderboard(out_dir: Path, checkpoints: Sequence[Entry] = (), tasks: Sequence[str] | None
                    = None, episodes: int | None = None, full: bool = False, workers: int = 2,
                    soccer: bool = True, progress: bool = True) -> dict[str, Any]:
    """Evaluate everything, write ``leaderboard.{md,json}`` and PNGs; returns the JSON dict."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    chosen = [TASKS[t] for t in (tasks or TASKS) if t in TASKS]
    jobs, notes = [], []
    for task in chosen:
        n = episodes or (task.full_episodes if full else task.episodes)
        task_entries, task_notes = entries_for_task(task, checkpoints)
        notes += task_notes
        jobs += [(task, entry, n) for entry in task_entries]
    start = time.perf_counter()
    results = map_jobs(_evaluate_job, jobs, workers, "leaderboard", progress)

    report: dict[str, Any] = {"protocol": {
        "held_out_seed_base": HELD_OUT_SEED_BASE, "deterministic": True,
        "interval": "95 % percentile bootstrap, 2000 resamples"}, "tasks": {}, "notes": notes}
    sections = []
    for task in chosen:
        task_results = [r for r in results if r["task"] == task.env_id]
        if not task_results:
            continue
        rows = summarise_task(task, task_results)
        n = len(task_results[0]["episodes"])
        report["tasks"][task.env_id] = {"episodes": n, "rows": rows,
                                        "raw": {r["entry"]: r["episodes"] for r in task_results}}
        sections.append(task_markdown(task, rows, n))
        figure = out_dir / f"leaderboard_{task.env_id.split('/')[-1]}.png"
        plot_task(task, rows, figure)
        sections.append(f"![{task.env_id}]({figure.name})\n")
    if soccer:
        from mavsoccer.agents.round_robin import run_round_robin

        soccer_report = run_round_robin(out_dir, checkpoints, full=full, progress=progress,
                                        workers=workers, matches=episodes)
        report["soccer"] = soccer_report["json"]
        sections.append(soccer_report["markdown"])
    report["wall_time_s"] = round(time.perf_counter() - start, 1)
    header = ["# mavsoccer leaderboard", "",
              f"Held-out seeds from {HELD_OUT_SEED_BASE}; deterministic actions; "
              f"{report['wall_time_s']:.0f} s wall time.", ""]
    if notes:
        header += ["Notes:", *[f"- {note}" for note in notes], ""]
    (out_dir / "leaderboard.md").write_text("\n".join(header) + "\n".join(sections))
    (out_dir / "leaderboard.json").write_text(json.dumps(report, indent=2, allow_nan=True))
    return report
