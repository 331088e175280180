"""The Python API: one function per `flaptaichi` command, with the command's options as keyword arguments.

Every function takes the option's name (``--max-evaluations`` -> ``max_evaluations``, ``--set`` -> ``set``), its
default and its validation: a bad value raises the error the command line prints (`ConfigError`, `OptionError`,
`RunError`, `StoreError`; one line naming the option, the value and what is allowed). Counts accept what the
command line accepts (``100000``, ``1e5``, ``"1e5"``, ``"100_000"``). Each returns a result object with
``.summary()`` (the text the command prints) and ``.to_xarray()``::

    import flaptaichi as ft
    run = ft.mc(samples=1e4, steps=40, out="results/mc.h5", force=True, quiet=True)
    print(run.summary())
    tree = run.to_xarray()

Taichi is imported when a function runs a model, not when `flaptaichi` is imported.
"""
from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from flaptaichi.model import constraints
from flaptaichi.model.config import Config, ConfigError
from flaptaichi.model.config import load_config as _load_file
from flaptaichi.model.keys import with_sets
from flaptaichi.model.layout import STROKES
from flaptaichi.model.options import OptionError, choice, count, number, value_range
from flaptaichi.results import (
    CalibrationRun,
    LifeRun,
    MCRun,
    ReliabilityRun,
    Result,
    SensitivityRun,
    open_tree,
)
from flaptaichi.run.cluster import check_scheduler

__all__ = ["load_config", "mc", "reliability", "sensitivity", "life", "calibrate", "open_result",
           "ConfigError", "OptionError"]

MAX_SEED = 2**63 - 1
MAX_SAMPLES = constraints.MAX_SAMPLES
Count = int | float | str    # 100000, 1e5, "1e5", "100_000"
Number = float | str
Sets = Sequence[str] | dict[str, Any] | None


def _text(value: Any) -> str:
    """An API value as the command line would have received it."""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def _count(option: str, value: Count, low: int = 1, high: int = MAX_SAMPLES) -> int:
    return count(option, _text(value), low, high)


def _number(option: str, value: Number, allowed: constraints.Range) -> float:
    return number(option, _text(value), allowed)


def _set_texts(sets: Sets) -> list[str]:
    if sets is None:
        return []
    if isinstance(sets, dict):
        from flaptaichi.model.config import toml_value

        return [f"{key}={toml_value(value)}" for key, value in sets.items()]
    if isinstance(sets, str):
        return [sets]
    return list(sets)


def load_config(config: str | Path | None = None, *, set: Sets = None, mu: Number | None = None,
                wear: Number | None = None, steps: Count | None = None, stroke: str | None = None) -> Config:
    """The shipped configuration, the TOML file `config` layered over it, then each `set` ("KEY=VALUE" strings
    or a {key: value} dict), then the options mu, wear (m), steps and stroke; validated like the file."""
    cfg = with_sets(_load_file(config), _set_texts(set))
    return cfg.with_values(
        stroke=None if stroke is None else choice("--stroke", stroke, STROKES),
        mu=None if mu is None else _number("--mu", mu, constraints.MU),
        wear=None if wear is None else _number("--wear", wear, constraints.WEAR),
        steps=None if steps is None else _count("--steps", steps, int(constraints.STEPS.low),
                                                int(constraints.STEPS.high)))


def threads_value(threads: Count | None) -> int | None:
    """--threads as a count (None: all cores)."""
    return None if threads is None else _count("--threads", threads, 1, 1024)


@contextlib.contextmanager
def executor(scheduler: str | None, worker_timeout: Number = 120) -> Iterator[Any]:
    """The run.units.Executor of `scheduler` (local:N, tcp://HOST:PORT; None: this process), checked before any
    work, with `worker_timeout` s without any worker ending the run (finished units kept for --resume)."""
    from flaptaichi.run import cluster

    timeout_s = _number("--worker-timeout", worker_timeout, constraints.WORKER_TIMEOUT)
    with cluster.open_executor(scheduler, timeout_s) as units:
        yield units


@contextlib.contextmanager
def chunk_source(scheduler: str | None, worker_timeout: Number) -> Iterator[dict]:
    """{"source": the --scheduler's ChunkSource} ({} for in-process) for studies.mc_job and the crude sweeps."""
    with executor(scheduler, worker_timeout) as units:
        yield {} if scheduler is None else {"source": units}


def _command(name: str, command: str | None) -> str:
    """What the file records as its command: the command line that called the API, or this API call."""
    return command if command is not None else f"flaptaichi.api.{name}(...)"


def _refuse_resume_force(resume: bool, force: bool) -> None:
    if resume and force:
        raise OptionError("--resume and --force: use one of them (--resume finishes the interrupted run, --force "
                          "discards it and starts again)")


# ------------------------------------------------------------------------------------------------ mc
def mc(*, config: str | Path | None = None, set: Sets = None, samples: Count = "1e5", seed: Count = 0,
       out: str | Path = "results/mc.h5", wear: Number | None = None, mu: Number | None = None,
       steps: Count | None = None, stroke: str | None = None, chunk: Count = 4096, threads: Count | None = None,
       arch: str = "cpu", family: Count = 100, resume: bool = False, force: bool = False, nominal: bool = False,
       quiet: bool = False, scheduler: str | None = None, worker_timeout: Number = 120, only: str = "all",
       limit: str = "both", store: str = "all", command: str | None = None) -> MCRun:
    """`flaptaichi mc`: the Monte Carlo study into one HDF5 file `out`; samples are model samples (mechanisms)."""
    from flaptaichi.progress import bar
    from flaptaichi.run import montecarlo
    from flaptaichi.run.engine import LIMIT_SELECTIONS
    from flaptaichi.storage.files import check_output_path
    from flaptaichi.storage.lock import output_lock
    from flaptaichi.studies import mc_job

    _refuse_resume_force(resume, force)
    cfg = load_config(config, set=set, mu=mu, wear=wear, steps=steps, stroke=stroke)
    arch = choice("--arch", arch, ("cpu", "cuda"))
    n_threads = threads_value(threads)
    check_scheduler(scheduler)
    timeout_s = _number("--worker-timeout", worker_timeout, constraints.WORKER_TIMEOUT)
    out = Path(out)
    if nominal:
        path = mc_job.run_nominal(cfg, out, arch=arch, threads=n_threads, force=force)
        return MCRun(path, [f"nominal trajectory written to {path}"])
    only = choice("--only", only, constraints.ONLY)
    limit = choice("--limit", limit, LIMIT_SELECTIONS)
    if only == "all" and limit != "both":
        raise OptionError(f"--limit {limit}: only with --only limit-states (a full run evaluates both limit states)")
    if only != "all" and cfg.motion.stroke != STROKES[0]:
        raise OptionError(f"--stroke {cfg.motion.stroke}: --only limit-states evaluates the extension stroke; "
                          "run the retraction with --only all")
    spec = montecarlo.RunSpec(cfg, samples=_count("--samples", samples, 1, MAX_SAMPLES),
                              seed=_count("--seed", seed, 0, MAX_SEED), chunk=_count("--chunk", chunk, 1, 10**7),
                              family=_count("--family", family, 0, 10**5) if only == "all" else 0,
                              arch=arch, threads=n_threads, only=only, limit=limit,
                              store=choice("--store", store, constraints.STORE))
    spec.check_memory()  # before the progress bar appears, as the output checks (under the output's lock, so a
    check_output_path(out)  # run in progress on `out` is OutputBusy, not its half-written checkpoint)
    with output_lock(out):
        mc_job.check_output(mc_job.identity(spec), out, resume, force)
    with chunk_source(scheduler, timeout_s) as source, bar(spec.samples, quiet) as advance:
        summary = mc_job.run_mc(spec, out, resume=resume, force=force, progress=advance,
                                    command=_command("mc", command), **source)
    return MCRun(summary.path, mc_lines(summary), run=summary)


def mc_lines(summary: Any) -> list[str]:
    """The closing summary of `flaptaichi mc`."""
    from flaptaichi.model.limit_states import LIMIT_STATES

    lines = [f"wrote {summary.path}",
             f"samples: {summary.samples} ({summary.ok} ok, {summary.failed} failed)",
             f"wall time: {summary.wall_time_s:.1f} s, {summary.samples_per_second:,.0f} samples/s"
             f" ({summary.computed_samples} computed in this run)"]
    for name, est in summary.reliability.items():
        lines.append(f"{LIMIT_STATES[name].label}: {est.summary()}")
    return lines


# ------------------------------------------------------------------------------------------------ reliability
RELIABILITY_METHODS = ("crude", "form", "sorm", "is", "subset")
MAX_EVALUATIONS = 10**10


def samples_per_level_value(value: Count) -> int:
    """--samples-per-level: a multiple of 10 (p0 = 0.1), at least 20."""
    n = _count("--samples-per-level", value, 20, 10**8)
    if n % 10:
        raise OptionError(f"--samples-per-level = {_text(value)!r}: must be a multiple of 10 (p0 = 0.1)")
    return n


def reliability(*, limit: str, method: str = "subset", out: str | Path = "results/reliability.h5",
                samples: Count | None = None, target_cov: Number = 0.1, max_evaluations: Count = "1e5",
                samples_per_level: Count = constraints.SUBSET_SAMPLES_PER_LEVEL, wear: Number | None = None,
                mu: Number | None = None,
                config: str | Path | None = None, set: Sets = None, steps: Count | None = None, seed: Count = 0,
                threads: Count | None = None, resume: bool = False, force: bool = False, quiet: bool = False,
                scheduler: str | None = None, worker_timeout: Number = 120,
                command: str | None = None) -> ReliabilityRun:
    """`flaptaichi reliability`: the failure probability of `limit` by `method` with its interval, c.o.v. and
    model evaluations, into the HDF5 file `out`. `limit="both"`: one estimate per limit state and one of the
    series system (either fails), into PATH-deflection_accuracy.h5, PATH-seizure.h5 and PATH-series.h5.
    `.converged` is False where a c.o.v. stayed above the target (the command's exit code 1). With method
    "crude", `samples` (model samples) runs exactly that many instead of stopping at `target_cov` or
    `max_evaluations`."""
    from flaptaichi.model.limit_states import LIMIT_STATES
    from flaptaichi.reliability.fixed_samples import NO_TARGET
    from flaptaichi.reliability.model import check_config
    from flaptaichi.reliability.series import SERIES
    from flaptaichi.run import engine

    limit = choice("--limit", limit, ("both", *LIMIT_STATES))
    method = choice("--method", method, RELIABILITY_METHODS)
    cov = _number("--target-cov", target_cov, constraints.TARGET_COV)
    budget = _count("--max-evaluations", max_evaluations, 1, MAX_EVALUATIONS)
    if samples is not None:
        if method != "crude":
            raise OptionError(f"--samples = {_text(samples)!r}: only with --method crude (the other methods stop "
                              "at --target-cov or --max-evaluations)")
        cov, budget = NO_TARGET, _count("--samples", samples, 1, MAX_EVALUATIONS)
    run = {"method": method, "seed": _count("--seed", seed, 0, MAX_SEED), "cov": cov, "budget": budget,
           "per_level": samples_per_level_value(samples_per_level), "fixed": samples is not None,
           "max_evaluations": _text(max_evaluations)}
    cfg = load_config(config, set=set, mu=mu, wear=wear, steps=steps)
    n_threads = threads_value(threads)
    check_config(cfg)  # before the checkpoint exists
    out = Path(out)
    if limit != "both":
        targets = {limit: out}
    else:
        _refuse_resume_force(resume, force)
        targets = {name: out.with_name(f"{out.stem}-{name}{out.suffix}") for name in (*LIMIT_STATES, SERIES)}
    check_scheduler(scheduler)
    engine.init_taichi("cpu", n_threads)
    estimates, lines = {}, []
    with executor(scheduler, worker_timeout) as units:  # large model calls split over the cluster
        for name, path in targets.items():
            estimates[name], written = _estimate_into(cfg, name, path, run, resume, force, quiet,
                                                      _command("reliability", command), units)
            lines += [estimates[name].summary(), written]
    return ReliabilityRun(out if limit != "both" else None, lines, estimates=estimates, files=targets)


def _estimate_into(cfg: Config, limit: str, out: Path, run: dict[str, Any], resume: bool, force: bool,
                   quiet: bool, command: str, units: Any) -> tuple[Any, str]:
    """One limit state's (or the series system's) estimate into `out`, or the finished one read back when
    resuming a `--limit both` run that wrote it already; (result, the line saying so)."""
    from flaptaichi.reliability.estimate import estimate
    from flaptaichi.reliability.fixed_samples import fixed_count_result
    from flaptaichi.run.cluster import TaskFailed
    from flaptaichi.storage import reliability_file, store
    from flaptaichi.storage.lock import output_lock

    identity = reliability_file.identity(cfg, limit, run["method"], run["seed"], run["cov"], run["budget"],
                                         run["per_level"])
    with output_lock(out):  # one writer per output, as mc
        if resume and out.exists() and reliability_file.matches(out, identity):
            return reliability_file.read_result(out), f"{out}: finished before, read back"
        checkpoint = reliability_file.prepare(out, identity, resume, force)
        try:
            result = estimate(cfg, limit, run["method"], seed=run["seed"], target_cov=run["cov"],
                              max_evaluations=run["budget"], samples_per_level=run["per_level"],
                              checkpoint=checkpoint, progress=None if quiet else print, executor=units)
        except (KeyboardInterrupt, TaskFailed):
            checkpoint.flush()
            raise
        if run["fixed"]:
            result = fixed_count_result(result)
        if result.diagnostics.get("reason") == "no_failure":
            store.discard_checkpoint(out)
            raise OptionError(f"--max-evaluations = {run['max_evaluations']!r}: the {limit} limit state never failed "
                              f"within {result.evaluations:,} evaluations ({run['method']}: {result.message}); raise "
                              "--max-evaluations or use --method form")
        reliability_file.write_result(out, result, reliability_file.run_attributes(cfg, identity, command))
    return result, f"wrote {out} (wall time {result.diagnostics['wall_time_s']:.1f} s)"


# ------------------------------------------------------------------------------------------------ sensitivity
def sensitivity(*, output: str | None = None, reliability: str | Path | None = None, limit: str | None = None,
                scale: str | None = None, samples: Count | None = None, wear: Number | None = None,
                mu: Number | None = None, config: str | Path | None = None, set: Sets = None,
                steps: Count | None = None, seed: Count | None = None, sequence: str | None = None,
                bootstrap: Count | None = None, chunk: Count | None = None, threads: Count | None = None,
                force: bool = False, quiet: bool = False, out: str | Path | None = None,
                command: str | None = None) -> SensitivityRun:
    """`flaptaichi sensitivity`: Sobol' indices of the per-sample `output` (samples: base samples N of the
    Saltelli design, N (2 + inputs + groups) model evaluations), or the score-function sensitivities of the
    failures in the mc result `reliability` for `limit` (no new model run)."""
    from flaptaichi.cli import sensitivity_command as cmd  # (its table and attribute helpers; no command runs)

    if (output is None) == (reliability is None):
        raise OptionError("give --output NAME (Sobol' indices) or --reliability FILE.h5 (reliability "
                          "sensitivities), one of them")
    n_threads = threads_value(threads)
    if reliability is not None:
        given = {"samples": samples, "wear": wear, "mu": mu, "config": config, "set": set, "steps": steps,
                 "seed": seed, "sequence": sequence, "bootstrap": bootstrap}
        _refuse_given("--reliability (the file holds the configuration and the samples)", given)
        return _reliability_sensitivity(cmd, Path(reliability), limit, scale, _count("--chunk", chunk or 4096, 1,
                                        10**7), None if out is None else Path(out), force, n_threads, command)
    _refuse_given("--output (they need --reliability)", {"limit": limit, "scale": scale})
    return _sobol(cmd, output, load_config(config, set=set, mu=mu, wear=wear, steps=steps), samples, seed,
                  sequence, bootstrap, chunk, Path(out) if out is not None else None, force, quiet, n_threads,
                  command)


def _refuse_given(mode: str, given: dict[str, Any]) -> None:
    for option, value in given.items():
        if value is not None:
            raise OptionError(f"--{option.replace('_', '-')} = {value!r}: not used with {mode}")


def _sobol(cmd: Any, output: str, cfg: Config, samples: Count | None, seed: Count | None, sequence: str | None,
           bootstrap: Count | None, chunk: Count | None, out: Path | None, force: bool, quiet: bool,
           threads: int | None, command: str | None) -> SensitivityRun:
    import time

    from flaptaichi.progress import bar
    from flaptaichi.report import figures, figures_sensitivity
    from flaptaichi.run import engine
    from flaptaichi.sensitivity import model as flap
    from flaptaichi.storage import sensitivity_file

    choice("--output", output, tuple(flap.OUTPUTS))
    if out is None:
        raise OptionError("--out PATH.h5 is required with --output")
    n = _count("--samples", samples or cmd.DEFAULT_SAMPLES, cmd.MIN_BASE_SAMPLES, cmd.MAX_BASE_SAMPLES)
    seq = choice("--sequence", sequence or "random", ("random", "sobol"))
    if seq == "sobol" and n & (n - 1):
        raise OptionError(f"--samples = {n}: a Sobol' sequence needs a power of two (e.g. {1 << n.bit_length()})")
    resamples = _count("--bootstrap", bootstrap or 500, 10, 100_000)
    rows = _count("--chunk", chunk or 256, 1, 10**6)
    seed_value = _count("--seed", seed if seed is not None else cmd.DEFAULT_SEED, 0, MAX_SEED)
    sensitivity_file.check_out(out, force)
    engine.init_taichi("cpu", threads)
    t0 = time.perf_counter()
    with bar(n * flap.design_blocks(cfg), quiet) as advance:
        res, model = flap.flap_sobol(cfg, [output], n, seed_value, sequence=seq, resamples=resamples, chunk=rows,
                                     progress=advance)
    wall = time.perf_counter() - t0
    attrs = {**cmd._sobol_attrs(cfg, model, seed_value, seq, wall), "command": _command("sensitivity", command)}
    written = sensitivity_file.write_sobol(out, res, attrs, flap.group_members(cfg))
    written.append(figures.save(figures_sensitivity.fig_sobol_indices(res), out.with_suffix(".png")))
    lines = [*cmd.sobol_lines(res, model.status_counts, wall, model.limit_selection),
             "wrote " + ", ".join(str(p) for p in written)]
    return SensitivityRun(out, lines, sobol=res)


def _reliability_sensitivity(cmd: Any, path: Path, limit: str | None, scale: str | None, chunk: int,
                             out: Path | None, force: bool, threads: int | None,
                             command: str | None) -> SensitivityRun:
    from flaptaichi.model.limit_states import LIMIT_STATES
    from flaptaichi.model.sampling import input_space
    from flaptaichi.report.markdown_sensitivity import score_table
    from flaptaichi.run import engine
    from flaptaichi.sensitivity.from_result import reliability_sensitivity
    from flaptaichi.storage import provenance, sensitivity_file, store
    from flaptaichi.studies.convergence import result_config

    if limit is None:
        raise OptionError(f"--limit is required with --reliability: one of {', '.join(LIMIT_STATES)}")
    choice("--limit", limit, tuple(LIMIT_STATES))
    if out is not None:
        sensitivity_file.check_out(out, force)
    result = store.read_mc(path)
    factors = cmd.parse_scale(scale, input_space(result_config(result)).names) if scale is not None else None
    engine.init_taichi("cpu", threads)
    study = reliability_sensitivity(result, limit, factors, chunk)
    lines = cmd.reliability_lines(study)
    if out is not None:
        written = sensitivity_file.write_reliability_sensitivity(
            out, study.score, {"source": str(path), "limit": limit, "samples": study.samples,
                               "form_evaluations": study.form_evaluations, "scale": scale or "",
                               "config_toml": study.config.toml_text, "command": _command("sensitivity", command),
                               "git_commit": provenance.git_commit(), "created": provenance.created(),
                               **provenance.versions()}, study.design_points)
        written.append(store.write_text(out.with_suffix(".md"), score_table(study.score,
                                                                            design_points=study.design_points)))
        lines.append("wrote " + ", ".join(str(p) for p in written))
    return SensitivityRun(out, lines, study=study)


# ------------------------------------------------------------------------------------------------ life
FLIGHTS = constraints.Range(0, 1e8)
LIFE_TARGET = constraints.Range(0.0, 1.0, high_open=True)


def flight_counts(text: str) -> tuple[int, ...]:
    """--flights START:STOP:STEP or a,b,c: whole numbers of flights, ascending."""
    values = value_range("--flights", text, FLIGHTS)
    if any(v != int(v) for v in values) or values != sorted(values):
        raise OptionError(f"--flights = {text!r}: must be whole numbers of flights in ascending order")
    return tuple(int(v) for v in values)


def life(*, flights: str | Sequence[int] = "0:120000:10000", limit: str = "both", method: str = "crude",
         target_cov: Number = 0.1, max_evaluations: Count = "1e5", samples: Count = "1e5",
         model: str = "projection", seed: Count = 0, target: Number = 0.999, block: Count | None = None,
         mu: Number | None = None, config: str | Path | None = None, set: Sets = None, chunk: Count = 4096,
         threads: Count | None = None, out: str | Path = "results/life.h5", resume: bool = False,
         force: bool = False, quiet: bool = False, scheduler: str | None = None, worker_timeout: Number = 120,
         command: str | None = None) -> LifeRun:
    """`flaptaichi life`: reliability of the limit states versus flights (samples: model samples, the mechanisms
    followed over their life), into `out` with PATH.csv, PATH.md and PATH.png beside it."""
    from flaptaichi.progress import bar
    from flaptaichi.report.figures import save
    from flaptaichi.report.figures_life import fig_life
    from flaptaichi.run.engine import LIMIT_SELECTIONS
    from flaptaichi.studies import life as study

    flights_text = flights if isinstance(flights, str) else ",".join(str(f) for f in flights)
    method = choice("--method", method, study.METHODS)
    spec = study.LifeSpec(
        load_config(config, set=set, mu=mu), flight_counts(flights_text), _count("--samples", samples, 1, MAX_SAMPLES),
        seed=_count("--seed", seed, 0, MAX_SEED), model=choice("--model", model, study.MODELS),
        limit=choice("--limit", limit, LIMIT_SELECTIONS), chunk=_count("--chunk", chunk, 1, 10**7),
        block=None if block is None else _count("--block", block, 1, 10**7), threads=threads_value(threads),
        method=method, target_cov=_number("--target-cov", target_cov, constraints.TARGET_COV),
        max_evaluations=_count("--max-evaluations", max_evaluations, 1, MAX_SAMPLES))
    level = _number("--target", target, LIFE_TARGET)
    out = Path(out)
    check_scheduler(scheduler)
    study.check_output(spec, out, resume, force)
    with executor(scheduler, worker_timeout) as units, bar(spec.samples, quiet) as advance:
        table = study.run_life(spec, out, target=level, force=force, resume=resume, progress=advance,
                               command=_command("life", command), executor=units)
    figure = save(fig_life(table), out.with_suffix(".png"))
    lines = [*table.lines(), f"wrote {out}, {out.with_suffix('.csv')}, {out.with_suffix('.md')}, {figure}"]
    return LifeRun(out, lines, table=table, figure=figure)


# ------------------------------------------------------------------------------------------------ calibrate
def calibrate(*, target: Sequence[str], vary: Sequence[str], out: str | Path = "results/calibrated.toml",
              samples: Count = "2e4", seed: Count = 0, config: str | Path | None = None, set: Sets = None,
              steps: Count | None = None, threads: Count | None = None, max_steps: Count = 40,
              force: bool = False, resume: bool = False, quiet: bool = False, scheduler: str | None = None,
              worker_timeout: Number = 120) -> CalibrationRun:
    """`flaptaichi calibrate`: fit the config keys `vary` to the target tables (samples: model samples per
    condition, the same at every evaluation); write the fitted values as the TOML overlay `out`. The finished
    objective evaluations are kept in PATH.partial/ until the overlay is written (`resume` continues from them)."""
    from flaptaichi.calibration.evaluations import EvaluationStore, identity
    from flaptaichi.calibration.fit import calibrate as fit_targets
    from flaptaichi.calibration.overlay import overlay_text, parameter_lines, point_lines, summary_lines
    from flaptaichi.calibration.parameters import parse_vary
    from flaptaichi.calibration.targets import check_expressible, read_targets
    from flaptaichi.model.config import read_layer
    from flaptaichi.run import engine
    from flaptaichi.storage import reliability_file, store
    from flaptaichi.storage.files import atomic_write_text

    cfg = load_config(config, set=set, steps=steps)
    points = [point for name in ([target] if isinstance(target, str) else target) for point in read_targets(name)]
    check_expressible(points, cfg)
    params = [parse_vary(text, cfg) for text in ([vary] if isinstance(vary, str) else vary)]
    keys = [p.key for p in params]
    for key in keys:
        if keys.count(key) > 1:
            raise OptionError(f"--vary {key}: given more than once")
    n = _count("--samples", samples, 100, MAX_SAMPLES)
    n_seed = _count("--seed", seed, 0, MAX_SEED)
    n_steps = _count("--max-steps", max_steps, 1, 10_000)
    out = check_writable(Path(out), force)
    base_layer = read_layer(config) if config is not None else None
    engine.init_taichi("cpu", threads_value(threads))

    def progress(evaluation: int, chi2: float) -> None:
        if not quiet:
            print(f"evaluation {evaluation}: chi2 = {chi2:.4g}", file=sys.stderr)

    check_scheduler(scheduler)
    with executor(scheduler, worker_timeout) as units:  # each evaluation's sample blocks: one task each
        reliability_file.prepare(out, identity(cfg, points, params, n, n_seed, cfg.time.steps, 0.05), resume, force)
        fit = fit_targets(cfg, points, params, n, n_seed, cfg.time.steps, max_steps=n_steps, progress=progress,
                          executor=units, saved=EvaluationStore(out))
    base = str(config) if config is not None else "the shipped configs/flap_mechanism.toml"
    atomic_write_text(out, overlay_text(fit, base, base_layer))  # first: the fit is kept whatever stdout
    store.discard_checkpoint(out)
    lines = [*summary_lines(fit), *parameter_lines(fit), *(f"warning: {w}" for w in fit.warnings),
             *point_lines(fit), f"wrote {out}"]
    return CalibrationRun(out, lines, fit=fit)


def check_writable(out: Path, force: bool) -> Path:
    """--out of a text writer (calibrate, compare): a file whose directory exists (results/ is made), written only
    with force where it exists."""
    from flaptaichi.storage.outputs import check_outputs

    check_outputs(out)  # not '', '/', a directory, a device or a FIFO, with or without --force
    if out.parent == Path("results"):
        out.parent.mkdir(exist_ok=True)
    if not out.parent.is_dir():
        raise OptionError(f"--out {str(out)!r}: must be a file in an existing directory")
    if out.exists() and not force:
        raise OptionError(f"--out {str(out)!r}: exists; use --force to overwrite it")
    return out


# ------------------------------------------------------------------------------------------------ files
def open_result(path: str | Path) -> Result:
    """Any flaptaichi HDF5 file (mc, sweep, reliability, sensitivity, life) as a result object: `.summary()` is
    what `flaptaichi info` prints for an mc file and the estimate's summary for a reliability file; `.to_xarray()`
    the file as an xarray DataTree."""
    from flaptaichi.storage import reliability_file, store

    path = Path(path)
    kind = store.file_format(path)
    if kind == store.FORMAT:
        from flaptaichi.report.text import info_lines

        return Result(path, info_lines(path))
    if kind == reliability_file.FORMAT:
        result = reliability_file.read_result(path)
        return ReliabilityRun(path, [result.summary()], estimates={result.limit_state: result},
                              files={result.limit_state: path})
    open_tree(path)  # a readable tree, or a StoreError now
    return Result(path, [f"{path}: a {kind} file"])
