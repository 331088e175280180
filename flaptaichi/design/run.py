"""A whole design study: the optimum, its verification, the two baselines and the trade-off front."""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from flaptaichi.design.baselines import common_factor, largest_sobol
from flaptaichi.design.optimiser import Allocation, optimise
from flaptaichi.design.problem import Problem
from flaptaichi.design.verify import Verification, verify
from flaptaichi.model.cost_model import Design
from flaptaichi.reliability.streams import Checkpoint

FRONT_STREAM = 8  # streams of the trade-off levels: FRONT_STREAM + level index (after the baselines')


@dataclass(frozen=True)
class FrontPoint:
    """The optimum with the first requirement at another level: cost, whether it converged and verified."""

    target_pf: float
    allocation: Allocation


@dataclass(frozen=True)
class DesignStudy:
    optimum: Allocation
    verification: tuple[Verification, ...]
    common: Allocation
    single_name: str
    sobol_total: np.ndarray
    single: Allocation
    front: tuple[FrontPoint, ...]

    @property
    def verified(self) -> bool:
        """Converged and every requirement passed its independent verification."""
        return self.optimum.converged and all(v.passed for v in self.verification)


def run_study(problem: Problem, settings: Design, *, seed: int, front_levels: Sequence[float] = (),
              confidence: float = 0.95, checkpoint: Callable[[int], Checkpoint] | None = None,
              progress: Callable[[str], None] | None = None) -> DesignStudy:
    """Optimum (stage 0), verification, baselines (a) and (b), then one optimum per front level (stages 3...);
    `checkpoint(stage)` keeps each optimisation's outer iterations for --resume."""
    def stage(i: int) -> Checkpoint | None:
        return checkpoint(i) if checkpoint else None

    optimum = optimise(problem, settings, seed=seed, checkpoint=stage(0), progress=progress)
    checks = verify(problem, optimum.tolerances, seed=seed, target_cov=settings.verify_cov,
                    max_evaluations=settings.verify_max_evaluations, confidence=confidence)
    if progress:
        progress("design: verification: " + "; ".join(f"{v.label}: {v.verdict}" for v in checks))
    common = common_factor(problem, settings, seed=seed, checkpoint=stage(1), progress=progress)
    name, indices, single = largest_sobol(problem, settings, seed=seed, checkpoint=stage(2), progress=progress)
    front = []
    for i, level in enumerate(front_levels):
        first = problem.requirements[0]
        moved = problem.with_requirements([first.with_target(level), *problem.requirements[1:]])
        front.append(FrontPoint(level, optimise(moved, settings, seed=seed, stream=FRONT_STREAM + i,
                                                checkpoint=stage(3 + i), progress=progress)))
    return DesignStudy(optimum, tuple(checks), common, name, indices, single, tuple(front))
