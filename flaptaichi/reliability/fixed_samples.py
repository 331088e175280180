"""Crude Monte Carlo with a fixed sample count (`reliability --method crude --samples N`): no stopping rule, so the
estimate of N samples is the result whatever its c.o.v. (which it states)."""
from __future__ import annotations

from dataclasses import replace

from flaptaichi.reliability.intervals import ReliabilityEstimate
from flaptaichi.reliability.result import ProbabilityResult

NO_TARGET = 0.0  # the crude loop's target c.o.v. that no estimate reaches: it runs to its max_evaluations


def fixed_count_result(result: ProbabilityResult) -> ProbabilityResult:
    """The crude result of a run to NO_TARGET, read as the estimate of a fixed sample count (a run without any
    failure stays unconverged: it bounds Pf, it does not estimate it)."""
    failures, samples = int(result.diagnostics["failures"]), int(result.diagnostics["samples"])
    if failures == 0:
        return result
    est = ReliabilityEstimate(failures, samples, confidence=result.confidence)
    lower, upper = est.pf_interval
    return replace(result, failure_probability=est.failure_probability, pf_lower=lower, pf_upper=upper,
                   coefficient_of_variation=est.coefficient_of_variation, converged=True,
                   message=f"fixed sample count ({samples:,} samples, no c.o.v. target)",
                   diagnostics={**{k: v for k, v in result.diagnostics.items() if k != "target_cov"}, "reason": ""})
