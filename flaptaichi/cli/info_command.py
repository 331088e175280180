"""`flaptaichi info FILE`: what any file flaptaichi writes holds (flaptaichi.report.info)."""
from __future__ import annotations

from pathlib import Path

import typer


def info(file: Path = typer.Argument(..., help="Any file flaptaichi writes (mc, sweep, reliability, sensitivity, "
                                     "life, ...).")) -> None:
    """Format, conditions, headline numbers with their intervals and provenance of a file (for an mc result:
    samples, seed, config digest, status counts, run time and the two reliabilities)."""
    from flaptaichi.report.info import info_lines

    for line in info_lines(file):
        typer.echo(line)
