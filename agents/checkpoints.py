"""Checkpoints that load without running code from the file.

A Stable-Baselines3 ``.zip`` stores class parameters in a JSON member ``data`` in which several
fields are cloudpickled (``":serialized:"``) and are unpickled by ``BaseAlgorithm.load`` — a file
from a stranger can run anything. Our checkpoints are ordinary SB3 zips with one more member,
``mavsoccer.json``, holding everything needed to rebuild the policy from plain data: the
algorithm, the policy alias, the policy keyword arguments (activation functions by name), the
spaces, and the observation-normalisation statistics. Loading reads only that JSON and
``policy.pth`` (with ``torch.load(weights_only=True)``); the ``data`` member is never parsed, so
its pickled fields never run. A zip without ``mavsoccer.json`` is refused with a clear error.

VecNormalize's own ``.pkl`` is a pickle too, which is why the statistics travel as JSON here.
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

__all__ = [
    "ALGORITHMS",
    "ACTIVATIONS",
    "Checkpoint",
    "CheckpointError",
    "ObservationNormalizer",
    "load_checkpoint",
    "copy_checkpoint",
    "save_checkpoint",
    "space_from_json",
    "space_to_json",
]

FORMAT_VERSION = 1
META_MEMBER = "mavsoccer.json"
POLICY_MEMBER = "policy.pth"

# Activation functions a config may name; nothing else is ever resolved from a string.
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU",
               "silu": "SiLU", "gelu": "GELU"}


def _algorithm_classes() -> dict[str, Any]:
    from sb3_contrib import RecurrentPPO
    from stable_baselines3 import PPO, SAC, TD3

    return {"ppo": PPO, "sac": SAC, "td3": TD3, "recurrent_ppo": RecurrentPPO}


ALGORITHMS = ("ppo", "sac", "td3", "recurrent_ppo")


class CheckpointError(ValueError):
    """The file is not a loadable mavsoccer checkpoint."""


def space_to_json(space: spaces.Space) -> dict[str, Any]:
    if isinstance(space, spaces.Discrete):  # a choice among options (skill_team's formations)
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if not isinstance(space, spaces.Box):
        raise CheckpointError(f"only Box and Discrete spaces are supported in checkpoints, "
                              f"got {space}")
    return {
        "type": "Box",
        "shape": list(space.shape),
        "dtype": str(space.dtype),
        "low": space.low.ravel().tolist(),
        "high": space.high.ravel().tolist(),
    }


def space_from_json(spec: dict[str, Any]) -> spaces.Box | spaces.Discrete:
    if isinstance(spec, dict) and spec.get("type") == "Discrete":
        return spaces.Discrete(int(spec["n"]), start=int(spec.get("start", 0)))
    if not isinstance(spec, dict) or spec.get("type") != "Box":
        raise CheckpointError(f"unsupported space description {spec!r}")
    shape = tuple(int(n) for n in spec["shape"])
    dtype = np.dtype(spec["dtype"])
    low = np.asarray(spec["low"], dtype=dtype).reshape(shape)
    high = np.asarray(spec["high"], dtype=dtype).reshape(shape)
    return spaces.Box(low=low, high=high, shape=shape, dtype=dtype)


def policy_kwargs_from_config(config: dict[str, Any] | None) -> dict[str, Any]:
    """Plain-data policy kwargs (activation by name) -> the kwargs SB3 policies take."""
    import torch.nn as nn

    kwargs = dict(config or {})
    name = kwargs.pop("activation_fn", None)
    if name is not None:
        if name not in ACTIVATIONS:
            raise CheckpointError(
                f"unknown activation_fn {name!r}; choose one of {', '.join(ACTIVATIONS)}"
            )
        kwargs["activation_fn"] = getattr(nn, ACTIVATIONS[name])
    for key, value in kwargs.items():
        if key == "activation_fn":
            continue
        _check_plain(key, value)
    return kwargs


def _check_plain(key: str, value: Any) -> None:
    if isinstance(value, (bool, int, float, str)) or value is None:
        return
    if isinstance(value, (list, tuple)):
        for item in value:
            _check_plain(key, item)
        return
    if isinstance(value, dict):
        for item in value.values():
            _check_plain(key, item)
        return
    raise CheckpointError(f"policy_kwargs[{key!r}] must be plain data, got {type(value).__name__}")


@dataclass(frozen=True)
class ObservationNormalizer:
    """VecNormalize's observation transform, frozen: clip((obs - mean) / sqrt(var + eps))."""

    mean: np.ndarray
    var: np.ndarray
    clip: float
    epsilon: float

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        scaled = (observation - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(scaled, -self.clip, self.clip).astype(np.float32)

    def to_json(self) -> dict[str, Any]:
        return {"mean": self.mean.tolist(), "var": self.var.tolist(), "clip": self.clip,
                "epsilon": self.epsilon}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> ObservationNormalizer:
        return cls(np.asarray(data["mean"], dtype=np.float64),
                   np.asarray(data["var"], dtype=np.float64),
                   float(data["clip"]), float(data["epsilon"]))

    @classmethod
    def from_vec_normalize(cls, vec_normalize: Any) -> ObservationNormalizer:
        rms = vec_normalize.obs_rms
        return cls(np.array(rms.mean, dtype=np.float64), np.array(rms.var, dtype=np.float64),
                   float(vec_normalize.clip_obs), float(vec_normalize.epsilon))


@dataclass
class Checkpoint:
    """A policy rebuilt from a checkpoint, ready for ``predict``."""

    path: Path
    meta: dict[str, Any]
    policy: Any
    normalizer: ObservationNormalizer | None

    @property
    def algo(self) -> str:
        return self.meta["algo"]

    @property
    def recurrent(self) -> bool:
        return self.meta["algo"] == "recurrent_ppo"

    @property
    def observation_space(self) -> spaces.Box:
        return space_from_json(self.meta["observation_space"])

    @property
    def action_space(self) -> spaces.Box | spaces.Discrete:
        return space_from_json(self.meta["action_space"])


def save_checkpoint(model: Any, path: Path, algo: str, policy: str,
                    policy_kwargs: dict[str, Any] | None, normalizer: ObservationNormalizer | None,
                    meta: dict[str, Any]) -> Path:
    """Save ``model`` as an SB3 zip and add ``mavsoccer.json`` so it loads safely."""
    if algo not in ALGORITHMS:
        raise CheckpointError(f"unknown algo {algo!r}; choose one of {', '.join(ALGORITHMS)}")
    path = Path(path)
    if path.suffix != ".zip":
        path = path.with_suffix(".zip")
    path.parent.mkdir(parents=True, exist_ok=True)
    policy_kwargs_from_config(policy_kwargs)  # refuse what could not be rebuilt later
    model.save(path)
    record = {
        "format_version": FORMAT_VERSION,
        "algo": algo,
        "policy": policy,
        "policy_kwargs": dict(policy_kwargs or {}),
        "use_sde": bool(getattr(model, "use_sde", False)),
        "observation_space": space_to_json(model.observation_space),
        "action_space": space_to_json(model.action_space),
        "obs_normalization": normalizer.to_json() if normalizer is not None else None,
        **meta,
    }
    with zipfile.ZipFile(path, "a") as archive:
        archive.writestr(META_MEMBER, json.dumps(record, indent=2))
    return path


def copy_checkpoint(source: Path, target: Path, meta: dict[str, Any]) -> Path:
    """Copy checkpoint ``source`` to ``target`` with its ``mavsoccer.json`` entries updated by
    ``meta`` (the weights and every other member as they are). Written under a temporary name
    and renamed, so ``target`` may be ``source``."""
    source, target = Path(source), Path(target)
    record = {**read_checkpoint_meta(source), **meta}
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_name(target.name + ".partial")
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(partial, "w",
                                                         zipfile.ZIP_DEFLATED) as new:
        for item in old.infolist():
            if item.filename != META_MEMBER:
                new.writestr(item, old.read(item.filename))
        new.writestr(META_MEMBER, json.dumps(record, indent=2))
    partial.replace(target)
    return target


def read_checkpoint_meta(path: Path) -> dict[str, Any]:
    """The checkpoint's ``mavsoccer.json`` (validated), without touching anything else."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    if not zipfile.is_zipfile(path):
        raise CheckpointError(f"{path} is not a checkpoint (not a zip archive)")
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
        if META_MEMBER not in names or POLICY_MEMBER not in names:
            raise CheckpointError(
                f"{path} is not a mavsoccer checkpoint: it lacks {META_MEMBER} or {POLICY_MEMBER}."
                " Plain SB3 zips are refused because loading them unpickles code; save with"
                " mavsoccer.agents.checkpoints.save_checkpoint (what `mavsoccer train` does)."
            )
        try:
            meta = json.loads(archive.read(META_MEMBER).decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as err:
            raise CheckpointError(f"{path}: {META_MEMBER} is not valid JSON ({err})") from err
    if not isinstance(meta, dict):
        raise CheckpointError(f"{path}: {META_MEMBER} is not a JSON object")
    if meta.get("format_version") != FORMAT_VERSION:
        version = meta.get("format_version")
        raise CheckpointError(f"{path}: unsupported checkpoint format {version!r}")
    if meta.get("algo") not in ALGORITHMS:
        raise CheckpointError(f"{path}: unknown algo {meta.get('algo')!r}")
    return meta


def load_checkpoint(path: Path | str) -> Checkpoint:
    """Rebuild the policy of a mavsoccer checkpoint from plain data and weights only."""
    import torch

    path = Path(path)
    meta = read_checkpoint_meta(path)
    algo_cls = _algorithm_classes()[meta["algo"]]
    aliases = algo_cls.policy_aliases
    if meta.get("policy") not in aliases:
        raise CheckpointError(f"{path}: unknown policy {meta.get('policy')!r} for {meta['algo']}")
    kwargs = policy_kwargs_from_config(meta.get("policy_kwargs"))
    if meta.get("use_sde"):
        kwargs["use_sde"] = True
    policy = aliases[meta["policy"]](
        space_from_json(meta["observation_space"]), space_from_json(meta["action_space"]),
        lambda _progress: 0.0, **kwargs,
    )
    with zipfile.ZipFile(path) as archive:
        raw = archive.read(POLICY_MEMBER)
    try:
        state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises UnpicklingError (or others) on unsafe payloads
        raise CheckpointError(
            f"{path}: {POLICY_MEMBER} is not a plain weights file ({err})"
        ) from err
    try:
        policy.load_state_dict(state)
    except (RuntimeError, TypeError, AttributeError) as err:
        raise CheckpointError(f"{path}: weights do not fit the described policy ({err})") from err
    policy.set_training_mode(False)
    norm = meta.get("obs_normalization")
    normalizer = ObservationNormalizer.from_json(norm) if norm else None
    return Checkpoint(path=path, meta=meta, policy=policy, normalizer=normalizer)
