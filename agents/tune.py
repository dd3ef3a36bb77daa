"""Training seeds and hyper-parameter search as Ray Tune trials.

- ``train_seeds``: ``mavsoccer train ENV --algo A --seeds 0-4 [--ray ADDRESS]`` — one Tune trial
  per training seed, each an ordinary ``train`` run written to ``runs/<env>/<algo>/<seed>/``, and
  one PNG with every seed's learning curve (``learning_curves.png`` beside the seed folders).
  One seed is not a result (Agarwal et al. 2021, "Deep RL at the Edge of the Statistical
  Precipice"): this is how an entry gets several.
- ``tune_hyperparams``: ``mavsoccer tune ENV --algo A --trials N [--ray ADDRESS]`` — Ray Tune
  with Optuna's TPE sampler (``ray.tune.search.optuna.OptunaSearch``) over the algorithm's main
  knobs; every trial trains with the sampled values and is scored on the validation seeds (never
  the leaderboard's held-out ones) by the task's primary leaderboard metric; the best entry is
  written beside the zoo file as ``<algo>.<Env>.tuned.yml``: an RL Zoo3 file with that one
  entry, which ``mavsoccer train --config`` and ``rl_zoo3.train --conf-file`` both read.

Ray and Optuna are imported inside the functions (``pip install "mavsoccer[ray]"``).
"""

from __future__ import annotations

import json
import re
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mavsoccer.agents.evaluate import VALIDATION_SEED_BASE, resolve_env_id
from mavsoccer.agents.recipe import zoo_config_path
from mavsoccer.agents.train import load_train_config

__all__ = ["parse_seeds", "plot_seed_curves", "search_space", "train_seeds", "tune_hyperparams"]

# Validation seeds of the tuning score: the validation range, past what EvalCallback uses
# (VALIDATION_SEED_BASE + training seed), so no trial is scored on the episodes it was
# selected on.
TUNE_SEED_BASE = VALIDATION_SEED_BASE + 10_000


def parse_seeds(text: str) -> list[int]:
    """``"0-4"`` -> [0, 1, 2, 3, 4]; ``"0,3,7"`` -> [0, 3, 7]; ranges and lists combine."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        match = re.fullmatch(r"(\d+)-(\d+)", part)
        if match:
            low, high = int(match[1]), int(match[2])
            if high < low:
                raise ValueError(f"--seeds range {part!r} runs backwards")
            seeds += range(low, high + 1)
        elif part.isdigit():
            seeds.append(int(part))
        else:
            raise ValueError(f"--seeds must look like 0-4 or 0,1,2, got {text!r}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds {text!r} repeats a seed")
    return seeds


def _init_ray(address: str | None, num_cpus: int | None = None) -> bool:
    import ray

    if ray.is_initialized():
        return False
    if address in (None, "", "local"):
        ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
    else:
        ray.init(address=address, log_to_driver=False)
    return True


def _fit(trainable: Any, cpus: int, param_space: dict[str, Any], storage: Path, name: str,
         ray_address: str | None, tune_config: Any = None) -> Any:
    """Run the Tune experiment ``name`` on Ray (``ray_address``, or a local Ray started and
    stopped here) and return its result grid."""
    from ray import tune

    started = _init_ray(ray_address)
    try:
        kwargs = {} if tune_config is None else {"tune_config": tune_config}
        tuner = tune.Tuner(tune.with_resources(trainable, {"cpu": cpus}), param_space=param_space,
                           run_config=tune.RunConfig(name=name, storage_path=str(storage.resolve()),
                                                     verbose=0), **kwargs)
        return tuner.fit()
    finally:
        if started:
            import ray

            ray.shutdown()


def plot_seed_curves(algo_dir: Path, seeds: list[int], title: str) -> Path | None:
    """Every seed's evaluation return against timesteps (EvalCallback's npz), one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 3.8), dpi=100)
    drawn = 0
    for seed in seeds:
        path = Path(algo_dir) / str(seed) / "evaluations.npz"
        if not path.is_file():
            continue
        data = np.load(path)
        ax.plot(data["timesteps"], data["results"].mean(axis=1), marker=".", label=f"seed {seed}")
        drawn += 1
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xlabel("timesteps")
    ax.set_ylabel("evaluation return (validation seeds)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = Path(algo_dir) / "learning_curves.png"
    fig.savefig(out)
    plt.close(fig)
    return out


def train_seeds(env_id: str, algo: str, seeds: list[int], runs_dir: Path | str = "runs",
                timesteps: int | None = None, config_path: Path | str | None = None,
                ray_address: str | None = None, cpus_per_trial: int = 1,
                protocol_path: Path | str | None = None) -> dict[str, Any]:
    """One Ray Tune trial per seed; returns ``{"runs": {seed: run_dir}, "curves": png}``
    (``protocol_path``: our validation keys instead of ``protocol.yml``)."""
    from ray import tune

    env_id = resolve_env_id(env_id)
    load_train_config(env_id, algo, config_path, protocol_path)  # fails here, not per trial
    runs_dir = Path(runs_dir).resolve()
    config_file = None if config_path is None else str(Path(config_path).resolve())
    protocol_file = None if protocol_path is None else str(Path(protocol_path).resolve())

    def trial(params: dict[str, Any]) -> None:
        from mavsoccer.agents.train import train

        result = train(env_id, algo, config_path=config_file, timesteps=timesteps,
                       seed=int(params["seed"]), runs_dir=runs_dir, progress=False,
                       protocol_path=protocol_file)
        tune.report({"timesteps": result.timesteps, "wall_time_s": result.wall_time_s,
                     "run_dir": str(result.run_dir)})

    grid = _fit(trial, cpus_per_trial, {"seed": tune.grid_search(list(seeds))}, runs_dir / "_tune",
                f"seeds-{env_id.split('/')[-1]}-{algo}", ray_address)
    runs, errors = {}, {}
    for result in grid:
        seed = int(result.config["seed"])
        if result.error is not None:
            errors[seed] = f"{type(result.error).__name__}: {result.error}"
        else:
            runs[seed] = result.metrics["run_dir"]
    algo_dir = runs_dir / env_id.split("/")[-1] / algo
    curves = plot_seed_curves(algo_dir, sorted(runs), f"{algo.upper()} on {env_id}: "
                              f"{len(runs)} seeds")
    return {"runs": dict(sorted(runs.items())), "errors": errors, "curves": curves}


def search_space(algo: str) -> dict[str, Any]:
    """The knobs Tune samples for ``algo`` (ranges as in RL Zoo3's Optuna samplers,
    rl_zoo3/hyperparams_opt.py), the rest of the YAML entry kept."""
    from ray import tune

    if algo in ("ppo", "recurrent_ppo"):
        return {"learning_rate": tune.loguniform(1e-5, 1e-3),
                "gamma": tune.choice([0.9, 0.95, 0.98, 0.99]),
                "gae_lambda": tune.choice([0.8, 0.9, 0.95, 0.98]),
                "ent_coef": tune.loguniform(1e-8, 1e-2),
                "n_epochs": tune.choice([5, 10, 20])}
    if algo in ("sac", "td3"):
        return {"learning_rate": tune.loguniform(1e-5, 1e-3),
                "gamma": tune.choice([0.95, 0.98, 0.99]),
                "tau": tune.choice([0.005, 0.01, 0.02]),
                "batch_size": tune.choice([64, 128, 256])}
    raise ValueError(f"no search space for {algo!r}")


def _score(env_id: str, env_kwargs: dict[str, Any], checkpoint: Path, episodes: int
           ) -> tuple[float, str]:
    """Higher is better: the task's primary leaderboard metric (sign-flipped where lower is
    better) on validation seeds, or the mean return where the env has no leaderboard task."""
    from mavsoccer.agents.evaluate import evaluate_agent
    from mavsoccer.agents.leaderboard import TASKS
    from mavsoccer.agents.policy_agent import PolicyAgent

    result = evaluate_agent(env_id, lambda env: PolicyAgent(env, checkpoint), "trial",
                            episodes, TUNE_SEED_BASE, env_kwargs, progress=False)
    if env_id not in TASKS:
        return float(result["summary"]["return"]), "return"
    metric = TASKS[env_id].primary
    values = np.array([ep[metric.name] for ep in result["episodes"]], dtype=float)
    value = float(metric.estimate(values).estimate)
    if not np.isfinite(value):
        value = -np.inf if metric.higher_is_better else np.inf
    return (value if metric.higher_is_better else -value), metric.name


def tune_hyperparams(env_id: str, algo: str, trials: int, timesteps: int | None = None,
                     config_path: Path | str | None = None, runs_dir: Path | str = "runs",
                     ray_address: str | None = None, eval_episodes: int = 5,
                     seed: int = 0, out_path: Path | str | None = None,
                     protocol_path: Path | str | None = None) -> dict[str, Any]:
    """Search ``trials`` configurations; writes and returns the best (``<algo>.<Env>.tuned.yml``).
    """
    import optuna
    from ray import tune
    from ray.tune.search.optuna import OptunaSearch

    env_id = resolve_env_id(env_id)
    if env_id.endswith("Soccer5v5-v0"):
        raise ValueError("tune scores single-agent tasks; the 5v5 team is tuned by its "
                         "self-play recipe")
    if trials < 1:
        raise ValueError(f"--trials must be >= 1, got {trials}")
    source = Path(config_path) if config_path is not None else zoo_config_path(algo)
    base = load_train_config(env_id, algo, source, protocol_path)
    protocol_file = None if protocol_path is None else str(Path(protocol_path).resolve())
    if timesteps is not None:
        base = replace(base, n_timesteps=int(timesteps))
    runs_dir = Path(runs_dir).resolve()

    def trial(params: dict[str, Any]) -> None:
        from mavsoccer.agents.train import train

        sampled = replace(base, hyperparams={**base.hyperparams, **params})
        trial_dir = Path(tempfile.mkdtemp(prefix="mavsoccer-tune-"))
        config_file = trial_dir / source.name
        config_file.write_text(yaml.safe_dump({env_id: sampled.zoo_entry()}))
        result = train(env_id, algo, config_path=config_file, seed=seed,
                       runs_dir=trial_dir / "runs", progress=False, protocol_path=protocol_file)
        score, metric = _score(env_id, base.env_kwargs, result.checkpoint, eval_episodes)
        tune.report({"score": score, "metric": metric})

    sampler = optuna.samplers.TPESampler(seed=seed)
    search = OptunaSearch(metric="score", mode="max", sampler=sampler)
    grid = _fit(trial, 1, search_space(algo), runs_dir / "_tune",
                f"tune-{env_id.split('/')[-1]}-{algo}", ray_address,
                tune_config=tune.TuneConfig(search_alg=search, num_samples=trials))
    finished = [r for r in grid if r.error is None and "score" in (r.metrics or {})]
    if not finished:
        errors = [str(r.error) for r in grid if r.error is not None]
        raise ValueError(f"no trial finished: {errors[:1]}")
    best = max(finished, key=lambda r: r.metrics["score"])
    tuned = replace(base, hyperparams={**base.hyperparams, **_plain(best.config)})
    out = Path(out_path) if out_path is not None else source.with_name(
        f"{source.stem}.{env_id.split('/')[-1]}.tuned.yml")
    header = (f"# {algo} on {env_id}: best of {len(finished)} Ray Tune trials (Optuna TPE, "
              f"seed {seed}), {base.n_timesteps} timesteps each, scored by "
              f"{best.metrics['metric']} on {eval_episodes} validation episodes from seed "
              f"{TUNE_SEED_BASE}: score {best.metrics['score']:.4g} (higher is better).\n")
    out.write_text(header + yaml.safe_dump({env_id: tuned.zoo_entry()}, sort_keys=False))
    load_train_config(env_id, algo, out, protocol_path)  # a config `train` accepts
    return {"best_config": _plain(best.config), "score": best.metrics["score"],
            "metric": best.metrics["metric"], "trials": len(finished), "path": out,
            "all": [{"config": _plain(r.config), "score": r.metrics["score"]}
                    for r in finished]}


def _plain(config: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(config, default=float))
