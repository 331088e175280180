"""The `flaptaichi` command line: thin typer commands over the library. Bad input: one line, exit code 2."""
from __future__ import annotations

import functools
import os
import shlex
import sys
from pathlib import Path
from typing import Callable, Optional

import typer

from .config import ConfigError, load_config
from .engine import EngineError
from .montecarlo import MAX_SAMPLES, RunError, RunSpec
from .options import OptionError, choice, count, number
from .store import StoreError, partial_dir

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Monte Carlo reliability of an aircraft flap mechanism (Taichi kernel, HDF5 results).")

USER_ERRORS = (ConfigError, OptionError, StoreError, RunError, EngineError)


def fail(message: str, code: int = 2) -> None:
    typer.echo(f"flaptaichi: error: {message}", err=True)
    raise typer.Exit(code)


def user_errors(command: Callable) -> Callable:
    """Turn the library's input errors into one line on stderr and exit code 2."""
    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        try:
            return command(*args, **kwargs)
        except USER_ERRORS as exc:
            fail(str(exc))
    return wrapper


def _threads(text: Optional[str]) -> Optional[int]:
    return None if text is None else count("--threads", text, 1, 1024)


def _config(path: Optional[Path], mu: Optional[str], wear: Optional[str], steps: Optional[str] = None):
    config = load_config(path)
    return config.with_values(
        mu=None if mu is None else number("--mu", mu, 0.0, 1.0, high_open=True),
        wear=None if wear is None else number("--wear", wear, 0.0, 0.1),
        steps=None if steps is None else count("--steps", steps, 4, 1_000_000))


@app.command()
@user_errors
def mc(
    config: Optional[Path] = typer.Option(None, "--config", help="TOML file layered over the shipped config."),
    samples: str = typer.Option("1e5", "--samples", help="Number of samples: 1e5, 100000 or 100_000."),
    seed: str = typer.Option("0", "--seed", help="Seed; sample i depends on (seed, i) only."),
    out: Path = typer.Option(Path("results/mc.h5"), "--out", help="Result file (HDF5)."),
    wear: Optional[str] = typer.Option(None, "--wear", help="Total wear Delta (m): lowers the mean of w3."),
    mu: Optional[str] = typer.Option(None, "--mu", help="Track friction coefficient."),
    steps: Optional[str] = typer.Option(None, "--steps", help="Time steps over the stroke (default: config)."),
    chunk: str = typer.Option("4096", "--chunk", help="Samples per kernel launch and checkpoint."),
    threads: Optional[str] = typer.Option(None, "--threads", help="CPU threads (default: all cores)."),
    arch: str = typer.Option("cpu", "--arch", help="cpu or cuda."),
    family: str = typer.Option("100", "--family", help="Full curves stored for the first K samples."),
    resume: bool = typer.Option(False, "--resume", help="Finish an interrupted run (same command line)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing result or checkpoint."),
    nominal: bool = typer.Option(False, "--nominal", help="Run the nominal mechanism only, with its trajectory."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
) -> None:
    """Run the Monte Carlo study and write one self-describing HDF5 file."""
    from . import montecarlo, progress

    cfg = _config(config, mu, wear, steps)
    arch = choice("--arch", arch, ("cpu", "cuda"))
    n_threads = _threads(threads)
    if nominal:
        path = montecarlo.run_nominal(cfg, out, arch=arch, threads=n_threads, force=force)
        typer.echo(f"nominal trajectory written to {path}")
        return
    spec = RunSpec(cfg, samples=count("--samples", samples, 1, MAX_SAMPLES), seed=count("--seed", seed, 0, 2**63 - 1),
                   chunk=count("--chunk", chunk, 1, 10**7), family=count("--family", family, 0, 10**5),
                   arch=arch, threads=n_threads)
    command = "flaptaichi " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    try:
        with progress.bar(spec.samples, quiet) as advance:
            summary = montecarlo.run_mc(spec, out, resume=resume, force=force, progress=advance, command=command)
    except KeyboardInterrupt:
        fail(f"interrupted: finished chunks are kept in {partial_dir(out)}; "
             "run the same command with --resume to finish", code=130)
    for line in progress.summary_lines(summary):
        typer.echo(line)


@app.command()
@user_errors
def info(file: Path = typer.Argument(..., help="A result file written by flaptaichi mc.")) -> None:
    """Samples, seed, config digest, status counts, run time and the two reliabilities of a result."""
    from .report_text import info_lines

    for line in info_lines(file):
        typer.echo(line)


def main() -> None:  # pragma: no cover - entry point
    os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
    app()
