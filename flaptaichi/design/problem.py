"""A tolerance-allocation problem: design variables with cost laws and bounds, and requirements on limit functions.

A `RequirementModel` gives the batched limit function of u at any tolerances t (u standardised at t) and, for
each of its inputs, the design variable whose tolerance scales that input's sigma. The flap (design/flap.py) and
the analytic test problems implement it; the optimiser sees nothing else, so every model evaluation goes through
`LimitFunction.__call__` (the batched seam).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from flaptaichi.model.cost_model import CostLaw
from flaptaichi.reliability.model import LimitFunction


class RequirementModel(Protocol):
    """One requirement P_f(t) <= target_pf."""

    label: str
    target_pf: float

    def limit_function(self, t: np.ndarray) -> LimitFunction:
        """The limit function at tolerances t (its u standardised with the sigmas of t)."""
        ...

    def owners(self, g: LimitFunction) -> np.ndarray:
        """(d,) design-variable index of each of g's inputs, -1 where it is not a design variable."""
        ...

    def with_target(self, target_pf: float) -> RequirementModel:
        """The same requirement at another level (the trade-off front)."""
        ...


@dataclass(frozen=True)
class Problem:
    """Minimise sum_v cost_v(t_v) over lower <= t <= upper subject to every requirement."""

    names: tuple[str, ...]
    start: np.ndarray                 # the shipped tolerances (unit of each input)
    laws: tuple[CostLaw, ...]
    requirements: tuple[RequirementModel, ...]
    total_sobol: Callable[[], np.ndarray] | None = None  # per variable, for baseline (b)

    @property
    def lower(self) -> np.ndarray:
        return np.array([law.lower for law in self.laws])

    @property
    def upper(self) -> np.ndarray:
        return np.array([law.upper for law in self.laws])

    def cost(self, t: np.ndarray) -> float:
        """Total cost (relative units)."""
        return float(sum(law.cost(x) for law, x in zip(self.laws, t, strict=True)))

    def costs(self, t: np.ndarray) -> np.ndarray:
        """Cost per variable."""
        return np.array([float(law.cost(x)) for law, x in zip(self.laws, t, strict=True)])

    def d_cost(self, t: np.ndarray) -> np.ndarray:
        """d cost / d ln t per variable."""
        return np.array([float(law.d_cost_d_log_t(x)) for law, x in zip(self.laws, t, strict=True)])

    def with_requirements(self, requirements: Sequence[RequirementModel]) -> Problem:
        return Problem(self.names, self.start, self.laws, tuple(requirements), self.total_sobol)
