"""The zoo of shipped checkpoints: ``agents/zoo/<name>/`` with the model and how it was made.

Each entry folder holds ``model.zip`` (a safe checkpoint, see ``checkpoints.py``), ``meta.json``
(env id and kwargs, algorithm, command, seed, wall time, timesteps), ``config.yaml`` (the exact
hyper-parameters) and ``learning_curve.png``. An entry is named by its folder, e.g.
``ppo-MAVWaypoint``, and plays the env it was trained on.

An entry may hold several training seeds: besides its own ``model.zip`` (the seed in its
``meta.json``), ``seeds/<k>/model.zip`` with its ``meta.json`` for every further seed ``k``.
The leaderboard plays every seed's checkpoint and reports the entry across them.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["ZOO_DIR", "ZooEntry", "install_run", "zoo_entries"]

ZOO_DIR = Path(__file__).resolve().parent / "zoo"


@dataclass(frozen=True)
class ZooEntry:
    name: str
    folder: Path
    meta: dict[str, Any]

    @property
    def checkpoint(self) -> Path:
        return self.folder / "model.zip"

    @property
    def env_id(self) -> str:
        return self.meta["env_id"]

    @property
    def env_kwargs(self) -> dict[str, Any]:
        return dict(self.meta.get("env_kwargs") or {})

    def checkpoints(self) -> list[tuple[int | None, Path]]:
        """(training seed, model.zip) of every seed this entry holds, its own first."""
        found = [(self.meta.get("seed"), self.checkpoint)]
        seeds_dir = self.folder / "seeds"
        if seeds_dir.is_dir():
            for folder in sorted(seeds_dir.iterdir(), key=lambda p: p.name):
                meta, model = folder / "meta.json", folder / "model.zip"
                if meta.is_file() and model.is_file():
                    found.append((json.loads(meta.read_text()).get("seed"), model))
        return found

    @property
    def kind(self) -> str:
        """``"single"`` for a one-env agent, ``"team"`` for a 5v5 team policy."""
        return self.meta.get("kind", "single")


def zoo_entries(zoo_dir: Path = ZOO_DIR) -> dict[str, ZooEntry]:
    """Every complete entry in the zoo, by name."""
    entries = {}
    if not zoo_dir.is_dir():
        return entries
    for folder in sorted(p for p in zoo_dir.iterdir() if p.is_dir()):
        meta_path, model = folder / "meta.json", folder / "model.zip"
        if meta_path.is_file() and model.is_file():
            entries[folder.name] = ZooEntry(folder.name, folder, json.loads(meta_path.read_text()))
    return entries


def install_run(run_dir: Path, name: str, zoo_dir: Path = ZOO_DIR) -> ZooEntry:
    """Copy a finished training run into the zoo under ``name`` (what gets committed)."""
    run_dir = Path(run_dir)
    target = zoo_dir / name
    target.mkdir(parents=True, exist_ok=True)
    for file in ("model.zip", "meta.json", "config.yaml", "learning_curve.png"):
        source = run_dir / file
        if source.is_file():
            shutil.copy2(source, target / file)
    if not (target / "model.zip").is_file():
        raise ValueError(f"{run_dir} has no model.zip")
    return zoo_entries(zoo_dir)[name]
