"""Crude Monte Carlo: the failure fraction of simulated samples with exact (Clopper-Pearson) intervals."""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from flaptaichi.model.config import Config
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.reliability.intervals import ReliabilityEstimate, estimate
from flaptaichi.reliability.result import ProbabilityResult

METHOD = "crude Monte Carlo"


def reliabilities(outputs: Mapping[str, np.ndarray], status: np.ndarray,
                  config: Config) -> dict[str, ReliabilityEstimate]:
    """Crude Monte Carlo estimate of each limit state over the samples that simulated (status 0)."""
    valid = status == 0
    return {name: estimate(ls.failed(outputs, config) & valid, valid, config.limits.confidence)
            for name, ls in LIMIT_STATES.items()}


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
