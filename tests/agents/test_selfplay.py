"""The self-play opponent schedule: warm-up team first, then the anchor team or past selves."""

from __future__ import annotations

import numpy as np
import pytest

from mavsoccer.agents.selfplay import FrozenPolicy, OpponentPool, SelfPlayConfig


def _snapshot(label: str) -> FrozenPolicy:
    return FrozenPolicy(policy=None, normalizer=None, deterministic=False, label=label)


def test_the_warm_up_opponent_plays_every_match_until_the_warm_up_ends():
    config = SelfPlayConfig(warmup_opponent="idle", warmup_timesteps=1000,
                            anchor_opponent="scripted_team", anchor_prob=0.5)
    pool = OpponentPool(config, warmup="IDLE", anchor="SCRIPTED")
    pool.add(_snapshot("self@10"))  # a snapshot that must not be served yet
    rng = np.random.default_rng(0)
    pool.timesteps = 999
    assert {pool.sample(rng) for _ in range(50)} == {"IDLE"}
    assert pool.served == {"idle": 50}


def test_after_the_warm_up_the_anchor_plays_its_share_and_past_selves_the_rest():
    config = SelfPlayConfig(warmup_opponent="idle", warmup_timesteps=1000,
                            anchor_opponent="scripted_team", anchor_prob=0.3, pool_size=2)
    pool = OpponentPool(config, warmup="IDLE", anchor="SCRIPTED")
    for label in ("self@1000", "self@2000", "self@3000"):
        pool.add(_snapshot(label))
    pool.timesteps = 5000
    rng = np.random.default_rng(1)
    served = [pool.sample(rng) for _ in range(2000)]
    anchors = sum(1 for s in served if s == "SCRIPTED")
    assert "IDLE" not in served
    assert 0.25 < anchors / len(served) < 0.35
    # Only the last pool_size snapshots stay in the pool.
    assert set(pool.served) == {"scripted_team", "self@2000", "self@3000"}


def test_without_an_anchor_name_the_warm_up_team_is_the_anchor():
    config = SelfPlayConfig(warmup_opponent="random", warmup_timesteps=0, anchor_prob=1.0)
    pool = OpponentPool(config, warmup="RANDOM")
    pool.add(_snapshot("self@0"))
    assert pool.sample(np.random.default_rng(0)) == "RANDOM"
    assert pool.served == {"random": 1}


def test_unknown_or_out_of_range_settings_are_refused():
    with pytest.raises(ValueError, match="unknown selfplay keys"):
        SelfPlayConfig.from_dict({"warmup_oponent": "idle"})
    with pytest.raises(ValueError, match="anchor_prob"):
        SelfPlayConfig.from_dict({"anchor_prob": 1.5})


def test_a_team_given_per_game_serves_each_game_its_own_instance():
    config = SelfPlayConfig(warmup_opponent="scripted_team", warmup_timesteps=10,
                            anchor_prob=1.0)
    pool = OpponentPool(config, warmup=["TEAM-0", "TEAM-1"])
    rng = np.random.default_rng(0)
    assert [pool.sample(rng, game) for game in (0, 1, 1, 0)] == ["TEAM-0", "TEAM-1", "TEAM-1",
                                                                   "TEAM-0"]
    pool.timesteps = 10
    pool.add(_snapshot("self@10"))
    assert pool.sample(rng, 1) == "TEAM-1"  # after the warm-up: the anchor, per game too
