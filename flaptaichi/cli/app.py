"""The `flaptaichi` command line: thin typer commands over the library. Bad input: one line, exit code 2."""
from __future__ import annotations

import contextlib
import functools
import os
import shlex
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Annotated, Optional

import typer

from flaptaichi.cli.options import OptionError, choice, count, number
from flaptaichi.model import constraints
from flaptaichi.model.config import ConfigError, load_config
from flaptaichi.run.cluster import TaskFailed  # (no Dask import: that happens only for --scheduler)
from flaptaichi.run.engine import LIMIT_SELECTIONS, EngineError
from flaptaichi.run.montecarlo import MAX_SAMPLES, RunError, RunSpec
from flaptaichi.storage.store import StoreError, partial_dir

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Monte Carlo reliability of an aircraft flap mechanism (Taichi kernel, HDF5 results).")

USER_ERRORS = (ConfigError, OptionError, StoreError, RunError, EngineError)

# Options shared by mc and the sweeps.
ConfigOption = Annotated[Optional[Path], typer.Option("--config", help="TOML file layered over the shipped config.")]
SamplesOption = Annotated[str, typer.Option("--samples", help="Number of samples (per sweep point): 1e5, 100000 "
                                            "or 100_000.")]
SeedOption = Annotated[str, typer.Option("--seed", help="Seed; sample i depends on (seed, i) only, so every sweep "
                                         "point sees the same samples (common random numbers).")]
StepsOption = Annotated[Optional[str], typer.Option("--steps", help="Time steps over the stroke (default: config).")]
ChunkOption = Annotated[str, typer.Option("--chunk", help="Samples per kernel launch and checkpoint.")]
ThreadsOption = Annotated[Optional[str], typer.Option("--threads", help="CPU threads (default: all cores).")]
QuietOption = Annotated[bool, typer.Option("--quiet", help="No progress bar.")]
SchedulerOption = Annotated[Optional[str], typer.Option("--scheduler", help="Run the chunks on Dask: local:N or "
                                                        "tcp://HOST:PORT (needs the cluster extra).")]
OnlyOption = Annotated[str, typer.Option("--only", help="all (the full stroke: curves, statistics, family) or "
                                         "limit-states (the limit-state outputs alone, 10-100x faster).")]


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
        except OSError as exc:  # an output or input path the system refuses (permissions, no such directory)
            where = f"{exc.filename!r}: " if exc.filename else ""
            fail(f"{where}{exc.strerror or exc.__class__.__name__}")
    return wrapper


def _threads(text: Optional[str]) -> Optional[int]:
    return None if text is None else count("--threads", text, 1, 1024)


def _config(path: Optional[Path], mu: Optional[str], wear: Optional[str], steps: Optional[str] = None):
    config = load_config(path)
    return config.with_values(
        mu=None if mu is None else number("--mu", mu, constraints.MU),
        wear=None if wear is None else number("--wear", wear, constraints.WEAR),
        steps=None if steps is None else count("--steps", steps, int(constraints.STEPS.low),
                                                int(constraints.STEPS.high)))


def _check_scheduler(scheduler: Optional[str]) -> None:
    """Validate --scheduler and that Dask is installed, before any work. Dask is imported only when asked for."""
    if scheduler is not None:
        from flaptaichi.run import cluster

        cluster.parse_scheduler(scheduler)
        cluster.require_dask()


@contextlib.contextmanager
def _source(scheduler: Optional[str]) -> Iterator[dict]:
    """{"source": the --scheduler's ChunkSource} ({} for in-process), closing the cluster connection at the end."""
    if scheduler is None:
        yield {}
        return
    from flaptaichi.run import cluster

    with cluster.dask_source(scheduler) as source:
        yield {"source": source}


@app.command()
@user_errors
def mc(
    config: ConfigOption = None,
    samples: SamplesOption = "1e5",
    seed: SeedOption = "0",
    out: Path = typer.Option(Path("results/mc.h5"), "--out", help="Result file (HDF5)."),
    wear: Optional[str] = typer.Option(None, "--wear", help="Total wear Delta (m): lowers the mean of w3."),
    mu: Optional[str] = typer.Option(None, "--mu", help="Track friction coefficient."),
    steps: StepsOption = None,
    chunk: ChunkOption = "4096",
    threads: ThreadsOption = None,
    arch: str = typer.Option("cpu", "--arch", help="cpu or cuda."),
    family: str = typer.Option("100", "--family", help="Full curves stored for the first K samples."),
    resume: bool = typer.Option(False, "--resume", help="Finish an interrupted run (same command line)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing result or checkpoint."),
    nominal: bool = typer.Option(False, "--nominal", help="Run the nominal mechanism only, with its trajectory."),
    quiet: QuietOption = False,
    scheduler: SchedulerOption = None,
    only: OnlyOption = "all",
    limit: str = typer.Option("both", "--limit", help="With --only limit-states: both, deflection_accuracy "
                              "(no dynamics at all) or seizure."),
    store: str = typer.Option("all", "--store", help="Per-sample arrays kept in the file: all (inputs and outputs), "
                              "outputs, or none (reliability counts only; the inputs follow from the seed)."),
) -> None:
    """Run the Monte Carlo study and write one self-describing HDF5 file."""
    from flaptaichi.cli import progress
    from flaptaichi.run import montecarlo

    cfg = _config(config, mu, wear, steps)
    arch = choice("--arch", arch, ("cpu", "cuda"))
    n_threads = _threads(threads)
    _check_scheduler(scheduler)
    if nominal:
        path = montecarlo.run_nominal(cfg, out, arch=arch, threads=n_threads, force=force)
        typer.echo(f"nominal trajectory written to {path}")
        return
    only = choice("--only", only, montecarlo.ONLY)
    limit = choice("--limit", limit, LIMIT_SELECTIONS)
    if only == "all" and limit != "both":
        fail(f"--limit {limit}: only with --only limit-states (a full run evaluates both limit states)")
    spec = RunSpec(cfg, samples=count("--samples", samples, 1, MAX_SAMPLES), seed=count("--seed", seed, 0, 2**63 - 1),
                   chunk=count("--chunk", chunk, 1, 10**7),
                   family=count("--family", family, 0, 10**5) if only == "all" else 0,
                   arch=arch, threads=n_threads, only=only, limit=limit,
                   store=choice("--store", store, montecarlo.STORE))
    command = "flaptaichi " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    try:
        with _source(scheduler) as source, progress.bar(spec.samples, quiet) as advance:
            summary = montecarlo.run_mc(spec, out, resume=resume, force=force, progress=advance, command=command,
                                        **source)
    except KeyboardInterrupt:
        fail(f"interrupted: finished chunks are kept in {partial_dir(out)}; "
             "run the same command with --resume to finish", code=130)
    except TaskFailed as exc:  # a chunk failed for good on the cluster
        fail(f"{exc}; the finished chunks are kept in {partial_dir(out)}; "
             "fix the cause and run the same command with --resume to finish", code=1)
    for line in progress.summary_lines(summary):
        typer.echo(line)


@app.command()
@user_errors
def info(file: Path = typer.Argument(..., help="A result file written by flaptaichi mc.")) -> None:
    """Samples, seed, config digest, status counts, run time and the two reliabilities of a result."""
    from flaptaichi.report.text import info_lines

    for line in info_lines(file):
        typer.echo(line)


def main() -> None:  # pragma: no cover - entry point
    os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
    app()


# ------------------------------------------------------------------------------------------------ studies
@app.command()
@user_errors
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


@app.command("wear")
@user_errors
def wear_projection(
    file: Optional[Path] = typer.Argument(None, help="A result file (its mean curves give gamma); "
                                          "without it, a nominal simulation of --config."),
    hinge: str = typer.Option(..., "--hinge", help="Hinge C wear |e| (m)."),
    track: str = typer.Option(..., "--track", help="Track and roller wear Delta2 (m)."),
    config: Optional[Path] = typer.Option(None, "--config", help="TOML file layered over the shipped config "
                                          "(without FILE)."),
    steps: Optional[str] = typer.Option(None, "--steps", help="Time steps of the nominal simulation (without FILE)."),
) -> None:
    """Project hinge C wear on the track wear direction (paper Fig. 9): gamma, Delta1, Delta and the w3 shift."""
    import math

    from flaptaichi.storage import store
    from flaptaichi.studies.convergence import result_config
    from flaptaichi.studies.wear import contact_direction_deg, projection_for

    e = number("--hinge", hinge, constraints.WEAR)
    d2 = number("--track", track, constraints.WEAR)
    names = ("hinge_C_force", "hinge_C_angle_deg")
    if file is not None:
        result = store.read_mc(file)
        cfg = result_config(result)
        channels = {name: result.stats[name]["mean"] for name in names}
        source = f"the mean curves of {file} (mu = {cfg.friction.mu:g}, wear = {cfg.wear.delta:g} m)"
    else:
        from flaptaichi.model.layout import C
        from flaptaichi.run import engine

        cfg = _config(config, None, None, steps)
        run = engine.nominal(cfg)
        channels = {name: run.channels[0, :, C[name]] for name in names}
        source = f"a nominal simulation (mu = {cfg.friction.mu:g})"
    w = projection_for(channels, cfg, e, d2)
    typer.echo(f"contact force direction at C: {contact_direction_deg(channels):.2f} deg from +X (force-weighted "
               f"mean over the stroke, from {source})")
    typer.echo(f"gamma = {w.gamma_deg:.2f} deg (from the downward chord normal, on the side of the track's "
               f"inward normal, which is at alpha = {w.alpha_deg:g} deg)")
    cosine = math.cos(math.radians(w.gamma_deg - w.alpha_deg))
    typer.echo(f"Delta1 = |e| cos(gamma - alpha) = {w.hinge_wear:g} * {cosine:.5f}"
               f" = {w.delta1:.6f} m")
    typer.echo(f"Delta = Delta1 + Delta2 = {w.delta1:.6f} + {w.track_wear:g} = {w.delta:.6f} m")
    typer.echo(f"w3 mean: {w.w3_nominal:.6f} -> {w.w3_mean_after:.6f} m (lowered by Delta; "
               f"run flaptaichi mc --wear {w.delta:.6f})")


sweep_app = typer.Typer(no_args_is_help=True, help="Parameter sweeps: Table 2 (wear) and Table 3 (friction).")
app.add_typer(sweep_app, name="sweep")


def _run_sweep_command(parameter: str, values: str, cfg, samples: str, seed: str, out: Optional[Path], chunk: str,
                       threads: Optional[str], quiet: bool, force: bool, scheduler: Optional[str], only: str) -> None:
    from flaptaichi.cli import progress
    from flaptaichi.cli.options import value_range
    from flaptaichi.studies import sweeps

    vals = value_range("--values", values, constraints.WEAR if parameter == "wear" else constraints.MU)
    n = count("--samples", samples, 1, MAX_SAMPLES)
    path = out if out is not None else sweeps.default_out(parameter)
    command = "flaptaichi " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    _check_scheduler(scheduler)
    try:
        with _source(scheduler) as source, progress.bar(n * len(vals), quiet) as advance:
            table = sweeps.run_sweep(parameter, vals, cfg, n, count("--seed", seed, 0, 2**63 - 1), path,
                                     chunk=count("--chunk", chunk, 1, 10**7), threads=_threads(threads),
                                     force=force, progress=advance, command=command,
                                     only=choice("--only", only, ("all", "limit-states")), **source)
    except KeyboardInterrupt:
        fail(f"interrupted: finished points are kept in {sweeps.points_dir(path)}; "
             "run the same command again to finish", code=130)
    except TaskFailed as exc:  # a chunk failed for good on the cluster
        fail(f"{exc}; finished points and chunks are kept in {sweeps.points_dir(path)}; "
             "fix the cause and run the same command again to finish", code=1)
    for line in table.lines():
        typer.echo(line)
    typer.echo(f"wrote {path}, {path.with_suffix('.csv')}, {path.with_suffix('.md')}")


def _register_sweep(parameter: str, fixed_flag: str, fixed_default: str, fixed_help: str, values_help: str,
                    doc: str) -> None:
    """`flaptaichi sweep PARAMETER`: the options of both sweeps, the held value (`--mu` or `--wear`) named by
    `fixed_flag`."""

    @sweep_app.command(parameter, help=doc)
    @user_errors
    def command(
        values: str = typer.Option(..., "--values", help=values_help),
        fixed: str = typer.Option(fixed_default, fixed_flag, help=fixed_help),
        samples: SamplesOption = "1e5",
        seed: SeedOption = "0",
        config: ConfigOption = None,
        steps: StepsOption = None,
        out: Optional[Path] = typer.Option(None, "--out", help=f"Sweep file (default results/sweep-{parameter}.h5)."),
        chunk: ChunkOption = "4096",
        threads: ThreadsOption = None,
        quiet: QuietOption = False,
        force: bool = typer.Option(False, "--force", help="Recompute every point and overwrite the sweep."),
        scheduler: SchedulerOption = None,
        only: OnlyOption = "all",
    ) -> None:
        held = {"mu": fixed, "wear": None} if fixed_flag == "--mu" else {"mu": None, "wear": fixed}
        _run_sweep_command(parameter, values, _config(config, steps=steps, **held), samples, seed, out, chunk,
                           threads, quiet, force, scheduler, only)


_register_sweep("wear", "--mu", "0.05", "Track friction coefficient (paper 4.1: 0.05).",
                "Wear Delta (m): START:STOP:STEP or a,b,c.",
                "Reliability of deflection accuracy vs. wear (paper Table 2); one MC per value, same seed.")
_register_sweep("friction", "--wear", "0.012", "Total wear Delta (m) (paper 4.2: 0.012).",
                "Friction coefficient mu: START:STOP:STEP or a,b,c.",
                "Reliability against seizure vs. the friction coefficient (paper Table 3); one MC per value.")


# ------------------------------------------------------------------------------------------------ report
@app.command()
@user_errors
def report(
    file: Path = typer.Argument(..., help="A result file written by flaptaichi mc."),
    sweeps: Optional[list[Path]] = typer.Argument(
        None, help="Further result files (any number): sweeps (flaptaichi sweep), Sobol' files (sensitivity)."),
    out: Path = typer.Option(Path("results/report"), "--out", help="Directory for report.md and the PNG figures."),
) -> None:
    """The paper's figures 4-10 (PNG) and report.md (tables vs. paper and docs/model.md) from a result, its sweeps
    and sensitivity files."""
    from flaptaichi.report.markdown import write_report

    path = write_report(file, list(sweeps or []), out)
    typer.echo(f"report written to {path}")
from flaptaichi.cli import sensitivity_command  # noqa: E402,F401  (registers the command)
