"""Results written as units finish, so that an interrupted run resumes where it stopped.

The store is one JSON-lines file: a line per finished unit, ``{"key": ..., "ok": ..., "value":
...}``, appended and flushed the moment the unit's result reaches the driver (only the driver
writes, so no locking is needed). On a rerun every unit whose key has an ``ok`` line is read back
instead of being run again; failed units are run again. A line cut short by an interruption is
skipped. Values make the same JSON round trip as fresh results (``executor.normalise``), so a
resumed table is the table an uninterrupted run would have written.

A key names everything a result depends on that can change between runs with the same code:
the task and its env kwargs, the entry and a fingerprint of its checkpoint file, the seeds.
A code change is not in the key: rerun with ``--fresh`` after one.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from mavsoccer.agents.executor import Executor, Failure, SerialExecutor

__all__ = ["ResultsStore", "file_fingerprint", "run_units", "unit_key"]


def unit_key(*parts: Any) -> str:
    """A stable text key (``repr`` of frozen dataclasses and of plain data is stable)."""
    return json.dumps([p if isinstance(p, (str, int, float, bool, type(None))) else repr(p)
                       for p in parts])


def file_fingerprint(path: str | Path) -> str:
    """The first 16 hex digits of the file's SHA-256 ("missing" if there is no such file)."""
    path = Path(path)
    if not path.is_file():
        return "missing"
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


class ResultsStore:
    """An append-only JSON-lines file of unit results (``path=None``: in memory only)."""

    def __init__(self, path: str | Path | None, fresh: bool = False) -> None:
        self.path = Path(path) if path is not None else None
        self.values: dict[str, Any] = {}
        self.resumed = 0
        if self.path is None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if fresh and self.path.exists():
            self.path.unlink()
        if self.path.exists():
            for line in self.path.read_text().splitlines():
                try:
                    record = json.loads(line)
                except json.JSONDecodeError:
                    continue  # the last line of an interrupted run
                if record.get("ok"):
                    self.values[record["key"]] = record["value"]
                else:
                    self.values.pop(record.get("key"), None)

    def __contains__(self, key: str) -> bool:
        return key in self.values

    def get(self, key: str) -> Any:
        self.resumed += 1
        return self.values[key]

    def put(self, key: str, value: Any) -> None:
        ok = not isinstance(value, Failure)
        if ok:
            self.values[key] = value
        if self.path is None:
            return
        record = {"key": key, "ok": ok, "value": value if ok else value.as_dict()}
        with self.path.open("a") as file:
            file.write(json.dumps(record, allow_nan=True) + "\n")
            file.flush()


def run_units(function: Callable[[Any], Any], units: Sequence[Any], keys: Sequence[str],
              executor: Executor | None = None, store: ResultsStore | None = None,
              description: str = "units", progress: bool = True) -> list[Any]:
    """``[function(unit) for unit in units]`` (or a ``Failure`` each), via the executor, in order.

    Units already in ``store`` are not run; every new result is written to it as it arrives.
    """
    from tqdm.auto import tqdm

    if len(keys) != len(units):
        raise ValueError(f"{len(keys)} keys for {len(units)} units")
    executor = executor or SerialExecutor()
    store = store or ResultsStore(None)
    results: list[Any] = [None] * len(units)
    todo = []
    for index, key in enumerate(keys):
        if key in store:
            results[index] = store.get(key)
        else:
            todo.append(index)
    with tqdm(total=len(units), initial=len(units) - len(todo), desc=description, unit="unit",
              disable=not progress) as bar:
        for position, value in executor.imap(function, [units[i] for i in todo]):
            index = todo[position]
            results[index] = value
            store.put(keys[index], value)
            bar.update()
    return results
