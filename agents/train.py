"""Train a Stable-Baselines3 agent on a mavsoccer env from its YAML config.

Read top to bottom, this is the whole recipe:

1. the config: ``agents/configs/<EnvName>.yaml`` keyed by algorithm (RL-Zoo layout),
2. the training envs: ``make_vec_env`` with seeds from the training range, VecNormalize if the
   config asks for it,
3. the evaluation env: seeds from the validation range (never the leaderboard's held-out range),
4. the model, ``learn`` with an EvalCallback, a progress bar and TensorBoard logs,
5. a safe checkpoint (``agents/checkpoints.py``), the learning curve as a PNG, and the metadata
   (command, seed, wall time, timesteps) beside it, all in ``runs/<env>/<algo>/<seed>/``.

The 5v5 team (one policy shared by a team's robots, self-play) is trained by
``agents/selfplay.py``, which reuses steps 1, 4 and 5.
"""

from __future__ import annotations

import json
import platform
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mavsoccer.agents.checkpoints import ALGORITHMS, ObservationNormalizer, save_checkpoint
from mavsoccer.agents.evaluate import VALIDATION_SEED_BASE, resolve_env_id

__all__ = ["TrainConfig", "TrainResult", "load_train_config", "train"]

CONFIG_DIR = Path(__file__).resolve().parent / "configs"


@dataclass(frozen=True)
class TrainConfig:
    """One (env, algorithm) entry of a YAML config; every field has a YAML key of the same name."""

    env_id: str
    algo: str
    n_timesteps: int
    policy: str = "MlpPolicy"
    n_envs: int = 1
    vec_env: str = "dummy"  # "dummy", "subproc" or "batched" (the env's VectorEnv)
    normalize: dict[str, Any] = field(default_factory=dict)  # VecNormalize kwargs; {} = off
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparams: dict[str, Any] = field(default_factory=dict)  # algorithm constructor kwargs
    policy_kwargs: dict[str, Any] = field(default_factory=dict)  # plain data, see checkpoints.py
    eval_freq: int = 10_000  # in env steps summed over the training envs
    eval_episodes: int = 5
    selfplay: dict[str, Any] = field(default_factory=dict)  # 5v5 only, see selfplay.py


@dataclass(frozen=True)
class TrainResult:
    run_dir: Path
    checkpoint: Path
    wall_time_s: float
    timesteps: int


def config_path_for(env_id: str) -> Path:
    return CONFIG_DIR / f"{resolve_env_id(env_id).split('/')[-1]}.yaml"


def load_train_config(env_id: str, algo: str, path: Path | str | None = None) -> TrainConfig:
    """The ``algo`` entry of the YAML for ``env_id`` (``path`` overrides the shipped file)."""
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algo {algo!r}; choose one of {', '.join(ALGORITHMS)}")
    env_id = resolve_env_id(env_id)
    path = Path(path) if path is not None else config_path_for(env_id)
    if not path.is_file():
        raise ValueError(f"no training config at {path}")
    document = yaml.safe_load(path.read_text()) or {}
    if algo not in document:
        raise ValueError(f"{path} has no entry for {algo!r} (entries: {', '.join(document)})")
    entry = dict(document[algo])
    known = set(TrainConfig.__dataclass_fields__) - {"env_id", "algo"}
    unknown = set(entry) - known
    if unknown:
        raise ValueError(f"{path} [{algo}]: unknown keys {sorted(unknown)}")
    if "n_timesteps" not in entry:
        raise ValueError(f"{path} [{algo}]: n_timesteps is required")
    entry["n_timesteps"] = int(float(entry["n_timesteps"]))
    config = TrainConfig(env_id=env_id, algo=algo, **entry)
    if config.vec_env not in ("dummy", "subproc", "batched"):
        raise ValueError(f"vec_env must be 'dummy', 'subproc' or 'batched', "
                         f"got {config.vec_env!r}")
    if config.vec_env == "batched":
        from mavsoccer.agents.vec_env import has_vector_entry_point

        if not has_vector_entry_point(config.env_id):
            raise ValueError(f"vec_env 'batched' needs a vector entry point; {config.env_id} "
                             f"has none")
    return config


def _schedule(value: Any) -> Any:
    """RL-Zoo schedule strings: ``lin_3e-4`` is a linear decay from 3e-4 to 0."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress_remaining: progress_remaining * start
    return value


def _algorithm_kwargs(config: TrainConfig) -> dict[str, Any]:
    kwargs = {key: _schedule(value) for key, value in config.hyperparams.items()}
    for key in ("buffer_size", "batch_size", "n_steps", "learning_starts", "train_freq",
                "gradient_steps", "n_epochs"):
        if key in kwargs and isinstance(kwargs[key], float):
            kwargs[key] = int(kwargs[key])
    return kwargs


def make_model(config: TrainConfig, env: Any, seed: int, tensorboard_log: str | None) -> Any:
    """The SB3 (or sb3-contrib) algorithm object for ``config`` on ``env``."""
    from mavsoccer.agents.checkpoints import _algorithm_classes, policy_kwargs_from_config

    algo_cls = _algorithm_classes()[config.algo]
    return algo_cls(
        config.policy, env, seed=seed, device="cpu", verbose=0, tensorboard_log=tensorboard_log,
        policy_kwargs=policy_kwargs_from_config(config.policy_kwargs), **_algorithm_kwargs(config),
    )


class ProgressBar:
    """An SB3 callback drawing a tqdm bar over the timesteps (SB3's own bar needs ``rich``)."""

    def __new__(cls, total: int, description: str):
        from stable_baselines3.common.callbacks import BaseCallback
        from tqdm.auto import tqdm

        class _Bar(BaseCallback):
            def _on_training_start(self) -> None:
                self.bar = tqdm(total=total, desc=description, unit="step", smoothing=0.05)

            def _on_step(self) -> bool:
                self.bar.update(self.training_env.num_envs)
                return True

            def _on_training_end(self) -> None:
                self.bar.close()

        return _Bar()


def rounded_timesteps(model: Any, timesteps: int) -> int:
    """What ``learn`` will really run: on-policy algorithms finish their last rollout."""
    rollout = getattr(model, "n_steps", None)
    if rollout is None:
        return timesteps
    per_rollout = rollout * model.n_envs
    return -(-timesteps // per_rollout) * per_rollout


def plot_learning_curve(evaluations: Path, out: Path, title: str) -> Path | None:
    """Mean ± std of the evaluation return against timesteps, from EvalCallback's npz."""
    if not evaluations.is_file():
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.load(evaluations)
    steps, returns = data["timesteps"], data["results"]
    mean, std = returns.mean(axis=1), returns.std(axis=1)
    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    ax.plot(steps, mean, color="tab:blue")
    ax.fill_between(steps, mean - std, mean + std, color="tab:blue", alpha=0.25)
    ax.set_xlabel("timesteps")
    ax.set_ylabel("evaluation return")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def run_metadata(config: TrainConfig, seed: int, timesteps: int, wall_time_s: float) -> dict:
    import stable_baselines3
    import torch

    return {
        "env_id": config.env_id,
        "env_kwargs": config.env_kwargs,
        "seed": seed,
        "timesteps": timesteps,
        "wall_time_s": round(wall_time_s, 1),
        "command": "mavsoccer train " + " ".join(sys.argv[2:]) if sys.argv[1:2] == ["train"]
        else f"mavsoccer train {config.env_id} --algo {config.algo} --seed {seed}"
        f" --timesteps {timesteps}",
        "config": asdict(config),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {platform.processor() or 'cpu'}",
    }


def observation_normalizer(env: Any) -> ObservationNormalizer | None:
    """The frozen observation transform of a VecNormalize training env (None without one)."""
    from stable_baselines3.common.vec_env import VecNormalize

    if isinstance(env, VecNormalize) and env.norm_obs:
        return ObservationNormalizer.from_vec_normalize(env)
    return None


def learn_and_save(model: Any, config: TrainConfig, seed: int, run_dir: Path, callbacks: list,
                   progress: bool, description: str,
                   extra_meta: dict[str, Any] | None = None) -> TrainResult:
    """Steps 4 and 5: learn with a progress bar, then write the checkpoint and its metadata."""
    if progress:
        callbacks = [*callbacks, ProgressBar(rounded_timesteps(model, config.n_timesteps),
                                             description)]
    start = time.perf_counter()
    model.learn(total_timesteps=config.n_timesteps, callback=callbacks,
                tb_log_name=f"{config.algo}_{seed}")
    wall_time = time.perf_counter() - start
    meta = run_metadata(config, seed, int(model.num_timesteps), wall_time)
    meta.update(extra_meta or {})
    checkpoint = save_checkpoint(model, run_dir / "model.zip", config.algo, config.policy,
                                 config.policy_kwargs, observation_normalizer(model.get_env()),
                                 meta)
    (run_dir / "meta.json").write_text(json.dumps(meta, indent=2))
    (run_dir / "config.yaml").write_text(yaml.safe_dump({config.algo: {
        k: v for k, v in asdict(config).items() if k not in ("env_id", "algo")}}))
    return TrainResult(run_dir, checkpoint, wall_time, int(model.num_timesteps))


def train(env_id: str, algo: str, config_path: Path | str | None = None,
          timesteps: int | None = None, seed: int = 0, runs_dir: Path | str = "runs",
          progress: bool = True) -> TrainResult:
    """Train ``algo`` on ``env_id``; returns where the run was written."""
    import torch
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    config = load_train_config(env_id, algo, config_path)
    if timesteps is not None:
        if timesteps < 1:
            raise ValueError(f"timesteps must be >= 1, got {timesteps}")
        config = replace(config, n_timesteps=int(timesteps))
    if config.selfplay:
        from mavsoccer.agents.selfplay import train_team

        return train_team(config, seed=seed, runs_dir=Path(runs_dir), progress=progress)

    torch.set_num_threads(1)  # small MLPs: threads cost more than they give (SB3 migration guide)
    run_dir = Path(runs_dir) / config.env_id.split("/")[-1] / config.algo / str(seed)
    run_dir.mkdir(parents=True, exist_ok=True)

    # Training seeds: seed * 1000 + env index; far below the validation and held-out ranges.
    vec_cls = SubprocVecEnv if config.vec_env == "subproc" else DummyVecEnv
    if config.vec_env == "batched":  # the env's own VectorEnv, all envs as arrays in one process
        from mavsoccer.agents.vec_env import make_batched_vec_env

        train_env = make_batched_vec_env(config.env_id, config.n_envs, seed * 1000,
                                         config.env_kwargs)
        # The same wrapper chain as the training env (VecNormalize syncs along it).
        eval_env = make_batched_vec_env(config.env_id, 1, VALIDATION_SEED_BASE + seed,
                                        config.env_kwargs)
    else:
        train_env = make_vec_env(config.env_id, n_envs=config.n_envs, seed=seed * 1000,
                                 env_kwargs=config.env_kwargs, vec_env_cls=vec_cls)
        eval_env = make_vec_env(config.env_id, n_envs=1, seed=VALIDATION_SEED_BASE + seed,
                                env_kwargs=config.env_kwargs)
    if config.normalize:
        train_env = VecNormalize(train_env, **config.normalize)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                norm_obs=config.normalize.get("norm_obs", True))

    model = make_model(config, train_env, seed, tensorboard_log=str(run_dir / "tensorboard"))
    callbacks = [EvalCallback(eval_env, n_eval_episodes=config.eval_episodes,
                              eval_freq=max(config.eval_freq // config.n_envs, 1),
                              log_path=str(run_dir), deterministic=True, verbose=0)]
    result = learn_and_save(model, config, seed, run_dir, callbacks, progress,
                            f"{config.algo} {config.env_id}")
    plot_learning_curve(run_dir / "evaluations.npz", run_dir / "learning_curve.png",
                        f"{config.algo.upper()} on {config.env_id}")
    train_env.close()
    eval_env.close()
    return result
