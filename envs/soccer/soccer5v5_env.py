"""``mavsoccer/OmniSoccer5v5-v0``: control one team of the 5v5 game against a fixed opponent.

A Gymnasium view of ``SoccerParallelEnv`` (``parallel.py``): the controlled team's five robots
act together (their actions concatenated), the other team is played by ``opponent``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mavsoccer.envs.soccer.copying import CopyableEnv
from mavsoccer.envs.soccer.game import ACTION_DIM, FRAME_HZ
from mavsoccer.envs.soccer.parallel import SoccerParallelEnv

__all__ = ["OmniSoccer5v5Env", "OpponentFn"]

# opponent(observations (n_per_team, obs_dim) float32, info dict) -> actions (n_per_team, 5)
OpponentFn = Callable[[np.ndarray, dict], np.ndarray]


class OmniSoccer5v5Env(CopyableEnv, gym.Env):
    """One team (``team``, default blue) of the 5v5 game; the other team is ``opponent``.

    ### Action space
    ``Box(-1, 1, (5 n,), float32)``: robot i's action (vx, vy, omega, kick, dribble; see
    ``game.py``) at ``[5 i, 5 i + 5)``; clipped to the bounds; a wrong shape or a non-finite
    value raises ``ValueError`` naming the robot.

    ### Observation space
    ``Box(-2, 2, (n obs_dim,), float32)``: the team's robots' observations
    (``observation.py``), mirrored so that the team attacks +x, concatenated in index order
    (n = 5, obs_dim = 103 for the "paper" latency: 515 values).

    ### Reward
    The team reward of ``parallel.py``: +1 per goal scored, -1 per goal conceded, plus the
    optional shaping of ``reward`` (``RewardConfig``, off by default). With per-robot terms
    (``rewards.py``) the returned reward is the first robot's; ``info["robot_rewards"]`` has
    every robot's, in index order (what ``agents/team_vec_env.py`` trains each robot on).

    ### Starting state
    Kick-off formation, the kicking team from the seed, positions jittered.

    ### Episode end
    Termination after a goal if ``end_on_goal`` (default False: kick-off and play on).
    Truncation at ``match_seconds`` (default 60 s = 1800 frames).

    ``opponent``: ``"idle"`` (standing still), ``"random"`` (uniform actions from the env's
    seed), or a policy: a callable ``opponent(observations, info) -> actions`` or an object with
    ``act(observations, info)`` (and optionally ``reset(seed)``, called at every reset). It gets
    the opponent team's mirrored observations, shape (n, obs_dim), and an info dict of the same
    structure as the controlled team's below, seen from its side (its ``team``, ``score`` as
    (its goals, the other's), its robots' world indices in ``own``, their ``encoders`` and
    ``commands_in_flight``), so that any team agent plays either role; it returns shape (n, 5)
    or (5 n,).

    ``info`` (new objects every step): ``team``, ``score`` (for, against), ``game`` (as in
    ``parallel.py``), ``own`` (world indices of the controlled robots), ``vision`` (the game's
    camera report, world frame: ``robots`` (2n, 3), ``robot_age_frames`` (2n,), ``ball``,
    ``ball_age_frames``, ``time_s``), ``encoders`` (``wheel_speeds`` and ``ticks`` of the
    controlled robots, (n, 3)), ``commands_in_flight`` (the agents' own dicts of
    ``parallel.py``, one per controlled robot, SI, oldest first) and ``truth`` (the game's,
    for analysis only).

    Metrics: ``goal_diff``, ``goals_for``, ``goals_against``.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": FRAME_HZ}

    def __init__(
        self,
        opponent: str | OpponentFn | Any = "idle",
        team: str = "blue",
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__()
        if team not in ("blue", "yellow"):
            raise ValueError(f"team must be 'blue' or 'yellow', got {team!r}")
        if isinstance(opponent, str) and opponent not in ("idle", "random"):
            raise ValueError(f"opponent must be 'idle', 'random' or a policy, got {opponent!r}")
        if not isinstance(opponent, str) and not (callable(opponent) or hasattr(opponent, "act")):
            raise ValueError("opponent must be 'idle', 'random', a callable or have act()")
        self.render_mode = render_mode
        self.game_env = SoccerParallelEnv(render_mode=render_mode, **kwargs)
        self.config = self.game_env.config
        self.team = team
        self.opponent = opponent
        m = self.config.n_per_team
        self.n_per_team = m
        agents = self.game_env.possible_agents
        self.own_agents = agents[:m] if team == "blue" else agents[m:]
        self.opp_agents = agents[m:] if team == "blue" else agents[:m]
        self.own_indices = np.arange(m) if team == "blue" else np.arange(m, 2 * m)
        self.opp_indices = np.arange(m, 2 * m) if team == "blue" else np.arange(m)
        self.opp_team = "yellow" if team == "blue" else "blue"
        self.obs_dim = self.game_env.builder.dim
        self.observation_space = spaces.Box(-2.0, 2.0, shape=(m * self.obs_dim,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(m * ACTION_DIM,), dtype=np.float32)
        self.observation_layout = self.game_env.observation_layout
        self.latency_frames = self.config.latency_frames
        self._goals = np.zeros(2, dtype=np.int64)  # for, against
        self._opp_obs: np.ndarray | None = None
        self._opp_info: dict = {}
        self._last_metrics: dict[str, float] = {}

    # ------------------------------------------------------------------ helpers
    def _split(self, observations: dict[str, np.ndarray], agents: list[str]) -> np.ndarray:
        return np.stack([observations[a] for a in agents])

    def _opponent_actions(self) -> np.ndarray:
        m = self.n_per_team
        if isinstance(self.opponent, str) and self.opponent == "idle":
            return np.zeros((m, ACTION_DIM))
        if isinstance(self.opponent, str):
            return self.np_random.uniform(-1.0, 1.0, size=(m, ACTION_DIM))
        policy = self.opponent.act if hasattr(self.opponent, "act") else self.opponent
        actions = np.asarray(policy(self._opp_obs, self._opp_info), dtype=np.float64)
        if actions.size != m * ACTION_DIM:
            raise ValueError(
                f"opponent returned shape {actions.shape}; expected ({m}, {ACTION_DIM})"
            )
        return actions.reshape(m, ACTION_DIM)

    def _team_info(self, team: str, agents: list[str], indices: np.ndarray,
                   score: tuple[int, int], par_infos: dict[str, dict]) -> dict[str, Any]:
        """The info of one team, from its agents' infos in the parallel game: the same
        structure for the controlled team and the opponent."""
        first = par_infos[agents[0]]
        mine = [par_infos[name] for name in agents]
        return {
            "team": team,
            "score": score,
            "game": first["game"],
            "own": indices.copy(),
            "vision": first["game"]["vision"],
            "encoders": {
                key: np.stack([info["encoders"][key] for info in mine])
                for key in ("wheel_speeds", "ticks")
            },
            "commands_in_flight": [info["commands_in_flight"] for info in mine],
            "truth": first["game"]["truth"],
        }

    def _info(self, par_infos: dict[str, dict]) -> dict[str, Any]:
        shared = par_infos[self.own_agents[0]]["game"]
        goals_for, goals_against = int(self._goals[0]), int(self._goals[1])
        if isinstance(self.opponent, str):
            # "idle" and "random" read nothing; skip the cost of their info.
            self._opp_info = {"team": self.opp_team, "score": (goals_against, goals_for),
                              "game": shared}
        else:
            self._opp_info = self._team_info(self.opp_team, self.opp_agents, self.opp_indices,
                                             (goals_against, goals_for), par_infos)
        return self._team_info(self.team, self.own_agents, self.own_indices,
                               (goals_for, goals_against), par_infos)

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        # All randomness flows from this env's generator.
        self.game_env.np_random = self.np_random
        observations, infos = self.game_env.reset(options=options)
        if not isinstance(self.opponent, str) and hasattr(self.opponent, "reset"):
            self.opponent.reset(seed=int(self.np_random.integers(2**31 - 1)))
        self._goals[:] = 0
        self._last_metrics = {}
        self._opp_obs = self._split(observations, self.opp_agents)
        info = self._info(infos)
        return self._split(observations, self.own_agents).reshape(-1), info

    def step(self, action):
        m = self.n_per_team
        value = np.asarray(action, dtype=np.float64)
        if value.shape != (m * ACTION_DIM,):
            raise ValueError(
                f"action of team {self.team!r} has shape {value.shape}; expected "
                f"({m * ACTION_DIM},) = {m} robots x {ACTION_DIM}"
            )
        rows = value.reshape(m, ACTION_DIM)
        bad = ~np.isfinite(rows).all(axis=1)
        if bad.any():
            name = self.own_agents[int(np.argmax(bad))]
            raise ValueError(
                f"action of agent {name!r} is not finite; expected ({m * ACTION_DIM},) in [-1, 1]"
            )
        actions = {name: rows[i] for i, name in enumerate(self.own_agents)}
        opp = self._opponent_actions()
        if not np.isfinite(opp).all():
            raise ValueError("the opponent's actions are not finite")
        actions.update({name: opp[i] for i, name in enumerate(self.opp_agents)})
        observations, rewards, terminations, truncations, infos = self.game_env.step(actions)
        me = self.own_agents[0]
        event = infos[me]["game"]["event"]
        scored = "goal_blue" if self.team == "blue" else "goal_yellow"
        conceded = "goal_yellow" if self.team == "blue" else "goal_blue"
        if event == scored:
            self._goals[0] += 1
        elif event == conceded:
            self._goals[1] += 1
        self._opp_obs = self._split(observations, self.opp_agents)
        info = self._info(infos)
        info["robot_rewards"] = np.array([rewards[n] for n in self.own_agents], np.float32)
        terminated, truncated = bool(terminations[me]), bool(truncations[me])
        if terminated or truncated:
            self._last_metrics = self._compute_metrics()
            info["episode_metrics"] = dict(self._last_metrics)
        obs = self._split(observations, self.own_agents).reshape(-1)
        return obs, float(rewards[me]), terminated, truncated, info

    def _compute_metrics(self) -> dict[str, float]:
        goals_for, goals_against = int(self._goals[0]), int(self._goals[1])
        return {
            "goal_diff": float(goals_for - goals_against),
            "goals_for": float(goals_for),
            "goals_against": float(goals_against),
        }

    def episode_metrics(self) -> dict[str, float]:
        return dict(self._last_metrics) if self._last_metrics else self._compute_metrics()

    def render(self):
        return self.game_env.render()

    def close(self) -> None:
        self.game_env.close()
