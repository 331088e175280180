"""`flaptaichi design`: the cheapest tolerances meeting reliability requirements (tolerance allocation).

Writes the design file (HDF5) and beside it the TOML overlay of the designed tolerances (.toml, only for a
verified design), the table (.md, .csv). Exit codes: 0 verified; 1 written but not converged or failed its
verification (no overlay); 2 bad input (nothing written).
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from flaptaichi.api.arguments import refuse_resume_force, threads_value
from flaptaichi.cli.cluster_options import (
    WORKER_TIMEOUT_DEFAULT,
    SchedulerOption,
    WorkerTimeoutOption,
    worker_timeout_value,
)
from flaptaichi.cli.errors import fail, resumable
from flaptaichi.cli.options import (
    ConfigOption,
    QuietOption,
    SetOption,
    StepsOption,
    ThreadsOption,
    command_line,
    layered_config,
)
from flaptaichi.model import constraints
from flaptaichi.model.options import SAMPLES_MEANING, OptionError, count, value_range

SUFFIXES = (".toml", ".md", ".csv")  # the files written beside --out
FRONT_LEVELS = (1, 8)                # --front: at most this many levels (4-6 give the figure)


def _front(text: Optional[str]) -> list[float]:
    if text is None:
        return []
    levels = value_range("--front", text, constraints.Range(1e-15, 1.0, high_open=True))
    if len(levels) > FRONT_LEVELS[1]:
        raise OptionError(f"--front = {text!r}: at most {FRONT_LEVELS[1]} levels")
    return levels


def _summary(study, problem, verification_lines: list[str]) -> list[str]:
    o = study.optimum
    lines = [f"optimum: {o.message}; cost {o.cost:.4g} (shipped {problem.cost(problem.start):.4g}), "
             f"{o.evaluations:,} model evaluations"]
    lines += [f"  {s.label}: pf {s.pf:.3g} ± {s.se:.2g} (1 s.e.), one-sided upper bound {s.upper:.3g}, "
              f"{s.failures} failed samples" for s in o.requirements]
    lines += verification_lines
    lines.append(f"baseline (a) common factor: cost {study.common.cost:.4g} ({study.common.message}); "
                 f"optimum / (a) = {o.cost / study.common.cost:.3f}")
    lines.append(f"baseline (b) only {study.single_name} (largest total Sobol'): cost {study.single.cost:.4g} "
                 f"({study.single.message}); optimum / (b) = {o.cost / study.single.cost:.3f}")
    return lines


def design(
    ctx: typer.Context,
    require: list[str] = typer.Option(..., "--require", metavar="TEXT",
                                      help="A requirement, repeatable: LIMIT:pf<=P, optionally "
                                      "@mu=M,wear=W, or LIMIT:R>=R@flights=N."),
    out: Path = typer.Option(Path("results/design.h5"), "--out", metavar="PATH",
                             help="Design file (HDF5); the overlay .toml and the table .md/.csv go beside it."),
    front: Optional[str] = typer.Option(None, "--front", metavar="FLOAT,...",
                                        help="Levels of the first requirement's pf for the trade-off figure "
                                        "(4-6, e.g. 1e-5,3e-6,1e-6,3e-7,1e-7)."),
    samples: Optional[str] = typer.Option(None, "--samples", metavar="INTEGER",
                                          help=f"{SAMPLES_MEANING} per requirement and re-centring "
                                          "(default: design.samples)."),
    config: ConfigOption = None,
    set_: SetOption = None,
    steps: StepsOption = None,
    seed: str = typer.Option("0", "--seed", metavar="INTEGER", help="Seed of the design's samples."),
    threads: ThreadsOption = None,
    resume: bool = typer.Option(False, "--resume", help="Finish an interrupted design (same command line)."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing design or checkpoint."),
    quiet: QuietOption = False,
    scheduler: SchedulerOption = None,
    worker_timeout: WorkerTimeoutOption = WORKER_TIMEOUT_DEFAULT,
) -> None:
    """The cheapest tolerances (the design section's cost laws and bounds) meeting every --require at
    design.confidence, checked by an independent verification, with the two baselines."""
    import dataclasses

    from flaptaichi.design import tables
    from flaptaichi.design.flap import flap_problem
    from flaptaichi.design.requirements import parse_requirements
    from flaptaichi.design.run import run_study
    from flaptaichi.model.config import config_digest
    from flaptaichi.reliability.model import check_config
    from flaptaichi.run import engine
    from flaptaichi.run.cluster import check_scheduler, open_executor
    from flaptaichi.storage import checkpoints, design_file, reliability_file
    from flaptaichi.storage.files import atomic_write_text
    from flaptaichi.storage.lock import output_lock

    requirements = parse_requirements(require)
    levels = _front(front)
    n_seed = count("--seed", seed, 0, 2**63 - 1)
    cfg = layered_config(config, steps=steps, sets=set_)
    if samples is not None:
        cfg = dataclasses.replace(cfg, design=dataclasses.replace(cfg.design, samples=count(
            "--samples", samples, 100, 10**8)))
    check_config(cfg)
    check_scheduler(scheduler)
    timeout_s = worker_timeout_value(ctx, worker_timeout, scheduler)
    beside = [out.with_suffix(s) for s in SUFFIXES]
    for path in beside:
        if path.exists() and not force and not resume:
            fail(f"--out {str(out)!r}: {str(path)!r} already exists; use --force to overwrite it")
    identity = {"format": design_file.FORMAT, "config_sha256": config_digest(cfg), "seed": n_seed,
                "requirements": [r.text for r in requirements], "front": levels, "steps": cfg.time.steps}
    refuse_resume_force(resume, force)  # an option conflict: refused before the lock
    with output_lock(out):
        reliability_file.prepare(out, identity, resume, force)
        engine.init_taichi("cpu", threads_value(threads))
        with resumable(f"the finished outer iterations are kept in {checkpoints.partial_dir(out)}"), \
                open_executor(scheduler, timeout_s) as units:  # the large model calls split into tasks
            problem = flap_problem(cfg, requirements, n_seed, executor=units)
            study = run_study(problem, cfg.design, seed=n_seed, front_levels=levels,
                              confidence=cfg.limits.confidence,
                              checkpoint=lambda stage: design_file.StageCheckpoint(out, stage),
                              progress=None if quiet else typer.echo)
        verification = [f"verification ({v.result.method}, fresh seed): {v.label}: {v.verdict}; pf "
                        + (f"{v.result.failure_probability:.3g} [{v.result.pf_lower:.3g}, {v.result.pf_upper:.3g}] "
                           f"({100 * v.result.confidence:g} % interval), c.o.v. "
                           f"{100 * v.result.coefficient_of_variation:.1f} %" if v.result.converged else "none")
                        + f", {v.result.evaluations:,} model evaluations" for v in study.verification]
        summary = _summary(study, problem, verification)
        design_file.write_design(out, study, problem.start, problem.cost(problem.start),
                                 {**{k: v for k, v in identity.items() if k not in ("format", "requirements",
                                                                                    "front")},
                                  "requirements": "\n".join(identity["requirements"]), "front": levels or [0.0],
                                  "config_toml": cfg.toml_text, "command": command_line()})
        status = "VERIFIED" if study.verified else "NOT A RESULT: FAILED VERIFICATION OR DID NOT CONVERGE"
        atomic_write_text(beside[1], f"# Tolerance design ({status})\n\n" + "\n".join(f"- {x}" for x in summary)
                          + "\n\n" + tables.markdown_table(problem, study.optimum))
        atomic_write_text(beside[2], tables.csv_table(problem, study.optimum))
        if study.verified:
            atomic_write_text(beside[0], tables.overlay_text(problem, study.optimum, str(config or "the shipped "
                                                                                       "configuration"), summary))
        elif beside[0].exists():
            beside[0].unlink()
        for line in summary:
            typer.echo(line)
        typer.echo(f"wrote {out}, {beside[1]}, {beside[2]}" + (f", {beside[0]}" if study.verified else
                                                                 " (no overlay: the design is not verified)"))
        if not study.verified:
            raise typer.Exit(1)
