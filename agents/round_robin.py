"""The 5v5 round robin: every team entry against every other, from both sides.

A match is one episode of ``OmniSoccer5v5-v0``: the row team controls ``team`` ("blue" or
"yellow"), the column team is the env's opponent. Every ordered pairing plays ``matches``
held-out seeds, so each unordered pairing is played from both ends of the field with the same
seeds. Reported: a cross table of the row team's mean goal difference with a 95 % bootstrap
interval (stratified by side), openskill ordinals and Elo from all matches, and a heat map PNG.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.evaluate import HELD_OUT_SEED_BASE, make_env, map_jobs
from mavsoccer.agents.ratings import MatchResult, elo_ratings, openskill_ratings
from mavsoccer.agents.stats import bootstrap_interval
from mavsoccer.baselines import AsOpponent
from mavsoccer.baselines.rollout import play_episode

__all__ = ["RoundRobinConfig", "TeamEntry", "match_env", "play_match", "run_round_robin"]

SOCCER = "mavsoccer/OmniSoccer5v5-v0"


@dataclass(frozen=True)
class RoundRobinConfig:
    matches: int = 5  # per ordered pairing (so 2 x matches per pair of teams)
    full_matches: int = 10
    match_seconds: float = 30.0
    full_match_seconds: float = 60.0
    env_kwargs: tuple[tuple[str, Any], ...] = ()


@dataclass(frozen=True)
class TeamEntry:
    """A team: a registered agent name or a team checkpoint (picklable)."""

    name: str
    kind: str  # "baseline" or "checkpoint"
    source: str

    def make(self, env: Any) -> Any:
        if self.kind == "baseline":
            from mavsoccer.baselines import make_agent

            return make_agent(self.source, env)
        from mavsoccer.agents.policy_agent import PolicyAgent

        return PolicyAgent(env, self.source)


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


def _match_job(job: tuple[TeamEntry, TeamEntry, str, int, dict[str, Any]]) -> MatchResult:
    return play_match(*job)


def cross_table(teams: Sequence[str], results: Sequence[MatchResult]) -> dict[str, dict]:
    """Row team's goal difference against each column team, both sides pooled."""
    table: dict[str, dict] = {}
    for a in teams:
        table[a] = {}
        for b in teams:
            if a == b:
                continue
            diffs, sides = [], []
            for m in results:
                if m.blue == a and m.yellow == b:
                    diffs.append(m.blue_goals - m.yellow_goals)
                    sides.append(0)
                elif m.yellow == a and m.blue == b:
                    diffs.append(m.yellow_goals - m.blue_goals)
                    sides.append(1)
            table[a][b] = bootstrap_interval(diffs, strata=sides).as_dict()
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
    teams += [TeamEntry(e.name, "checkpoint", e.source) for e in checkpoints
              if e.env_id in (SOCCER, "mavsoccer/Soccer5v5-v0")]
    return teams


def run_round_robin(out_dir: Path, checkpoints: Sequence[Any] = (), full: bool = False,
                    matches: int | None = None, workers: int = 2, progress: bool = True,
                    config: RoundRobinConfig = RoundRobinConfig()) -> dict[str, Any]:
    """Play the round robin; returns ``{"json": ..., "markdown": ...}`` and writes the PNG."""
    teams = team_entries(checkpoints)
    n_matches = matches or (config.full_matches if full else config.matches)
    env_kwargs = {"match_seconds": config.full_match_seconds if full else config.match_seconds,
                  **dict(config.env_kwargs)}
    jobs = []
    for row, column in itertools.permutations(teams, 2):
        if row.name > column.name:
            continue  # each unordered pair once, played from both sides below
        for k in range(n_matches):
            seed = HELD_OUT_SEED_BASE + k
            jobs.append((row, column, "blue", seed, env_kwargs))
            jobs.append((row, column, "yellow", seed, env_kwargs))
    results = map_jobs(_match_job, jobs, workers, "5v5 round robin", progress)

    names = [t.name for t in teams]
    table = cross_table(names, results)
    skill = openskill_ratings(results, names)
    elo = elo_ratings(results, names)
    order = sorted(names, key=lambda t: -skill[t]["ordinal"])
    figure = plot_cross_table(order, table, Path(out_dir) / "leaderboard_soccer5v5.png")
    lines = ["### mavsoccer/OmniSoccer5v5-v0 — round robin", "",
             f"{n_matches} held-out seeds per pairing and side, {env_kwargs['match_seconds']:.0f} s"
             " matches; goal difference per match, mean [95 % bootstrap interval].", "",
             "| team | openskill ordinal | Elo | " + " | ".join(f"vs {t}" for t in order) + " |",
             "|---" * (len(order) + 3) + "|"]
    for a in order:
        cells = [_goal_difference_text(table[a][b]) if a != b else "—" for b in order]
        lines.append(f"| {a} | {skill[a]['ordinal']:.2f} | {elo[a]:.0f} | " + " | ".join(cells)
                     + " |")
    lines += ["", f"![5v5 round robin]({figure.name})", ""]
    report = {
        "teams": names,
        "matches_per_side": n_matches,
        "env_kwargs": env_kwargs,
        "results": [vars(m) for m in results],
        "cross_table": table,
        "openskill": skill,
        "elo": elo,
    }
    (Path(out_dir) / "round_robin.json").write_text(json.dumps(report, indent=2, allow_nan=True))
    return {"json": report, "markdown": "\n".join(lines)}


def _goal_difference_text(d: dict[str, float]) -> str:
    if not np.isfinite(d["estimate"]):
        return "n/a"
    return f"{d['estimate']:+.2f} [{d['low']:+.2f}, {d['high']:+.2f}]"
