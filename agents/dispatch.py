"""Seeded episodes as units of work: one unit per (entry, task, seed), on any executor.

``evaluate``, the leaderboard's single-robot and MAV tables and the sweeps all come down to "play
entry E on env T (with these kwargs) from each of these seeds". A ``EpisodeJob`` says that; it
is cut into one unit per seed, the units go to an executor (``agents/executor.py``), results are
kept per unit in the results store (``agents/results_store.py``), and the job gets its episodes
back in seed order with the units that crashed beside them. Each unit plays its episode with the
function every other path uses (``evaluate.play_episode``), so a unit's episode is the one a
serial ``evaluate`` from that seed plays.

Some agents are costly to build (the SOM drive calibrates its map, the MLP goto trains its
predictor: seconds each), so a worker keeps the env and agent of its last two (entry, task)
pairs and plays the next seed on them. That is exact because every episode starts from
``env.reset(seed)`` and ``agent.reset(seed)``: an episode does not depend on the ones played
before it (``tests/agents/test_executor.py`` checks it against fresh builds).
"""

from __future__ import annotations

import importlib.util
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from mavsoccer.agents.executor import Executor, Failure
from mavsoccer.agents.results_store import ResultsStore, file_fingerprint, run_units, unit_key

__all__ = ["EpisodeJob", "JobResult", "clear_cache", "episode_unit", "evaluate_parallel",
           "pin_torch_threads",
           "play_jobs"]


def pin_torch_threads() -> None:
    """One torch thread: small MLPs gain nothing from more, and every worker does the same."""
    if importlib.util.find_spec("torch") is not None:
        import torch

        torch.set_num_threads(1)


@dataclass(frozen=True)
class EpisodeJob:
    """``entry`` (a leaderboard ``Entry``) on ``env_id`` with ``env_kwargs``, from each seed."""

    env_id: str
    entry: Any
    seeds: tuple[int, ...]
    env_kwargs: dict[str, Any] = field(default_factory=dict)

    def units(self) -> list[tuple[str, dict[str, Any], Any, int]]:
        return [(self.env_id, self.env_kwargs, self.entry, int(s)) for s in self.seeds]


@dataclass
class JobResult:
    job: EpisodeJob
    episodes: list[dict[str, Any]]  # in seed order, each with its "training_seed"
    failures: list[tuple[int, str]]  # (seed, error) of the units that crashed

    @property
    def error(self) -> str | None:
        if not self.failures:
            return None
        first = self.failures[0][1]
        return f"crashed on {len(self.failures)} of {len(self.job.seeds)} episodes: {first}"


_CACHE: OrderedDict[str, tuple[Any, Any]] = OrderedDict()
_CACHE_SIZE = 2


def _env_and_agent(env_id: str, env_kwargs: dict[str, Any], entry: Any) -> tuple[Any, Any]:
    from mavsoccer.agents.evaluate import make_env

    key = repr((env_id, sorted(env_kwargs.items()), entry))
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    env = make_env(env_id, **env_kwargs)
    try:
        agent = entry.factory()(env)
    except BaseException:
        env.close()
        raise
    _CACHE[key] = (env, agent)
    while len(_CACHE) > _CACHE_SIZE:
        old_env, _ = _CACHE.popitem(last=False)[1]
        old_env.close()
    return env, agent


def clear_cache() -> None:
    """Close the cached envs (tests, and before a fork)."""
    while _CACHE:
        _CACHE.popitem()[1][0].close()


def episode_unit(unit: tuple[str, dict[str, Any], Any, int]) -> dict[str, Any]:
    """One episode of ``entry`` on ``env_id`` from ``seed`` (runs on a worker)."""
    from mavsoccer.agents.evaluate import play_episode, resolve_env_id

    env_id, env_kwargs, entry, seed = unit
    if entry.kind != "baseline":
        pin_torch_threads()
    env, agent = _env_and_agent(resolve_env_id(env_id), env_kwargs, entry)
    try:
        return play_episode(env, agent, seed)
    except BaseException:
        # an env left mid-episode by an exception is not reused
        _CACHE.pop(repr((resolve_env_id(env_id), sorted(env_kwargs.items()), entry)), None)
        env.close()
        raise


def _fingerprint(entry: Any, cache: dict[str, str]) -> str:
    if entry.kind == "baseline":
        return "baseline"
    if entry.source not in cache:
        cache[entry.source] = file_fingerprint(entry.source)
    return cache[entry.source]


def episode_key(job: EpisodeJob, seed: int, fingerprint: str) -> str:
    entry = job.entry
    return unit_key("episode", job.env_id, sorted(job.env_kwargs.items()), entry.name,
                    entry.kind, str(entry.source), fingerprint,
                    getattr(entry, "training_seed", None), int(seed))


def play_jobs(jobs: Sequence[EpisodeJob], executor: Executor | None = None,
              store: ResultsStore | None = None, description: str = "episodes",
              progress: bool = True) -> list[JobResult]:
    """Every job's episodes, one unit per seed, through ``executor`` and ``store``."""
    units, keys, owner = [], [], []
    fingerprints: dict[str, str] = {}
    for j, job in enumerate(jobs):
        fingerprint = _fingerprint(job.entry, fingerprints)
        for unit in job.units():
            units.append(unit)
            keys.append(episode_key(job, unit[3], fingerprint))
            owner.append(j)
    values = run_units(episode_unit, units, keys, executor, store, description, progress)
    results = [JobResult(job, [], []) for job in jobs]
    for j, unit, value in zip(owner, units, values, strict=True):
        if isinstance(value, Failure):
            results[j].failures.append((unit[3], value.error))
        else:
            training_seed = getattr(jobs[j].entry, "training_seed", None)
            results[j].episodes.append({**value, "training_seed": training_seed})
    return results


def evaluate_parallel(env_id: str, entry: Any, episodes: int, seed: int,
                      env_kwargs: dict[str, Any] | None = None, executor: Executor | None = None,
                      progress: bool = True) -> dict[str, Any]:
    """``evaluate.evaluate_agent``'s JSON layout, its episodes played as units on ``executor``.

    Raises ``ValueError`` naming the first crash if any episode crashed."""
    from mavsoccer.agents.evaluate import resolve_env_id, summarise

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    env_id = resolve_env_id(env_id)
    job = EpisodeJob(env_id, entry, tuple(range(seed, seed + episodes)), dict(env_kwargs or {}))
    result = play_jobs([job], executor, None, f"{entry.name} on {env_id}", progress)[0]
    if result.failures:
        seed_, error = result.failures[0]
        raise ValueError(f"{entry.name} crashed on {env_id} seed {seed_}: {error}")
    episodes_ = [{k: v for k, v in ep.items() if k != "training_seed"} for ep in result.episodes]
    return {"env_id": env_id, "agent": entry.name, "env_kwargs": dict(env_kwargs or {}),
            "episodes": episodes_, "summary": summarise(episodes_)}
