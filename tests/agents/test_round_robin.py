"""A round-robin match opens one physics world: the opponent is built on the match's own env."""

from __future__ import annotations

from mavsoccer.agents.round_robin import TeamEntry, play_match


def test_a_match_builds_both_teams_on_one_world(monkeypatch):
    from mavsoccer.envs.soccer import world

    opened = []
    original = world.SoccerWorld.__init__

    def counting(self, *args, **kwargs):
        opened.append(1)
        original(self, *args, **kwargs)

    monkeypatch.setattr(world.SoccerWorld, "__init__", counting)
    row = TeamEntry("scripted_team", "baseline", "scripted_team")
    column = TeamEntry("random", "baseline", "random")
    first = play_match(row, column, "yellow", 1_000_000, {"match_seconds": 1.0})
    assert len(opened) == 1
    again = play_match(row, column, "yellow", 1_000_000, {"match_seconds": 1.0})
    assert first == again  # the same seed replays the same match
    assert {first.blue, first.yellow} == {"scripted_team", "random"}
