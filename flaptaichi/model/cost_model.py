"""The [design] section: which tolerances are design variables and what each costs (tolerance-cost laws).

Two classic laws of Chase & Greenwood (1988), per design variable with tolerance t (the half-width of the
config's `tolerance`, in the input's unit; sigma = t / 3):

- "reciprocal": c(t) = a + b / t^k            (machined features; k = 1 is the classic reciprocal law)
- "exponential": c(t) = a + b exp(-m t)       (fits and bores; m in 1/unit of t)

`exponent` is k for the reciprocal law and m for the exponential one. Costs are in relative units (docs/model.md,
"Design"). The design variable "clearance" is the one clearance tolerance of every hinge in clearance.hinges;
its law prices all of them together. This module only describes and validates; the optimiser is design/.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LAWS = ("reciprocal", "exponential")
CLEARANCE = "clearance"  # the design variable of the hinge clearance
#: inputs that can be design variables: the mechanism's random entries and the hinge clearance
DESIGNABLE = ("l1", "l2", "l3", "l4", "l5", "w1", "w2", "w3", "alpha_deg", "aero_load", CLEARANCE)


@dataclass(frozen=True)
class CostLaw:
    """c(t) for one design variable (relative cost units), with the bounds lower <= t <= upper (unit of t)."""

    law: str
    a: float
    b: float
    exponent: float
    lower: float
    upper: float

    def cost(self, t: np.ndarray | float) -> np.ndarray:
        """c(t)."""
        t = np.asarray(t, dtype=float)
        if self.law == "reciprocal":
            return self.a + self.b / t**self.exponent
        return self.a + self.b * np.exp(-self.exponent * t)

    def d_cost_d_log_t(self, t: np.ndarray | float) -> np.ndarray:
        """dc / d ln t = t dc/dt."""
        t = np.asarray(t, dtype=float)
        if self.law == "reciprocal":
            return -self.exponent * self.b / t**self.exponent
        return -self.exponent * t * self.b * np.exp(-self.exponent * t)


@dataclass(frozen=True)
class Design:
    """The [design] section: design variables, cost laws and the optimiser's statistical settings."""

    variables: tuple[str, ...]
    cost: dict[str, CostLaw]
    confidence: float             # one-sided level at which each requirement must hold at the optimum
    samples: int                  # importance samples per requirement and re-centring
    ess_fraction: float           # re-centre when the failures' effective sample size falls below this fraction
    max_step: float               # largest factor on a tolerance between two re-centrings (< sqrt(2))
    verify_cov: float             # c.o.v. the independent verification must reach
    verify_max_evaluations: int   # its budget per requirement


def check_cost_law(key: str, law: CostLaw) -> str | None:
    """A problem with one law's bounds (None if usable): one line naming the field, the values and what is allowed."""
    if not law.lower < law.upper:
        return f"{key}: lower = {law.lower!r}, upper = {law.upper!r}: need lower < upper"
    return None
