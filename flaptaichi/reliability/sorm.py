"""SORM: Breitung's and Hohenbichler-Rackwitz's corrections of FORM from the curvatures at the design point.

The Hessian of each component margin in the tangent plane of its design point is taken by central finite
differences in the rotated space (orthonormal tangent vectors t_i perpendicular to alpha): every stencil point of
one design point in one kernel call. The main curvatures kappa_i are the eigenvalues of H_t / |grad g| (positive
where the failure surface bends away from the origin). Breitung: Pf = Phi(-beta) prod (1 + beta kappa_i)^-1/2;
Hohenbichler-Rackwitz: beta replaced by psi = phi(beta) / Phi(-beta) in the product.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np
from scipy.stats import norm

from flaptaichi.reliability.form import (
    DesignPoint,
    component_function,
    design_point_diagnostics,
    design_points,
    failed_design,
    series_probability,
)
from flaptaichi.reliability.model import LimitFunction
from flaptaichi.reliability.result import ProbabilityResult

METHOD = "SORM"
HESSIAN_STEP = 1e-2   # finite-difference step in u along the tangent vectors


def tangent_basis(alpha: np.ndarray) -> np.ndarray:
    """(d - 1, d) orthonormal vectors perpendicular to the unit vector alpha."""
    d = alpha.size
    q, _ = np.linalg.qr(np.column_stack([alpha, np.eye(d)[:, :d - 1]]))
    if abs(abs(q[:, 0] @ alpha) - 1.0) > 1e-12:  # alpha nearly in the span of the first d - 1 unit vectors
        q, _ = np.linalg.qr(np.column_stack([alpha, np.eye(d)[:, 1:]]))
    return q[:, 1:].T


def _stencil(n: int) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Coefficient rows (m, n) of the Hessian stencil in tangent coordinates, and the pairs i < j."""
    eye = np.eye(n)
    pairs = list(itertools.combinations(range(n), 2))
    rows = [np.zeros(n), *eye, *(-eye)]
    for i, j in pairs:
        rows += [eye[i] + eye[j], eye[i] - eye[j], -eye[i] + eye[j], -eye[i] - eye[j]]
    return np.array(rows), pairs


def tangent_hessian(component: Callable[[np.ndarray], np.ndarray], point: DesignPoint,
                    h: float = HESSIAN_STEP) -> np.ndarray:
    """Hessian (d - 1, d - 1) of the component margin at u* in the tangent coordinates (one batched call)."""
    basis = tangent_basis(point.alpha)
    n = basis.shape[0]
    coefficients, pairs = _stencil(n)
    values = component(point.u[None, :] + h * coefficients @ basis)
    if not np.all(np.isfinite(values)):
        raise FloatingPointError("the model did not simulate at a Hessian stencil point")
    f0, plus, minus = values[0], values[1:n + 1], values[n + 1:2 * n + 1]
    hessian = np.diag((plus - 2.0 * f0 + minus) / h**2)
    cross = values[2 * n + 1:].reshape(-1, 4)
    for (i, j), (pp, pm, mp, mm) in zip(pairs, cross, strict=True):
        hessian[i, j] = hessian[j, i] = (pp - pm - mp + mm) / (4.0 * h**2)
    return hessian


def curvatures(component: Callable[[np.ndarray], np.ndarray], point: DesignPoint) -> np.ndarray:
    """Main curvatures kappa_i (1/u-units) of the failure surface at the design point."""
    return np.linalg.eigvalsh(tangent_hessian(component, point) / point.gradient_norm)


def breitung(beta: float, kappa: np.ndarray) -> float:
    """Breitung's asymptotic SORM probability; NaN where some 1 + beta kappa <= 0."""
    factors = 1.0 + beta * kappa
    return float(norm.sf(beta) / math.sqrt(np.prod(factors))) if np.all(factors > 0) else math.nan


def hohenbichler_rackwitz(beta: float, kappa: np.ndarray) -> float:
    """Hohenbichler-Rackwitz SORM probability; NaN where some 1 + psi kappa <= 0."""
    psi = math.exp(norm.logpdf(beta) - norm.logsf(beta))
    factors = 1.0 + psi * kappa
    return float(norm.sf(beta) / math.sqrt(np.prod(factors))) if np.all(factors > 0) else math.nan


def sorm(g: LimitFunction, limit_state: str = "g", confidence: float = 0.95,
         progress: Callable[[str], None] | None = None) -> ProbabilityResult:
    """SORM estimate (Hohenbichler-Rackwitz; Breitung in the diagnostics) of P(g < 0) over g's components.

    The series system uses the components' SORM probabilities and the FORM joint probabilities of each pair.
    """
    start = g.evaluations
    try:
        points = design_points(g, progress)
        failed = failed_design(g, limit_state, METHOD, points, g.evaluations - start)
        if failed is not None:
            return failed
        kappas = [curvatures(component_function(g, p.component), p) for p in points]
    except FloatingPointError as exc:
        return ProbabilityResult(limit_state, METHOD, None, None, None, None, g.evaluations - start, confidence,
                                 False, f"SORM: {exc}", {"reason": "not_converged", "invalid_evaluations": g.invalid})
    betas = np.array([p.beta for p in points])
    alphas = np.array([p.alpha for p in points])
    pf_b = np.array([breitung(p.beta, k) for p, k in zip(points, kappas, strict=True)])
    pf_hr = np.array([hohenbichler_rackwitz(p.beta, k) for p, k in zip(points, kappas, strict=True)])
    diagnostics = {**design_point_diagnostics(g, points), "curvatures": np.array(kappas),
                   "component_pf_breitung": pf_b, "component_pf_hohenbichler_rackwitz": pf_hr,
                   "invalid_evaluations": g.invalid}
    if not np.all(np.isfinite(pf_hr)):
        return ProbabilityResult(limit_state, METHOD, None, None, None, None, g.evaluations - start, confidence,
                                 False, "SORM: a curvature makes 1 + psi kappa <= 0 (the failure surface folds "
                                 "around the origin); use sampling", {**diagnostics, "reason": "not_converged"})
    pf_hr_sys = series_probability(pf_hr, betas, alphas)[0]
    pf_form = series_probability(np.array([p.failure_probability for p in points]), betas, alphas)[0]
    diagnostics["pf_breitung"] = (series_probability(pf_b, betas, alphas)[0] if np.all(np.isfinite(pf_b))
                                  else math.nan)
    diagnostics["pf_hohenbichler_rackwitz"] = pf_hr_sys
    diagnostics["pf_form"] = pf_form
    message = (f"second-order approximation (Hohenbichler-Rackwitz; Breitung {diagnostics['pf_breitung']:.4g}, "
               f"FORM {pf_form:.4g}): no sampling error, no interval")
    return ProbabilityResult(limit_state, METHOD, pf_hr_sys, None, None, None, g.evaluations - start, confidence,
                             True, message, diagnostics)
