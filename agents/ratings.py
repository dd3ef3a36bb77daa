"""Ratings for the 5v5 round robin: openskill (Plackett-Luce) as the primary rating, Elo beside it.

In a zero-sum game the return depends on the opponent (Unity ML-Agents, ELO-Rating-System.md),
so teams are compared by ratings from a round robin and by the cross table of goal differences
(Weng & Lin 2011, "A Bayesian Approximation Method for Online Ranking", JMLR 12; the
``openskill`` package). Each team policy is one "player". Matches are fed in a fixed order,
so ratings are reproducible for the same results.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["MatchResult", "elo_ratings", "openskill_ratings"]

ELO_INITIAL = 1200.0  # ML-Agents docs/ELO-Rating-System.md
ELO_K = 16.0  # the K of the same page's example


@dataclass(frozen=True)
class MatchResult:
    """One match: team names and goals."""

    blue: str
    yellow: str
    blue_goals: int
    yellow_goals: int

    @property
    def blue_score(self) -> float:
        """1 for a blue win, 0.5 for a draw, 0 for a loss."""
        if self.blue_goals > self.yellow_goals:
            return 1.0
        if self.blue_goals < self.yellow_goals:
            return 0.0
        return 0.5


def elo_ratings(matches: Sequence[MatchResult], teams: Sequence[str] | None = None,
                k: float = ELO_K, initial: float = ELO_INITIAL) -> dict[str, float]:
    """Sequential Elo over the matches in the order given."""
    names = list(teams) if teams is not None else []
    for m in matches:
        names += [t for t in (m.blue, m.yellow) if t not in names]
    rating = {name: initial for name in names}
    for m in matches:
        expected_blue = 1.0 / (1.0 + 10.0 ** ((rating[m.yellow] - rating[m.blue]) / 400.0))
        delta = k * (m.blue_score - expected_blue)
        rating[m.blue] += delta
        rating[m.yellow] -= delta
    return rating


def openskill_ratings(matches: Sequence[MatchResult],
                      teams: Sequence[str] | None = None) -> dict[str, dict[str, float]]:
    """Plackett-Luce ratings (openskill): mu, sigma and the ordinal mu - 3 sigma per team.

    Goals are passed as scores, so the margin of victory counts (openskill >= 6.1).
    """
    from openskill.models import PlackettLuce

    model = PlackettLuce()
    names = list(teams) if teams is not None else []
    for m in matches:
        names += [t for t in (m.blue, m.yellow) if t not in names]
    rating = {name: model.rating(name=name) for name in names}
    for m in matches:
        if m.blue == m.yellow:
            continue  # a policy against itself carries no information about its rank
        [[blue], [yellow]] = model.rate(
            [[rating[m.blue]], [rating[m.yellow]]], scores=[m.blue_goals, m.yellow_goals]
        )
        rating[m.blue], rating[m.yellow] = blue, yellow
    return {
        name: {"mu": r.mu, "sigma": r.sigma, "ordinal": r.ordinal()} for name, r in rating.items()
    }
