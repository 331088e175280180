"""A rare-event estimate at several thresholds of one limit state (`flaptaichi reliability --thresholds a:b:n`):
the tail of the exceedance curve P(|err| > x) or P(T > x) where crude Monte Carlo sees no failure.

Each threshold is its own run (same seed, the config's [Δθ] or [T] replaced), kept in PATH.partial/ as it
finishes, so that an interrupted run, repeated, computes only the thresholds it lacks. No design point is shared
between thresholds: each IS run does its own FORM search (the count is in its evaluations).
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np

from flaptaichi.model.config import Config, to_toml
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.model.options import refuse_resume_with_force
from flaptaichi.reliability.estimate import estimate
from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.storage import checkpoints, reliability_file, store, thresholds_file


def with_threshold(config: Config, limit: str, value: float) -> Config:
    """`config` with the limit state's allowed value ([Δθ] deg or [T] N·m) set to `value`."""
    field = LIMIT_STATES[limit].threshold_field
    limits = dataclasses.replace(config.limits, **{field: float(value)})
    config = dataclasses.replace(config, limits=limits)
    return dataclasses.replace(config, toml_text=to_toml(config))


def point_path(out: Path, k: int) -> Path:
    return checkpoints.partial_dir(out) / f"threshold-{k}.h5"


def run_thresholds(config: Config, limit: str, method: str, thresholds: np.ndarray, out: Path, *, seed: int,
                   target_cov: float, max_evaluations: int, samples_per_level: int, command: str, force: bool,
                   resume: bool = False, progress: Callable[[str], None] | None = None) -> list[ProbabilityResult]:
    """Estimate P_f at every threshold and write `out` (thresholds_file); return the results in threshold order.
    An interrupted run (its finished thresholds in PATH.partial/) is finished with `resume`, which reuses them, or
    started again with `force`; without either it is refused (StoreError), as is `resume` with `force`."""
    partial = checkpoints.partial_dir(out)
    refuse_resume_with_force(resume, force, store.StoreError)
    if out.exists() and not force:
        raise store.StoreError(f"--out {str(out)!r}: a result already exists; use --force to overwrite it")
    if not (resume or force) and partial.is_dir() and any(partial.iterdir()):
        raise store.StoreError(f"--out {str(out)!r}: an interrupted run exists in {str(partial)!r}; use --resume "
                               "to finish it or --force to start again")
    if force:
        checkpoints.discard_checkpoint(out)
    checkpoints.partial_dir(out).mkdir(parents=True, exist_ok=True)
    results = []
    for k, x in enumerate(thresholds):
        cfg = with_threshold(config, limit, x)
        run = reliability_file.identity(cfg, limit, method, seed, target_cov, max_evaluations, samples_per_level)
        point = point_path(out, k)
        if point.exists() and reliability_file.matches(point, run):
            results.append(reliability_file.read_result(point))
            continue
        result = estimate(cfg, limit, method, seed=seed, target_cov=target_cov, max_evaluations=max_evaluations,
                          samples_per_level=samples_per_level, progress=progress)
        reliability_file.write_result(point, result, reliability_file.run_attributes(cfg, run, command))
        if progress:
            progress(f"threshold {x:g}: {result.summary()}")
        results.append(result)
    run = reliability_file.identity(config, limit, method, seed, target_cov, max_evaluations, samples_per_level)
    attrs = {**reliability_file.run_attributes(config, run, command), "limit": limit}
    thresholds_file.write_thresholds(out, thresholds, results, attrs)
    checkpoints.discard_checkpoint(out)
    return results
