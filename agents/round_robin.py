"""The 5v5 round robin: every team entry against every other, from both sides.

A match is one episode of ``OmniSoccer5v5-v0``: the row team controls ``team`` ("blue" or
"yellow"), the column team is the env's opponent. Every ordered pairing plays ``matches``
held-out seeds, so each unordered pairing is played from both ends of the field with the same
seeds; a team with several checkpoints shares those seeds among them (``round_robin_jobs``).
Reported: a cross table of the row team's mean goal difference with a 95 % bootstrap interval
(stratified by side, and by training seed where a team has several checkpoints), openskill
ordinals and Elo from all matches, and a heat map PNG.

Each match is one unit of work on the executor the leaderboard was given, with its result kept
in the results store (``agents/executor.py``, ``agents/results_store.py``); a team whose matches
crash is named in a note and its finished matches still count.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.evaluate import HELD_OUT_SEED_BASE, make_env
from mavsoccer.agents.executor import Executor, Failure, make_executor
from mavsoccer.agents.ratings import MatchResult, elo_ratings, openskill_ratings
from mavsoccer.agents.stats import bootstrap_interval
from mavsoccer.baselines import AsOpponent
from mavsoccer.baselines.rollout import play_episode
from mavsoccer.envs import OMNI_SOCCER_5V5, PARALLEL_ENV_ID

__all__ = ["REPLICATION_SEED_BASE", "RoundRobinConfig", "TeamEntry", "coverage_check",
           "match_env", "match_unit", "play_match", "play_round_robin", "round_robin_jobs",
           "run_round_robin"]

SOCCER = OMNI_SOCCER_5V5


@dataclass(frozen=True)
class RoundRobinConfig:
    # Per pairing and side. Five a side gave intervals that a rerun on another CPU missed (the
    # matches are chaotic: a 1-ulp difference is a fresh sample); 20 a side is what the
    # ``coverage`` check is run against.
    matches: int = 20
    full_matches: int = 40
    match_seconds: float = 30.0
    full_match_seconds: float = 60.0
    env_kwargs: tuple[tuple[str, Any], ...] = ()


@dataclass(frozen=True)
class TeamEntry:
    """A team: a registered agent name or a team checkpoint (picklable)."""

    name: str
    kind: str  # "baseline" or "checkpoint"
    source: str
    training_seed: int | None = None  # one of several checkpoints of one team (same name)

    def make(self, env: Any) -> Any:
        if self.kind == "baseline":
            from mavsoccer.baselines import make_agent

            return make_agent(self.source, env)
        from mavsoccer.agents.policy_agent import checkpoint_agent

        return checkpoint_agent(env, self.source)


class _OpponentSeat:
    """The env's opponent, seated once the env exists: the team agent is built on the match's
    own env (its config, layout and spaces), so no second pybullet world is opened to build it."""

    def __init__(self) -> None:
        self.agent: Any = None

    def reset(self, seed: int | None = None) -> None:
        self.agent.reset(seed=seed)

    def act(self, observations: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return self.agent.act(observations, info)


def match_env(opponent: Callable[[Any], Any], team: str, **env_kwargs: Any) -> Any:
    """An ``OmniSoccer5v5-v0`` env whose ``team`` the caller plays, its other team played by
    ``opponent(env)`` (a team agent of the gym view, built on this env)."""
    seat = _OpponentSeat()
    env = make_env(SOCCER, opponent=seat, team=team, **env_kwargs)
    try:
        seat.agent = AsOpponent(opponent(env))
    except BaseException:
        env.close()
        raise
    return env


def play_match(row: TeamEntry, column: TeamEntry, side: str, seed: int,
               env_kwargs: dict[str, Any]) -> MatchResult:
    """One match of ``row`` (playing ``side``) against ``column``."""
    env = match_env(column.make, side, **env_kwargs)
    try:
        metrics = play_episode(env, row.make(env), seed).metrics
    finally:
        env.close()
    goals_for, goals_against = int(metrics["goals_for"]), int(metrics["goals_against"])
    if side == "blue":
        return MatchResult(row.name, column.name, goals_for, goals_against)
    return MatchResult(column.name, row.name, goals_against, goals_for)


def match_unit(job: tuple[TeamEntry, TeamEntry, str, int, dict[str, Any]]) -> dict[str, Any]:
    """One match as plain data (runs on a worker): the MatchResult and both training seeds."""
    from mavsoccer.agents.dispatch import pin_torch_threads

    row, column = job[0], job[1]
    if "checkpoint" in (row.kind, column.kind):
        pin_torch_threads()
    result = play_match(*job)
    blue, yellow = (row, column) if job[2] == "blue" else (column, row)
    return {**vars(result), "blue_seed": blue.training_seed, "yellow_seed": yellow.training_seed}


def _match_key(job: tuple[TeamEntry, TeamEntry, str, int, dict[str, Any]],
               fingerprints: dict[str, str]) -> str:
    from mavsoccer.agents.results_store import file_fingerprint, unit_key

    def team(t: TeamEntry) -> tuple:
        if t.kind != "baseline" and t.source not in fingerprints:
            fingerprints[t.source] = file_fingerprint(t.source)
        return (t.name, t.kind, t.source, fingerprints.get(t.source, ""), t.training_seed)

    row, column, side, seed, env_kwargs = job
    return unit_key("match", team(row), team(column), side, int(seed),
                    sorted(env_kwargs.items()))


def cross_table(teams: Sequence[str], results: Sequence[MatchResult],
                seeds: Sequence[tuple[Any, Any]] | None = None) -> dict[str, dict]:
    """Row team's goal difference against each column team, both sides pooled.

    Strata: the side, and the (blue, yellow) training seeds of each match when ``seeds`` gives
    them, so that every resample keeps each side's and each checkpoint pair's share."""
    seeds = list(seeds) if seeds is not None else [(None, None)] * len(results)
    table: dict[str, dict] = {}
    for a in teams:
        table[a] = {}
        for b in teams:
            if a == b:
                continue
            diffs, strata = [], []
            for m, (blue_seed, yellow_seed) in zip(results, seeds, strict=True):
                if m.blue == a and m.yellow == b:
                    diffs.append(m.blue_goals - m.yellow_goals)
                    strata.append(("blue", blue_seed, yellow_seed))
                elif m.yellow == a and m.blue == b:
                    diffs.append(m.yellow_goals - m.blue_goals)
                    strata.append(("yellow", yellow_seed, blue_seed))
            labels = sorted(set(strata), key=repr)
            table[a][b] = bootstrap_interval(
                diffs, strata=[labels.index(s) for s in strata]).as_dict()
    return table


def plot_cross_table(teams: Sequence[str], table: dict[str, dict], out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(teams)
    grid = np.full((n, n), np.nan)
    for i, a in enumerate(teams):
        for j, b in enumerate(teams):
            if a != b:
                grid[i, j] = table[a][b]["estimate"]
    limit = max(1.0, float(np.nanmax(np.abs(grid))) if np.isfinite(grid).any() else 1.0)
    fig, ax = plt.subplots(figsize=(1.3 * n + 2.5, 1.1 * n + 1.5), dpi=100)
    image = ax.imshow(grid, cmap="RdBu", vmin=-limit, vmax=limit)
    for i, j in itertools.product(range(n), range(n)):
        if np.isfinite(grid[i, j]):
            ax.text(j, i, f"{grid[i, j]:+.1f}", ha="center", va="center", fontsize=9)
    ax.set_xticks(range(n), teams, rotation=30, ha="right")
    ax.set_yticks(range(n), teams)
    ax.set_xlabel("opponent")
    ax.set_title("5v5 goal difference per match (row team's view)")
    fig.colorbar(image, ax=ax, shrink=0.8)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def team_entries(checkpoints: Sequence[Any] = ()) -> list[TeamEntry]:
    """The registered team agents plus the team checkpoints (leaderboard Entry objects)."""
    from mavsoccer.baselines import agents_for_env

    teams = [TeamEntry(name, "baseline", name) for name in agents_for_env(SOCCER)]
    teams += [TeamEntry(e.name, "checkpoint", e.source, getattr(e, "training_seed", None))
              for e in checkpoints if e.env_id in (SOCCER, PARALLEL_ENV_ID)]
    return teams


def round_robin_jobs(teams: Sequence[TeamEntry], n_matches: int, env_kwargs: dict[str, Any],
                     seed_base: int = HELD_OUT_SEED_BASE) -> list[tuple]:
    """Every unordered pairing of team names, both sides, ``n_matches`` seeds.

    A team with several checkpoints (training seeds) shares its pairings' seeds among them:
    seed k is played by checkpoint pair k mod (pairs), from both sides, so a pairing costs the
    same however many seeds an entry ships and each checkpoint pair is a stratum of about
    ``n_matches / pairs`` matches a side (with fewer seeds than pairs, the later pairs do not
    play)."""
    names = sorted({t.name for t in teams})
    jobs = []
    for a, b in itertools.combinations(names, 2):
        pairs = [(row, column) for row in teams if row.name == a
                 for column in teams if column.name == b]
        for k in range(n_matches):
            row, column = pairs[k % len(pairs)]
            jobs.append((row, column, "blue", seed_base + k, env_kwargs))
            jobs.append((row, column, "yellow", seed_base + k, env_kwargs))
    return jobs


def play_round_robin(jobs: Sequence[tuple], executor: Executor | None = None, store: Any = None,
                     progress: bool = True) -> tuple[list[MatchResult], list, list[str]]:
    """Matches, their (blue, yellow) training seeds, and a note per team whose matches crashed."""
    from mavsoccer.agents.results_store import run_units

    fingerprints: dict[str, str] = {}
    keys = [_match_key(job, fingerprints) for job in jobs]
    values = run_units(match_unit, jobs, keys, executor, store, "5v5 round robin", progress)
    results, seeds, crashes = [], [], {}
    for job, value in zip(jobs, values, strict=True):
        if isinstance(value, Failure):
            for team in (job[0].name, job[1].name):
                crashes.setdefault(team, []).append(value.error)
            continue
        seeds.append((value.pop("blue_seed"), value.pop("yellow_seed")))
        results.append(MatchResult(**value))
    notes = [f"{team}: {len(errors)} matches crashed, first: {errors[0]}"
             for team, errors in crashes.items()]
    return results, seeds, notes


def run_round_robin(out_dir: Path, checkpoints: Sequence[Any] = (), full: bool = False,
                    matches: int | None = None, workers: int | None = None,
                    progress: bool = True, config: RoundRobinConfig = RoundRobinConfig(),
                    executor: Executor | None = None, store: Any = None,
                    seed_base: int = HELD_OUT_SEED_BASE, write: bool = True) -> dict[str, Any]:
    """Play the round robin; returns ``{"json": ..., "markdown": ...}`` and writes the PNG."""
    teams = team_entries(checkpoints)
    n_matches = matches or (config.full_matches if full else config.matches)
    env_kwargs = {"match_seconds": config.full_match_seconds if full else config.match_seconds,
                  **dict(config.env_kwargs)}
    jobs = round_robin_jobs(teams, n_matches, env_kwargs, seed_base)
    owned = executor is None
    executor = executor or make_executor(workers)
    try:
        results, seeds, notes = play_round_robin(jobs, executor, store, progress)
    finally:
        if owned:
            executor.close()

    names = list(dict.fromkeys(t.name for t in teams))
    table = cross_table(names, results, seeds)
    skill = openskill_ratings(results, names)
    elo = elo_ratings(results, names)
    order = sorted(names, key=lambda t: -skill[t]["ordinal"])
    figure = Path(out_dir) / "leaderboard_soccer5v5.png"
    if write:
        plot_cross_table(order, table, figure)
    several = {t.name for t in teams if sum(u.name == t.name for u in teams) > 1}
    lines = ["### mavsoccer/OmniSoccer5v5-v0 — round robin", "",
             f"{n_matches} held-out seeds per pairing and side, {env_kwargs['match_seconds']:.0f} s"
             " matches; goal difference per match, mean [95 % bootstrap interval, stratified by "
             "side and training seed].", "",
             "| team | openskill ordinal | Elo | " + " | ".join(f"vs {t}" for t in order) + " |",
             "|---" * (len(order) + 3) + "|"]
    for a in order:
        cells = [_goal_difference_text(table[a][b]) if a != b else "—" for b in order]
        label = a + (" (several seeds)" if a in several else "")
        lines.append(f"| {label} | {skill[a]['ordinal']:.2f} | {elo[a]:.0f} | "
                     + " | ".join(cells) + " |")
    if notes:
        lines += ["", "Crashed:", *[f"- {note}" for note in notes]]
    lines += ["", f"![5v5 round robin]({figure.name})", ""]
    report = {
        "teams": names,
        "matches_per_side": n_matches,
        "seed_base": seed_base,
        "env_kwargs": env_kwargs,
        "results": [vars(m) for m in results],
        "training_seeds": seeds,
        "cross_table": table,
        "openskill": skill,
        "elo": elo,
        "notes": notes,
    }
    if write:
        (Path(out_dir) / "round_robin.json").write_text(json.dumps(report, indent=2,
                                                                   allow_nan=True))
    return {"json": report, "markdown": "\n".join(lines)}


def _goal_difference_text(d: dict[str, float]) -> str:
    if not np.isfinite(d["estimate"]):
        return "n/a"
    return f"{d['estimate']:+.2f} [{d['low']:+.2f}, {d['high']:+.2f}]"


# Seeds of a replication: far from the held-out range's first thousands, never used elsewhere.
REPLICATION_SEED_BASE = 2_000_000


def coverage_check(out_dir: Path, checkpoints: Sequence[Any] = (), matches: int | None = None,
                   executor: Executor | None = None, store: Any = None, progress: bool = True,
                   config: RoundRobinConfig = RoundRobinConfig(),
                   replication_seed_base: int = REPLICATION_SEED_BASE) -> dict[str, Any]:
    """Rerun the round robin on other match seeds: how often does the first run's 95 % interval
    of a pairing's goal difference contain the second run's estimate?

    Were the intervals honest, a fresh sample's estimate would fall inside about 83 % of the
    time (not 95 %: both estimates vary, so their difference has sqrt(2) times the spread of
    one; P(|Z| < 1.96 / sqrt(2)) = 0.834). Far fewer means intervals too narrow to hold on
    another machine, where every match is a fresh sample (a 1-ulp difference grows chaotically).
    """
    first = run_round_robin(out_dir, checkpoints, matches=matches, progress=progress,
                            config=config, executor=executor, store=store, write=False)["json"]
    second = run_round_robin(out_dir, checkpoints, matches=matches, progress=progress,
                             config=config, executor=executor, store=store,
                             seed_base=replication_seed_base, write=False)["json"]
    cells = []
    for a, b in itertools.combinations(first["teams"], 2):
        one, two = first["cross_table"][a][b], second["cross_table"][a][b]
        inside = bool(one["low"] <= two["estimate"] <= one["high"])
        cells.append({"row": a, "column": b, "first": one, "second": two, "covered": inside})
    covered = sum(c["covered"] for c in cells)
    report = {"matches_per_side": first["matches_per_side"], "seed_bases": [
        first["seed_base"], second["seed_base"]], "pairings": len(cells), "covered": covered,
        "coverage": covered / len(cells) if cells else float("nan"), "expected": 0.834,
        "cells": cells}
    (Path(out_dir) / "coverage.json").write_text(json.dumps(report, indent=2, allow_nan=True))
    return report
