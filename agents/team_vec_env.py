"""One team of the 5v5 game as an SB3 VecEnv, for a policy shared by the team's robots.

Each robot of the learning team in each game is one row of the VecEnv: with ``n_games`` games of
five a side, ``num_envs = 5 * n_games`` and one policy acts for every row (parameter sharing,
the recipe of SuperSuit's ``pettingzoo_env_to_vec_env_v1``). Underneath, each game is an
``OmniSoccer5v5-v0`` env, whose ``opponent`` plays the other team; ``opponent_sampler(rng, game)``
picks a new opponent for every match of game ``game``, which is how self-play plugs in (a team
agent with a memory, like the scripted team, must not be shared by two games at once: the
sampler knows which game it serves). The learning team changes side
every match (one env per side and game): observations are mirrored, so one policy plays blue and
yellow alike.

Each game draws from its own streams, children of the run's seed: game ``g`` of a run seeded
``s`` picks its opponents with ``SeedSequence(s, spawn_key=(g,)).spawn(2)[0]`` and its match
seeds from the other child (numpy's documented way to split one seed into independent streams,
"Parallel random number generation"). A game's matches therefore do not depend on which other
games share its VecEnv: the games of a run may be split over several VecEnvs
(``first_game``), e.g. over Ray actors (``selfplay_games.py``), and each game plays exactly the
matches it plays in one local VecEnv.

``observation_features`` (a ``team_features.FEATURE_SETS`` name) appends computed columns to
every row, as ``PolicyAgent`` appends them for a
checkpoint that records ``observation_features``: a policy fine-tuned here sees what it saw
when it was imitated, and plays on the leaderboard as it trained.

Unlike SuperSuit's SB3 wrapper, a match that ends on the clock is reported as a truncation
(``info["TimeLimit.truncated"]``), so PPO bootstraps its value there instead of treating the
final whistle as a terminal state (SuperSuit's ``MarkovVectorEnv`` reports no truncation).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

__all__ = ["TeamPolicy", "TeamVecEnv"]

# What OmniSoccer5v5-v0 accepts as ``opponent``: a callable on the opponent team's observations
# (robots, obs_dim) and info, returning actions (robots, 5) — or an object with ``act`` (and
# optionally ``reset(seed)``).
TeamPolicy = Any


class TeamVecEnv(VecEnv):
    """``n_games`` games; the rows are the learning team's robots."""

    def __init__(self, make_team_env: Callable[[str], gym.Env], n_games: int,
                 opponent_sampler: Callable[[np.random.Generator, int], TeamPolicy],
                 seed: int = 0, swap_sides: bool = True, first_game: int = 0,
                 observation_features: str = "none") -> None:
        """``opponent_sampler(rng, game)`` gets this VecEnv's game index (0 .. n_games - 1) and
        that game's stream; ``first_game``: the run's index of this VecEnv's first game;
        ``observation_features``: columns appended to every row (see the module docstring)."""
        if n_games < 1:
            raise ValueError(f"n_games must be >= 1, got {n_games}")
        if first_game < 0:
            raise ValueError(f"first_game must be >= 0, got {first_game}")
        self.first_game = int(first_game)
        sides = ("blue", "yellow") if swap_sides else ("blue",)
        self.games = [{side: make_team_env(side) for side in sides} for _ in range(n_games)]
        probe = self.games[0]["blue"].unwrapped
        self.robots = int(probe.n_per_team)
        self.obs_dim = int(probe.obs_dim)
        from mavsoccer.agents.team_features import feature_transform

        self.features = feature_transform(observation_features, probe)
        features = self.features
        self.row_dim = self.obs_dim + (int(features.width_change) if features is not None else 0)
        self.slots = np.arange(self.robots)
        self.action_dim = probe.action_space.shape[0] // self.robots
        low = float(probe.observation_space.low.min())
        high = float(probe.observation_space.high.max())
        if features is not None:  # most feature columns lie in +-2 (team_features.py)
            low, high = min(low, -2.0), max(high, 2.0)
        observation_space = spaces.Box(low, high, shape=(self.row_dim,), dtype=np.float32)
        action_space = spaces.Box(-1.0, 1.0, shape=(self.action_dim,), dtype=np.float32)
        self.opponent_sampler = opponent_sampler
        self.sides = sides
        self._seed_streams(seed)
        self.side_index = np.zeros(n_games, dtype=int)
        self.matches_played = np.zeros(n_games, dtype=int)
        super().__init__(n_games * self.robots, observation_space, action_space)
        self._actions: np.ndarray | None = None
        self.episode_returns = np.zeros(self.num_envs)
        self.episode_lengths = np.zeros(self.num_envs, dtype=int)

    def _seed_streams(self, seed: int) -> None:
        """Per game: a generator for the opponent draws and a SeedSequence for match seeds."""
        self.rngs: list[np.random.Generator] = []
        self.match_seeds: list[np.random.SeedSequence] = []
        for game in range(len(self.games)):
            root = np.random.SeedSequence(seed, spawn_key=(self.first_game + game,))
            opponents, matches = root.spawn(2)
            self.rngs.append(np.random.default_rng(opponents))
            self.match_seeds.append(matches)

    def _env(self, game: int) -> gym.Env:
        return self.games[game][self.sides[self.side_index[game]]]

    def _rows(self, game: int) -> slice:
        return slice(game * self.robots, (game + 1) * self.robots)

    def _start_match(self, game: int) -> np.ndarray:
        if self.matches_played[game] > 0:
            self.side_index[game] = (self.side_index[game] + 1) % len(self.sides)
        self.matches_played[game] += 1
        env = self._env(game)
        env.unwrapped.opponent = self.opponent_sampler(self.rngs[game], game)
        seed = int(self.match_seeds[game].spawn(1)[0].generate_state(1)[0])
        observation, _ = env.reset(seed=seed)
        return self._team_rows(observation)

    def _team_rows(self, observation: np.ndarray) -> np.ndarray:
        """The team observation as (robots, row_dim) rows, features appended."""
        rows = observation.reshape(self.robots, self.obs_dim)
        return rows if self.features is None else self.features(rows, self.slots)

    # -- VecEnv API ------------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        obs = np.zeros((self.num_envs, self.row_dim), dtype=np.float32)
        for game in range(len(self.games)):
            obs[self._rows(game)] = self._start_match(game)
        self.episode_returns[:] = 0.0
        self.episode_lengths[:] = 0
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32)

    def step_wait(self):
        obs = np.zeros((self.num_envs, self.row_dim), dtype=np.float32)
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for game in range(len(self.games)):
            rows = self._rows(game)
            env = self._env(game)
            team_action = np.clip(self._actions[rows], -1.0, 1.0).reshape(-1)
            observation, reward, terminated, truncated, info = env.step(team_action)
            # Each robot its own reward (the team's, plus its per-robot terms where configured).
            own = info.get("robot_rewards", reward)
            rewards[rows] = own
            self.episode_returns[rows] += own
            self.episode_lengths[rows] += 1
            if terminated or truncated:
                last = self._team_rows(observation)
                metrics = env.unwrapped.episode_metrics()
                for i in range(self.robots):
                    row = rows.start + i
                    infos[row] = {
                        "terminal_observation": last[i],
                        "TimeLimit.truncated": bool(truncated and not terminated),
                        "episode": {"r": float(self.episode_returns[row]),
                                    "l": int(self.episode_lengths[row])},
                        "episode_metrics": metrics,
                        "side": env.unwrapped.team,
                    }
                self.episode_returns[rows] = 0.0
                self.episode_lengths[rows] = 0
                dones[rows] = True
                obs[rows] = self._start_match(game)
            else:
                obs[rows] = self._team_rows(observation)
        return obs, rewards, dones, infos

    def close(self) -> None:
        for game in self.games:
            for env in game.values():
                env.close()

    def _game_of(self, indices) -> list[gym.Env]:
        return [self._env(i // self.robots) for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(env.unwrapped, attr_name) for env in self._game_of(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for env in self._game_of(indices):
            setattr(env.unwrapped, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        return [getattr(env.unwrapped, method_name)(*method_args, **method_kwargs)
                for env in self._game_of(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def seed(self, seed: int | None = None) -> list[int | None]:
        if seed is not None:
            self._seed_streams(seed)
        return [seed] * self.num_envs
