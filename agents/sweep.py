"""Robustness sweeps: every entry of a task across the values of one env parameter.

``mavsoccer sweep OmniGoTo --param latency_frames=0,2,4,7,9`` plays every leaderboard entry of
the task (hand-built baselines and the checkpoints trained on it, all at their trained
settings) on the task's held-out seeds at each value, and draws each metric against the value
with its 95 % bootstrap interval: one PNG per task and parameter. How much the latency costs
each method is the chapter's own question: Prüter, Burchardt and Salomon, "Evolutionary Design
of a Control Architecture for Soccer-Playing Robots" (Innovations in Intelligent Machines 1,
2007, pp. 201-222), Sect. 3.2 and Fig. 14 measure seven camera frames (234 ms at 30 frames/s)
and Sects. 3-4 compensate them.

The episodes are units of work like the leaderboard's (``agents/dispatch.py``), so a sweep runs
serially, on ``--workers`` or on ``--ray`` with the same numbers, and resumes from
``sweep_units.jsonl``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.dispatch import play_jobs
from mavsoccer.agents.evaluate import HELD_OUT_SEED_BASE, resolve_env_id
from mavsoccer.agents.executor import Executor, make_executor
from mavsoccer.agents.leaderboard import (
    MAV,
    TASKS,
    Entry,
    entries_for_task,
    gather_rows,
    summarise_task,
    task_jobs,
)
from mavsoccer.agents.results_store import ResultsStore
from mavsoccer.envs import OMNI_DRIVE, OMNI_GOTO, OMNI_NAVIGATE

__all__ = ["SWEEP_PARAMS", "SweepParam", "parse_param", "run_sweep"]

SOCCER_TASKS = (OMNI_DRIVE, OMNI_GOTO, OMNI_NAVIGATE)


def _latency(frames: int) -> dict[str, Any]:
    from mavsoccer.envs.soccer.latency import LatencyConfig

    # The whole camera-to-wheel transport on the vision line: k frames of 1/30 s, no radio
    # delay or jitter. 7 frames is the chapter's measured loop (Prüter et al. 2007, Fig. 14).
    return {"latency": LatencyConfig(vision_frames=int(frames), command_delay_s=0.0,
                                     jitter_s=0.0, name=f"vision{int(frames)}")}


def _variation(scale: float) -> dict[str, Any]:
    from mavsoccer.envs.soccer.drive import VariationConfig

    base = VariationConfig()
    spreads = {f.name: getattr(base, f.name) * float(scale) for f in fields(base)}
    return {"variation": VariationConfig(**spreads)}


def _grip(mu_std: float) -> dict[str, Any]:
    from mavsoccer.envs.soccer.drive import VariationConfig

    return {"variation": replace(VariationConfig(), mu_std=float(mu_std))}


def _vision_noise(scale: float) -> dict[str, Any]:
    from mavsoccer.envs.soccer.vision import vision_preset

    base = vision_preset("paper")
    s = float(scale)
    return {"vision": replace(base, robot_position_sigma_m=base.robot_position_sigma_m * s,
                              robot_heading_sigma_rad=base.robot_heading_sigma_rad * s,
                              ball_position_sigma_m=base.ball_position_sigma_m * s,
                              name=f"paper-noise-x{s:g}")}


@dataclass(frozen=True)
class SweepParam:
    """A named env parameter: how a value is read and which env kwargs it becomes."""

    name: str
    env_ids: tuple[str, ...]
    parse: Callable[[str], Any]
    to_kwargs: Callable[[Any], dict[str, Any]]
    help: str


SWEEP_PARAMS: dict[str, SweepParam] = {p.name: p for p in (
    SweepParam("latency_frames", SOCCER_TASKS, int, _latency,
               "camera-to-wheel delay in 30 Hz frames, all on the vision line (7 = 233 ms)"),
    SweepParam("variation_scale", SOCCER_TASKS, float, _variation,
               "scale on every robot-to-robot spread (wheel radius, motor gain, grip, CoM)"),
    SweepParam("mu_std", SOCCER_TASKS, float, _grip,
               "per-wheel grip spread (slip), the other spreads at their defaults"),
    SweepParam("vision_noise", SOCCER_TASKS, float, _vision_noise,
               "scale on the camera's position and heading noise (paper preset = 1)"),
    SweepParam("wind", (MAV,), str, lambda v: {"wind": v}, "wind level: none, light, moderate"),
    SweepParam("sensor_noise", (MAV,), float, lambda v: {"sensor_noise": float(v)},
               "scale on every sensor noise sigma"),
    SweepParam("estimator", (MAV,), str, lambda v: {"estimator": v},
               "what the autopilot flies on: ekf, lpf or truth"),
)}


def parse_param(text: str, env_id: str) -> tuple[SweepParam, list[Any]]:
    """``name=v1,v2,...`` into the parameter and its values, checked against the env."""
    env_id = resolve_env_id(env_id)
    name, sep, values = text.partition("=")
    if not sep or not values:
        raise ValueError(f"--param must look like name=v1,v2,..., got {text!r}")
    applicable = [p for p in SWEEP_PARAMS.values() if env_id in p.env_ids]
    if name not in SWEEP_PARAMS or env_id not in SWEEP_PARAMS[name].env_ids:
        known = ", ".join(f"{p.name} ({p.help})" for p in applicable) or "none"
        raise ValueError(f"{name!r} is not a sweep parameter of {env_id}; known: {known}")
    param = SWEEP_PARAMS[name]
    try:
        parsed = [param.parse(v.strip()) for v in values.split(",") if v.strip()]
        for value in parsed:
            param.to_kwargs(value)  # the env's configs refuse bad values (negative spreads ...)
    except ValueError as err:
        raise ValueError(f"bad value in --param {text!r}: {err}") from err
    if not parsed:
        raise ValueError(f"--param {text!r} has no values")
    return param, parsed


def run_sweep(env_id: str, param: SweepParam, values: Sequence[Any], out_dir: Path,
              checkpoints: Sequence[Entry] = (), agents: Sequence[str] | None = None,
              episodes: int | None = None, executor: Executor | None = None,
              workers: int | None = None, ray: str | None = None, fresh: bool = False,
              progress: bool = True) -> dict[str, Any]:
    """Play the sweep, write ``sweep_<env>_<param>.{json,md,png}``; returns the JSON dict."""
    env_id = resolve_env_id(env_id)
    if env_id not in TASKS:
        raise ValueError(f"no sweep task for {env_id}; tasks: {', '.join(TASKS)}")
    task = TASKS[env_id]
    entries, _ = entries_for_task(task, checkpoints)
    if agents:
        unknown = set(agents) - {e.name for e in entries}
        if unknown:
            raise ValueError(f"not entries of {env_id}: {sorted(unknown)}; entries: "
                             f"{sorted({e.name for e in entries})}")
        entries = [e for e in entries if e.name in agents]
    n = episodes or task.episodes
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    jobs, value_of = [], []
    for k, value in enumerate(values):
        kwargs = {**task.env_kwargs, **param.to_kwargs(value)}
        new = task_jobs(task, entries, n, HELD_OUT_SEED_BASE, kwargs)
        jobs += new
        value_of += [k] * len(new)
    owned = executor is None
    executor = executor or make_executor(workers, ray)
    try:
        store = ResultsStore(out_dir / "sweep_units.jsonl", fresh=fresh)
        results = play_jobs(jobs, executor, store, f"sweep {param.name}", progress)
    finally:
        if owned:
            executor.close()
    curves: dict[str, dict[str, list]] = {}
    for k, value in enumerate(values):
        picked = [i for i, v in enumerate(value_of) if v == k]
        rows = summarise_task(task, gather_rows([jobs[i] for i in picked],
                                                [results[i] for i in picked]))
        for row in rows:
            curve = curves.setdefault(row["entry"], {"kind": row["kind"], "values": [],
                                                     "metrics": [], "errors": []})
            curve["values"].append(value)
            curve["metrics"].append(row["metrics"])
            curve["errors"].append(row.get("error"))
    stem = f"sweep_{env_id.split('/')[-1]}_{param.name}"
    report = {"env_id": env_id, "param": param.name, "help": param.help, "values": list(values),
              "episodes": n, "held_out_seed_base": HELD_OUT_SEED_BASE,
              "executor": executor.describe(), "entries": curves}
    (out_dir / f"{stem}.json").write_text(json.dumps(report, indent=2, allow_nan=True))
    (out_dir / f"{stem}.md").write_text(sweep_markdown(report, task))
    plot_sweep(report, task, out_dir / f"{stem}.png")
    return report


def sweep_markdown(report: dict[str, Any], task: Any) -> str:
    primary = task.primary
    values = report["values"]
    lines = [f"### {report['env_id']}: {primary.name} against {report['param']}", "",
             f"{report['param']}: {report['help']}. {report['episodes']} held-out episodes per "
             "entry and value; estimate [95 % bootstrap interval].", "",
             "| entry | " + " | ".join(f"{report['param']}={v}" for v in values) + " |",
             "|---" * (len(values) + 1) + "|"]
    for name, curve in report["entries"].items():
        cells = []
        for metrics, error in zip(curve["metrics"], curve["errors"], strict=True):
            d = metrics[primary.name]
            text = "n/a" if not np.isfinite(d["estimate"]) else (
                f"{d['estimate']:.3g} [{d['low']:.3g}, {d['high']:.3g}]")
            cells.append(text + (" (crashed)" if error else ""))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    crashes = [f"- {name} at {report['param']}={value}: {error}"
               for name, curve in report["entries"].items()
               for value, error in zip(curve["values"], curve["errors"], strict=True) if error]
    if crashes:
        # e.g. a policy whose observation length changes with the latency (the command history
        # spans the delay) cannot play another latency: said here, not hidden.
        lines += ["", "Crashed:", *crashes]
    return "\n".join(lines) + "\n"


def plot_sweep(report: dict[str, Any], task: Any, out: Path) -> Path:
    """One panel per metric: the metric against the parameter, one line per entry."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    values = report["values"]
    numeric = all(isinstance(v, (int, float)) for v in values)
    x = np.asarray(values, dtype=float) if numeric else np.arange(len(values), dtype=float)
    n = len(task.metrics)
    cols = min(n, 3)
    grid = -(-n // cols)
    fig, axes = plt.subplots(grid, cols, figsize=(4.2 * cols, 3.3 * grid), dpi=100,
                             squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax, metric in zip(axes.ravel(), task.metrics, strict=False):
        for name, curve in report["entries"].items():
            est = np.array([m[metric.name]["estimate"] for m in curve["metrics"]])
            low = np.array([m[metric.name]["low"] for m in curve["metrics"]])
            high = np.array([m[metric.name]["high"] for m in curve["metrics"]])
            style = "--" if curve["kind"] == "checkpoint" else "-"
            line, = ax.plot(x, est, style, marker="o", label=name)
            ax.fill_between(x, low, high, color=line.get_color(), alpha=0.15)
        arrow = "higher is better" if metric.higher_is_better else "lower is better"
        stat = "IQM" if metric.statistic == "iqm" else "mean"
        ax.set_title(f"{metric.name} ({stat}), {arrow}", fontsize=9)
        ax.set_xlabel(report["param"])
        if not numeric:
            ax.set_xticks(x, [str(v) for v in values])
        ax.grid(alpha=0.3)
    axes.ravel()[0].legend(fontsize=7)
    fig.suptitle(f"{report['env_id']}: {report['episodes']} held-out episodes per point "
                 "(dashed: trained, at their training settings)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
