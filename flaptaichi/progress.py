"""The progress bar of a long run (rich): samples done, samples/s and ETA."""
from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


@contextlib.contextmanager
def bar(total: int, quiet: bool) -> Iterator[Callable[[int], None]]:
    """A progress bar over `total` samples with samples/s and ETA; yields advance(n_samples)."""
    if quiet:
        yield lambda n: None
        return
    columns = (TextColumn("samples"), BarColumn(), MofNCompleteColumn(), TaskProgressColumn(),
               TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
    with Progress(*columns, transient=False) as progress:
        task = progress.add_task("mc", total=total, rate="")

        def advance(n: int) -> None:
            progress.update(task, advance=n)
            speed = progress.tasks[0].speed
            progress.update(task, rate=f"{speed:,.0f} samples/s" if speed else "")

        yield advance
