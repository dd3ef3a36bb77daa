"""Reproduction ``navigate``: the GA path planner as an agent among moving robots (Pruter et al.
2007, Sect. 5), against driving straight at the goal and a potential field.

The chapter shows its planner re-planning around two moving obstacles (Fig. 25, reproduced by
``ga-planner``) but reports no navigation statistics; this experiment measures what the planner
buys on the task it was built for. ``OmniNavigate-v0`` (nine robots driving to random way points,
the full latency, slip and camera noise): 100 held-out seeds per agent (the same seeds for all
three), success rate, collisions per episode and time, each a mean with a 95 % bootstrap
interval, plus the paired difference in collisions (per seed, the same scene). The agents share
the own-pose prediction, obstacle extrapolation, speed profile and heading hold
(``navigation.NavigateAgentBase``), so the differences are the route's. Their parameters
were chosen on development seeds 0-99; the seeds reported here are the protocol's held-out ones.

Writes ``navigate_metrics.png`` (bars with intervals) and ``navigate_episode.png`` (one
episode's true trajectories of the three agents among the moving robots).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.evaluate import HELD_OUT_SEED_BASE, make_env
from mavsoccer.agents.reproduce import Reproduction, Row
from mavsoccer.agents.stats import bootstrap_interval
from mavsoccer.envs import OMNI_NAVIGATE

__all__ = ["AGENTS", "play_recorded", "run"]

ENV_ID = OMNI_NAVIGATE
AGENTS = ("straight_navigate", "potential_navigate", "ga_navigate")
COLOURS = {"straight_navigate": "tab:orange", "potential_navigate": "tab:green",
           "ga_navigate": "tab:blue"}
METRICS = (("success", "success rate"), ("collisions", "collisions / episode"),
           ("time_s", "time [s]"))


def _make_agent(name: str, env: Any) -> Any:
    from mavsoccer.baselines import make_agent

    return make_agent(name, env)


class _Timed:
    """An agent whose ``act`` calls are timed (the mean cost per frame)."""

    def __init__(self, agent: Any) -> None:
        self.agent, self.spent, self.frames = agent, 0.0, 0

    def reset(self, seed: int | None = None) -> None:
        self.agent.reset(seed=seed)

    def act(self, observation: Any, info: dict[str, Any]) -> Any:
        t0 = time.perf_counter()
        action = self.agent.act(observation, info)
        self.spent += time.perf_counter() - t0
        self.frames += 1
        return action


def play_recorded(env: Any, agent: Any, seed: int, record: bool = False) -> dict[str, Any]:
    """One episode (``baselines.rollout``); metrics, the agent's mean cost per frame (``act_ms``;
    the ``scripted-team`` reproduction times its matches with it too) and (``record``,
    OmniNavigate only) the true trajectories of the robot and the obstacles (for the figure only;
    the agent sees none)."""
    from mavsoccer.baselines.rollout import play_episode

    robot, others = [], []

    def keep(info: dict[str, Any]) -> None:
        robot.append(np.array(info["truth"]["pose"][0:2]))
        others.append(np.array(info["truth"]["others"][:, 0:2]))

    timed = _Timed(agent)
    episode = play_episode(env, timed, seed,
                           on_step=(lambda t, observation, info: keep(info)) if record else None)
    out = dict(episode.metrics)
    out["act_ms"] = 1e3 * timed.spent / timed.frames
    if record:
        keep(episode.final_info)
        out["robot"], out["others"] = np.array(robot), np.array(others)
        out["goal"] = np.array(env.unwrapped.target["goal"])
    return out


def _interval_text(values: np.ndarray, digits: int = 3) -> str:
    return bootstrap_interval(values).format(digits)


def _plot_metrics(results: dict[str, list[dict]], path: Path, note: str) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.6))
    axes = fig.subplots(1, len(METRICS))
    for ax, (key, label) in zip(axes, METRICS, strict=True):
        for k, name in enumerate(AGENTS):
            interval = bootstrap_interval([ep[key] for ep in results[name]])
            ax.bar(k, interval.estimate, color=COLOURS[name], alpha=0.8)
            ax.errorbar(k, interval.estimate, yerr=[[interval.estimate - interval.low],
                                                    [interval.high - interval.estimate]],
                        color="k", capsize=5)
        ax.set_xticks(range(len(AGENTS)), [n.replace("_navigate", "") for n in AGENTS])
        ax.set_title(label)
    n = len(next(iter(results.values())))
    fig.suptitle(f"OmniNavigate-v0, {n} held-out seeds: mean and 95 % bootstrap interval{note}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def _plot_episode(episodes: dict[str, dict], seed: int, path: Path, radius: float,
                  field: Any, note: str) -> None:
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle

    fig = Figure(figsize=(9, 7.4))
    ax = fig.subplots()
    half_l, half_w = field.length / 2, field.width / 2
    ax.add_patch(Rectangle((-half_l, -half_w), field.length, field.width, fill=False,
                           edgecolor="0.5"))
    reference = episodes["ga_navigate"]
    others = reference["others"]
    for j in range(others.shape[1]):
        ax.plot(others[:, j, 0], others[:, j, 1], "-", color="0.6", lw=0.8)
        ax.add_patch(Circle(tuple(others[-1, j]), radius, color="0.6", alpha=0.5))
        ax.add_patch(Circle(tuple(others[0, j]), radius, fill=False, edgecolor="0.6", ls=":"))
    for name in AGENTS:
        ep = episodes[name]
        track = ep["robot"]
        ax.plot(track[:, 0], track[:, 1], "-", color=COLOURS[name], lw=2,
                label=f"{name}: {'reached' if ep['success'] else 'missed'} in "
                      f"{ep['time_s']:.1f} s, {int(ep['collisions'])} collision(s)")
        ax.add_patch(Circle(tuple(track[-1]), radius, color=COLOURS[name], alpha=0.6))
    start = reference["robot"][0]
    ax.add_patch(Circle(tuple(start), radius, fill=False, edgecolor="k"))
    ax.plot(*reference["goal"], "k*", ms=14, label="goal")
    ax.set_aspect("equal")
    ax.set_xlim(-half_l - 0.3, half_l + 0.3)
    ax.set_ylim(-half_w - 0.3, half_w + 0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"seed {seed}: true trajectories (grey: the moving robots during the GA run, "
                 f"dotted at the start)\n{note.lstrip('; ')}", fontsize=9)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=1)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def run(out_dir: Path, quick: bool = False) -> Reproduction:
    """The comparison over held-out seeds; writes the two PNGs into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    n_seeds = 12 if quick else 100
    seeds = [HELD_OUT_SEED_BASE + k for k in range(n_seeds)]
    note = " (quick)" if quick else ""
    rep = Reproduction("navigate", "navigation among moving robots: GA planner vs straight "
                       f"line vs potential field, OmniNavigate-v0, {n_seeds} held-out seeds"
                       f"{note}")
    env = make_env(ENV_ID)
    results: dict[str, list[dict]] = {}
    try:
        for name in AGENTS:
            agent = _make_agent(name, env)
            results[name] = [play_recorded(env, agent, s) for s in seeds]
        # The example: the first held-out seed on which the straight line collides.
        straight = results["straight_navigate"]
        pick = next((k for k, ep in enumerate(straight) if ep["collisions"] > 0), 0)
        example = {name: play_recorded(env, _make_agent(name, env), seeds[pick], record=True)
                   for name in AGENTS}
        radius = env.unwrapped.config.robot.radius
        field = env.unwrapped.config.field
    finally:
        env.close()

    metrics_png = out_dir / "navigate_metrics.png"
    episode_png = out_dir / "navigate_episode.png"
    _plot_metrics(results, metrics_png, note)
    _plot_episode(example, seeds[pick], episode_png, radius, field,
                  f"; the first held-out seed on which the straight line collides{note}")
    rep.figures += [metrics_png, episode_png]

    for name in AGENTS:
        eps = results[name]
        success = np.array([ep["success"] for ep in eps])
        collisions = np.array([ep["collisions"] for ep in eps])
        times = np.array([ep["time_s"] for ep in eps])
        reached = times[success > 0]
        cost = np.array([ep["act_ms"] for ep in eps])
        rep.rows += [
            Row(f"{name}: success rate", _interval_text(success), "",
                "goal within 0.1 m before 15 s"),
            Row(f"{name}: collisions / episode", _interval_text(collisions), "",
                "new contacts with a moving robot"),
            Row(f"{name}: time to the goal [s]", _interval_text(reached) if reached.size
                else "n/a", "", f"successful episodes ({reached.size})"),
            Row(f"{name}: act cost [ms / frame]", f"{np.median(cost):.2f}", "",
                "median over episodes, this machine"),
        ]
    ga = np.array([ep["collisions"] for ep in results["ga_navigate"]])
    for other in ("straight_navigate", "potential_navigate"):
        diff = ga - np.array([ep["collisions"] for ep in results[other]])
        rep.rows.append(Row(f"collisions, ga_navigate - {other} (paired by seed)",
                            _interval_text(diff), "",
                            "negative: the planner collides less"))
    rep.rows.append(Row("example episode seed", str(seeds[pick]), "",
                        "first held-out seed on which straight_navigate collides"))
    return rep
