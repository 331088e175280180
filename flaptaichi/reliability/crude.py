"""Crude Monte Carlo: the failure fraction of simulated samples with exact (Clopper-Pearson) intervals."""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from flaptaichi.model.config import Config, Limits
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.reliability.intervals import ReliabilityEstimate
from flaptaichi.reliability.result import ProbabilityResult

METHOD = "crude Monte Carlo"


def from_counts(failures: int, ok: int, samples: int, limits: Limits) -> ReliabilityEstimate:
    """The estimate from `failures` among the `ok` samples that simulated, of `samples` in all: those that did
    not simulate are failures (limits.unsimulated = "fail": a mechanism that cannot reach take-off does not work)
    or left out ("exclude")."""
    unsimulated = samples - ok
    if limits.unsimulated == "fail":
        return ReliabilityEstimate(failures + unsimulated, samples, confidence=limits.confidence,
                                   unsimulated=unsimulated, unsimulated_policy="fail")
    return ReliabilityEstimate(failures, ok, confidence=limits.confidence, unsimulated=unsimulated,
                               unsimulated_policy="exclude")


def counted(failed: np.ndarray, status: np.ndarray, limits: Limits) -> tuple[np.ndarray, np.ndarray]:
    """Per sample: (failure flag, counted flag) under limits.unsimulated (see from_counts)."""
    simulated = status == 0
    if limits.unsimulated == "fail":
        return (failed & simulated) | ~simulated, np.ones_like(simulated)
    return failed & simulated, simulated


def estimate_of(failed: np.ndarray, status: np.ndarray, limits: Limits) -> ReliabilityEstimate:
    """from_counts for per-sample failure flags and status codes."""
    ok = status == 0
    return from_counts(int(np.count_nonzero(failed & ok)), int(np.count_nonzero(ok)), int(status.size), limits)


def reliabilities(outputs: Mapping[str, np.ndarray], status: np.ndarray,
                  config: Config) -> dict[str, ReliabilityEstimate]:
    """Crude Monte Carlo estimate of each limit state (samples that did not simulate as limits.unsimulated says)."""
    return {name: estimate_of(ls.failed(outputs, config), status, config.limits) for name, ls in LIMIT_STATES.items()}


def as_result(limit_state: str, est: ReliabilityEstimate, evaluations: int | None = None) -> ProbabilityResult:
    """The estimator-seam view of a crude estimate (evaluations default to the samples counted)."""
    lower, upper = est.pf_interval
    converged = est.failures > 0
    return ProbabilityResult(
        limit_state=limit_state, method=METHOD, failure_probability=est.failure_probability if converged else None,
        pf_lower=lower, pf_upper=upper, coefficient_of_variation=est.coefficient_of_variation,
        evaluations=est.samples if evaluations is None else evaluations, confidence=est.confidence,
        converged=converged,
        message="" if converged else (f"no failure in {est.samples:,} samples: Pf < {est.pf_upper_bound:.3g} "
                                      f"({100 * est.confidence:g} % one-sided)"),
        diagnostics={"failures": est.failures, "samples": est.samples, "pf_upper_bound": est.pf_upper_bound})
