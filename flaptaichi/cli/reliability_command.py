"""`flaptaichi reliability`: one limit state's failure probability by crude MC, FORM, SORM, IS or subset simulation.

Exit codes: 0 converged; 1 written but not converged (c.o.v. above the target at --max-evaluations, or no design
point); 2 bad input, including a limit state that never failed within --max-evaluations (nothing written).
"""
from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Optional

import typer

from flaptaichi.cli.app import (
    ConfigOption,
    QuietOption,
    SeedOption,
    StepsOption,
    ThreadsOption,
    _config,
    _threads,
    app,
    fail,
    refuse_unused,
    user_errors,
)
from flaptaichi.cli.options import OptionError, choice, count, number
from flaptaichi.model import constraints
from flaptaichi.model.limit_states import LIMIT_STATES

METHOD_CHOICES = ("crude", "form", "sorm", "is", "subset")
MAX_EVALUATIONS = 10**10


def samples_per_level_value(text: str) -> int:
    """--samples-per-level: a multiple of 10 (p0 = 0.1), at least 20."""
    value = count("--samples-per-level", text, 20, 10**8)
    if value % 10:
        raise OptionError(f"--samples-per-level = {text!r}: must be a multiple of 10 (p0 = 0.1)")
    return value


def with_method(argv: list[str], method: str) -> str:
    """The command line argv with --method set to `method` (its FORM/SORM-only meaning kept otherwise)."""
    out, skip = [], False
    for i, arg in enumerate(argv):
        if skip:
            skip = False
            continue
        if arg == "--method" and i + 1 < len(argv):
            out += ["--method", method]
            skip = True
        elif arg.startswith("--method="):
            out.append(f"--method={method}")
        else:
            out.append(arg)
    return "flaptaichi " + " ".join(shlex.quote(a) for a in out)


def approximation_caveats(result, argv: list[str]) -> None:
    """On stderr: why a FORM/SORM number cannot be trusted, or why there is none, and the command that checks."""
    from flaptaichi.reliability.validity import suggestion

    if not result.approximation:
        return
    for warning in result.warnings:
        typer.echo(f"warning: {warning}", err=True)
    if result.warnings:
        typer.echo(f"warning: {suggestion(with_method(argv, 'is'))}", err=True)
    elif not result.converged:
        typer.echo(f"warning: no design point, so importance sampling cannot run either; "
                   f"{suggestion(with_method(argv, 'subset'))}", err=True)


@app.command("reliability")
@user_errors
def reliability(
    ctx: typer.Context,
    limit: str = typer.Option(..., "--limit", help="deflection_accuracy or seizure."),
    method: str = typer.Option("subset", "--method", help="crude, form, sorm, is or subset."),
    out: Path = typer.Option(..., "--out", help="Result file (HDF5)."),
    target_cov: str = typer.Option("0.1", "--target-cov", help="Stop when the estimate's c.o.v. is this small."),
    max_evaluations: str = typer.Option("1e5", "--max-evaluations", help="Model evaluations at most."),
    samples_per_level: str = typer.Option("1000", "--samples-per-level", help="Subset simulation: N per level."),
    wear: Optional[str] = typer.Option(None, "--wear", help="Total wear Delta (m): lowers the mean of w3."),
    mu: Optional[str] = typer.Option(None, "--mu", help="Track friction coefficient."),
    config: ConfigOption = None,
    steps: StepsOption = None,
    seed: SeedOption = "0",
    threads: ThreadsOption = None,
    resume: bool = typer.Option(False, "--resume", help="Finish an interrupted run (same command line)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing result or checkpoint."),
    quiet: QuietOption = False,
) -> None:
    """Failure probability of one limit state with its interval, c.o.v. and model evaluations (HDF5 file)."""
    from flaptaichi.reliability.estimate import estimate
    from flaptaichi.reliability.model import check_config
    from flaptaichi.run import engine
    from flaptaichi.storage import reliability_file, store
    from flaptaichi.storage.lock import output_lock

    limit = choice("--limit", limit, tuple(LIMIT_STATES))
    method = choice("--method", method, METHOD_CHOICES)
    if method in ("form", "sorm"):
        refuse_unused(ctx, ("target_cov", "max_evaluations", "samples_per_level", "seed"),
                      f"with --method {method} (no sampling: a design-point search)")
    elif method != "subset":
        refuse_unused(ctx, ("samples_per_level",), f"with --method {method} (subset simulation only)")
    cov = number("--target-cov", target_cov, constraints.TARGET_COV)
    budget = count("--max-evaluations", max_evaluations, 1, MAX_EVALUATIONS)
    per_level = samples_per_level_value(samples_per_level)
    n_seed = count("--seed", seed, 0, 2**63 - 1)
    cfg = _config(config, mu, wear, steps)
    n_threads = _threads(threads)
    check_config(cfg)  # before the checkpoint exists
    identity = reliability_file.identity(cfg, limit, method, n_seed, cov, budget, per_level)
    with output_lock(out):  # one writer per output, as mc
        checkpoint = reliability_file.prepare(out, identity, resume, force)
        engine.init_taichi("cpu", n_threads)
        try:
            result = estimate(cfg, limit, method, seed=n_seed, target_cov=cov, max_evaluations=budget,
                              samples_per_level=per_level, checkpoint=checkpoint,
                              progress=None if quiet else typer.echo)
        except KeyboardInterrupt:
            checkpoint.flush()
            fail(f"interrupted: the run so far is kept in {store.partial_dir(out)}; "
                 "run the same command with --resume to finish", code=130)
        if result.diagnostics.get("reason") == "no_failure":
            store.discard_checkpoint(out)
            fail(f"--max-evaluations = {max_evaluations!r}: the {limit} limit state never failed within "
                 f"{result.evaluations:,} evaluations ({method}: {result.message}); raise --max-evaluations or "
                 "use --method form")
        command = "flaptaichi " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        reliability_file.write_result(out, result, reliability_file.run_attributes(cfg, identity, command))
        typer.echo(result.summary())
        approximation_caveats(result, sys.argv[1:])
        typer.echo(f"wrote {out} (wall time {result.diagnostics['wall_time_s']:.1f} s)")
        if not result.converged:
            raise typer.Exit(1)
