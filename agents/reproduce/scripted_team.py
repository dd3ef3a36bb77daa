"""Reproduction ``scripted-team``: the scripted five-robot team (GA planner, latency predictor,
online Kohonen slip map, and our camera tracks and ball planner; ``baselines/scripted_team.py``,
``baselines/team_planner.py``) against the 5v5 env's ``idle`` and ``random`` opponents, from
both sides of the field.

The chapter reports that its methods improved the team's play "in experiments that are not
shown" (Pruter et al. 2007, p. 221), so there is no paper number to meet; this
measures the team that the leaderboard's trained agents are compared with. Each opponent plays
``matches`` held-out seeds (the protocol's range) half from each side, the same seeds for both
sides; reported: goals for, against and the difference per match, means with 95 % bootstrap
intervals stratified by side, the difference per side, and the team's ``act`` cost per frame
(wall time inside the match's worker process, so it grows with whatever else shares the cores).
Writes ``scripted_team_goals.png``.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.evaluate import HELD_OUT_SEED_BASE, make_env
from mavsoccer.agents.reproduce import Reproduction, Row
from mavsoccer.agents.reproduce.navigate import play_recorded
from mavsoccer.agents.stats import bootstrap_interval
from mavsoccer.envs import OMNI_SOCCER_5V5

__all__ = ["OPPONENTS", "play_match", "run"]

ENV_ID = OMNI_SOCCER_5V5
OPPONENTS = ("idle", "random")
SIDES = ("blue", "yellow")


def play_match(opponent: str, side: str, seed: int, match_seconds: float) -> dict[str, Any]:
    """One match of ``scripted_team`` (playing ``side``) against ``opponent``: the metrics and
    the team's ``act`` cost (``navigate.play_recorded``)."""
    from mavsoccer.baselines import make_agent

    env = make_env(ENV_ID, opponent=opponent, team=side, match_seconds=match_seconds)
    try:
        agent = make_agent("scripted_team", env)
        result = play_recorded(env, agent, seed)
    finally:
        env.close()
    return {"opponent": opponent, "side": side, "seed": seed, **result,
            "slip_samples": float(np.mean(agent.slip.samples))}


def _job(job: tuple[str, str, int, float]) -> dict[str, Any]:
    return play_match(*job)


def _plot(results: list[dict], path: Path, note: str) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 3.8))
    ax = fig.subplots()
    labels, k = [], 0
    for opponent in OPPONENTS:
        for side in SIDES:
            diffs = [r["goal_diff"] for r in results if r["opponent"] == opponent
                     and r["side"] == side]
            interval = bootstrap_interval(diffs)
            ax.bar(k, interval.estimate, color="tab:blue" if side == "blue" else "goldenrod")
            ax.errorbar(k, interval.estimate, yerr=[[interval.estimate - interval.low],
                                                    [interval.high - interval.estimate]],
                        color="k", capsize=5)
            labels.append(f"vs {opponent}\nas {side}")
            k += 1
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xticks(range(k), labels)
    ax.set_ylabel("goal difference per match")
    ax.set_title(f"scripted_team, mean and 95 % bootstrap interval{note}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def run(out_dir: Path, quick: bool = False, workers: int | None = None) -> Reproduction:
    """The matches, in ``workers`` processes (default: 1 when ``quick``, else 2, the budget's
    two cores); writes ``scripted_team_goals.png``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    matches = 4 if quick else 20  # per opponent, half from each side
    # 30 s matches (the round robin's), half the env's default, to fit the reproduction budget.
    match_seconds = 10.0 if quick else 30.0
    note = " (quick)" if quick else ""
    seeds = [HELD_OUT_SEED_BASE + k for k in range(matches // 2)]
    jobs = [(opponent, side, seed, match_seconds) for opponent in OPPONENTS for side in SIDES
            for seed in seeds]
    workers = (1 if quick else 2) if workers is None else int(workers)
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            results = list(pool.map(_job, jobs))
    else:
        results = [_job(job) for job in jobs]
    rep = Reproduction("scripted-team", f"scripted 5v5 team vs the idle and random opponents, "
                       f"{matches} held-out matches each ({matches // 2} per side), "
                       f"{match_seconds:.0f} s{note}")
    figure = out_dir / "scripted_team_goals.png"
    _plot(results, figure, note)
    rep.figures.append(figure)
    for opponent in OPPONENTS:
        mine = [r for r in results if r["opponent"] == opponent]
        strata = [SIDES.index(r["side"]) for r in mine]
        for key, label in (("goals_for", "goals for"), ("goals_against", "goals against"),
                           ("goal_diff", "goal difference")):
            values = [r[key] for r in mine]
            rep.rows.append(Row(f"vs {opponent}: {label} / match",
                                bootstrap_interval(values, strata=strata).format(3), "",
                                "both sides, stratified by side"))
        for side in SIDES:
            diffs = [r["goal_diff"] for r in mine if r["side"] == side]
            wins = sum(d > 0 for d in diffs)
            rep.rows.append(Row(f"vs {opponent}, as {side}: goal difference",
                                bootstrap_interval(diffs).format(3), "",
                                f"won {wins} of {len(diffs)}"))
    samples = np.array([r["slip_samples"] for r in results])
    rep.rows.append(Row("online slip map: samples learnt per robot and match",
                        f"{np.mean(samples):.1f}", "",
                        "steady, free windows of 6 fresh frames (OnlineSlipMap)"))
    cost = np.array([r["act_ms"] for r in results])
    rep.rows.append(Row("act cost [ms / frame, five robots]", f"{np.median(cost):.2f}", "",
                        f"median over matches (max {cost.max():.2f}); this machine"))
    return rep
