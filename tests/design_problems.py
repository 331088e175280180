"""Analytic tolerance-allocation problems with known optima (Lagrange), for tests/test_design*.py."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import norm

from flaptaichi.design.problem import Problem
from flaptaichi.model.cost_model import CostLaw
from flaptaichi.reliability.model import AnalyticLimitFunction


@dataclass
class LinearRequirement:
    """g(x) = b0 - sum c_i x_i, x_i ~ N(0, (t_i / 3)^2): P_f = Phi(-3 b0 / sqrt(sum c_i^2 t_i^2))."""

    label: str
    target_pf: float
    c: np.ndarray
    b0: float

    def limit_function(self, t: np.ndarray) -> AnalyticLimitFunction:
        scale = self.c * np.asarray(t) / 3.0
        return AnalyticLimitFunction(len(self.c), lambda u: self.b0 - u @ scale)

    def owners(self, g: AnalyticLimitFunction) -> np.ndarray:
        return np.arange(len(self.c))

    def with_target(self, target_pf: float) -> LinearRequirement:
        return LinearRequirement(self.label, target_pf, self.c, self.b0)

    def exact_pf(self, t: np.ndarray) -> float:
        return float(norm.sf(3.0 * self.b0 / np.linalg.norm(self.c * t)))


def linear_problem(target_pf: float = 1e-6, k: float = 1.0) -> tuple[Problem, np.ndarray]:
    """Four inputs, reciprocal-power costs b_i / t^k: (problem, the Lagrange optimum t*)."""
    c = np.array([1.0, 2.0, 0.5, 1.5])
    b = np.array([1.0, 0.5, 2.0, 1.0])
    b0 = 1.0
    beta = -norm.ppf(target_pf)
    radius = 3.0 * b0 / beta                      # sum (c_i t_i)^2 <= radius^2 at the target
    # Lagrange: k b_i / t_i^(k+1) = 2 lam c_i^2 t_i  ->  (c_i t_i) proportional to (b_i c_i^k)^(1 / (k + 2))
    tau = (b * c**k) ** (1.0 / (k + 2.0))
    optimum = radius * tau / np.linalg.norm(tau) / c
    laws = tuple(CostLaw("reciprocal", 0.0, float(bi), k, 0.01 * o, 100.0 * o)
                 for bi, o in zip(b, optimum, strict=True))
    requirement = LinearRequirement("linear pf", target_pf, c, b0)
    start = 2.0 * optimum                         # the "shipped" tolerances: too loose
    return Problem(("x1", "x2", "x3", "x4"), start, laws, (requirement,)), optimum
