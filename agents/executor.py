"""Where units of work run: in this process, on local worker processes, or as Ray tasks.

A *unit* is one picklable piece of work — one episode of one entry on one task, one match of the
round robin — and a *unit function* a module-level function of it that returns plain data. The
three executors run the same unit functions on the same units, and every result makes a JSON
round trip before it is used (``normalise``), so that a table is identical digit for digit
whichever executor made it, and whether a result was computed now or read back from the results
store (``agents/results_store.py``).

Faults: an exception inside a unit is caught where it ran and comes back as a ``Failure`` (the
entry is reported as crashed, the other units go on). A worker process that dies (killed, out of
memory) is a different fault: a local pool is rebuilt and its unfinished units resubmitted; on
Ray, the task is retried by Ray itself (``max_retries``, Ray docs "Fault tolerance: tasks").

Ray is imported only when a Ray executor is made: ``import mavsoccer.agents`` never imports it.
"""

from __future__ import annotations

import json
import os
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

__all__ = [
    "Executor",
    "Failure",
    "ProcessExecutor",
    "RayExecutor",
    "SerialExecutor",
    "default_workers",
    "make_executor",
    "normalise",
    "run_guarded",
]


@dataclass(frozen=True)
class Failure:
    """A unit that raised: the exception's type and message, and where it was raised."""

    error: str
    traceback: str = ""

    def as_dict(self) -> dict[str, str]:
        return {"error": self.error, "traceback": self.traceback}


def _json_default(value: Any) -> Any:
    # numpy scalars and arrays (episode_metrics may return them); everything else is an error.
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"a unit returned {type(value).__name__}, which is not plain data")


def normalise(value: Any) -> Any:
    """``value`` after a JSON round trip: Python floats, ints, lists and dicts only.

    JSON writes floats by their shortest repr, which reads back to the same double, so nothing
    is rounded; non-finite floats survive too (``allow_nan``).
    """
    return json.loads(json.dumps(value, default=_json_default, allow_nan=True))


def run_guarded(function: Callable[[Any], Any], unit: Any) -> Any:
    """``normalise(function(unit))``, or a ``Failure`` if it raises (runs on the worker)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        return normalise(function(unit))
    except Exception as err:  # noqa: BLE001 - a crashing entry is reported, not fatal
        return Failure(f"{type(err).__name__}: {err}", traceback.format_exc(limit=8))


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not on Linux
        return max(os.cpu_count() or 1, 1)


class Executor:
    """Runs ``function`` on every unit; ``imap`` yields ``(index, result)`` as units finish."""

    name = "executor"

    def imap(self, function: Callable[[Any], Any], units: Sequence[Any]
             ) -> Iterator[tuple[int, Any]]:
        raise NotImplementedError

    def close(self) -> None:
        """Release the workers (a Ray started here is shut down)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def describe(self) -> str:
        return self.name


class SerialExecutor(Executor):
    """Every unit in this process, in order."""

    name = "serial"

    def imap(self, function, units):
        for index, unit in enumerate(units):
            yield index, run_guarded(function, unit)


class ProcessExecutor(Executor):
    """A local process pool; a pool whose worker died is rebuilt and the lost units rerun."""

    def __init__(self, workers: int, max_restarts: int = 3) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = int(workers)
        self.max_restarts = int(max_restarts)
        self.name = f"{self.workers} local processes"

    def imap(self, function, units):
        remaining = dict(enumerate(units))
        restarts = 0
        while remaining:
            try:
                with ProcessPoolExecutor(max_workers=self.workers) as pool:
                    futures = {pool.submit(run_guarded, function, unit): index
                               for index, unit in remaining.items()}
                    pending = set(futures)
                    while pending:
                        done, pending = wait(pending, return_when=FIRST_COMPLETED)
                        for future in done:
                            index = futures[future]
                            result = future.result()  # raises BrokenProcessPool on a dead worker
                            del remaining[index]
                            yield index, result
            except BrokenProcessPool:
                restarts += 1
                if restarts > self.max_restarts:
                    for index in sorted(remaining):
                        yield index, Failure("worker process died (local pool, "
                                             f"{self.max_restarts} restarts)")
                    return


class RayExecutor(Executor):
    """Ray tasks, one CPU each, on a running cluster (``address``) or a Ray started here.

    ``address``: ``"auto"`` (the cluster this machine belongs to, as ``ray start`` left it), a
    ``host:port`` or ``ray://`` address, or ``None`` to start a local Ray with ``num_cpus``
    (shut down again by ``close``). A Ray already initialised in this process is used as it is.
    """

    def __init__(self, address: str | None = None, num_cpus: int | None = None,
                 max_retries: int = 3) -> None:
        try:
            import ray
        except ImportError as err:  # pragma: no cover - ray is in the default install
            raise ValueError('--ray needs Ray: pip install "mavsoccer[ray]"') from err
        self._ray = ray
        self._started = False
        if not ray.is_initialized():
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
            self._started = True
        self.max_retries = int(max_retries)
        # Ray retries a task whose worker died (system failure) up to max_retries times; an
        # exception inside the unit is already caught by run_guarded, so it is never retried.
        self._task = ray.remote(num_cpus=1, max_retries=self.max_retries)(run_guarded)
        cpus = int(ray.cluster_resources().get("CPU", 0))
        self.name = f"Ray ({cpus} CPUs)"

    def imap(self, function, units):
        ray = self._ray
        function_ref = ray.put(function)
        refs = {self._task.remote(function_ref, unit): index for index, unit in enumerate(units)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    result = ray.get(ref)
                except Exception as err:  # noqa: BLE001 - retries exhausted: report, go on
                    result = Failure(f"Ray task lost after {self.max_retries} retries: "
                                     f"{type(err).__name__}: {err}")
                yield refs[ref], result

    def close(self) -> None:
        if self._started:
            self._ray.shutdown()
            self._started = False


def make_executor(workers: int | None = None, ray: str | None = None,
                  ray_cpus: int | None = None) -> Executor:
    """The executor the CLI flags ask for.

    ``ray``: ``None`` for no Ray; ``"local"`` (or ``""``) to start a local Ray with ``ray_cpus``
    (default: ``workers``, or all cores); ``"auto"`` or an address to join a cluster. Without
    Ray: ``workers`` local processes (``None``: all cores; 1: this process).
    """
    if ray is not None:
        address = None if ray in ("", "local") else ray
        return RayExecutor(address, num_cpus=ray_cpus or workers)
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"--workers must be >= 1, got {n}")
    return SerialExecutor() if n == 1 else ProcessExecutor(n)

