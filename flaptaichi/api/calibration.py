"""`flaptaichi calibrate` as a function: config keys fitted to measured values, written as a TOML overlay."""
from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from flaptaichi.api.arguments import (
    MAX_SAMPLES,
    MAX_SEED,
    Count,
    Number,
    Sets,
    check_writable,
    count_value,
    executor,
    load_config,
    threads_value,
)
from flaptaichi.model.options import OptionError
from flaptaichi.results import (
    CalibrationRun,
)
from flaptaichi.run.cluster import check_scheduler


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
    from flaptaichi.storage import checkpoints, reliability_file
    from flaptaichi.storage.files import atomic_write_text

    cfg = load_config(config, set=set, steps=steps)
    points = [point for name in ([target] if isinstance(target, str) else target) for point in read_targets(name)]
    check_expressible(points, cfg)
    params = [parse_vary(text, cfg) for text in ([vary] if isinstance(vary, str) else vary)]
    keys = [p.key for p in params]
    for key in keys:
        if keys.count(key) > 1:
            raise OptionError(f"--vary {key}: given more than once")
    n = count_value("--samples", samples, 100, MAX_SAMPLES)
    n_seed = count_value("--seed", seed, 0, MAX_SEED)
    n_steps = count_value("--max-steps", max_steps, 1, 10_000)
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
    checkpoints.discard_checkpoint(out)
    lines = [*summary_lines(fit), *parameter_lines(fit), *(f"warning: {w}" for w in fit.warnings),
             *point_lines(fit), f"wrote {out}"]
    return CalibrationRun(out, lines, fit=fit)
