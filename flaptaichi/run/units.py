"""The executor seam of every long job: a job's checkpoint units, computed here or on a Dask cluster.

A job calls `executor.map(task, units, shared)` and gets `(position, task(*shared, unit))` for every unit, in the
order they finish (in this process: in order). The client is the only writer: the job saves each result as it
arrives and assembles in unit order, so the numbers never depend on the executor or the number of workers.
`task` must be a module-level function (pickled by reference) and `shared`/`units` plain data; `slots` says how
many units can run at once (a job may split one batch of model calls into that many pieces).

`IN_PROCESS` runs the units one after another; `run.cluster.DaskSource` (--scheduler) is the other executor.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol


class Executor(Protocol):
    """Where a job's units run (this process, or a Dask cluster)."""

    @property
    def slots(self) -> int:
        """Units that can run at the same time (1 in this process; the cluster's worker threads)."""
        ...

    def map(self, task: Callable[..., Any], units: Sequence[Any], shared: tuple = (),
            what: str = "unit") -> Iterator[tuple[int, Any]]:
        """(position in `units`, task(*shared, unit)) for every unit, as each finishes (`what`: the unit's name in
        messages)."""
        ...


class InProcess:
    """The units one after another in this process."""

    slots = 1

    def map(self, task: Callable[..., Any], units: Sequence[Any], shared: tuple = (),
            what: str = "unit") -> Iterator[tuple[int, Any]]:
        for position, unit in enumerate(units):
            yield position, task(*shared, unit)


IN_PROCESS = InProcess()


def in_order(executor: Executor, task: Callable[..., Any], units: Sequence[Any], shared: tuple = (),
             what: str = "unit", finished: Callable[[Any], None] | None = None) -> list[Any]:
    """task(*shared, unit) for every unit, in unit order (a job that needs all of them before going on);
    finished(unit) as each one finishes (a progress bar)."""
    results: list[Any] = [None] * len(units)
    for position, value in executor.map(task, units, shared, what):
        results[position] = value
        if finished is not None:
            finished(units[position])
    return results
