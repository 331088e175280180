"""`flaptaichi sensitivity`: Sobol' indices of a per-sample output (--output), or reliability sensitivities of an
existing result (--reliability FILE.h5 --limit NAME [--scale NAME=FACTOR,...])."""
from __future__ import annotations

import json
import math
import shlex
import sys
import time
from pathlib import Path
from typing import Optional

import typer

from flaptaichi.cli.app import (
    ConfigOption,
    QuietOption,
    SetOption,
    StepsOption,
    ThreadsOption,
    _config,
    _threads,
    app,
    fail,
    user_errors,
)
from flaptaichi.cli.cluster_options import (
    WORKER_TIMEOUT_DEFAULT,
    SchedulerOption,
    WorkerTimeoutOption,
    executor,
)
from flaptaichi.model.options import SAMPLES_MEANING, OptionError, choice, count
from flaptaichi.run.cluster import TaskFailed  # (no Dask import)

DEFAULT_SAMPLES = "1024"
DEFAULT_SEED = "0"
MAX_BASE_SAMPLES = 2**22
MIN_BASE_SAMPLES = 16  # the convergence check's smallest prefix, N/8, needs 2 rows
TABLE_ROWS = 12
SCALE_RANGE = (1e-3, 1e3)  # --scale factors: a what-if of tolerances a thousand times tighter or wider at most


def parse_scale(text: str, names: tuple[str, ...]) -> dict[str, float]:
    """'l3=0.5,w3=0.8' -> {'l3': 0.5, 'w3': 0.8}: each name a random input, each factor a number > 0."""
    allowed = "must be NAME=FACTOR[,NAME=FACTOR...] with FACTOR > 0"
    scale: dict[str, float] = {}
    for part in text.split(","):
        name, sep, value = part.strip().partition("=")
        try:
            factor = float(value)
        except ValueError:
            factor = math.nan
        if not sep or not math.isfinite(factor) or factor <= 0 or name in scale:
            raise OptionError(f"--scale = {text!r}: {allowed}, each name once")
        if not SCALE_RANGE[0] <= factor <= SCALE_RANGE[1]:
            raise OptionError(f"--scale = {text!r}: {name}={value}: allowed factors {SCALE_RANGE[0]:g} to "
                              f"{SCALE_RANGE[1]:g} (the re-weighted samples say nothing beyond)")
        if name not in names:
            raise OptionError(f"--scale = {text!r}: {name!r} is not a random input; allowed {', '.join(names)}")
        scale[name] = factor
    return scale


def _refuse(mode: str, **given: object) -> None:
    for option, value in given.items():
        if value is not None:
            fail(f"--{option.replace('_', '-')} = {value!r}: not used with {mode}")


@app.command()
@user_errors
def sensitivity(
    ctx: typer.Context,
    output: Optional[str] = typer.Option(None, "--output", help="Sobol' indices of this per-sample output, e.g. "
                                         "takeoff_deflection_error_deg, seizure_torque, peak_hinge_C_force."),
    reliability: Optional[Path] = typer.Option(None, "--reliability", help="Reliability sensitivities from the "
                                               "samples of this flaptaichi mc result (no new model run)."),
    limit: Optional[str] = typer.Option(None, "--limit", help="With --reliability: deflection_accuracy or seizure."),
    scale: Optional[str] = typer.Option(None, "--scale", help="With --reliability: what-if of scaled tolerances, "
                                        "e.g. l3=0.5,w3=0.8 (sigma_i -> factor * sigma_i)."),
    samples: Optional[str] = typer.Option(None, "--samples", help=f"{SAMPLES_MEANING}: the base samples N of the "
                                          f"Saltelli design (default {DEFAULT_SAMPLES}); model evaluations: "
                                          "N (2 + inputs + groups)."),
    wear: Optional[str] = typer.Option(None, "--wear", help="Total wear Delta (m): lowers the mean of w3."),
    mu: Optional[str] = typer.Option(None, "--mu", help="Track friction coefficient."),
    config: ConfigOption = None,
    set_: SetOption = None,
    steps: StepsOption = None,
    seed: Optional[str] = typer.Option(None, "--seed", help=f"Seed of the design and the bootstrap (default "
                                       f"{DEFAULT_SEED})."),
    sequence: Optional[str] = typer.Option(None, "--sequence", help="random (Philox) or sobol (scrambled, N a "
                                           "power of two); default random."),
    bootstrap: Optional[str] = typer.Option(None, "--bootstrap", help="Bootstrap resamples (default 500)."),
    chunk: Optional[str] = typer.Option(None, "--chunk", help="Base rows per kernel launch (all blocks of those "
                                        "rows in one launch; default 256, 4096 with --reliability)."),
    threads: ThreadsOption = None,
    force: bool = typer.Option(False, "--force", help="Overwrite an existing result."),
    resume: bool = typer.Option(False, "--resume", help="With --output: finish an interrupted run (same command "
                                "line); its finished blocks are kept in PATH.h5.partial/."),
    quiet: QuietOption = False,
    out: Optional[Path] = typer.Option(None, "--out", help="Result file PATH.h5 (CSV and PNG beside it); "
                                       "required with --output, optional with --reliability."),
    scheduler: SchedulerOption = None,
    worker_timeout: WorkerTimeoutOption = WORKER_TIMEOUT_DEFAULT,
) -> None:
    """Which inputs drive the outputs (Sobol' indices) or the failures (score-function sensitivities, what-if)."""
    if (output is None) == (reliability is None):
        fail("give --output NAME (Sobol' indices) or --reliability FILE.h5 (reliability sensitivities), one of them")
    n_threads = _threads(threads)
    if reliability is not None:
        if resume:
            fail("--resume: not used with --reliability (nothing to resume: no new model run)")
        _refuse("--reliability (the file holds the configuration and the samples)", samples=samples, wear=wear,
                mu=mu, config=config, set=set_, steps=steps, seed=seed, sequence=sequence, bootstrap=bootstrap,
                scheduler=scheduler)
        _reliability(reliability, limit, scale, count("--chunk", chunk or "4096", 1, 10**7), out, force, n_threads)
        return
    _refuse("--output (they need --reliability)", limit=limit, scale=scale)
    with executor(ctx, scheduler, worker_timeout) as units:  # one task per --chunk base rows on a cluster
        _sobol(output, _config(config, mu, wear, steps, sets=set_), samples, seed, sequence, bootstrap, chunk, out,
               force, quiet, n_threads, units, resume)


def _sobol(output: str, cfg, samples, seed, sequence, bootstrap, chunk, out: Optional[Path], force: bool,
           quiet: bool, threads: Optional[int], units, resume: bool) -> None:
    from flaptaichi.cli import progress
    from flaptaichi.model.sampling import input_space
    from flaptaichi.report import figure_base, figures_sensitivity
    from flaptaichi.run import engine
    from flaptaichi.sensitivity import model as flap
    from flaptaichi.storage import sensitivity_file

    choice("--output", output, tuple(flap.OUTPUTS))
    if out is None:
        fail("--out PATH.h5 is required with --output")
    n = count("--samples", samples or DEFAULT_SAMPLES, MIN_BASE_SAMPLES, MAX_BASE_SAMPLES)
    seq = choice("--sequence", sequence or "random", ("random", "sobol"))
    if seq == "sobol" and n & (n - 1):
        fail(f"--samples = {n}: a Sobol' sequence needs a power of two (e.g. {1 << n.bit_length()})")
    resamples = count("--bootstrap", bootstrap or "500", 10, 100_000)
    rows = count("--chunk", chunk or "256", 1, 10**6)
    seed_value = count("--seed", seed or DEFAULT_SEED, 0, 2**63 - 1)
    sensitivity_file.check_out(out, force, outputs=(output,))
    if not input_space(cfg).names:
        fail("the configuration has no random input (every tolerance is 0): there is no Sobol' index to compute")
    from flaptaichi.model.config import config_digest
    from flaptaichi.storage import checkpoints, reliability_file

    identity = {"format": "flaptaichi-sensitivity", "config_sha256": config_digest(cfg), "output": output,
                "samples": n, "seed": seed_value, "sequence": seq, "chunk": rows}
    reliability_file.prepare(out, identity, resume, force)  # the checkpoint of the finished blocks
    engine.init_taichi("cpu", threads)
    t0 = time.perf_counter()
    try:
        with progress.bar(n * flap.design_blocks(cfg), quiet) as advance:
            res, model = flap.flap_sobol(cfg, [output], n, seed_value, sequence=seq, resamples=resamples,
                                         chunk=rows, progress=advance, executor=units, checkpoint=out)
    except ValueError as exc:  # too few base rows simulated in every block
        fail(f"--output {output}: {exc}; no index can be estimated (check the configuration's tolerances)")
    except KeyboardInterrupt:
        fail(f"interrupted: finished blocks are kept in {checkpoints.partial_dir(out)}; "
             "run the same command with --resume to finish", code=130)
    except TaskFailed as exc:  # a block failed for good on the cluster, or no worker came
        fail(f"{exc}; the finished blocks are kept in {checkpoints.partial_dir(out)}; "
             "fix the cause and run the same command with --resume to finish", code=1)
    wall = time.perf_counter() - t0
    written = sensitivity_file.write_sobol(out, res, _sobol_attrs(cfg, model, seed_value, seq, wall),
                                           flap.group_members(cfg))
    checkpoints.discard_checkpoint(out)
    written.append(figure_base.save(figures_sensitivity.fig_sobol_indices(res), out.with_suffix(".png")))
    for line in sobol_lines(res, model.status_counts, wall, model.limit_selection):
        typer.echo(line)
    typer.echo("wrote " + ", ".join(str(p) for p in written))


def _sobol_attrs(cfg, model, seed: int, sequence: str, wall: float) -> dict:
    from flaptaichi.model.config import config_digest
    from flaptaichi.storage import provenance

    return {"config_toml": cfg.toml_text, "config_sha256": config_digest(cfg), "seed": seed, "sequence": sequence,
            "mu": cfg.friction.mu, "wear": cfg.wear.delta, "steps": cfg.time.steps,
            "engine_path": "limit_state_chunk" if model.limit_selection else "run_chunk",
            "nominal_takeoff_deflection_deg": model.nominal_takeoff_deg,
            "status_counts": json.dumps(model.status_counts),
            "command": "flaptaichi " + " ".join(shlex.quote(a) for a in sys.argv[1:]), "wall_time_s": wall,
            "git_commit": provenance.git_commit(), "created": provenance.created(), **provenance.versions()}


def _interval(value: float, low: float, high: float) -> str:
    return f"{value:7.3f} [{low:6.3f}, {high:6.3f}]"


def sobol_lines(res, status_counts: dict[str, int], wall: float, selection: Optional[str]) -> list[str]:
    """The terminal table (ranked by total index) and the run's figures."""
    lines = [f"Sobol' indices of {res.outputs[0]} ({100 * res.confidence:g} % bootstrap intervals, "
             f"{res.bootstrap} resamples), ranked by total index:",
             f"{'rank':>4}  {'input':<16} {'first order S_i':<25} {'total S_Ti':<25}"]
    for rank, i in enumerate(res.ranking(0), start=1):
        name = res.factors[i] + (" (group)" if res.groups[i] else "")
        lines.append(f"{rank:>4}  {name:<16} {_interval(res.first[i, 0], res.first_low[i, 0], res.first_high[i, 0])}"
                     f"   {_interval(res.total[i, 0], res.total_low[i, 0], res.total_high[i, 0])}")
    singles = [i for i, g in enumerate(res.groups) if not g]
    lines.append(f"sum over inputs: S = {res.first[singles, 0].sum():.3f}, S_T = {res.total[singles, 0].sum():.3f}")
    bad = sum(v for k, v in status_counts.items() if k != "ok")
    lines.append(f"{res.evaluations:,} model evaluations (N = {res.base_samples:,} base samples x "
                 f"{len(res.factors) + 2} blocks, engine {'limit_state_chunk' if selection else 'run_chunk'}) in "
                 f"{wall:.1f} s, {res.evaluations / wall:,.0f} evaluations/s")
    lines.append(f"{bad} evaluations with status != 0 ({status_counts}); {res.dropped_rows} base rows dropped "
                 "from every block")
    top = res.ranking(0)[:3]
    lines.append("convergence (total index of the top inputs vs base samples): " + "; ".join(
        f"N = {size}: " + ", ".join(f"{res.factors[i]} {res.convergence_total[j, i, 0]:.3f}" for i in top)
        for j, size in enumerate(res.convergence_samples)))
    lines.append("convergence check: " + ("stable (no index >= 0.05 moved by more than its half-width from N/2 to N)"
                                          if res.stable[0] else "NOT stable: an index >= 0.05 moved by more than "
                                          "its half-width from N/2 to N; increase --samples"))
    return lines


def _reliability(path: Path, limit: Optional[str], scale: Optional[str], chunk: int, out: Optional[Path],
                 force: bool, threads: Optional[int]) -> None:
    from flaptaichi.model.limit_states import LIMIT_STATES
    from flaptaichi.model.sampling import input_space
    from flaptaichi.report.markdown_sensitivity import score_table
    from flaptaichi.run import engine
    from flaptaichi.sensitivity.from_result import TooFewFailures, reliability_sensitivity
    from flaptaichi.storage import files, provenance, sensitivity_file, store
    from flaptaichi.studies.convergence import result_config

    if limit is None:
        fail(f"--limit is required with --reliability: one of {', '.join(LIMIT_STATES)}")
    choice("--limit", limit, tuple(LIMIT_STATES))
    if out is not None:
        sensitivity_file.check_out(out, force)
    result = store.read_mc(path)
    if result.attrs.get("store", "all") != "all" or not result.inputs:
        fail(f"--reliability {str(path)!r}: holds no per-sample inputs (written with --store "
             f"{result.attrs.get('store')}); the sensitivities need them: run mc with --store all")
    if LIMIT_STATES[limit].output not in result.outputs:
        fail(f"--limit {limit}: {str(path)!r} holds no {LIMIT_STATES[limit].output} samples (run with --limit "
             f"{result.attrs.get('limit')}); give that limit state")
    factors = parse_scale(scale, input_space(result_config(result)).names) if scale is not None else None
    engine.init_taichi("cpu", threads)
    try:
        study = reliability_sensitivity(result, limit, factors, chunk)
    except TooFewFailures as exc:
        fail(f"--reliability {path}, --limit {limit}: {exc}")
    for line in reliability_lines(study):
        typer.echo(line)
    if out is not None:
        written = sensitivity_file.write_reliability_sensitivity(
            out, study.score, {"source": str(path), "limit": limit, "samples": study.samples,
                               "form_evaluations": study.form_evaluations, "scale": scale or "",
                               "config_toml": study.config.toml_text,
                               "command": "flaptaichi " + " ".join(shlex.quote(a) for a in sys.argv[1:]),
                               "git_commit": provenance.git_commit(), "created": provenance.created(),
                               **provenance.versions()}, study.design_points)
        table = score_table(study.score, design_points=study.design_points)
        written.append(files.atomic_write_text(out.with_suffix(".md"), table))
        typer.echo("wrote " + ", ".join(str(p) for p in written))


UNSIMULATED_WORDS = {"fail": "counted as failures", "exclude": "excluded"}


def reliability_lines(study) -> list[str]:
    """Baseline Pf, the score-function table (ranked by |elasticity|) and the what-if."""
    s = study.score
    lines = [f"{study.path}: {study.baseline.summary()}",
             f"score-function sensitivities of {study.limit} from {s.samples:,} samples ({study.invalid} with "
             f"status != 0, {UNSIMULATED_WORDS[study.config.limits.unsimulated]} as limits.unsimulated says), no "
             "extra model evaluation; ranked by |elasticity|, the ones within 2 s.e. of 0 last:",
             f"{'input':<10} {'sigma':>10} {'sigma dPf/dmu':>22} {'sigma dPf/dsigma':>24} {'elasticity':>20}"
             + "".join(f"{f'FORM alpha^2 ({k + 1})':>18}" for k in range(len(study.design_points)))]
    significant = s.significant()
    for i in s.ranking()[:TABLE_ROWS]:
        sig = s.sigmas[i]
        lines.append(f"{s.names[i]:<10} {sig:10.4g} {sig * s.d_mean[i]:+10.4g} ± {sig * s.d_mean_se[i]:.3g}"
                     f" {sig * s.d_sigma[i]:+12.4g} ± {sig * s.d_sigma_se[i]:.3g} {s.elasticity[i]:+9.3f} ± "
                     f"{s.elasticity_se[i]:.3f}"
                     + "".join(f"{p.importance_factors[i]:18.4f}" for p in study.design_points)
                     + ("" if significant[i] else "  not distinguishable from 0"))
    lines.append("(sigma dPf/dmu, sigma dPf/dsigma: the change of Pf per one-sigma change of the input's mean or "
                 "sigma, sigma in the input's unit, m, deg or N; elasticity = sigma/Pf dPf/dsigma; "
                 "'not distinguishable from 0': |elasticity| < 2 s.e.)")
    for k, p in enumerate(study.design_points):
        state = "converged" if p.converged else f"NOT converged ({p.message}): its alpha^2 is not a design point's"
        lines.append(f"FORM design point {k + 1}: beta = {p.beta:.4f}, Phi(-beta) = {p.failure_probability:.4g}, "
                     f"{p.iterations} iterations, {state}")
    if study.design_points:
        lines.append(f"(FORM: {study.form_evaluations:,} model evaluations of the limit-state kernel)")
    w = study.what_if
    if w is not None:
        scaled = ", ".join(f"{k} x {v:g}" for k, v in w.scale.items())
        lines.append(f"what-if sigma {scaled}: {w.result.summary()}")
        ess = "n/a" if not math.isfinite(w.ess_fraction) else f"{w.ess_fraction:.3f}"
        lines.append(f"  method: {w.method} (ESS/N of the re-weighting = {ess}; re-weighting is "
                     f"used when >= {_threshold()} and every factor < sqrt(2)); change of Pf on paired samples: "
                     f"{w.change:+.4g} ± {w.change_se:.2g} (s.e.)")
    return lines


def _threshold() -> float:
    from flaptaichi.sensitivity.score import ESS_THRESHOLD

    return ESS_THRESHOLD
