"""Train one policy shared by a 5v5 team: first against a fixed team, then against its past selves.

The recipe, top to bottom:

1. the games: ``OmniSoccer5v5-v0`` envs seen through ``TeamVecEnv`` — one VecEnv row per robot of
   the learning team, the side swapped every match;
2. the opponents: an ``OpponentPool`` that serves the warm-up opponent (the scripted team by
   default) until ``warmup_timesteps``, then, for every new match, the anchor opponent (the
   warm-up one unless ``anchor_opponent`` names another) with probability ``anchor_prob`` or
   else one of the last ``pool_size`` frozen snapshots of the learner (``snapshot_every``
   timesteps apart);
3. PPO on top, with VecNormalize as configured; the snapshots carry the normaliser statistics of
   their moment, so that a past self sees the world as it did then;
4. evaluation: every ``eval_freq`` timesteps, ``eval_matches`` matches from each side against
   ``eval_opponent`` (the scripted team by default) on validation seeds; the goal difference is
   the learning curve;
5. the checkpoint (per-robot policy, ``kind: team``), its metadata and the curve, as for every run;
   as it goes, the resumable checkpoints of ``resume.py`` with the pool's snapshots beside them.

The ``selfplay`` section of ``agents/configs/protocol.yml`` holds the knobs of steps 2 and 4 (see
``SelfPlayConfig``); the PPO hyper-parameters are the env's entry in ``ppo.yml`` (RL Zoo3 format).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.checkpoints import ObservationNormalizer
from mavsoccer.agents.evaluate import VALIDATION_SEED_BASE, make_env
from mavsoccer.agents.recipe import (
    ProgressBar,
    TrainConfig,
    TrainResult,
    command_line,
    make_model,
    observation_normalizer,
    rounded_timesteps,
    save_run,
)
from mavsoccer.agents.resume import (
    DEFAULT_CHECKPOINT_EVERY,
    RESUME_DIR,
    ResumeCallback,
    restore_model,
    stage_meta,
    stage_wall_time,
)

__all__ = ["FrozenPolicy", "OpponentPool", "SelfPlayConfig", "train_team"]


@dataclass(frozen=True)
class SelfPlayConfig:
    n_games: int = 2
    warmup_opponent: str = "scripted_team"  # a registered team agent
    warmup_timesteps: int = 200_000
    snapshot_every: int = 50_000
    pool_size: int = 5
    anchor_prob: float = 0.3  # after warm-up: chance that a match is against the anchor team
    anchor_opponent: str | None = None  # a registered team agent; None: the warm-up opponent
    eval_opponent: str = "scripted_team"  # the learning curve's opponent
    eval_matches: int = 2
    deterministic_snapshots: bool = False

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SelfPlayConfig:
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown selfplay keys {sorted(unknown)}; known: {sorted(known)}")
        counts = {"n_games", "warmup_timesteps", "snapshot_every", "pool_size", "eval_matches"}
        config = cls(**{k: int(float(v)) if k in counts else v for k, v in data.items()})
        if not 0.0 <= config.anchor_prob <= 1.0:
            raise ValueError(f"anchor_prob must be in [0, 1], got {config.anchor_prob}")
        return config


class FrozenPolicy:
    """A snapshot of the learner: weights and normaliser frozen at the moment it was taken."""

    def __init__(self, policy: Any, normalizer: ObservationNormalizer | None,
                 deterministic: bool, label: str) -> None:
        self.policy = policy
        self.normalizer = normalizer
        self.deterministic = deterministic
        self.label = label

    def __call__(self, observations: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        obs = observations.astype(np.float32)
        if self.normalizer is not None:
            obs = self.normalizer(obs)
        action, _ = self.policy.predict(obs, deterministic=self.deterministic)
        return action


class OpponentPool:
    """Serves the opponent for every new match (see the module docstring, step 2)."""

    def __init__(self, config: SelfPlayConfig, warmup: Any, anchor: Any | None = None) -> None:
        self.config = config
        self.warmup = warmup
        self.anchor = warmup if anchor is None else anchor
        self.anchor_label = config.anchor_opponent or config.warmup_opponent
        self.snapshots: list[FrozenPolicy] = []
        self.timesteps = 0
        self.served: dict[str, int] = {}

    def add(self, snapshot: FrozenPolicy) -> None:
        self.snapshots.append(snapshot)
        del self.snapshots[: -self.config.pool_size]

    def sample(self, rng: np.random.Generator, game: int = 0) -> Any:
        """The opponent of the next match of ``game``. The warm-up and anchor teams may be given
        as one instance per game (a team agent with a memory serves one game at a time)."""
        if self.timesteps < self.config.warmup_timesteps:
            choice, label = _for_game(self.warmup, game), self.config.warmup_opponent
        elif not self.snapshots or rng.random() < self.config.anchor_prob:
            choice, label = _for_game(self.anchor, game), self.anchor_label
        else:
            choice = self.snapshots[int(rng.integers(len(self.snapshots)))]
            label = choice.label
        self.served[label] = self.served.get(label, 0) + 1
        return choice


def _for_game(team: Any, game: int) -> Any:
    return team[game] if isinstance(team, (list, tuple)) else team


def team_opponent(name: str, env: Any) -> Any:
    """The registered team agent ``name``, built on ``env`` (an ``OmniSoccer5v5-v0`` env: the
    opponent sees the same layout and spaces, mirrored), as a 5v5 env's opponent."""
    from mavsoccer.baselines import AsOpponent, make_agent

    return AsOpponent(make_agent(name, env))


def _evaluate_against(model: Any, normalizer: ObservationNormalizer | None, opponent_name: str,
                      env_kwargs: dict[str, Any], matches: int, seed: int) -> float:
    """Mean goal difference of the current policy (deterministic) against a team, both sides."""
    from mavsoccer.agents.checkpoints import Checkpoint, space_to_json
    from mavsoccer.agents.policy_agent import PolicyAgent
    from mavsoccer.agents.round_robin import match_env
    from mavsoccer.baselines import make_agent
    from mavsoccer.baselines.rollout import play_episode

    spaces_meta = {"algo": "ppo", "observation_space": space_to_json(model.observation_space),
                   "action_space": space_to_json(model.action_space)}
    checkpoint = Checkpoint(Path("<training>"), spaces_meta, model.policy, normalizer)
    diffs = []
    for k in range(matches):
        for side in ("blue", "yellow"):
            env = match_env(lambda e: make_agent(opponent_name, e), side, **env_kwargs)
            try:
                episode = play_episode(env, PolicyAgent(env, checkpoint), seed + k)
            finally:
                env.close()
            diffs.append(episode.metrics["goal_diff"])
    return float(np.mean(diffs))


def _pool_state(pool: OpponentPool, folder: Path) -> dict[str, Any]:
    """The pool as ``state.json`` records it: each snapshot's weights are in their own file,
    named by its label, written once and never overwritten (a kill while saving leaves the
    previous state's files intact)."""
    import torch

    snapshots = []
    for snap in pool.snapshots:
        name = "pool_" + snap.label.replace("@", "_") + ".pth"
        if not (folder / name).is_file():
            tmp = folder / (name + ".tmp")
            torch.save(snap.policy.state_dict(), tmp)
            tmp.replace(folder / name)
        snapshots.append({"label": snap.label, "file": name,
                          "deterministic": snap.deterministic,
                          "normalizer": snap.normalizer.to_json() if snap.normalizer else None})
    return {"snapshots": snapshots, "served": dict(pool.served), "timesteps": pool.timesteps}


def _restore_pool(pool: OpponentPool, policy: Any, folder: Path, state: dict[str, Any]) -> None:
    """Snapshots (weights loaded with ``weights_only=True``), counts and clock of a saved pool;
    ``policy`` is a policy of the same architecture to copy."""
    import torch

    pool.snapshots = []
    for snap in state["snapshots"]:
        frozen = copy.deepcopy(policy)
        frozen.load_state_dict(torch.load(folder / snap["file"], weights_only=True))
        frozen.set_training_mode(False)
        normalizer = snap.get("normalizer")
        pool.add(FrozenPolicy(frozen, ObservationNormalizer.from_json(normalizer)
                              if normalizer else None, bool(snap["deterministic"]),
                              snap["label"]))
    pool.served = {k: int(v) for k, v in state["served"].items()}
    pool.timesteps = int(state["timesteps"])


def _drop_stale_snapshots(folder: Path, pool_state: dict[str, Any]) -> None:
    keep = {snap["file"] for snap in pool_state["snapshots"]}
    for path in folder.glob("pool_*.pth"):
        if path.name not in keep:
            path.unlink()


def train_team(config: TrainConfig, seed: int = 0, runs_dir: Path = Path("runs"),
               progress: bool = True, run_dir: Path | None = None,
               state: dict[str, Any] | None = None,
               checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY,
               stop_after: int | None = None) -> TrainResult:
    """Self-play PPO for the 5v5 team: ``mavsoccer train OmniSoccer5v5-v0 --algo ppo``.

    ``state`` (``resume.load_state``) continues the run in ``run_dir`` from its checkpoint:
    weights, optimizer, VecNormalize, timestep count, the opponent pool with its snapshots, the
    snapshot and evaluation clocks and the learning curve so far.
    """
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    from mavsoccer.agents.team_vec_env import TeamVecEnv

    if config.algo != "ppo":
        raise ValueError(f"self-play is set up for ppo, got {config.algo!r}")
    sp = SelfPlayConfig.from_dict(config.selfplay)
    torch.set_num_threads(1)
    if run_dir is None:
        run_dir = Path(runs_dir) / config.env_id.split("/")[-1] / config.algo / str(seed)
    run_dir.mkdir(parents=True, exist_ok=True)

    env_kwargs = dict(config.env_kwargs)

    def make_team_env(side: str):
        return make_env(config.env_id, opponent="idle", team=side, **env_kwargs)

    pools: list[OpponentPool] = []  # filled below: the opponents are built on the games' envs
    venv = TeamVecEnv(make_team_env, sp.n_games, lambda rng, game: pools[0].sample(rng, game),
                      seed=seed)
    # One warm-up and one anchor team per game, built on that game's env: the scripted team
    # keeps per-match state (camera tracks, pose histories, plans) that two games must not share.
    games = [venv.games[g]["blue"] for g in range(sp.n_games)]
    warmup = [team_opponent(sp.warmup_opponent, env) for env in games]
    anchor = None
    if sp.anchor_opponent not in (None, sp.warmup_opponent):
        anchor = [team_opponent(sp.anchor_opponent, env) for env in games]
    pool = OpponentPool(sp, warmup, anchor)
    pools.append(pool)
    train_env = VecNormalize(venv, **config.normalize) if config.normalize else venv
    model = make_model(config, train_env, seed, tensorboard_log=str(run_dir / "tensorboard"))

    def current_normalizer() -> ObservationNormalizer | None:
        return observation_normalizer(train_env)

    curve: list[tuple[int, float]] = []

    class SelfPlayCallback(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_snapshot = sp.warmup_timesteps
            self.next_eval = config.eval_freq

        def _on_step(self) -> bool:
            pool.timesteps = self.num_timesteps
            if self.num_timesteps >= self.next_snapshot:
                frozen = copy.deepcopy(model.policy)
                frozen.set_training_mode(False)
                pool.add(FrozenPolicy(frozen, current_normalizer(), sp.deterministic_snapshots,
                                      f"self@{self.num_timesteps}"))
                self.next_snapshot += sp.snapshot_every
            if self.num_timesteps >= self.next_eval:
                diff = _evaluate_against(model, current_normalizer(), sp.eval_opponent,
                                         env_kwargs, sp.eval_matches, VALIDATION_SEED_BASE)
                curve.append((self.num_timesteps, diff))
                self.logger.record(f"selfplay/goal_diff_vs_{sp.eval_opponent}", diff)
                self.next_eval += config.eval_freq
            return True

    selfplay_cb = SelfPlayCallback()
    folder = run_dir / RESUME_DIR
    saved_pool: dict[str, Any] = {}  # the pool as the last state.json written names it
    if state is not None:
        saved_pool.update(state["pool"])
        restore_model(model, run_dir, state)
        _restore_pool(pool, model.policy, folder, state["pool"])
        clocks = state["selfplay"]
        selfplay_cb.next_snapshot = int(clocks["next_snapshot"])
        selfplay_cb.next_eval = int(clocks["next_eval"])
        curve.extend((int(t), float(d)) for t, d in clocks["learning_curve"])

    def extra_save(target: Path) -> None:
        # Snapshot files of neither the state on disk nor the one about to be written go;
        # the rest stay until the next save (a kill in between finds what its state names).
        fresh = _pool_state(pool, target)
        if saved_pool:
            _drop_stale_snapshots(target, {"snapshots": saved_pool["snapshots"]
                                           + fresh["snapshots"]})
        saved_pool.clear()
        saved_pool.update(fresh)

    def extra_state() -> dict[str, Any]:
        return {"pool": dict(saved_pool),
                "selfplay": {"next_snapshot": selfplay_cb.next_snapshot,
                             "next_eval": selfplay_cb.next_eval,
                             "learning_curve": [list(p) for p in curve]}}

    saver = ResumeCallback(run_dir, config, seed, checkpoint_every, stop_after, state,
                           command_line(config, seed), extra_state, extra_save)
    callbacks = [selfplay_cb, saver]
    remaining = config.n_timesteps - int(model.num_timesteps)
    if progress:
        callbacks.append(ProgressBar(rounded_timesteps(model, remaining),
                                     f"self-play {config.env_id}"))
    model.learn(total_timesteps=remaining, callback=callbacks,
                tb_log_name=f"{config.algo}_{seed}", reset_num_timesteps=False)
    finished = not saver.stopping
    if finished:
        saver.save(finished=True)
    _drop_stale_snapshots(folder, saved_pool)
    extra = {"kind": "team", "robots": venv.robots, "opponents_served": pool.served,
             "learning_curve": curve, **stage_meta(saver, finished)}
    result = save_run(model, config, seed, run_dir, stage_wall_time(saver), extra_meta=extra,
                      timesteps=saver.saved_timesteps)
    _plot_curve(curve, run_dir / "learning_curve.png", sp)
    train_env.close()
    return result


def _plot_curve(curve: list[tuple[int, float]], out: Path, sp: SelfPlayConfig) -> None:
    if not curve:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, diffs = zip(*curve, strict=True)
    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    ax.plot(steps, diffs, marker="o")
    ax.axvline(sp.warmup_timesteps, color="0.5", ls="--", lw=1)
    ax.text(sp.warmup_timesteps, ax.get_ylim()[1], " self-play from here", va="top", fontsize=8)
    ax.axhline(0.0, color="0.7", lw=0.8)
    ax.set_xlabel("timesteps (robot steps)")
    ax.set_ylabel(f"goal difference vs {sp.eval_opponent}")
    ax.set_title(f"5v5 team: validation matches against {sp.eval_opponent}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
