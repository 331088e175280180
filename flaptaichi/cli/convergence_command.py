"""`flaptaichi convergence FILE`: how the statistics of an mc result settle with the sample count."""
from __future__ import annotations

from pathlib import Path

import typer

from flaptaichi.model.options import count


def convergence(
    file: Path = typer.Argument(..., help="A result file written by flaptaichi mc."),
    points: str = typer.Option("60", "--points", help="Sample counts n, log-spaced from 1e2 to N."),
) -> None:
    """CV (std/mean) of delta_end, peak |omega|, peak |alpha| and the reliabilities vs. the first n samples."""
    from flaptaichi.storage import store
    from flaptaichi.studies.convergence import convergence_lines, convergence_study

    study = convergence_study(store.read_mc(file), count("--points", points, 2, 10_000))
    for line in convergence_lines(study):
        typer.echo(line)
