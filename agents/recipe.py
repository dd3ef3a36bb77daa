"""What ``train.py`` and ``selfplay.py`` share: the training config, the model, the safe save.

The hyper-parameters are RL Baselines3 Zoo's own format (rl_zoo3 ``hyperparams/<algo>.yml``):
one file per algorithm, ``agents/configs/<zoo algo>.yml``, keyed by env id, each entry the
algorithm's constructor arguments plus the zoo's own keys (``n_timesteps``, ``policy``,
``n_envs``, ``normalize``, ``env_kwargs``, ``policy_kwargs`` as the zoo's ``"dict(...)"``
string). So ``python -m rl_zoo3.train --algo ppo --env mavsoccer/OmniGoTo-v0 --gym-packages
mavsoccer.envs --conf-file agents/configs/ppo.yml`` reads them as they are. What the zoo has no
key for is ours and lives beside them in ``agents/configs/protocol.yml`` (algorithm -> env id):
the validation budget (``eval_freq``, ``eval_episodes``) and the 5v5 ``selfplay`` section.

The zoo evaluates ``policy_kwargs`` strings with Python's ``eval``; we never do: they are parsed
(``parse_policy_kwargs``) into plain data (activation functions by name), which is also what a
safe checkpoint stores (``checkpoints.py``).
"""

from __future__ import annotations

import ast
import json
import platform
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mavsoccer.agents.checkpoints import (
    ACTIVATIONS,
    ALGORITHMS,
    ObservationNormalizer,
    save_checkpoint,
)
from mavsoccer.agents.evaluate import resolve_env_id

__all__ = [
    "CONFIG_DIR",
    "PROTOCOL_FILE",
    "ZOO_ALGOS",
    "TrainConfig",
    "TrainResult",
    "format_policy_kwargs",
    "load_train_config",
    "make_model",
    "observation_normalizer",
    "parse_policy_kwargs",
    "save_run",
    "zoo_config_path",
]

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
PROTOCOL_FILE = CONFIG_DIR / "protocol.yml"
# Our algorithm names -> RL Zoo3's (its ``--algo`` and its file names).
ZOO_ALGOS = {"ppo": "ppo", "sac": "sac", "td3": "td3", "recurrent_ppo": "ppo_lstm"}
# Keys of a zoo entry that are not constructor arguments of the algorithm.
_ZOO_KEYS = ("n_timesteps", "policy", "n_envs", "normalize", "env_kwargs", "policy_kwargs")
# Keys the zoo understands but this project does not use; refused rather than ignored.
_UNSUPPORTED = ("env_wrapper", "vec_env_wrapper", "frame_stack", "callback", "monitor_kwargs",
                "noise_type", "noise_std", "replay_buffer_class", "replay_buffer_kwargs")
_PROTOCOL_KEYS = ("eval_freq", "eval_episodes", "selfplay")
_INT_KEYS = ("buffer_size", "batch_size", "n_steps", "learning_starts", "train_freq",
             "gradient_steps", "n_epochs")
_ACTIVATION_NAMES = {cls: name for name, cls in ACTIVATIONS.items()}


@dataclass(frozen=True)
class TrainConfig:
    """One (env, algorithm) entry: the zoo's keys, the algorithm's arguments (``hyperparams``)
    and ours from ``protocol.yml``; ``config_file`` names the zoo file it came from."""

    env_id: str
    algo: str
    n_timesteps: int
    policy: str = "MlpPolicy"
    n_envs: int = 1
    normalize: dict[str, Any] = field(default_factory=dict)  # VecNormalize kwargs; {} = off
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparams: dict[str, Any] = field(default_factory=dict)  # algorithm constructor kwargs
    policy_kwargs: dict[str, Any] = field(default_factory=dict)  # plain data, see checkpoints.py
    eval_freq: int = 10_000  # in env steps summed over the training envs
    eval_episodes: int = 5
    selfplay: dict[str, Any] = field(default_factory=dict)  # 5v5 only, see selfplay.py
    config_file: str = ""
    hybrid: str = ""  # a hybrids.HYBRIDS name: the policy learns a residual on its baseline

    def zoo_entry(self) -> dict[str, Any]:
        """This config as an entry of an RL Zoo3 ``<algo>.yml`` (under its env id)."""
        entry: dict[str, Any] = {"n_timesteps": self.n_timesteps, "policy": self.policy}
        if self.n_envs != 1:
            entry["n_envs"] = self.n_envs
        if self.normalize:
            entry["normalize"] = dict(self.normalize)
        if self.env_kwargs:
            entry["env_kwargs"] = dict(self.env_kwargs)
        entry.update(self.hyperparams)
        if self.policy_kwargs:
            entry["policy_kwargs"] = format_policy_kwargs(self.policy_kwargs)
        return entry


@dataclass(frozen=True)
class TrainResult:
    run_dir: Path
    checkpoint: Path
    wall_time_s: float
    timesteps: int


# ------------------------------------------------------------------------ policy_kwargs
def _plain(node: ast.expr, where: str) -> Any:
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
            and node.value.id == "nn":
        if node.attr not in _ACTIVATION_NAMES:
            raise ValueError(f"{where}: nn.{node.attr} is not an activation we load; choose one of "
                             + ", ".join(f"nn.{c}" for c in _ACTIVATION_NAMES))
        return _ACTIVATION_NAMES[node.attr]
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
            and node.func.id == "dict" and not node.args:
        return {kw.arg: _plain(kw.value, where) for kw in node.keywords}
    if isinstance(node, ast.Dict):
        return {ast.literal_eval(k): _plain(v, where) for k, v in zip(node.keys, node.values,
                                                                      strict=True)}
    if isinstance(node, (ast.List, ast.Tuple)):
        return [_plain(item, where) for item in node.elts]
    try:
        return ast.literal_eval(node)
    except ValueError:
        raise ValueError(f"{where}: {ast.unparse(node)!r} is not plain data") from None


def parse_policy_kwargs(value: str | dict[str, Any] | None, where: str = "policy_kwargs"
                        ) -> dict[str, Any]:
    """The zoo's ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"`` (or a mapping) as plain
    data: ``{"net_arch": [64, 64], "activation_fn": "tanh"}``. Nothing is evaluated."""
    if value is None:
        return {}
    if isinstance(value, dict):
        return dict(value)
    try:
        tree = ast.parse(str(value), mode="eval").body
    except SyntaxError as err:
        raise ValueError(f"{where}: cannot parse {value!r}: {err.msg}") from None
    if not (isinstance(tree, ast.Call) and isinstance(tree.func, ast.Name)
            and tree.func.id == "dict") and not isinstance(tree, ast.Dict):
        raise ValueError(f"{where}: expected dict(...), got {value!r}")
    return _plain(tree, where)


def _python(value: Any) -> str:
    if isinstance(value, dict):
        return "dict(" + ", ".join(f"{k}={_python(v)}" for k, v in value.items()) + ")"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_python(v) for v in value) + "]"
    return repr(value)


def format_policy_kwargs(kwargs: dict[str, Any]) -> str:
    """Plain-data policy kwargs as the zoo's string (activation names as ``nn.<Class>``)."""
    parts = []
    for key, value in kwargs.items():
        text = f"nn.{ACTIVATIONS[value]}" if key == "activation_fn" else _python(value)
        parts.append(f"{key}={text}")
    return "dict(" + ", ".join(parts) + ")"


# ------------------------------------------------------------------------ loading
def zoo_config_path(algo: str) -> Path:
    """The shipped RL Zoo3 file of ``algo`` (our name), e.g. ``agents/configs/ppo.yml``."""
    return CONFIG_DIR / f"{ZOO_ALGOS[algo]}.yml"


def _read_yaml(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise ValueError(f"no training config at {path}")
    document = yaml.safe_load(path.read_text()) or {}
    if not isinstance(document, dict):
        raise ValueError(f"{path}: expected a mapping of env ids")
    return document


def load_train_config(env_id: str, algo: str, path: Path | str | None = None,
                      protocol: Path | str | None = None) -> TrainConfig:
    """The ``env_id`` entry of the zoo file of ``algo`` (``path`` overrides the shipped one, as
    the zoo's ``--conf-file`` does) with our keys from ``protocol`` (default ``protocol.yml``)."""
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algo {algo!r}; choose one of {', '.join(ALGORITHMS)}")
    env_id = resolve_env_id(env_id)
    path = Path(path) if path is not None else zoo_config_path(algo)
    document = _read_yaml(path)
    if env_id not in document:
        raise ValueError(f"{path} has no entry for {env_id!r} (entries: {', '.join(document)})")
    entry = dict(document[env_id] or {})
    where = f"{path} [{env_id}]"
    unsupported = sorted(set(entry) & set(_UNSUPPORTED))
    if unsupported:
        raise ValueError(f"{where}: zoo keys {unsupported} are not supported by mavsoccer train")
    misplaced = sorted(set(entry) & set(_PROTOCOL_KEYS))
    if misplaced:
        raise ValueError(f"{where}: {misplaced} are not RL Zoo3 keys; they go in protocol.yml")
    for key in ("n_timesteps", "policy"):
        if key not in entry:
            raise ValueError(f"{where}: {key} is required (RL Zoo3 needs it too)")
    hyperparams = {k: v for k, v in entry.items() if k not in _ZOO_KEYS}
    for key in _INT_KEYS:
        if isinstance(hyperparams.get(key), float):
            hyperparams[key] = int(hyperparams[key])
    ours = _protocol_entry(Path(protocol) if protocol is not None else PROTOCOL_FILE, algo, env_id)
    normalize = entry.get("normalize", False)
    if isinstance(normalize, str):  # the zoo's "dict(norm_obs=True, norm_reward=False)"
        normalize = parse_policy_kwargs(normalize, f"{where} normalize")
    if normalize is True:  # the zoo's `normalize: true`: VecNormalize's defaults
        normalize = {"norm_obs": True, "norm_reward": True}
    normalize = dict(normalize or {})
    if normalize and "gamma" in hyperparams:
        normalize = {**normalize, "gamma": hyperparams["gamma"]}  # the zoo's rule
    return TrainConfig(
        env_id=env_id, algo=algo, n_timesteps=int(float(entry["n_timesteps"])),
        policy=str(entry["policy"]), n_envs=int(entry.get("n_envs", 1)),
        normalize=dict(normalize), env_kwargs=dict(entry.get("env_kwargs") or {}),
        hyperparams=hyperparams,
        policy_kwargs=parse_policy_kwargs(entry.get("policy_kwargs"), f"{where} policy_kwargs"),
        config_file=_display(path), **ours)


def _protocol_entry(path: Path, algo: str, env_id: str) -> dict[str, Any]:
    if not path.is_file():
        return {}
    section = (yaml.safe_load(path.read_text()) or {}).get(algo) or {}
    entry = dict(section.get(env_id) or {})
    unknown = sorted(set(entry) - set(_PROTOCOL_KEYS))
    if unknown:
        raise ValueError(f"{path} [{algo}][{env_id}]: unknown keys {unknown}; known: "
                         f"{', '.join(_PROTOCOL_KEYS)}")
    for key in ("eval_freq", "eval_episodes"):
        if key in entry:
            entry[key] = int(float(entry[key]))
    return entry


def _display(path: Path) -> str:
    """A config path as recorded: relative to the package root where it is a shipped one."""
    root = CONFIG_DIR.parent.parent
    try:
        return str(path.resolve().relative_to(root))
    except ValueError:
        return str(path)


# ------------------------------------------------------------------------ model and saving
def _schedule(value: Any) -> Any:
    """RL Zoo3 schedule strings: ``lin_3e-4`` is a linear decay from 3e-4 to 0."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress_remaining: progress_remaining * start
    return value


def algorithm_kwargs(config: TrainConfig) -> dict[str, Any]:
    """The algorithm's constructor arguments (schedules built, counts as ints)."""
    return {key: _schedule(value) for key, value in config.hyperparams.items()}


def make_model(config: TrainConfig, env: Any, seed: int, tensorboard_log: str | None) -> Any:
    """The SB3 (or sb3-contrib) algorithm object for ``config`` on ``env`` (the self-play team;
    every other run builds it through RL Zoo3's ExperimentManager)."""
    from mavsoccer.agents.checkpoints import _algorithm_classes, policy_kwargs_from_config

    algo_cls = _algorithm_classes()[config.algo]
    return algo_cls(
        config.policy, env, seed=seed, device="cpu", verbose=0, tensorboard_log=tensorboard_log,
        policy_kwargs=policy_kwargs_from_config(config.policy_kwargs), **algorithm_kwargs(config),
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


def observation_normalizer(env: Any) -> ObservationNormalizer | None:
    """The frozen observation transform of a VecNormalize training env (None without one)."""
    from stable_baselines3.common.vec_env import VecNormalize

    if isinstance(env, VecNormalize) and env.norm_obs:
        return ObservationNormalizer.from_vec_normalize(env)
    return None


def run_metadata(config: TrainConfig, seed: int, timesteps: int, wall_time_s: float) -> dict:
    import stable_baselines3
    import torch

    return {
        "env_id": config.env_id,
        "env_kwargs": config.env_kwargs,
        "seed": seed,
        "timesteps": timesteps,
        "wall_time_s": round(wall_time_s, 1),
        "command": command_line(config, seed),
        "config": asdict(config),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {platform.processor() or 'cpu'}",
    }


def command_line(config: TrainConfig, seed: int) -> str:
    """The command of this process if it is ``mavsoccer train``, else its equivalent."""
    if sys.argv[1:2] == ["train"]:
        return "mavsoccer train " + " ".join(sys.argv[2:])
    return (f"mavsoccer train {config.env_id} --algo {config.algo} --seed {seed} --timesteps "
            f"{config.n_timesteps}" + (f" --hybrid {config.hybrid}" if config.hybrid else ""))


def write_config_record(config: TrainConfig, out: Path, record: dict[str, Any] | None = None
                        ) -> Path:
    """The run's ``config.yaml``: its entry in RL Zoo3's format (``{env id: entry}``), loadable
    with ``--conf-file``, and our protocol keys (and ``record``: budget, wall time, stages) as
    a comment header."""
    ours = {k: getattr(config, k) for k in (*_PROTOCOL_KEYS, "hybrid") if getattr(config, k)}
    header = (f"# RL Zoo3 {ZOO_ALGOS[config.algo]}.yml entry of this run (from "
              f"{config.config_file or 'a config'}); protocol.yml keys: {json.dumps(ours)}\n")
    if record:
        header += f"# run: {json.dumps(record)}\n"
    out.write_text(header + yaml.safe_dump({config.env_id: config.zoo_entry()}, sort_keys=False))
    return out


def save_run(model: Any, config: TrainConfig, seed: int, run_dir: Path, wall_time_s: float,
             extra_meta: dict[str, Any] | None = None, timesteps: int | None = None
             ) -> TrainResult:
    """The safe checkpoint, ``meta.json`` and ``config.yaml`` of a run (or of a stage of it) in
    ``run_dir``; ``timesteps``: the count its weights belong to (default the model's)."""
    timesteps = int(model.num_timesteps) if timesteps is None else int(timesteps)
    meta = run_metadata(config, seed, timesteps, wall_time_s)
    if config.hybrid:
        from mavsoccer.agents.hybrids import hybrid_spec

        meta.update({"hybrid": config.hybrid, "base": hybrid_spec(config.hybrid).base})
    meta.update(extra_meta or {})
    checkpoint = save_checkpoint(model, run_dir / "model.zip", config.algo, config.policy,
                                 config.policy_kwargs, observation_normalizer(model.get_env()),
                                 meta)
    (run_dir / "meta.json").write_text(json.dumps(meta, indent=2))
    stages = meta.get("stages") or []
    write_config_record(config, run_dir / "config.yaml", {
        "budget_timesteps": config.n_timesteps, "timesteps": timesteps,
        "wall_time_s": meta["wall_time_s"], "stages": len(stages) or 1,
        "wall_time_per_stage_s": [s["wall_time_s"] for s in stages] or [meta["wall_time_s"]],
        "command": meta["command"]})
    return TrainResult(run_dir, checkpoint, wall_time_s, timesteps)


def learning_curve(evaluations: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(timesteps, mean, std) of EvalCallback's ``evaluations.npz`` (None without one)."""
    if not evaluations.is_file():
        return None
    data = np.load(evaluations)
    returns = data["results"]
    return data["timesteps"], returns.mean(axis=1), returns.std(axis=1)
