"""`flaptaichi report FILE...`: report.md, report.html and the figures of any result files (flaptaichi.report)."""
from __future__ import annotations

from pathlib import Path

import typer


def report(
    files: list[Path] = typer.Argument(
        ..., help="Result files, any number and combination: mc results, sweeps (flaptaichi sweep), Sobol' files "
        "(sensitivity), reliability files (flaptaichi reliability), life files (flaptaichi life)."),
    out: Path = typer.Option(Path("results/report"), "--out", help="Directory for report.md, report.html and the "
                             "PNG figures."),
    force: bool = typer.Option(False, "--force", help="Replace the report in an existing --out folder (exactly "
                               "the files it wrote; no earlier figure survives)."),
) -> None:
    """report.md, a self-contained report.html and the PNG figures (the paper's figures 4-10, exceedance curves,
    rare events, sensitivity, wear life) from any result files, every number with its conditions."""
    from flaptaichi.report.markdown import write_report

    path = write_report(files[0], files[1:], out, force=force)
    typer.echo(f"report written to {path} and {path.with_suffix('.html')}")
