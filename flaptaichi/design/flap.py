"""The flap mechanism as a tolerance-allocation problem: its design variables, requirements and Sobol' ranking.

A design variable is a mechanism input's `tolerance` (l1 ... aero_load) or "clearance", the one tolerance of the
hinge clearance offsets (ex_h, ey_h of every hinge). Tolerances enter the model only through sigma = t / 3.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flaptaichi.design.problem import Problem
from flaptaichi.design.requirements import Requirement
from flaptaichi.model.config import Config, Distribution, to_toml
from flaptaichi.model.cost_model import CLEARANCE
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.model.sampling import input_space
from flaptaichi.reliability.model import FlapLimitFunction, LimitFunction
from flaptaichi.reliability.split import MIN_ROWS, split_calls
from flaptaichi.run.units import IN_PROCESS, Executor
from flaptaichi.sensitivity.design import Factor, saltelli_design
from flaptaichi.sensitivity.model import flap_model, standard_normal
from flaptaichi.sensitivity.sobol import sobol_indices
from flaptaichi.studies.life_limit import LifeLimitFunction

SOBOL_BASE_SAMPLES = 512   # base samples of baseline (b)'s Sobol' ranking (a ranking, not a reported index)


def shipped_tolerances(config: Config, names: Sequence[str]) -> np.ndarray:
    """The configuration's tolerances of the design variables (unit of each input)."""
    return np.array([config.clearance.tolerance if n == CLEARANCE else getattr(config.mechanism, n).tolerance
                     for n in names])


def with_tolerances(config: Config, names: Sequence[str], t: np.ndarray) -> Config:
    """`config` with the design variables' tolerances replaced by t."""
    mechanism, clearance = config.mechanism, config.clearance
    for name, value in zip(names, t, strict=True):
        if name == CLEARANCE:
            clearance = dataclasses.replace(clearance, tolerance=float(value))
        else:
            dist = getattr(mechanism, name)
            mechanism = dataclasses.replace(mechanism, **{name: Distribution(dist.nominal, float(value))})
    changed = dataclasses.replace(config, mechanism=mechanism, clearance=clearance)
    return dataclasses.replace(changed, toml_text=to_toml(changed))


def owner_of(input_name: str, names: Sequence[str]) -> int:
    """The design variable of one sampled input (-1: none)."""
    if input_name in names:
        return list(names).index(input_name)
    if input_name[:3] in ("ex_", "ey_") and CLEARANCE in names:
        return list(names).index(CLEARANCE)
    return -1


def conditions_of(config: Config, requirement: Requirement) -> Config:
    """The config at the requirement's friction and wear."""
    return config.with_values(mu=requirement.mu, wear=requirement.wear)


@dataclass
class FlapRequirement:
    """A requirement on the flap model: one stroke (FlapLimitFunction) or after `flights` (LifeLimitFunction);
    its model calls of at least 2 `min_rows` points are split over `executor` (reliability.split: bit-identical)."""

    requirement: Requirement
    config: Config
    names: tuple[str, ...]
    executor: Executor = IN_PROCESS
    min_rows: int = MIN_ROWS

    @property
    def label(self) -> str:
        return self.requirement.label

    @property
    def target_pf(self) -> float:
        return self.requirement.target_pf

    def limit_function(self, t: np.ndarray) -> LimitFunction:
        config = with_tolerances(conditions_of(self.config, self.requirement), self.names, t)
        if self.requirement.flights:
            g: LimitFunction = LifeLimitFunction(config, self.requirement.limit, self.requirement.flights)
        else:
            g = FlapLimitFunction(config, self.requirement.limit)
        return split_calls(g, self.executor, self.min_rows)

    def owners(self, g: LimitFunction) -> np.ndarray:
        return np.array([owner_of(name, self.names) for name in g.names])

    def with_target(self, target_pf: float) -> FlapRequirement:
        return dataclasses.replace(self, requirement=self.requirement.with_target(target_pf))


def total_sobol(config: Config, requirement: Requirement, names: Sequence[str], seed: int) -> np.ndarray:
    """Total Sobol' index per design variable of the requirement's limit-state output at its friction and wear
    (unworn for a life requirement), the clearance as the group of all its offsets (Jansen estimator)."""
    cfg = conditions_of(config, requirement)
    inputs = list(input_space(cfg).names)
    factors = [Factor(n, tuple(j for j, i in enumerate(inputs) if owner_of(i, names) == v))
               for v, n in enumerate(names)]
    design = saltelli_design(SOBOL_BASE_SAMPLES, len(inputs), [f for f in factors if f.columns], standard_normal,
                             seed)
    output = LIMIT_STATES[requirement.limit].output
    result = sobol_indices(design, flap_model(cfg, [output]), [output], seed, resamples=10)
    by_name = dict(zip(result.factors, result.total[:, 0], strict=True))
    return np.array([by_name.get(n, 0.0) for n in names])


def flap_problem(config: Config, requirements: Sequence[Requirement], seed: int = 0, *,
                 executor: Executor = IN_PROCESS, min_rows: int = MIN_ROWS) -> Problem:
    """The allocation problem of config.design's variables under `requirements` (Sobol' ranking of the first);
    large model calls split over `executor` (a --scheduler), the numbers those of this process."""
    names = config.design.variables
    laws = tuple(config.design.cost[n] for n in names)
    models = tuple(FlapRequirement(r, config, names, executor, min_rows) for r in requirements)
    return Problem(names, shipped_tolerances(config, names), laws, models,
                   total_sobol=lambda: total_sobol(config, requirements[0], names, seed))
