"""FORM and SORM with their validity checks (reliability.validity): the estimators `reliability` runs.

`checked_form` runs FORM, then SORM's curvatures at its design points (one batched call per component) and a
restarted search per component; `checked_sorm` runs SORM and the restarts. The warnings go into
`diagnostics["warnings"]` (the file keeps them; `ProbabilityResult.summary` says the number cannot be trusted),
with the evaluations the checks cost counted in the result's.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from flaptaichi.reliability import validity
from flaptaichi.reliability.form import component_function, form, series_probability
from flaptaichi.reliability.model import LimitFunction
from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.reliability.sorm import curvatures, hohenbichler_rackwitz, sorm


def _restart_warnings(g: LimitFunction, betas: np.ndarray, alphas: np.ndarray) -> list[str]:
    found: list[str] = []
    for k, (beta, alpha) in enumerate(zip(betas, alphas, strict=True)):
        try:
            other = validity.restart(component_function(g, k), alpha, k)
        except FloatingPointError:
            continue  # the restart left the region where the model simulates: no second point found
        found += validity.second_point_warning(k, float(beta), alpha, other)
    return found


def _with_warnings(result: ProbabilityResult, g: LimitFunction, start: int, warnings: list[str]) -> ProbabilityResult:
    return replace(result, evaluations=g.evaluations - start,
                   diagnostics={**result.diagnostics, "warnings": warnings})


def checked_form(g: LimitFunction, limit_state: str = "g", confidence: float = 0.95,
                 progress: Callable[[str], None] | None = None) -> ProbabilityResult:
    """FORM with the checks: beta, FORM against SORM, a second design point."""
    start = g.evaluations
    result, points = form(g, limit_state, confidence, progress)
    if not result.converged:
        return result
    betas, alphas = np.array([p.beta for p in points]), np.array([p.alpha for p in points])
    warnings = validity.beta_warnings(betas)
    try:
        pf_sorm_components = np.array([hohenbichler_rackwitz(p.beta, curvatures(component_function(g, p.component), p))
                                       for p in points])
        pf_sorm = (series_probability(pf_sorm_components, betas, alphas)[0] if np.all(np.isfinite(pf_sorm_components))
                   else float("nan"))
    except FloatingPointError:
        pf_sorm = float("nan")
    warnings += validity.form_sorm_warning(result.failure_probability, pf_sorm)
    warnings += _restart_warnings(g, betas, alphas)
    checked = _with_warnings(result, g, start, warnings)
    return replace(checked, diagnostics={**checked.diagnostics, "pf_sorm_check": pf_sorm})


def checked_sorm(g: LimitFunction, limit_state: str = "g", confidence: float = 0.95,
                 progress: Callable[[str], None] | None = None) -> ProbabilityResult:
    """SORM with the checks: beta, FORM against SORM, a second design point."""
    start = g.evaluations
    result = sorm(g, limit_state, confidence, progress)
    if not result.converged:
        return result
    d = result.diagnostics
    warnings = validity.beta_warnings(d["beta"])
    warnings += validity.form_sorm_warning(d["pf_form"], result.failure_probability)
    warnings += _restart_warnings(g, d["beta"], d["alpha"])
    return _with_warnings(result, g, start, warnings)
