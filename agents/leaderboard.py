"""The leaderboard: every entry on every task it can play, on fixed held-out seeds.

Protocol (one for all entries):

- seeds ``HELD_OUT_SEED_BASE + i`` for ``i < episodes`` — never used by training or model
  selection (``agents/evaluate.py``);
- deterministic actions; each task's env with the task's keyword arguments; an entry whose
  checkpoint was trained with other env kwargs is not silently played on a different task;
- per metric, a point estimate (mean, or IQM where a few outlying episodes would dominate the
  mean) with a 95 % percentile-bootstrap interval (``agents/stats.py``);
- 5v5: a round robin between the team entries, every pairing played from both sides, with a
  cross table of goal differences and openskill/Elo ratings (``agents/ratings.py``);
- an entry with several training seeds (one checkpoint each) plays every held-out seed with
  every checkpoint; its interval resamples episodes within each training seed (stratified
  bootstrap, Agarwal et al. 2021, "Deep RL at the Edge of the Statistical Precipice", §4).

Every (entry, task, seed) is one unit of work (``agents/dispatch.py``): the units run serially,
on local processes or on Ray (``agents/executor.py``), each result is written to
``leaderboard_units.jsonl`` as it arrives, and a rerun resumes from that file
(``agents/results_store.py``). An entry that crashes is reported in its row; the others finish.

Outputs: ``leaderboard.md``, ``leaderboard.json`` and one PNG per task in the output folder.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.dispatch import EpisodeJob, play_jobs
from mavsoccer.agents.evaluate import HELD_OUT_SEED_BASE
from mavsoccer.agents.executor import Executor, make_executor
from mavsoccer.agents.paired import paired_markdown, paired_rows, plot_paired
from mavsoccer.agents.results_store import ResultsStore
from mavsoccer.agents.stats import Interval, bootstrap_interval, iqm, mean
from mavsoccer.envs import MAV_WAYPOINT, OMNI_DRIVE, OMNI_GOTO, OMNI_NAVIGATE, OMNI_SOCCER_5V5

__all__ = ["Entry", "MetricSpec", "TASKS", "TaskSpec", "gather_rows", "run_leaderboard",
           "task_jobs"]

MAV, DRIVE, GOTO, NAVIGATE, SOCCER = (MAV_WAYPOINT, OMNI_DRIVE, OMNI_GOTO, OMNI_NAVIGATE,
                                      OMNI_SOCCER_5V5)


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
    # The metric the paired comparison plots (the one a method of the chapter set out to
    # improve); the primary (ranking) metric when empty.
    headline: str = ""

    @property
    def primary(self) -> MetricSpec:
        return self.metrics[0]

    @property
    def headline_metric(self) -> MetricSpec:
        return next((m for m in self.metrics if m.name == self.headline), self.primary)


TASKS: dict[str, TaskSpec] = {
    MAV: TaskSpec(MAV, (
        MetricSpec("completed", True), MetricSpec("time_s", False, "iqm", given="completed"),
        MetricSpec("cross_track_m", False, "iqm"), MetricSpec("roll_rms_deg", False, "iqm"),
        MetricSpec("pitch_rms_deg", False, "iqm"), MetricSpec("course_rms_deg", False, "iqm"),
        MetricSpec("position_rms_m", False, "iqm"),
    ), episodes=20, full_episodes=50, headline="cross_track_m"),
    DRIVE: TaskSpec(DRIVE, (MetricSpec("drift_deg", False, "iqm"),), episodes=50,
                    full_episodes=100),
    GOTO: TaskSpec(GOTO, (
        MetricSpec("final_error_m", False, "iqm"), MetricSpec("overshoot_m", False, "iqm"),
        MetricSpec("settle_time_s", False, "iqm"),
    ), episodes=50, full_episodes=100, headline="settle_time_s"),
    NAVIGATE: TaskSpec(NAVIGATE, (
        MetricSpec("success", True), MetricSpec("collisions", False),
        MetricSpec("time_s", False, "iqm", given="success"),
    ), episodes=50, full_episodes=100, headline="collisions"),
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
    training_seed: int | None = None  # one of several checkpoints of one entry (same name)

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


def summarise_task(task: TaskSpec, results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per entry: every metric's estimate and interval, stratified by training seed
    where the entry has several; ranked by the primary metric, crashed entries last."""
    rows = []
    for result in results:
        seeds = sorted({ep.get("training_seed") for ep in result["episodes"]},
                       key=lambda s: (s is None, s))
        row = {"entry": result["entry"], "kind": result["kind"], "metrics": {},
               "origin": result.get("origin", ""), "built_on": result.get("built_on", ""),
               "training_seeds": [s for s in seeds if s is not None]}
        if result.get("error"):
            row["error"] = result["error"]
        for metric in task.metrics:
            episodes = [ep for ep in result["episodes"]
                        if metric.given is None or ep.get(metric.given) == 1]
            values = np.array([ep[metric.name] for ep in episodes], dtype=float)
            strata = None
            if len(seeds) > 1:
                strata = np.array([seeds.index(ep.get("training_seed")) for ep in episodes])
            row["metrics"][metric.name] = metric.estimate(values, strata).as_dict()
        rows.append(row)
    primary = task.primary
    sign = -1.0 if primary.higher_is_better else 1.0

    def key(row: dict[str, Any]) -> tuple[bool, float]:
        value = row["metrics"][primary.name]["estimate"]
        return "error" in row, sign * value if np.isfinite(value) else np.inf

    return sorted(rows, key=key)


def _interval_text(d: dict[str, float]) -> str:
    return Interval(d["estimate"], d["low"], d["high"], int(d["n"])).format()


def task_markdown(task: TaskSpec, rows: list[dict[str, Any]], episodes: int) -> str:
    names = [m.name + (" (IQM)" if m.statistic == "iqm" else "")
             + (f" if {m.given}" if m.given else "") for m in task.metrics]
    arrows = ["↑" if m.higher_is_better else "↓" for m in task.metrics]
    header = " | ".join(f"{n} {a}" for n, a in zip(names, arrows, strict=True))
    lines = [f"### {task.env_id}", "",
             f"{episodes} held-out episodes per entry (and per training seed where an entry has "
             "several, stratified by seed); estimate [95 % bootstrap interval].", "",
             f"| entry | {header} |", "|---" * (len(names) + 1) + "|"]
    for row in rows:
        cells = [_interval_text(row["metrics"][m.name]) for m in task.metrics]
        label = row["entry"]
        if row.get("origin") and row["origin"] != "hand-built":
            label += f" *({row['origin']}{': ' + row['built_on'] if row.get('built_on') else ''})*"
        if len(row.get("training_seeds", [])) > 1:
            label += f" ({len(row['training_seeds'])} seeds)"
        if row.get("error"):
            label += f" — **{row['error']}**"
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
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


def task_jobs(task: TaskSpec, entries: Sequence[Entry], episodes: int,
              seed_base: int = HELD_OUT_SEED_BASE,
              env_kwargs: dict[str, Any] | None = None) -> list[EpisodeJob]:
    """One job per (entry, training seed) on ``task``, over ``episodes`` held-out seeds."""
    seeds = tuple(range(seed_base, seed_base + episodes))
    kwargs = dict(task.env_kwargs if env_kwargs is None else env_kwargs)
    return [EpisodeJob(task.env_id, entry, seeds, kwargs) for entry in entries]


def gather_rows(jobs: Sequence[EpisodeJob], results: Sequence[Any]) -> list[dict[str, Any]]:
    """Job results grouped by entry name: all training seeds of an entry in one row."""
    grouped: dict[str, dict[str, Any]] = {}
    for job, result in zip(jobs, results, strict=True):
        row = grouped.setdefault(job.entry.name, {"entry": job.entry.name,
                                                  "kind": job.entry.kind,
                                                  "origin": job.entry.origin,
                                                  "built_on": job.entry.built_on,
                                                  "episodes": []})
        row["episodes"] += result.episodes
        if result.error and not row.get("error"):
            row["error"] = result.error
    return list(grouped.values())


def run_leaderboard(out_dir: Path, checkpoints: Sequence[Entry] = (), tasks: Sequence[str] | None
                    = None, episodes: int | None = None, full: bool = False,
                    workers: int | None = None, soccer: bool = True, progress: bool = True,
                    executor: Executor | None = None, ray: str | None = None,
                    resume: bool = True, fresh: bool = False,
                    matches: int | None = None) -> dict[str, Any]:
    """Evaluate everything, write ``leaderboard.{md,json}`` and PNGs; returns the JSON dict.

    ``executor`` (or ``workers`` / ``ray``, see ``executor.make_executor``) runs the units;
    ``resume`` reads finished units back from ``leaderboard_units.jsonl`` in ``out_dir``
    (``fresh`` discards it first). ``episodes`` sets every task's budget, ``matches`` the round
    robin's (``episodes`` too, when ``matches`` is not given).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    chosen = [TASKS[t] for t in (tasks or TASKS) if t in TASKS]
    owned = executor is None
    executor = executor or make_executor(workers, ray)
    store = ResultsStore(out_dir / "leaderboard_units.jsonl" if resume else None, fresh=fresh)
    jobs, notes, task_of = [], [], []
    for task in chosen:
        n = episodes or (task.full_episodes if full else task.episodes)
        task_entries, task_notes = entries_for_task(task, checkpoints)
        notes += task_notes
        new = task_jobs(task, task_entries, n)
        jobs += new
        task_of += [task.env_id] * len(new)
    start = time.perf_counter()
    try:
        results = play_jobs(jobs, executor, store, "leaderboard", progress)
        report: dict[str, Any] = {"protocol": {
            "held_out_seed_base": HELD_OUT_SEED_BASE, "deterministic": True,
            "interval": "95 % percentile bootstrap, 2000 resamples, stratified by training "
                        "seed"}, "executor": executor.describe(), "tasks": {}, "notes": notes}
        sections = []
        paired_by_task: dict[str, list[dict[str, Any]]] = {}
        for task in chosen:
            picked = [k for k, env_id in enumerate(task_of) if env_id == task.env_id]
            if not picked:
                continue
            task_results = gather_rows([jobs[k] for k in picked], [results[k] for k in picked])
            rows = summarise_task(task, task_results)
            n = len(jobs[picked[0]].seeds)
            report["tasks"][task.env_id] = {"episodes": n, "rows": rows,
                                            "raw": {r["entry"]: r["episodes"]
                                                    for r in task_results}}
            raw = report["tasks"][task.env_id]["raw"]
            paired_by_task[task.env_id] = paired = paired_rows(task, rows, raw)
            report["tasks"][task.env_id]["paired"] = paired
            sections.append(task_markdown(task, rows, n))
            if paired:
                sections.append(paired_markdown(task, paired))
            figure = out_dir / f"leaderboard_{task.env_id.split('/')[-1]}.png"
            plot_task(task, rows, figure)
            sections.append(f"![{task.env_id}]({figure.name})\n")
        paired_png = plot_paired(chosen, paired_by_task, out_dir / "leaderboard_paired.png")
        if paired_png is not None:
            sections.append(f"![paired comparisons]({paired_png.name})\n")
        if soccer:
            from mavsoccer.agents.round_robin import run_round_robin

            soccer_report = run_round_robin(out_dir, checkpoints, full=full, progress=progress,
                                            matches=matches or episodes, executor=executor,
                                            store=store)
            report["soccer"] = soccer_report["json"]
            sections.append(soccer_report["markdown"])
    finally:
        if owned:
            executor.close()
    report["wall_time_s"] = round(time.perf_counter() - start, 1)
    report["units_resumed"] = store.resumed
    header = ["# mavsoccer leaderboard", "",
              f"Held-out seeds from {HELD_OUT_SEED_BASE}; deterministic actions; "
              f"{report['wall_time_s']:.0f} s wall time on {report['executor']}"
              + (f" ({store.resumed} units read back from the results store)"
                 if store.resumed else "") + ".", ""]
    if notes:
        header += ["Notes:", *[f"- {note}" for note in notes], ""]
    (out_dir / "leaderboard.md").write_text("\n".join(header) + "\n".join(sections))
    (out_dir / "leaderboard.json").write_text(json.dumps(report, indent=2, allow_nan=True))
    return report
