"""Checkpoints a run takes as it goes, and ``--resume RUN_DIR`` from the last one.

A run writes ``RUN_DIR/resume/`` every ``checkpoint_every`` timesteps (and when it stops):

- ``model.zip``: the algorithm's SB3 save. Resuming reads only its tensors (policy weights and
  the optimizers' state, ``BaseAlgorithm.set_parameters``, which loads ``*.pth`` members with
  ``torch.load(weights_only=True)`` and never parses the pickled ``data`` member); the model
  itself is rebuilt from the run's recorded config, as on the first stage;
- ``state.json``: the timestep and episode counts, the VecNormalize statistics as plain numbers,
  the run's config, its seed, the wall time of every stage so far and a short log of
  (timesteps, learning rate) at each checkpoint; a self-play run adds its opponent pool
  (``selfplay.py``); off-policy runs add ``replay_buffer.pkl`` (SB3's own, a pickle: resume
  only runs you made).

Both files are written to a temporary name and renamed, so a run killed while saving keeps the
previous checkpoint. Checkpoints are taken when a rollout starts (after the previous rollout's
update), so the saved weights, optimizer and timestep count belong together; a stage stopped
with ``stop_after`` ends at such a point too. The resumed run learns with
``reset_num_timesteps=False`` for the remaining ``n_timesteps - timesteps``, so SB3's progress
(``1 - timesteps / n_timesteps``), and with it every learning-rate and clip-range schedule,
continues where it stopped. The env episodes in flight at the checkpoint are not restored (a
resumed run starts new episodes), so a resumed run is not step-for-step the uninterrupted one.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.recipe import TrainConfig

__all__ = ["DEFAULT_CHECKPOINT_EVERY", "RESUME_DIR", "ResumeCallback", "load_state",
           "restore_model", "stage_meta", "stage_wall_time", "vecnormalize_state"]

RESUME_DIR = "resume"
STATE_FILE = "state.json"
MODEL_FILE = "model.zip"
REPLAY_FILE = "replay_buffer.pkl"
DEFAULT_CHECKPOINT_EVERY = 50_000


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _rms_state(rms: Any) -> dict[str, Any]:
    return {"mean": np.asarray(rms.mean).tolist(), "var": np.asarray(rms.var).tolist(),
            "count": float(rms.count)}


def _restore_rms(rms: Any, state: dict[str, Any]) -> None:
    rms.mean = np.asarray(state["mean"], dtype=np.float64).reshape(np.shape(rms.mean))
    rms.var = np.asarray(state["var"], dtype=np.float64).reshape(np.shape(rms.var))
    rms.count = float(state["count"])


def vecnormalize_state(venv: Any) -> dict[str, Any] | None:
    """VecNormalize's running statistics as plain numbers (None without a VecNormalize)."""
    from stable_baselines3.common.vec_env import VecNormalize

    if not isinstance(venv, VecNormalize):
        return None
    return {"obs_rms": _rms_state(venv.obs_rms), "ret_rms": _rms_state(venv.ret_rms)}


def restore_vecnormalize(venv: Any, state: dict[str, Any] | None) -> None:
    """Put saved statistics back into the training env's VecNormalize."""
    from stable_baselines3.common.vec_env import VecNormalize

    if state is None:
        return
    if not isinstance(venv, VecNormalize):
        raise ValueError("the checkpoint has VecNormalize statistics but the run has no "
                         "VecNormalize (its config changed?)")
    _restore_rms(venv.obs_rms, state["obs_rms"])
    _restore_rms(venv.ret_rms, state["ret_rms"])


def config_from_dict(data: dict[str, Any]) -> TrainConfig:
    """A ``TrainConfig`` from its ``asdict`` record (``meta.json`` / ``state.json``)."""
    known = {f.name for f in fields(TrainConfig)}
    return TrainConfig(**{k: v for k, v in data.items() if k in known})


def load_state(run_dir: Path | str) -> dict[str, Any]:
    """The last checkpoint's state of ``run_dir``; a clear error where there is none."""
    folder = Path(run_dir) / RESUME_DIR
    state_path, model_path = folder / STATE_FILE, folder / MODEL_FILE
    if not state_path.is_file() or not model_path.is_file():
        raise ValueError(f"{run_dir} has no checkpoint to resume from (expected "
                         f"{state_path} and {model_path})")
    state = json.loads(state_path.read_text())
    state["config"] = config_from_dict(state["config"])
    return state


def restore_model(model: Any, run_dir: Path, state: dict[str, Any]) -> None:
    """Weights, optimizer state, counts and normaliser of the checkpoint into a fresh ``model``
    built from the same config on the same kind of env."""
    folder = Path(run_dir) / RESUME_DIR
    model.set_parameters(str(folder / MODEL_FILE), exact_match=True, device="cpu")
    model.num_timesteps = int(state["timesteps"])
    model._episode_num = int(state.get("episode_num", 0))
    restore_vecnormalize(model.get_env(), state.get("vecnormalize"))
    replay = folder / REPLAY_FILE
    if replay.is_file() and hasattr(model, "load_replay_buffer"):
        model.load_replay_buffer(str(replay))


def _learning_rate(model: Any) -> float:
    """The rate the optimizer last used (on-policy: the policy's; SAC/TD3: the actor's)."""
    optimizer = getattr(model.policy, "optimizer", None)
    if optimizer is None:
        optimizer = model.actor.optimizer
    return float(optimizer.param_groups[0]["lr"])


class ResumeCallback:
    """An SB3 callback that checkpoints every ``every`` timesteps (and at the end) and stops the
    stage once it has run ``stop_after`` timesteps (None: run to the budget).

    ``extra_state()`` returns what a caller adds to ``state.json`` (the self-play pool);
    ``extra_save(folder)`` writes its files beside it, before the state that names them.
    """

    def __new__(cls, *args: Any, **kwargs: Any):
        from stable_baselines3.common.callbacks import BaseCallback

        class _Resume(BaseCallback):
            def __init__(self, run_dir: Path, config: TrainConfig, seed: int, every: int,
                         stop_after: int | None = None, state: dict[str, Any] | None = None,
                         command: str = "", extra_state=None, extra_save=None) -> None:
                super().__init__()
                if every < 1:
                    raise ValueError(f"checkpoint_every must be >= 1, got {every}")
                if stop_after is not None and stop_after < 1:
                    raise ValueError(f"stop_after must be >= 1, got {stop_after}")
                self.folder = Path(run_dir) / RESUME_DIR
                self.config, self.seed, self.every = config, seed, every
                self.stop_after = stop_after
                self.prior = state or {}
                self.command = command
                self.extra_state, self.extra_save = extra_state, extra_save
                self.start_timesteps = int(self.prior.get("timesteps", 0))
                self.next_checkpoint = self.start_timesteps + every
                self.stopping = False
                self.saved_timesteps = self.start_timesteps
                self.log: list[dict[str, float]] = list(self.prior.get("log", []))
                self.last_state: dict[str, Any] = dict(self.prior)
                self.t0 = time.perf_counter()

            def _on_rollout_start(self) -> None:
                t = self.num_timesteps
                done = t - self.start_timesteps
                if self.stop_after is not None and done >= self.stop_after:
                    self.save()
                    self.stopping = True
                elif t >= self.next_checkpoint:
                    self.save()
                    self.next_checkpoint = t + self.every

            def _on_step(self) -> bool:
                return not self.stopping

            def stage(self, finished: bool) -> dict[str, Any]:
                return {"from": self.start_timesteps, "to": self.saved_timesteps,
                        "wall_time_s": round(time.perf_counter() - self.t0, 1),
                        "command": self.command, "finished": finished}

            def save(self, finished: bool = False) -> dict[str, Any]:
                """Write the checkpoint at the current timestep count; returns its state."""
                self.folder.mkdir(parents=True, exist_ok=True)
                model = self.model
                self.saved_timesteps = int(model.num_timesteps)
                lr = _learning_rate(model)
                if not self.log or self.log[-1]["timesteps"] != self.saved_timesteps:
                    self.log.append({"timesteps": self.saved_timesteps, "learning_rate": lr})
                tmp = self.folder / "model.tmp.zip"
                model.save(str(tmp))
                os.replace(tmp, self.folder / MODEL_FILE)
                if hasattr(model, "save_replay_buffer") and getattr(model, "replay_buffer",
                                                                    None) is not None:
                    tmp = self.folder / "replay_buffer.tmp.pkl"
                    model.save_replay_buffer(str(tmp))
                    os.replace(tmp, self.folder / REPLAY_FILE)
                if self.extra_save is not None:
                    self.extra_save(self.folder)
                state = {
                    "timesteps": self.saved_timesteps,
                    "episode_num": int(getattr(model, "_episode_num", 0)),
                    "n_timesteps": self.config.n_timesteps,
                    "seed": self.seed,
                    "config": asdict(self.config),
                    "vecnormalize": vecnormalize_state(model.get_env()),
                    "stages": [*self.prior.get("stages", []), self.stage(finished)],
                    "log": self.log,
                    **(self.extra_state() if self.extra_state is not None else {}),
                }
                _atomic_write_text(self.folder / STATE_FILE, json.dumps(state, indent=1))
                self.last_state = state
                return state

        return _Resume(*args, **kwargs)


def stage_wall_time(saver: Any) -> float:
    """The run's wall time: every stage's, up to its last checkpoint (what a killed stage ran
    after its last checkpoint is lost with it, and not counted)."""
    return float(sum(s["wall_time_s"] for s in saver.last_state.get("stages", [])))


def stage_meta(saver: Any, finished: bool) -> dict[str, Any]:
    """What ``meta.json`` records of the stages: the budget, the stages, whether it is done."""
    state = saver.last_state
    return {"budget_timesteps": saver.config.n_timesteps, "finished": finished,
            "stages": state.get("stages", []), "checkpoint_every": saver.every,
            "wall_time_per_stage_s": [s["wall_time_s"] for s in state.get("stages", [])]}
