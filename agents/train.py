"""Train a Stable-Baselines3 agent on a mavsoccer env: RL Baselines3 Zoo does the work.

``mavsoccer train ENV --algo A`` is ``python -m rl_zoo3.train --algo A --env ENV --gym-packages
mavsoccer.envs --conf-file agents/configs/<A>.yml`` with three things of ours on top:

1. **the protocol's seeds**: the training envs use ``seed * 1000`` (+ env index, far below the
   validation and held-out ranges), the EvalCallback's env the validation range
   (``VALIDATION_SEED_BASE + seed``), never the leaderboard's held-out range; the zoo seeds both
   with ``--seed``. The validation budget comes from ``agents/configs/protocol.yml``;
2. **the run's layout**: ``runs/<env>/<algo>/<seed>/`` with the zoo's files (its SB3 zip,
   ``vecnormalize.pkl``, ``evaluations.npz``, ``config.yml``, TensorBoard logs) and ours;
3. **a safe checkpoint** (``checkpoints.py``: loads without unpickling), the learning curve as a
   PNG and ``meta.json`` (command, seed, wall time, timesteps, the config), what the zoo and the
   leaderboard load.

The zoo's ExperimentManager does the rest, as it does for any env: it reads the YAML, builds the
schedules, the (Vec)envs, VecNormalize, the EvalCallback, TensorBoard logging and the model, runs
``learn`` and saves. The 5v5 team (one policy shared by a team's robots, self-play) is not a
single-agent run: ``selfplay.train_team`` trains it with the same config and the same saving.

Runs checkpoint as they go and continue with ``--resume RUN_DIR`` (``resume.py``: weights,
optimizer, VecNormalize statistics, timestep count, so that the schedules continue; the zoo's
``--trained-agent`` would restart the count). ``--hybrid NAME`` trains a residual policy on a
baseline through ``hybrids.ResidualWrapper``, given to the zoo as its ``env_wrapper``.

``VEC_ENV_FACTORIES`` lets an env bring its own training VecEnv (e.g. a batched one): a factory
``(n_envs, seed, env_kwargs) -> VecEnv`` registered under the env id replaces the zoo's
``make_vec_env`` for the training envs and the validation env.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.evaluate import VALIDATION_SEED_BASE, resolve_env_id
from mavsoccer.agents.recipe import (
    CONFIG_DIR,
    ZOO_ALGOS,
    ProgressBar,
    TrainConfig,
    TrainResult,
    command_line,
    learning_curve,
    load_train_config,
    rounded_timesteps,
    save_run,
    write_config_record,
    zoo_config_path,
)
from mavsoccer.agents.resume import (
    DEFAULT_CHECKPOINT_EVERY,
    RESUME_DIR,
    ResumeCallback,
    load_state,
    restore_model,
    stage_meta,
    stage_wall_time,
)
from mavsoccer.envs import VECTOR_ENTRY_POINTS

__all__ = ["CONFIG_DIR", "VEC_ENV_FACTORIES", "TrainConfig", "TrainResult", "load_train_config",
           "train"]

# env id -> (n_envs, seed, env_kwargs) -> VecEnv for the training envs (see the module docstring).
VEC_ENV_FACTORIES: dict[str, Callable[[int, int, dict[str, Any]], Any]] = {}


def _batched_factory(env_id: str) -> Callable[[int, int, dict[str, Any]], Any]:
    def factory(n_envs: int, seed: int, env_kwargs: dict[str, Any]) -> Any:
        from mavsoccer.agents.vec_env import make_batched_vec_env

        return make_batched_vec_env(env_id, n_envs, seed, env_kwargs)

    return factory


# Envs with a batched implementation train on it: the same missions as the zoo's DummyVecEnv for
# the same seeds (tests/envs/mav/test_vector_env.py), several times faster.
for _env_id in VECTOR_ENTRY_POINTS:
    VEC_ENV_FACTORIES[_env_id] = _batched_factory(_env_id)


def plot_learning_curve(evaluations: Path, out: Path, title: str) -> Path | None:
    """Mean ± std of the evaluation return against timesteps, from EvalCallback's npz, and
    beside it the evaluation episodes' length (for a task that ends when it is done, such as
    OmniGoTo's settling, the length is what improves; a hybrid's return is the env's own,
    recorded by the Monitor inside its wrapper, without the training shaping)."""
    curve = learning_curve(evaluations)
    if curve is None:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, mean, std = curve
    with np.load(evaluations) as data:
        lengths = data["ep_lengths"] if "ep_lengths" in data.files else None
    panels = 2 if lengths is not None and len(lengths) == len(steps) else 1
    fig, axes = plt.subplots(1, panels, figsize=(6 * panels, 3.5), dpi=100, squeeze=False)
    series = [(mean, std, "evaluation return", "tab:blue")]
    if panels == 2:
        lengths = np.asarray(lengths, dtype=float)
        series.append((lengths.mean(axis=1), lengths.std(axis=1), "evaluation episode length",
                       "tab:orange"))
    for ax, (centre, spread, label, colour) in zip(axes[0], series, strict=True):
        ax.plot(steps, centre, color=colour)
        ax.fill_between(steps, centre - spread, centre + spread, color=colour, alpha=0.25)
        ax.set_xlabel("timesteps")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def _experiment(config: TrainConfig, seed: int, run_dir: Path, config_path: Path) -> Any:
    """RL Zoo3's ExperimentManager for ``config``, with the protocol's seeds and our layout
    (and, for a hybrid, ``ResidualWrapper`` around every env, as the zoo's ``env_wrapper``)."""
    from rl_zoo3.exp_manager import ExperimentManager

    wrapper = None
    if config.hybrid:
        from mavsoccer.agents.hybrids import hybrid_wrapper

        # The validation env is wrapped the same way; its Monitor sits inside the wrapper, so
        # the evaluation return it reports is the env's own, without the training shaping.
        wrapper = hybrid_wrapper(config.hybrid)

    class ProtocolExperiment(ExperimentManager):
        def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False):
            factory = VEC_ENV_FACTORIES.get(config.env_id)
            if wrapper is not None:
                self.env_wrapper = wrapper
            # A batched VecEnv has no per-env Gymnasium wrapper: a config with an env_wrapper
            # (a hybrid's) trains on the zoo's per-env envs.
            if factory is not None and self.env_wrapper is None:
                # The validation env is batched too (one env, the validation seeds): SB3 syncs
                # VecNormalize statistics along wrapper chains that must match.
                env_seed = VALIDATION_SEED_BASE + seed if eval_env else seed * 1000
                return self._maybe_normalize(factory(n_envs, env_seed, self.env_kwargs),
                                             eval_env)
            zoo_seed = self.seed
            self.seed = VALIDATION_SEED_BASE + seed if eval_env else seed * 1000
            try:
                return super().create_envs(n_envs, eval_env=eval_env, no_log=no_log)
            finally:
                self.seed = zoo_seed

    zoo_algo = ZOO_ALGOS[config.algo]
    args = argparse.Namespace(algo=zoo_algo, env=config.env_id, conf_file=str(config_path),
                              seed=seed, n_timesteps=config.n_timesteps,
                              eval_freq=config.eval_freq, eval_episodes=config.eval_episodes,
                              gym_packages=["mavsoccer.envs"], log_folder=str(run_dir))
    experiment = ProtocolExperiment(
        args, zoo_algo, config.env_id, log_folder=str(run_dir),
        tensorboard_log=str(run_dir / "tensorboard"), n_timesteps=config.n_timesteps,
        eval_freq=config.eval_freq, n_eval_episodes=config.eval_episodes,
        env_kwargs=dict(config.env_kwargs), seed=seed, verbose=0, device="cpu", log_interval=-1,
        config=str(config_path))
    # The zoo writes under <log_folder>/<algo>/<env>_<n>/; a run of ours is the folder itself.
    experiment.log_path = str(run_dir)
    experiment.save_path = str(run_dir)
    experiment.params_path = str(run_dir / "zoo")
    return experiment


def _restore_evaluations(experiment: Any, run_dir: Path) -> None:
    """A resumed run's EvalCallback continues the first stages' curve and best score (it would
    otherwise overwrite ``evaluations.npz`` and ``best_model.zip`` with its own)."""
    import warnings
    import zipfile

    from stable_baselines3.common.callbacks import EvalCallback

    path = run_dir / "evaluations.npz"
    if not path.is_file():
        return
    try:
        with np.load(path) as data:  # every array read here, inside the try
            timesteps, results, lengths = data["timesteps"], data["results"], data["ep_lengths"]
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, KeyError) as err:
        # SB3's EvalCallback writes the file in place, so a run killed while it wrote leaves
        # it cut short; the checkpoint itself is whole, so the run goes on with a fresh curve.
        warnings.warn(f"{path} is unreadable ({err}); the resumed run's evaluation curve "
                      "starts afresh", RuntimeWarning, stacklevel=2)
        return
    for callback in experiment.callbacks:
        if isinstance(callback, EvalCallback):
            callback.evaluations_timesteps = [int(t) for t in timesteps]
            callback.evaluations_results = [list(r) for r in results]
            callback.evaluations_length = [list(r) for r in lengths]
            if len(results):
                callback.best_mean_reward = float(np.max(np.mean(results, axis=1)))


def resolve_run(env_id: str, algo: str, config_path: Path | str | None, timesteps: int | None,
                seed: int, runs_dir: Path | str, protocol_path: Path | str | None,
                resume: Path | str | None, hybrid: str | None
                ) -> tuple[TrainConfig, int, Path, dict[str, Any] | None]:
    """(config, seed, run folder, checkpoint state or None) of a new or a resumed run; every
    inconsistency is refused here, before any env is built."""
    if resume is not None:
        state = load_state(resume)
        config = state["config"]
        given = (resolve_env_id(env_id), algo, hybrid or "")
        if given != (config.env_id, config.algo, config.hybrid):
            raise ValueError(f"{resume} is a run of {config.env_id} --algo {config.algo}"
                             + (f" --hybrid {config.hybrid}" if config.hybrid else "")
                             + f", not {given[0]} --algo {algo}"
                             + (f" --hybrid {hybrid}" if hybrid else ""))
        if timesteps is not None and int(timesteps) != config.n_timesteps:
            raise ValueError(f"--timesteps cannot change a resumed run's budget "
                             f"({config.n_timesteps}): its schedules are fractions of it")
        if config_path is not None or protocol_path is not None:
            raise ValueError("a resumed run keeps its recorded config: no --config/--protocol")
        if state["timesteps"] >= config.n_timesteps:
            raise ValueError(f"{resume} already ran its budget of {config.n_timesteps} steps")
        return config, int(state["seed"]), Path(resume), state
    config = load_train_config(env_id, algo, config_path, protocol_path)
    if timesteps is not None:
        if timesteps < 1:
            raise ValueError(f"timesteps must be >= 1, got {timesteps}")
        config = replace(config, n_timesteps=int(timesteps))
    folder = config.algo
    if hybrid:
        from mavsoccer.agents.hybrids import hybrid_spec
        from mavsoccer.agents.skill_team import SkillTeamSpec

        spec = hybrid_spec(hybrid)
        if spec.env_id != config.env_id:
            raise ValueError(f"hybrid {hybrid!r} plays {spec.env_id}, not {config.env_id}")
        if isinstance(spec, SkillTeamSpec):
            # One policy for the whole team through the skill wrapper: the protocol's 5v5
            # entry is the self-play team's schedule; the skill team's budget is its spec's.
            config = replace(config, selfplay={}, eval_freq=spec.eval_freq,
                             eval_episodes=spec.eval_episodes)
        elif config.selfplay:
            raise ValueError("hybrids train single-env runs, not the self-play team")
        config = replace(config, hybrid=hybrid)
        folder = f"{config.algo}-{hybrid}"
    run_dir = Path(runs_dir) / config.env_id.split("/")[-1] / folder / str(seed)
    return config, seed, run_dir, None


def train(env_id: str, algo: str, config_path: Path | str | None = None,
          timesteps: int | None = None, seed: int = 0, runs_dir: Path | str = "runs",
          progress: bool = True, protocol_path: Path | str | None = None,
          resume: Path | str | None = None, hybrid: str | None = None,
          checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY,
          stop_after: int | None = None, env_actors: int | None = None,
          ray_address: str | None = None) -> TrainResult:
    """Train ``algo`` on ``env_id`` (``config_path``: a zoo file instead of the shipped one,
    ``protocol_path``: our keys instead of ``protocol.yml``); returns where the run went.

    ``hybrid`` names a ``hybrids.HYBRIDS`` spec: the policy learns a residual on its baseline.
    The run checkpoints every ``checkpoint_every`` timesteps (``resume.py``); ``stop_after``
    ends this stage after that many timesteps; ``resume`` continues the run in that folder from
    its last checkpoint, with its recorded config and seed. ``env_actors`` K (self-play only)
    puts the 5v5 games in K Ray actors on ``ray_address`` (``selfplay.train_team``).
    """
    import torch

    config, seed, run_dir, state = resolve_run(env_id, algo, config_path, timesteps, seed,
                                               runs_dir, protocol_path, resume, hybrid)
    if config.selfplay:
        from mavsoccer.agents.selfplay import train_team

        return train_team(config, seed=seed, runs_dir=Path(runs_dir), progress=progress,
                          run_dir=run_dir, state=state, checkpoint_every=checkpoint_every,
                          stop_after=stop_after, env_actors=env_actors,
                          ray_address=ray_address)
    if env_actors is not None:
        raise ValueError("env_actors puts the 5v5 self-play games in Ray actors; "
                         f"{config.env_id} trains through RL Zoo3")

    torch.set_num_threads(1)  # small MLPs: threads cost more than they give (SB3 migration guide)
    run_dir.mkdir(parents=True, exist_ok=True)
    if state is not None or config.hybrid:
        # The run's own record is the zoo file it continues from (resumed) or trains on.
        (run_dir / RESUME_DIR).mkdir(exist_ok=True)
        source = write_config_record(config, run_dir / RESUME_DIR / "config.yml")
    else:
        source = Path(config_path) if config_path is not None else zoo_config_path(config.algo)
    experiment = _experiment(config, seed, run_dir, source)
    model, _ = experiment.setup_experiment()
    if state is not None:
        restore_model(model, run_dir, state)
        _restore_evaluations(experiment, run_dir)
    saver = ResumeCallback(run_dir, config, seed, checkpoint_every, stop_after, state,
                           command_line(config, seed))
    callbacks = [*experiment.callbacks, saver]
    remaining = config.n_timesteps - int(model.num_timesteps)
    if progress:
        callbacks.append(ProgressBar(rounded_timesteps(model, remaining),
                                     f"{config.algo} {config.env_id}"))
    try:
        # reset_num_timesteps=False: SB3's progress, hence every schedule, counts from the
        # checkpoint's timesteps towards the run's whole budget.
        model.learn(remaining, callback=callbacks, reset_num_timesteps=False)
    finally:
        model.env.close()
    finished = not saver.stopping
    if finished:
        saver.save(finished=True)
    experiment.save_trained_model(model)
    result = save_run(model, config, seed, run_dir, stage_wall_time(saver),
                      extra_meta=stage_meta(saver, finished), timesteps=saver.saved_timesteps)
    plot_learning_curve(run_dir / "evaluations.npz", run_dir / "learning_curve.png",
                        f"{config.algo.upper()} on {config.env_id}"
                        + (f" ({config.hybrid})" if config.hybrid else ""))
    return result
