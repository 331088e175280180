"""`flaptaichi sensitivity` as a function: Sobol' indices of a per-sample output, or the score-function
sensitivities of the failures in an mc result."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from flaptaichi.api.arguments import (
    MAX_SEED,
    Count,
    Number,
    Sets,
    command_text,
    count_value,
    load_config,
    refuse_given,
    threads_value,
)
from flaptaichi.model.config import Config
from flaptaichi.model.options import OptionError, choice
from flaptaichi.results import (
    SensitivityRun,
)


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
        refuse_given("--reliability (the file holds the configuration and the samples)", given)
        return _reliability_sensitivity(cmd, Path(reliability), limit, scale, count_value("--chunk", chunk or 4096, 1,
                                        10**7), None if out is None else Path(out), force, n_threads, command)
    refuse_given("--output (they need --reliability)", {"limit": limit, "scale": scale})
    return _sobol(cmd, output, load_config(config, set=set, mu=mu, wear=wear, steps=steps), samples, seed,
                  sequence, bootstrap, chunk, Path(out) if out is not None else None, force, quiet, n_threads,
                  command)


def _sobol(cmd: Any, output: str, cfg: Config, samples: Count | None, seed: Count | None, sequence: str | None,
           bootstrap: Count | None, chunk: Count | None, out: Path | None, force: bool, quiet: bool,
           threads: int | None, command: str | None) -> SensitivityRun:
    import time

    from flaptaichi.progress import bar
    from flaptaichi.report import figure_base, figures_sensitivity
    from flaptaichi.run import engine
    from flaptaichi.sensitivity import model as flap
    from flaptaichi.storage import sensitivity_file

    choice("--output", output, tuple(flap.OUTPUTS))
    if out is None:
        raise OptionError("--out PATH.h5 is required with --output")
    n = count_value("--samples", samples or cmd.DEFAULT_SAMPLES, cmd.MIN_BASE_SAMPLES, cmd.MAX_BASE_SAMPLES)
    seq = choice("--sequence", sequence or "random", ("random", "sobol"))
    if seq == "sobol" and n & (n - 1):
        raise OptionError(f"--samples = {n}: a Sobol' sequence needs a power of two (e.g. {1 << n.bit_length()})")
    resamples = count_value("--bootstrap", bootstrap or 500, 10, 100_000)
    rows = count_value("--chunk", chunk or 256, 1, 10**6)
    seed_value = count_value("--seed", seed if seed is not None else cmd.DEFAULT_SEED, 0, MAX_SEED)
    sensitivity_file.check_out(out, force)
    engine.init_taichi("cpu", threads)
    t0 = time.perf_counter()
    with bar(n * flap.design_blocks(cfg), quiet) as advance:
        res, model = flap.flap_sobol(cfg, [output], n, seed_value, sequence=seq, resamples=resamples, chunk=rows,
                                     progress=advance)
    wall = time.perf_counter() - t0
    attrs = {**cmd._sobol_attrs(cfg, model, seed_value, seq, wall), "command": command_text("sensitivity", command)}
    written = sensitivity_file.write_sobol(out, res, attrs, flap.group_members(cfg))
    written.append(figure_base.save(figures_sensitivity.fig_sobol_indices(res), out.with_suffix(".png")))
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
    from flaptaichi.storage import files, provenance, sensitivity_file, store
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
                               "config_toml": study.config.toml_text, "command": command_text("sensitivity", command),
                               "git_commit": provenance.git_commit(), "created": provenance.created(),
                               **provenance.versions()}, study.design_points)
        written.append(files.atomic_write_text(out.with_suffix(".md"), score_table(study.score,
                                                                            design_points=study.design_points)))
        lines.append("wrote " + ", ".join(str(p) for p in written))
    return SensitivityRun(out, lines, study=study)
