"""Crude Monte Carlo on a limit function of u, in fixed batches until a target c.o.v. or a budget.

Sample i is the limit function's `standard_normals(seed, i)` (for the flap model: the samples of `flaptaichi mc`),
so the estimate does not depend on the batch size. Samples that did not simulate count as failures. Intervals
are exact Clopper-Pearson (`intervals.py`).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flaptaichi.reliability.crude import as_result
from flaptaichi.reliability.intervals import ReliabilityEstimate
from flaptaichi.reliability.model import LimitFunction
from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.reliability.streams import Checkpoint, NoCheckpoint

BATCH = 8192   # samples per model call (a fixed size: the numbers do not depend on it anyway)


def crude_monte_carlo(g: LimitFunction, *, seed: int, target_cov: float, max_evaluations: int,
                      limit_state: str = "g", confidence: float = 0.95, batch: int = BATCH,
                      checkpoint: Checkpoint | None = None,
                      progress: Callable[[str], None] | None = None) -> ProbabilityResult:
    """Pf = failures / samples, batches of `batch` samples until c.o.v. <= target_cov or max_evaluations."""
    checkpoint = checkpoint or NoCheckpoint()
    saved = checkpoint.load()
    failures = samples = invalid = 0
    history: list[tuple[int, float, float, float]] = []
    if saved is not None:
        failures, samples, invalid = int(saved["failures"]), int(saved["samples"]), int(saved["invalid"])
        history = [tuple(h) for h in saved["history"].tolist()]
    est = ReliabilityEstimate(failures, samples, confidence=confidence) if samples else None
    while samples < max_evaluations and not (failures > 0 and est.coefficient_of_variation <= target_cov):
        count = min(batch, max_evaluations - samples)
        before = g.invalid
        failures += int(np.count_nonzero(g(g.standard_normals(seed, samples, count)) < 0.0))
        invalid += g.invalid - before
        samples += count
        est = ReliabilityEstimate(failures, samples, confidence=confidence)
        history.append((samples, est.failure_probability, *est.pf_interval))
        checkpoint.save({"failures": np.array(failures), "samples": np.array(samples),
                         "invalid": np.array(invalid), "history": np.array(history)})
        if progress:
            progress(f"crude: {samples:,} samples, {failures} failures")
    result = as_result(limit_state, est)
    diagnostics = {**result.diagnostics, "invalid_evaluations": invalid, "batch": batch,
                   "history": np.array(history), "target_cov": target_cov}
    converged = failures > 0 and est.coefficient_of_variation <= target_cov
    message = result.message if failures == 0 else (
        "" if converged else f"c.o.v. {100 * est.coefficient_of_variation:.1f} % above the target "
        f"{100 * target_cov:g} % at max evaluations ({samples:,}): not converged")
    if not converged:
        diagnostics["unconverged_estimate"] = est.failure_probability  # for diagnosis, never printed as a result
    diagnostics["reason"] = "" if converged else ("no_failure" if failures == 0 else "cov_above_target")
    return ProbabilityResult(limit_state, result.method, est.failure_probability if converged else None,
                             *(est.pf_interval if converged else (None, None)),
                             est.coefficient_of_variation if converged else None, samples, confidence, converged,
                             message, diagnostics)
