"""Reliability sensitivities of an existing `flaptaichi mc` result: score-function derivatives and a what-if.

The samples' standard normals are recovered from the stored inputs (u = (x - mean) / sigma with the file's
configuration); only samples with status 0 count, as in the file's crude estimate. The what-if of scaled
tolerances re-weights those samples when the weights are usable (`score.reweighting_usable`), and otherwise
runs the scaled configuration on the same (seed, sample) standard normals as the file (common random numbers),
so the change of Pf is estimated on paired samples either way. Beside them, FORM's importance factors alpha_i^2
of each design point of the limit state (a few hundred batched model evaluations; reliability.form).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flaptaichi.model.config import Config
from flaptaichi.model.sampling import input_space
from flaptaichi.reliability import crude, series
from flaptaichi.reliability.form import DesignPoint, design_points
from flaptaichi.reliability.model import FlapLimitFunction
from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.sensitivity import score
from flaptaichi.storage.store import MCResult
from flaptaichi.studies.convergence import result_config

RERUN = "common-random-number crude run"


class TooFewFailures(ValueError):
    """Fewer than score.MIN_FAILURES failures among the valid samples."""


@dataclass(frozen=True)
class WhatIf:
    """Pf with scaled tolerances, how it was obtained, and its paired change from the file's Pf."""

    scale: dict[str, float]
    result: ProbabilityResult
    method: str
    ess_fraction: float
    change: float
    change_se: float


@dataclass(frozen=True)
class ReliabilitySensitivity:
    """Everything `flaptaichi sensitivity --reliability` reports."""

    path: Path
    limit: str
    config: Config
    samples: int
    invalid: int
    baseline: ProbabilityResult
    score: score.ScoreSensitivities
    what_if: WhatIf | None
    design_points: tuple[DesignPoint, ...] = ()  # FORM, one per failure region; alpha over score.names
    form_evaluations: int = 0


def _paired(new: np.ndarray, old: np.ndarray) -> tuple[float, float]:
    diff = np.asarray(new, dtype=float) - np.asarray(old, dtype=float)
    return float(diff.mean()), float(diff.std(ddof=1) / np.sqrt(len(diff)))


def what_if(result: MCResult, config: Config, limit: str, scale: Mapping[str, float], u: np.ndarray,
            failed: np.ndarray, valid: np.ndarray, chunk: int = 4096) -> WhatIf:
    """Re-weight the valid samples (u, failed) if the weights stay usable, else a common-random-number run."""
    space = input_space(config)
    factors = score.scale_vector(space.names, scale)
    confidence = config.limits.confidence
    reused = score.reweighted(u, failed, factors, limit, confidence)
    fraction = reused.diagnostics["ess_fraction"]
    if score.reweighting_usable(factors, fraction):
        weights = score.likelihood_ratio(u, factors)
        change, se = _paired(weights * failed, failed)
        return WhatIf(dict(scale), reused, score.REWEIGHTED, fraction, change, se)
    n = len(result.status)
    run = score.crn_run(config, int(result.attrs["seed"]), n, limit, dict(scale), chunk)
    new, new_counted = run.counted(config.limits)
    old = np.zeros(n, bool)
    old[valid] = failed
    both = new_counted & valid
    change, se = _paired(new[both], old[both])
    return WhatIf(dict(scale), score.crn_result(run, limit, config.limits), RERUN, fraction, change, se)


def form_importance(config: Config, limit: str) -> tuple[tuple[DesignPoint, ...], int]:
    """FORM design points of `limit` (one per failure region) on the limit-state kernel, and the model
    evaluations they cost; importance factors alpha_i^2 in the order of input_space(config).names."""
    g = FlapLimitFunction(config, limit)
    points = tuple(design_points(g))
    return points, g.evaluations


def reliability_sensitivity(result: MCResult, limit: str, scale: Mapping[str, float] | None = None,
                            chunk: int = 4096, form: bool = True) -> ReliabilitySensitivity:
    """Score-function sensitivities of `limit` from the samples of `result`, the what-if of `scale`, and (form)
    FORM's importance factors of the same configuration. `limit` "series" (reliability.series.SERIES): the series
    system, failed where either limit state fails in the file's outputs (FORM's design points are its limit
    states': none here)."""
    config = result_config(result)
    space = input_space(config)
    raw = series.failed(limit, result.outputs, config)
    flags, valid = crude.counted(raw, result.status, config.limits)
    baseline = crude.as_result(limit, crude.estimate_of(raw, result.status, config.limits))
    failed = flags[valid]
    if np.count_nonzero(failed) < score.MIN_FAILURES:
        raise TooFewFailures(f"{np.count_nonzero(failed)} failures in {len(failed):,} samples: too few for "
                             "reliability sensitivities; run more samples or use --method is")
    u = space.to_u({name: result.inputs[name][valid] for name in space.names})
    sens = score.score_sensitivities(u, failed, space.sigmas, space.names, limit)
    change = what_if(result, config, limit, scale, u, failed, valid, chunk) if scale else None
    points, evaluations = form_importance(config, limit) if form and limit != series.SERIES else ((), 0)
    return ReliabilitySensitivity(Path(result.path), limit, config, len(valid), int(np.count_nonzero(result.status)),
                                  baseline, sens, change, points, evaluations)
