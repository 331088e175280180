"""The `flaptaichi` command line: thin typer commands over the library. Bad input: one line, exit code 2."""
from __future__ import annotations

import functools
import shlex
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Optional

import typer
from typer._click import exceptions as click_errors  # typer 0.29 ships its own click

from flaptaichi import api
from flaptaichi.api.arguments import chunk_source, threads_value
from flaptaichi.api.rare_events import MAX_EVALUATIONS, samples_per_level_value
from flaptaichi.calibration.targets import TargetError
from flaptaichi.cli.cluster_options import SchedulerOption as SchedulerOption  # (shared by every long job)
from flaptaichi.cli.cluster_options import WorkerTimeoutOption as WorkerTimeoutOption
from flaptaichi.cli.options import apply_metavars
from flaptaichi.display import printable
from flaptaichi.model import constraints
from flaptaichi.model.config import Config, ConfigError
from flaptaichi.model.constraints import MAX_SAMPLES
from flaptaichi.model.options import SAMPLES_MEANING, OptionError, choice, count, number
from flaptaichi.run.cluster import (
    TaskFailed,  # (no Dask import: that happens only for --scheduler)
    check_scheduler,
)
from flaptaichi.run.engine import EngineError, quiet_taichi
from flaptaichi.run.montecarlo import RunError
from flaptaichi.storage.checkpoints import partial_dir
from flaptaichi.storage.errors import DiskFull, is_disk_full
from flaptaichi.storage.lock import OutputBusy
from flaptaichi.storage.store import StoreError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Monte Carlo reliability of an aircraft flap mechanism (Taichi kernel, HDF5 results).")


def _print_version(value: bool) -> None:
    if value:
        from flaptaichi.version import __version__

        typer.echo(f"flaptaichi {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                       help="Print the version (derived from git: tag, commits since, commit) "
                                            "and exit.")) -> None:
    pass


USER_ERRORS = (ConfigError, OptionError, StoreError, RunError, EngineError, TargetError)

# Options shared by mc and the sweeps.
ConfigOption = Annotated[Optional[Path], typer.Option("--config", help="TOML file layered over the shipped config.")]
SetOption = Annotated[Optional[list[str]], typer.Option("--set", help="Set one config key, validated like the TOML, "
                                                        "e.g. --set friction.mu=0.1 --set "
                                                        "mechanism.l3.tolerance=0.003 (repeatable; over --config).")]
SamplesOption = Annotated[str, typer.Option("--samples", help=f"{SAMPLES_MEANING} (in a sweep: per point): 1e5, "
                                            "100000 or 100_000.")]
SeedOption = Annotated[str, typer.Option("--seed", help="Seed; sample i depends on (seed, i) only (in a sweep every "
                                         "point sees the same samples: common random numbers).")]
StepsOption = Annotated[Optional[str], typer.Option("--steps", help="Time steps over the stroke (default: config).")]
ChunkOption = Annotated[str, typer.Option("--chunk", help="Samples per kernel launch and checkpoint.")]
ThreadsOption = Annotated[Optional[str], typer.Option("--threads", help="CPU threads (default: all cores).")]
QuietOption = Annotated[bool, typer.Option("--quiet", help="No progress bar.")]
OnlyOption = Annotated[str, typer.Option("--only", help="all (the full stroke: curves, statistics, family) or "
                                         "limit-states (the limit-state outputs alone, 10-100x faster).")]


MAX_MESSAGE_CHARS = 1000  # an error line longer than this is cut (its values are cut at 80 characters already)


def error_line(message: str) -> str:
    """The one line of an error: control characters escaped, cut to MAX_MESSAGE_CHARS."""
    text = printable(message)
    return "flaptaichi: error: " + (text if len(text) <= MAX_MESSAGE_CHARS else text[:MAX_MESSAGE_CHARS] + "...")


def fail(message: str, code: int = 2) -> None:
    typer.echo(error_line(message), err=True)
    raise typer.Exit(code)


def refuse_unused(ctx: typer.Context, names: tuple[str, ...], why: str) -> None:
    """One line naming the options of `names` (parameter names) given on the command line, which do not apply,
    and why."""
    given = [f"--{name.replace('_', '-')}" for name in names
             if (source := ctx.get_parameter_source(name)) is not None and source.name != "DEFAULT"]
    if given:
        fail(f"{', '.join(given)}: {'does' if len(given) == 1 else 'do'} not apply {why}")


def user_errors(command: Callable) -> Callable:
    """Turn the library's input errors into one line on stderr and exit code 2 (warnings the failing command
    raised on the way, e.g. NumPy's overflow on an absurd input, are dropped: the line says what is wrong)."""
    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            try:
                result = _one_line_errors(command, *args, **kwargs)
            except typer.Exit as exit_:
                if exit_.exit_code not in (0, None):
                    raise
                result = exit_
        for warning in caught:  # the command succeeded: its warnings are shown as usual
            warnings.showwarning(warning.message, warning.category, warning.filename, warning.lineno)
        if isinstance(result, typer.Exit):
            raise result
        return result
    return wrapper


def _one_line_errors(command: Callable, *args, **kwargs):
    """Run `command`; the library's errors become one line (fail)."""
    try:
        return command(*args, **kwargs)
    except (DiskFull, OutputBusy) as exc:  # not the input's fault: nothing to correct in the command line
        fail(str(exc), code=1)
    except USER_ERRORS as exc:
        fail(str(exc))
    except OSError as exc:  # an output or input path the system refuses (permissions, no such directory)
        if is_disk_full(exc):
            fail(f"no space left on the device of {exc.filename or 'an output'!r}", code=1)
        where = f"{exc.filename!r}: " if exc.filename else ""
        fail(f"{where}{exc.strerror or exc.__class__.__name__}")


def _threads(text: Optional[str]) -> Optional[int]:
    """--threads as a count (None: all cores)."""
    return threads_value(text)


def _config(path: Optional[Path], mu: Optional[str], wear: Optional[str], steps: Optional[str] = None,
            stroke: Optional[str] = None, sets: Optional[list[str]] = None) -> Config:
    """The --config layer, then each --set, then the --mu, --wear, --steps and --stroke options (each validated)."""
    return api.load_config(path, set=sets, mu=mu, wear=wear, steps=steps, stroke=stroke)


def _worker_timeout(ctx: typer.Context, text: str, scheduler: Optional[str]) -> float:
    from flaptaichi.cli.cluster_options import worker_timeout_value

    return worker_timeout_value(ctx, text, scheduler)


def command_line() -> str:
    """The command line as typed, as the files record it."""
    return "flaptaichi " + " ".join(shlex.quote(a) for a in sys.argv[1:])


@app.command()
@user_errors
def mc(
    ctx: typer.Context,
    config: ConfigOption = None,
    set_: SetOption = None,
    samples: SamplesOption = "1e5",
    seed: SeedOption = "0",
    out: Path = typer.Option(Path("results/mc.h5"), "--out", help="Result file (HDF5)."),
    wear: Optional[str] = typer.Option(None, "--wear", help="Total wear Delta (m): lowers the mean of w3."),
    mu: Optional[str] = typer.Option(None, "--mu", help="Track friction coefficient."),
    steps: StepsOption = None,
    stroke: Optional[str] = typer.Option(None, "--stroke", help="extension (retracted to full, the default) or "
                                         "retraction (full back to retracted; full runs only)."),
    chunk: ChunkOption = "4096",
    threads: ThreadsOption = None,
    arch: str = typer.Option("cpu", "--arch", help="cpu or cuda."),
    family: str = typer.Option("100", "--family", help="Full curves stored for the first K samples."),
    resume: bool = typer.Option(False, "--resume", help="Finish an interrupted run (same command line)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing result or checkpoint."),
    nominal: bool = typer.Option(False, "--nominal", help="Run the nominal mechanism only, with its trajectory."),
    quiet: QuietOption = False,
    scheduler: SchedulerOption = None,
    worker_timeout: WorkerTimeoutOption = "120",
    only: OnlyOption = "all",
    limit: str = typer.Option("both", "--limit", help="With --only limit-states: both, deflection_accuracy "
                              "(no dynamics at all) or seizure."),
    store: str = typer.Option("all", "--store", help="Per-sample arrays kept in the file: all (inputs and outputs), "
                              "outputs, or none (reliability counts only; the inputs follow from the seed)."),
) -> None:
    """Run the Monte Carlo study and write one self-describing HDF5 file."""
    if nominal:
        refuse_unused(ctx, ("samples", "seed", "chunk", "family", "resume", "scheduler", "worker_timeout", "only",
                            "limit", "store"), "to --nominal (one simulation of the nominal mechanism)")
    elif scheduler is None:
        refuse_unused(ctx, ("worker_timeout",), "without --scheduler")
    try:
        run = api.mc(config=config, set=set_, samples=samples, seed=seed, out=out, wear=wear, mu=mu, steps=steps,
                     stroke=stroke, chunk=chunk, threads=threads, arch=arch, family=family, resume=resume,
                     force=force, nominal=nominal, quiet=quiet, scheduler=scheduler, worker_timeout=worker_timeout,
                     only=only, limit=limit, store=store, command=command_line())
    except KeyboardInterrupt:
        fail(f"interrupted: finished chunks are kept in {partial_dir(out)}; "
             "run the same command with --resume to finish", code=130)
    except TaskFailed as exc:  # a chunk failed for good on the cluster
        fail(f"{exc}; the finished chunks are kept in {partial_dir(out)}; "
             "fix the cause and run the same command with --resume to finish", code=1)
    typer.echo(run.summary())


@app.command()
@user_errors
def info(file: Path = typer.Argument(..., help="Any file flaptaichi writes (mc, sweep, reliability, sensitivity, "
                                     "life, ...).")) -> None:
    """Format, conditions, headline numbers with their intervals and provenance of a file (for an mc result:
    samples, seed, config digest, status counts, run time and the two reliabilities)."""
    from flaptaichi.report.info import info_lines

    for line in info_lines(file):
        typer.echo(line)


def click_command() -> Any:
    """The click command of the typer app, every parameter with its metavar (cli.options.apply_metavars): what
    `flaptaichi` runs and what --help and the CLI reference show."""
    command = typer.main.get_command(app)
    apply_metavars(command)
    return command


def main() -> None:  # pragma: no cover - entry point
    """The `flaptaichi` command; a usage error (unknown command or option, missing argument) is one line, exit 2."""
    quiet_taichi()
    command = click_command()
    try:
        code = command.main(prog_name="flaptaichi", standalone_mode=False)
    except click_errors.NoArgsIsHelpError as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except click_errors.ClickException as exc:
        where = exc.ctx.command_path if getattr(exc, "ctx", None) else "flaptaichi"
        typer.echo(f"{error_line(exc.format_message().rstrip('.'))}; see {where} --help", err=True)
        sys.exit(2 if isinstance(exc, click_errors.UsageError) else exc.exit_code)
    except (typer.Abort, KeyboardInterrupt):
        typer.echo(error_line("interrupted (Ctrl-C)"), err=True)
        sys.exit(130)
    sys.exit(code if isinstance(code, int) else 0)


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
    ctx: typer.Context,
    file: Optional[Path] = typer.Argument(None, help="A result file (its mean curves give gamma); "
                                          "without it, a nominal simulation of --config."),
    hinge: str = typer.Option(..., "--hinge", help="Hinge C wear |e| (m)."),
    track: str = typer.Option(..., "--track", help="Track and roller wear Delta2 (m)."),
    config: Optional[Path] = typer.Option(None, "--config", help="TOML file layered over the shipped config "
                                          "(without FILE)."),
    set_: SetOption = None,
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
        refuse_unused(ctx, ("config", "set_", "steps"),
                      f"with FILE (the mean curves of {str(file)!r} are used as computed)")
        result = store.read_mc(file)
        cfg = result_config(result)
        channels = {name: result.stats[name]["mean"] for name in names}
        source = f"the mean curves of {file} (mu = {cfg.friction.mu:g}, wear = {cfg.wear.delta:g} m)"
    else:
        from flaptaichi.model.layout import C
        from flaptaichi.run import engine

        cfg = _config(config, None, None, steps, sets=set_)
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


SWEEP_METHODS = ("crude", "is", "subset")
sweep_app = typer.Typer(no_args_is_help=True, help="Parameter sweeps: Table 2 (wear) and Table 3 (friction).")
app.add_typer(sweep_app, name="sweep")


def _run_sweep_command(parameter: str, values: str, cfg, samples: str, seed: str, out: Path, chunk: str,
                       threads: Optional[str], quiet: bool, force: bool, scheduler: Optional[str], only: str,
                       worker_timeout: float) -> None:
    from flaptaichi.cli import progress
    from flaptaichi.model.options import value_range
    from flaptaichi.studies import sweeps

    vals = value_range("--values", values, constraints.WEAR if parameter == "wear" else constraints.MU)
    n = count("--samples", samples, 1, MAX_SAMPLES)
    path = out
    command = command_line()
    check_scheduler(scheduler)
    try:
        with chunk_source(scheduler, worker_timeout) as source, progress.bar(n * len(vals), quiet) as advance:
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


def _run_rare_sweep(parameter: str, values: str, cfg, seed: str, out: Path, threads: Optional[str],
                    quiet: bool, force: bool, rare: dict[str, str], units) -> None:
    """A sweep by importance sampling or subset simulation (studies.rare_sweep)."""
    from flaptaichi.model.options import value_range
    from flaptaichi.run import engine
    from flaptaichi.studies import rare_sweep, sweeps

    vals = value_range("--values", values, constraints.WEAR if parameter == "wear" else constraints.MU)
    kwargs = {"seed": count("--seed", seed, 0, 2**63 - 1),
              "target_cov": number("--target-cov", rare["target_cov"], constraints.TARGET_COV),
              "max_evaluations": count("--max-evaluations", rare["max_evaluations"], 1, MAX_EVALUATIONS),
              "samples_per_level": samples_per_level_value(rare["samples_per_level"])}
    path = out
    command = command_line()
    engine.init_taichi("cpu", _threads(threads))
    try:
        table = rare_sweep.run_rare_sweep(parameter, vals, cfg, rare["method"], out=path, force=force,
                                          command=command, progress=None if quiet else typer.echo,
                                          executor=units, **kwargs)
    except KeyboardInterrupt:
        fail(f"interrupted: finished points and the running point's state are kept in {sweeps.points_dir(path)}; "
             "run the same command again to finish", code=130)
    except TaskFailed as exc:  # a point failed for good on the cluster, or no worker came
        fail(f"{exc}; finished points are kept in {sweeps.points_dir(path)}; "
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
        ctx: typer.Context,
        values: str = typer.Option(..., "--values", help=values_help),
        fixed: str = typer.Option(fixed_default, fixed_flag, help=fixed_help),
        samples: SamplesOption = "1e5",
        seed: SeedOption = "0",
        config: ConfigOption = None,
        set_: SetOption = None,
        steps: StepsOption = None,
        out: Path = typer.Option(Path(f"results/sweep-{parameter}.h5"), "--out", help="Sweep file (HDF5); PATH.csv "
                                 "and PATH.md beside it."),
        chunk: ChunkOption = "4096",
        threads: ThreadsOption = None,
        quiet: QuietOption = False,
        force: bool = typer.Option(False, "--force", help="Recompute every point and overwrite the sweep."),
        scheduler: SchedulerOption = None,
        worker_timeout: WorkerTimeoutOption = "120",
        only: OnlyOption = "all",
        method: str = typer.Option("crude", "--method", help="crude (one MC per value), is or subset (a "
                                   "rare-event estimate per value; --samples, --chunk and --only do not apply)."),
        target_cov: str = typer.Option("0.1", "--target-cov", help="With --method is|subset: the c.o.v. to reach."),
        max_evaluations: str = typer.Option("1e5", "--max-evaluations", help="With --method is|subset: model "
                                            "evaluations per point at most."),
        samples_per_level: str = typer.Option(str(constraints.SUBSET_SAMPLES_PER_LEVEL), "--samples-per-level",
                                          help="With --method subset: N."),
    ) -> None:
        held = {"mu": fixed, "wear": None} if fixed_flag == "--mu" else {"mu": None, "wear": fixed}
        held["sets"] = set_
        method = choice("--method", method, SWEEP_METHODS)
        if method == "crude":
            refuse_unused(ctx, ("target_cov", "max_evaluations", "samples_per_level"),
                          "with --method crude (they set the rare-event estimators)")
            _run_sweep_command(parameter, values, _config(config, steps=steps, **held), samples, seed, out, chunk,
                               threads, quiet, force, scheduler, only, _worker_timeout(ctx, worker_timeout, scheduler))
            return
        refuse_unused(ctx, ("samples", "chunk", "only") + (("samples_per_level",) if method == "is" else ()),
                      f"with --method {method} (a rare-event estimate per point)")
        rare = {"method": method, "target_cov": target_cov, "max_evaluations": max_evaluations,
                "samples_per_level": samples_per_level}
        from flaptaichi.cli.cluster_options import executor

        with executor(ctx, scheduler, worker_timeout) as units:  # one task per point on a cluster
            _run_rare_sweep(parameter, values, _config(config, steps=steps, **held), seed, out, threads, quiet,
                            force, rare, units)


_register_sweep("wear", "--mu", "0.05", "Track friction coefficient (paper 4.1: 0.05).",
                "Wear Delta (m): START:STOP:STEP or a,b,c.",
                "Reliability of deflection accuracy vs. wear (paper Table 2); one MC per value, same seed.")
_register_sweep("friction", "--wear", "0.012", "Total wear Delta (m) (paper 4.2: 0.012).",
                "Friction coefficient mu: START:STOP:STEP or a,b,c.",
                "Reliability against seizure vs. the friction coefficient (paper Table 3); one MC per value.")


# ------------------------------------------------------------------------------------------------ config
config_app = typer.Typer(no_args_is_help=True, help="The configuration: every key with its value, unit and range.")
app.add_typer(config_app, name="config")


@config_app.command("show")
@user_errors
def config_show(config: ConfigOption = None, set_: SetOption = None) -> None:
    """Print the effective configuration (the shipped file, --config, then each --set): key = value, unit, allowed."""
    from flaptaichi.model.keys import show_lines

    for line in show_lines(_config(config, None, None, sets=set_)):
        typer.echo(line)


# ------------------------------------------------------------------------------------------------ report
@app.command()
@user_errors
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


from flaptaichi.cli import (  # noqa: E402,F401  (register their commands)
    calibrate_command,
    design_command,
    life,
    reliability_command,
    sensitivity_command,
)

life.register(app, user_errors, command_line, fail)
