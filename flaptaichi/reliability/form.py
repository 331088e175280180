"""FORM: the design point of each limit-state component by iHLRF with batched finite-difference gradients.

iHLRF (Zhang & Der Kiureghian 1995): the HL-RF direction d = [(grad g . u - g) / |grad g|^2] grad g - u with an
Armijo line search on the merit m(u) = |u|^2 / 2 + c |g|. Per iteration: one kernel call for g and its central
finite-difference gradient (2d + 1 points) and one for every trial step of the line search at once. beta = |u*|,
Pf = Phi(-beta), alpha = -grad g / |grad g| at u*, importance factors alpha_i^2. A series system of several
components (the two-sided deflection limit state) is combined by `series_probability`.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import integrate
from scipy.stats import norm

from flaptaichi.reliability.model import LimitFunction
from flaptaichi.reliability.result import ProbabilityResult

METHOD = "FORM"
GRADIENT_STEP = 1e-3            # central-difference step in u
LINE_SEARCH_STEPS = 8           # trial steps 1, 1/2, ..., 1/128, evaluated in one call
ARMIJO = 0.5                    # sufficient-decrease factor of the merit function
TOL_U = 1e-3                    # |u - (alpha . u) alpha| / |u| at convergence
TOL_G = 1e-3                    # |g| / |g(0)| at convergence
MAX_ITERATIONS = 50
MERIT_MARGIN = 2.0              # c = MERIT_MARGIN * |u| / |grad g| (+ 10): c > |u| / |grad g| as iHLRF needs


@dataclass(frozen=True)
class DesignPoint:
    """The design point of one component: u* (d,), beta = |u*| (with its sign: negative if g(0) < 0), the unit
    vector alpha toward failure, the gradient norm |grad g| at u* and the iterations it took."""

    component: int
    u: np.ndarray
    beta: float
    alpha: np.ndarray
    gradient_norm: float
    iterations: int
    converged: bool
    message: str = ""

    @property
    def failure_probability(self) -> float:
        return float(norm.sf(self.beta))

    @property
    def importance_factors(self) -> np.ndarray:
        return self.alpha**2


def _gradient_points(u: np.ndarray, h: float) -> np.ndarray:
    d = u.size
    steps = np.concatenate([np.zeros((1, d)), h * np.eye(d), -h * np.eye(d)])
    return u[None, :] + steps


def value_and_gradient(g: Callable[[np.ndarray], np.ndarray], u: np.ndarray,
                       h: float = GRADIENT_STEP) -> tuple[float, np.ndarray]:
    """g(u) and its central-difference gradient: 2d + 1 points in one call of g."""
    d = u.size
    values = g(_gradient_points(u, h))
    if not np.all(np.isfinite(values)):
        raise FloatingPointError("the model did not simulate at a finite-difference point")
    return float(values[0]), (values[1:d + 1] - values[d + 1:]) / (2.0 * h)


def _line_search(g: Callable[[np.ndarray], np.ndarray], u: np.ndarray, direction: np.ndarray, value: float,
                 gradient: np.ndarray, c: float) -> tuple[np.ndarray, float]:
    """The longest trial step satisfying Armijo's condition (all trials in one call); (u_new, g(u_new))."""
    lambdas = 0.5 ** np.arange(LINE_SEARCH_STEPS)
    trials = u[None, :] + lambdas[:, None] * direction[None, :]
    values = g(trials)
    merit0 = 0.5 * u @ u + c * abs(value)
    slope = u @ direction + c * np.sign(value) * (gradient @ direction)
    merits = 0.5 * np.einsum("ij,ij->i", trials, trials) + c * np.abs(values)
    ok = np.isfinite(values) & (merits <= merit0 + ARMIJO * lambdas * min(slope, 0.0))
    k = int(np.argmax(ok)) if ok.any() else LINE_SEARCH_STEPS - 1
    return trials[k], float(values[k])


def design_point(component: Callable[[np.ndarray], np.ndarray], dimension: int, index: int = 0,
                 progress: Callable[[str], None] | None = None, start: np.ndarray | None = None) -> DesignPoint:
    """iHLRF from the origin (or `start`) on one component margin g(u) (batched: (n, d) -> (n,))."""
    u = np.zeros(dimension) if start is None else np.asarray(start, dtype=float).copy()
    value, gradient = value_and_gradient(component, u)
    g0 = abs(value) if value != 0.0 else 1.0
    for iteration in range(1, MAX_ITERATIONS + 1):
        norm_grad = float(np.linalg.norm(gradient))
        if norm_grad == 0.0:
            return DesignPoint(index, u, math.nan, gradient, 0.0, iteration, False, "zero gradient")
        alpha = -gradient / norm_grad
        beta = float(alpha @ u)
        if (abs(value) <= TOL_G * g0 and iteration > 1
                and np.linalg.norm(u - beta * alpha) <= TOL_U * max(np.linalg.norm(u), 1.0)):
            return DesignPoint(index, u, beta, alpha, norm_grad, iteration, True)
        direction = (gradient @ u - value) / norm_grad**2 * gradient - u
        c = MERIT_MARGIN * max(np.linalg.norm(u) / norm_grad, abs(value) / norm_grad) + 10.0
        u, _ = _line_search(component, u, direction, value, gradient, c)
        value, gradient = value_and_gradient(component, u)
        if progress:
            progress(f"FORM component {index + 1}: iteration {iteration}, |u| = {np.linalg.norm(u):.4f}, "
                     f"g = {value:.4g}")
    alpha = -gradient / np.linalg.norm(gradient)
    return DesignPoint(index, u, float(alpha @ u), alpha, float(np.linalg.norm(gradient)), MAX_ITERATIONS, False,
                       f"iHLRF did not converge in {MAX_ITERATIONS} iterations")


def component_function(g: LimitFunction, k: int) -> Callable[[np.ndarray], np.ndarray]:
    """Component k of a limit function as a batched (n, d) -> (n,) function."""
    return lambda u: g.components(u)[:, k]


def design_points(g: LimitFunction, progress: Callable[[str], None] | None = None) -> list[DesignPoint]:
    """The design point of every component of g."""
    return [design_point(component_function(g, k), g.dimension, k, progress) for k in range(g.n_components)]


# ------------------------------------------------------------------------------------------------ systems
def bivariate_normal_cdf(a: float, b: float, rho: float) -> float:
    """P(X <= a, Y <= b) for standard normals with correlation rho (1-D quadrature, relative accuracy)."""
    if 1.0 - rho * rho < 1e-12:
        return float(min(norm.cdf(a), norm.cdf(b)) if rho > 0 else max(0.0, norm.cdf(a) - norm.sf(b)))
    s = math.sqrt(1.0 - rho * rho)
    value, _ = integrate.quad(lambda x: norm.pdf(x) * norm.cdf((b - rho * x) / s), -np.inf, a,
                              epsabs=0.0, epsrel=1e-10, limit=200)
    return float(value)


def series_probability(probabilities: np.ndarray, betas: np.ndarray,
                       alphas: np.ndarray) -> tuple[float, float, float]:
    """(estimate, Ditlevsen lower, Ditlevsen upper) of P(union of the components' linearised failure sets).

    Pairwise joint failure probabilities P_ij = Phi2(-beta_i, -beta_j; alpha_i . alpha_j). With one or two
    components the estimate is exact for the linearised sets (inclusion-exclusion); with more, it is the middle
    of Ditlevsen's bounds. `probabilities` are the components' probabilities (FORM or SORM).
    """
    order = np.argsort(-np.asarray(probabilities))
    p = np.asarray(probabilities, dtype=float)[order]
    b, a = np.asarray(betas)[order], np.asarray(alphas)[order]
    k = len(p)
    joint = np.zeros((k, k))
    for i in range(k):
        for j in range(i):
            joint[i, j] = bivariate_normal_cdf(-b[i], -b[j], float(a[i] @ a[j]))
    lower = p[0] + sum(max(0.0, p[i] - joint[i, :i].sum()) for i in range(1, k))
    upper = p.sum() - sum(joint[i, :i].max() for i in range(1, k))
    estimate = p.sum() - joint.sum() if k <= 2 else 0.5 * (lower + upper)
    return float(estimate), float(lower), float(min(upper, 1.0))


# ------------------------------------------------------------------------------------------------ the estimator
def design_point_diagnostics(g: LimitFunction, points: list[DesignPoint]) -> dict:
    """Per-component beta, u*, alpha, importance factors (named by input) and u* in physical units."""
    diagnostics: dict = {"input_names": list(g.names), "beta": np.array([p.beta for p in points]),
                         "design_points_u": np.array([p.u for p in points]),
                         "alpha": np.array([p.alpha for p in points]),
                         "importance_factors": np.array([p.importance_factors for p in points]),
                         "iterations": np.array([p.iterations for p in points]),
                         "component_pf": np.array([p.failure_probability for p in points])}
    to_physical = getattr(g, "to_physical", None)
    if to_physical is not None:
        physical = to_physical(diagnostics["design_points_u"])
        diagnostics["design_points_physical"] = np.stack([physical[name] for name in g.names], axis=1)
    return diagnostics


def failed_design(g: LimitFunction, limit_state: str, method: str, points: list[DesignPoint],
                  evaluations: int) -> ProbabilityResult | None:
    """A non-converged result if any design point search failed, else None."""
    bad = [p for p in points if not p.converged]
    if not bad:
        return None
    return ProbabilityResult(limit_state, method, None, None, None, None, evaluations, converged=False,
                             message="; ".join(f"component {p.component + 1}: {p.message}" for p in bad),
                             diagnostics={"reason": "not_converged", "invalid_evaluations": g.invalid})


def form(g: LimitFunction, limit_state: str = "g", confidence: float = 0.95,
         progress: Callable[[str], None] | None = None) -> tuple[ProbabilityResult, list[DesignPoint]]:
    """FORM estimate of P(g < 0) (series system over g's components) and the design points."""
    start = g.evaluations
    try:
        points = design_points(g, progress)
    except FloatingPointError as exc:
        return ProbabilityResult(limit_state, METHOD, None, None, None, None, g.evaluations - start,
                                 confidence, False, f"FORM: {exc}", {"reason": "not_converged",
                                                                     "invalid_evaluations": g.invalid}), []
    failed = failed_design(g, limit_state, METHOD, points, g.evaluations - start)
    if failed is not None:
        return failed, points
    pf, lower, upper = series_probability(np.array([p.failure_probability for p in points]),
                                          np.array([p.beta for p in points]), np.array([p.alpha for p in points]))
    diagnostics = {**design_point_diagnostics(g, points), "ditlevsen_lower": lower, "ditlevsen_upper": upper,
                   "invalid_evaluations": g.invalid, "system_beta": float(-norm.ppf(pf)) if pf > 0 else math.inf}
    message = (f"first-order approximation, beta = {diagnostics['system_beta']:.4f}: no sampling error, "
               "no interval (model approximation error not estimated)")
    return ProbabilityResult(limit_state, METHOD, pf, None, None, None, g.evaluations - start, confidence, True,
                             message, diagnostics), points
