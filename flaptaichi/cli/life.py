"""`flaptaichi life`: reliability versus flights from Archard wear (flaptaichi.studies.life)."""
from __future__ import annotations

import shlex
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Optional

import typer

from flaptaichi.cli.options import OptionError, choice, count, number, value_range
from flaptaichi.model import constraints
from flaptaichi.run.engine import LIMIT_SELECTIONS
from flaptaichi.run.montecarlo import MAX_SAMPLES

FLIGHTS = constraints.Range(0, 1e8)
TARGET = constraints.Range(0.0, 1.0, high_open=True)


def flight_counts(text: str) -> tuple[int, ...]:
    """--flights START:STOP:STEP or a,b,c: whole numbers of flights, ascending."""
    values = value_range("--flights", text, FLIGHTS)
    if any(v != int(v) for v in values) or values != sorted(values):
        raise OptionError(f"--flights = {text!r}: must be whole numbers of flights in ascending order")
    return tuple(int(v) for v in values)


def register(app: typer.Typer, user_errors: Callable, config_of: Callable, fail: Callable) -> None:
    """Add the life command to `app` (user_errors, config_of and fail are app.py's)."""
    from flaptaichi.cli.app import refuse_unused

    @app.command()
    @user_errors
    def life(
        ctx: typer.Context,
        flights: str = typer.Option("0:120000:10000", "--flights", help="Flight counts: START:STOP:STEP or a,b,c."),
        limit: str = typer.Option("both", "--limit", help="both, deflection_accuracy or seizure."),
        method: str = typer.Option("crude", "--method", help="crude (common random numbers across n); is or subset "
                                   "add a rare-event estimate at every flight count (the table's R)."),
        target_cov: str = typer.Option("0.1", "--target-cov", help="is, subset: stop at this c.o.v. of Pf ..."),
        max_evaluations: str = typer.Option("1e5", "--max-evaluations", help="... or after this many model "
                                            "evaluations, per flight count and limit state."),
        samples: str = typer.Option("1e5", "--samples", help="Samples (mechanisms) followed over their life."),
        model: str = typer.Option("projection", "--model", help="projection (the paper's Δ lowers w3) or vector "
                                  "(each hinge's wear vector offsets that hinge, the track wear lowers w3)."),
        seed: str = typer.Option("0", "--seed", help="Seed; sample i and its wear coefficients depend on (seed, i)."),
        target: str = typer.Option("0.999", "--target", help="Report the flights at which R falls below this."),
        block: Optional[str] = typer.Option(None, "--block", help="Flights between wear-rate updates "
                                            "(default: wear_life.block_flights)."),
        mu: Optional[str] = typer.Option(None, "--mu", help="Track friction coefficient (default: config)."),
        config: Optional[Path] = typer.Option(None, "--config", help="TOML file layered over the shipped config."),
        chunk: str = typer.Option("4096", "--chunk", help="Samples per chunk and checkpoint."),
        threads: Optional[str] = typer.Option(None, "--threads", help="CPU threads (default: all cores)."),
        out: Path = typer.Option(Path("results/life.h5"), "--out", help="Life file (HDF5); PATH.csv, PATH.md and "
                                 "PATH.png beside it."),
        resume: bool = typer.Option(False, "--resume", help="Finish an interrupted run (same command line)."),
        force: bool = typer.Option(False, "--force", help="Overwrite an existing result or checkpoint."),
        quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
    ) -> None:
        """Reliability of both limit states versus flights, from the Archard wear of each sample's own loads."""
        from flaptaichi.cli import progress
        from flaptaichi.report.figures import fig_life, save
        from flaptaichi.studies import life as study

        method = choice("--method", method, study.METHODS)
        if method == "crude":
            refuse_unused(ctx, ("target_cov", "max_evaluations"), "with --method crude (the rare-event methods' "
                          "stopping rule; crude follows every --samples sample)")
        spec = study.LifeSpec(
            config_of(config, mu, None), flight_counts(flights), count("--samples", samples, 1, MAX_SAMPLES),
            seed=count("--seed", seed, 0, 2**63 - 1), model=choice("--model", model, study.MODELS),
            limit=choice("--limit", limit, LIMIT_SELECTIONS), chunk=count("--chunk", chunk, 1, 10**7),
            block=None if block is None else count("--block", block, 1, 10**7),
            threads=None if threads is None else count("--threads", threads, 1, 1024), method=method,
            target_cov=number("--target-cov", target_cov, constraints.TARGET_COV),
            max_evaluations=count("--max-evaluations", max_evaluations, 1, MAX_SAMPLES))
        level = number("--target", target, TARGET)
        command = "flaptaichi " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        study.check_output(spec, out, resume, force)
        try:
            with progress.bar(spec.samples, quiet) as advance:
                table = study.run_life(spec, out, target=level, force=force, resume=resume, progress=advance,
                                       command=command)
        except KeyboardInterrupt:
            fail(f"interrupted: finished chunks are kept in {out}.partial; "
                 "run the same command with --resume to finish", code=130)
        figure = save(fig_life(table), out.with_suffix(".png"))
        for line in table.lines():
            typer.echo(line)
        typer.echo(f"wrote {out}, {out.with_suffix('.csv')}, {out.with_suffix('.md')}, {figure}")
