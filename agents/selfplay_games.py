"""The self-play games with their opponent pool, as one VecEnv: in the learner's process, or one
group of them in each Ray actor (``RayVecEnv``), with the same matches either way.

``SelfPlayGames`` holds games ``first_game .. first_game + n_games - 1`` of a run
(``TeamVecEnv``: each game draws from its own streams), the warm-up and anchor teams built on
them, and an ``OpponentPool`` of the learner's snapshots. What the pool needs from the learner
reaches it as messages (``SelfPlayGames.apply``, ``RayVecEnv.apply``: one call per group, with
small arguments):

- ``install_policy``: the policy's class and constructor arguments (SB3's
  ``_get_constructor_parameters``, what ``BasePolicy.save`` records), once;
- ``add_snapshot``: a ``Snapshot``, the policy's weights (a torch state dict, a few hundred kB)
  and the normaliser's statistics as numbers; never a pickled SB3 model;
- ``set_clock``: the timestep count of a resumed run.

The pool's clock is kept by the games themselves: every step of the run adds the number of rows
of the whole run (all groups), which is what the learner's ``num_timesteps`` adds, so a match
that starts during step ``k`` of the run sees the warm-up end at the same step in every group
without a message per step. A snapshot sent after step ``k`` (from the learner's callback, which
SB3 calls between steps) plays from step ``k + 1`` on, locally and remotely alike.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvWrapper

from mavsoccer.agents.checkpoints import ObservationNormalizer
from mavsoccer.agents.selfplay import FrozenPolicy, OpponentPool, SelfPlayConfig, team_opponent

__all__ = ["SelfPlayGames", "Snapshot", "game_groups", "on_games", "snapshot_of"]


@dataclass(frozen=True)
class Snapshot:
    """What the learner sends for one snapshot: plain tensors and numbers."""

    label: str
    weights: dict[str, Any]  # torch state dict of the policy, detached copies
    normalizer: dict[str, Any] | None  # ObservationNormalizer.to_json()
    deterministic: bool


def snapshot_of(policy: Any, normalizer: ObservationNormalizer | None, deterministic: bool,
                label: str) -> Snapshot:
    weights = {k: v.detach().clone() for k, v in policy.state_dict().items()}
    return Snapshot(label, weights, normalizer.to_json() if normalizer else None, deterministic)


def game_groups(n_games: int, groups: int) -> list[tuple[int, int]]:
    """(first game, number of games) of ``groups`` contiguous groups, sizes as equal as can be."""
    if not 1 <= groups <= n_games:
        raise ValueError(f"cannot split {n_games} games into {groups} groups (1 .. {n_games})")
    sizes = [n_games // groups + (1 if k < n_games % groups else 0) for k in range(groups)]
    firsts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)
    return [(int(f), int(n)) for f, n in zip(firsts, sizes, strict=True)]


def _call(name: str, args: tuple, games: SelfPlayGames) -> Any:
    return getattr(games, name)(*args)


def on_games(venv: VecEnv, name: str, *args: Any) -> list[Any]:
    """``SelfPlayGames.<name>(*args)`` on every group of games (``venv``: a ``SelfPlayGames`` or a
    ``RayVecEnv`` of them); one result per group."""
    return venv.apply(partial(_call, name, args))


class SelfPlayGames(VecEnvWrapper):
    """Games ``first_game ..`` of a self-play run of ``run_games`` games (``None``: these are all
    of them), with their opponent pool; seeded as ``TeamVecEnv`` seeds its games."""

    def __init__(self, env_id: str, env_kwargs: dict[str, Any], selfplay: SelfPlayConfig,
                 seed: int, n_games: int, first_game: int = 0,
                 run_games: int | None = None) -> None:
        from mavsoccer.agents.evaluate import make_env
        from mavsoccer.agents.team_vec_env import TeamVecEnv

        env_kwargs = dict(env_kwargs)

        def make_team_env(side: str) -> Any:
            return make_env(env_id, opponent="idle", team=side, **env_kwargs)

        games = TeamVecEnv(make_team_env, n_games, self._opponent, seed=seed,
                           first_game=first_game)
        # One warm-up and one anchor team per game, built on that game's env: the scripted team
        # keeps per-match state (camera tracks, pose histories, plans) two games must not share.
        blue = [games.games[g]["blue"] for g in range(n_games)]
        warmup = [team_opponent(selfplay.warmup_opponent, env) for env in blue]
        anchor = None
        if selfplay.anchor_opponent not in (None, selfplay.warmup_opponent):
            anchor = [team_opponent(selfplay.anchor_opponent, env) for env in blue]
        self.pool = OpponentPool(selfplay, warmup, anchor)
        self.robots = games.robots
        self.rows_per_step = (n_games if run_games is None else int(run_games)) * games.robots
        self.clock = 0
        self.template: Any = None
        super().__init__(games)

    def _opponent(self, rng: np.random.Generator, game: int) -> Any:
        return self.pool.sample(rng, game)

    # -- the VecEnv API: the games' own, with the pool's clock -------------------------------
    def reset(self) -> np.ndarray:
        self.pool.timesteps = self.clock
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(actions)

    def step_wait(self) -> tuple:
        self.pool.timesteps = self.clock  # matches that start in this step see this count
        result = self.venv.step_wait()
        self.clock += self.rows_per_step
        return result

    def apply(self, function: Any) -> list[Any]:
        """``[function(self)]``: the one group of a local run (``RayVecEnv.apply`` gives one
        result per actor)."""
        return [function(self)]

    # -- messages from the learner -----------------------------------------------------------
    def install_policy(self, policy_class: type, constructor: dict[str, Any]) -> None:
        import torch

        # Building a policy initialises weights from torch's global generator, which in a local
        # run is the learner's: fork it so that the learner draws what it would draw anyway.
        with torch.random.fork_rng(devices=[]):
            template = policy_class(**constructor)
        template.set_training_mode(False)
        self.template = template

    def add_snapshot(self, snapshot: Snapshot) -> None:
        if self.template is None:
            raise RuntimeError("add_snapshot before install_policy")
        policy = copy.deepcopy(self.template)
        policy.load_state_dict(snapshot.weights)
        policy.set_training_mode(False)
        normalizer = (ObservationNormalizer.from_json(snapshot.normalizer)
                      if snapshot.normalizer else None)
        self.pool.add(FrozenPolicy(policy, normalizer, snapshot.deterministic, snapshot.label))

    def set_clock(self, timesteps: int) -> None:
        self.clock = int(timesteps)
        self.pool.timesteps = self.clock

    def served(self) -> dict[str, int]:
        return dict(self.pool.served)

    def labels(self) -> list[str]:
        return [snap.label for snap in self.pool.snapshots]
