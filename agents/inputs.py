"""Checks of command-line input, run before any work starts.

Every check raises ``ValueError`` with one line that names the flag and what is accepted; the CLI
prints it on stderr and exits with code 2, so that a typo costs nothing: no episode is played,
no file is written, nothing a user had is touched. The ``sweep``/``tune`` commands use the same
checks.
"""

from __future__ import annotations

import ast
import inspect
import os
import sys
import textwrap
from pathlib import Path
from typing import Any

__all__ = [
    "accepted_env_kwargs",
    "check_count",
    "check_env_actors",
    "check_env_kwargs",
    "check_output_dir",
    "check_output_file",
    "check_seed",
]

# Keyword arguments ``gym.make`` itself takes (not the env's).
_MAKE_KWARGS = ("max_episode_steps", "disable_env_checker")
# Seeds go to numpy's SeedSequence through ``reset(seed=...)``: non-negative integers.
MAX_SEED = 2**32 - 1


def check_count(value: int | None, flag: str, minimum: int = 1) -> None:
    """A count (episodes, matches, workers, timesteps) must be at least ``minimum``."""
    if value is not None and value < minimum:
        raise ValueError(f"{flag} must be >= {minimum}, got {value}")


def check_env_actors(env_actors: int | None, ray: str | None, seeds: bool,
                     n_games: int | None) -> int | None:
    """``mavsoccer train``'s ``--ray`` and ``--env-actors``; returns the number of env actors
    (``None``: local envs). With ``--seeds``, ``--ray`` is where the seeds' Tune trials run and
    ``--env-actors`` is refused; without, ``--ray`` puts a self-play run's ``n_games`` games
    (``None``: not a self-play run) in Ray actors, one per game unless ``--env-actors`` says
    how many (1 .. ``n_games``)."""
    if env_actors is None and ray is None:
        return None
    if seeds:
        if env_actors is not None:
            raise ValueError("--env-actors: not with --seeds (each seed is a Ray Tune trial "
                             "with its own local envs)")
        return None
    if ray is None:
        raise ValueError("--env-actors needs --ray [ADDRESS], the Ray the actors run on")
    if n_games is None:
        raise ValueError("--ray without --seeds puts the 5v5 self-play games in Ray actors; "
                         "this run trains through RL Zoo3 (--seeds spreads seeds over Ray)")
    check_count(env_actors, "--env-actors")
    if env_actors is not None and env_actors > n_games:
        raise ValueError(f"--env-actors {env_actors}: the run has {n_games} games (selfplay "
                         f"n_games), at most one actor per game")
    import importlib.util

    if importlib.util.find_spec("ray") is None:
        raise ValueError('--ray: Ray is not installed (pip install "mavsoccer[ray]")')
    return n_games if env_actors is None else env_actors


def check_seed(seed: int | None, flag: str = "--seed", span: int = 1) -> None:
    """``seed`` .. ``seed + span - 1`` must be valid episode seeds (0 .. 2**32 - 1)."""
    if seed is None:
        return
    if seed < 0:
        raise ValueError(f"{flag} must be >= 0 (numpy seeds are non-negative), got {seed}")
    if seed + max(span, 1) - 1 > MAX_SEED:
        raise ValueError(f"{flag} {seed} with {span} episodes runs past the largest seed "
                         f"{MAX_SEED}")


def _missing_ancestors(path: Path) -> list[Path]:
    missing = []
    for parent in [path, *path.parents]:
        if parent.exists():
            if not parent.is_dir():
                raise ValueError(f"{parent} is not a directory")
            break
        missing.append(parent)
    return missing


def _probe_directory(directory: Path, flag: str, shown: Path) -> None:
    """Create ``directory`` (and its missing parents), write and remove a probe file in it, and
    remove what was created: afterwards the disk is as it was. Errors name ``shown``."""
    try:
        created = _missing_ancestors(directory)
    except ValueError as err:
        raise ValueError(f"{flag} {shown}: cannot write there ({err})") from None
    try:
        directory.mkdir(parents=True, exist_ok=True)
        probe = directory / f".mavsoccer-write-check-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise ValueError(f"{flag} {shown}: cannot write there "
                         f"({err.strerror or err})") from None
    finally:
        for folder in created:  # deepest first
            try:
                folder.rmdir()
            except OSError:
                pass


def check_output_dir(path: str | Path, flag: str) -> None:
    """``path`` is a directory we can create (if missing) and write files in."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{flag} {path}: exists and is not a directory")
    _probe_directory(path, flag, path)


def check_output_file(path: str | Path, flag: str) -> None:
    """``path`` is a file we can write: not a directory, in a directory we can write, and (if it
    exists already) writable itself. Nothing is truncated."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{flag} {path}: is a directory")
    _probe_directory(path.parent, flag, path)
    if path.exists():
        try:
            with open(path, "ab"):
                pass
        except OSError as err:
            raise ValueError(f"{flag} {path}: cannot write it ({err.strerror or err})") from None


# ------------------------------------------------------------------------ env kwargs
def _forwarded_classes(cls: type, var_name: str) -> list[type]:
    """Classes that ``cls.__init__`` hands its ``**var_name`` to: ``Name(..., **var_name)`` calls
    resolved in the class's module (``super().__init__(**kwargs)`` is the MRO's next class)."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls.__init__)))
    except (OSError, TypeError, SyntaxError):
        return []
    namespace = vars(sys.modules[cls.__module__])
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        if not any(k.arg is None and isinstance(k.value, ast.Name) and k.value.id == var_name
                   for k in node.keywords):
            continue
        if isinstance(node.func, ast.Name) and isinstance(namespace.get(node.func.id), type):
            found.append(namespace[node.func.id])
        elif isinstance(node.func, ast.Attribute) and node.func.attr == "__init__":
            mro = cls.__mro__
            if len(mro) > 1:
                found.append(mro[1])
    return found


def _init_parameters(cls: type, seen: set[type] | None = None) -> tuple[set[str], bool]:
    """(named keyword parameters of ``cls.__init__`` and of whatever its ``**kwargs`` reach,
    whether some ``**kwargs`` could not be followed)."""
    seen = set() if seen is None else seen
    if cls in seen or cls is object:
        return set(), False
    seen.add(cls)
    names: set[str] = set()
    open_ended = False
    try:
        parameters = inspect.signature(cls.__init__).parameters.values()
    except (TypeError, ValueError):
        return names, True
    for p in parameters:
        if p.name == "self" or p.kind is p.VAR_POSITIONAL:
            continue
        if p.kind is p.VAR_KEYWORD:
            targets = _forwarded_classes(cls, p.name)
            if not targets:
                open_ended = True
            for target in targets:
                more, more_open = _init_parameters(target, seen)
                names |= more
                open_ended |= more_open
        else:
            names.add(p.name)
    return names, open_ended


def accepted_env_kwargs(env_id: str) -> tuple[list[str], bool]:
    """The keyword arguments ``gym.make(env_id, ...)`` accepts (sorted) and whether the list may
    be incomplete (a ``**kwargs`` we could not follow)."""
    import gymnasium as gym

    from mavsoccer.agents.evaluate import resolve_env_id

    spec = gym.spec(resolve_env_id(env_id))
    entry = spec.entry_point
    if isinstance(entry, str):
        module_name, _, attr = entry.partition(":")
        __import__(module_name)
        entry = getattr(sys.modules[module_name], attr)
    if not isinstance(entry, type):
        return sorted(_MAKE_KWARGS), True
    names, open_ended = _init_parameters(entry)
    return sorted(names | set(_MAKE_KWARGS)), open_ended


def check_env_kwargs(env_id: str, env_kwargs: dict[str, Any], flag: str = "--env-kwargs",
                     build: bool = True) -> None:
    """Unknown keys are refused with the accepted ones named; with ``build``, the env is then
    made once (and closed) so that a bad value is refused too, before any episode."""
    import gymnasium as gym

    from mavsoccer.agents.evaluate import resolve_env_id

    env_id = resolve_env_id(env_id)
    accepted, open_ended = accepted_env_kwargs(env_id)
    unknown = sorted(set(env_kwargs) - set(accepted))
    if unknown and not open_ended:
        raise ValueError(f"{flag}: {env_id} takes no keyword argument "
                         f"{', '.join(repr(k) for k in unknown)}; accepted: {', '.join(accepted)}")
    if not build:
        return
    try:
        env = gym.make(env_id, **env_kwargs)
    except (TypeError, ValueError) as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ValueError(f"{flag}: {env_id}: {first}") from None
    env.close()
