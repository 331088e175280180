"""The progress bar of a long run (rich): samples done, samples/s and ETA."""
from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


@contextlib.contextmanager
def bar(total: int, quiet: bool) -> Iterator[Callable[[int], None]]:
    """A progress bar over `total` samples with samples/s and ETA; yields advance(n_samples).

    The bar appears at the first advance() call, which a job makes once its checks have passed and the engine is
    up: a refusal ("a result already exists", "no cuda device") is printed without a bar before it, and Taichi is
    imported while sys.stdout is still the terminal (under the bar's redirected stdout Taichi logs a line).
    """
    if quiet:
        yield lambda n: None
        return
    columns = (TextColumn("samples"), BarColumn(), MofNCompleteColumn(), TaskProgressColumn(),
               TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
    with contextlib.ExitStack() as stack:
        shown: list[tuple[Progress, TaskID]] = []

        def advance(n: int) -> None:
            if not shown:
                progress = stack.enter_context(Progress(*columns, transient=False))
                shown.append((progress, progress.add_task("mc", total=total, rate="")))
            progress, task = shown[0]
            progress.update(task, advance=n)
            speed = progress.tasks[0].speed
            progress.update(task, rate=f"{speed:,.0f} samples/s" if speed else "")

        yield advance
