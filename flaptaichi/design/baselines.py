"""The two baselines the optimum is measured against, by the same optimiser with tied variables.

(a) every tolerance scaled by one common factor (the cheapest factor meeting every requirement);
(b) only the variable of largest total Sobol' index tightened (or loosened), the others at their shipped values.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flaptaichi.design.optimiser import Allocation, Tie, optimise
from flaptaichi.design.problem import Problem
from flaptaichi.model.cost_model import Design
from flaptaichi.reliability.streams import Checkpoint

STREAM_COMMON, STREAM_SINGLE = 1, 2  # random streams of the baselines (the optimum uses stream 0)


def common_factor(problem: Problem, settings: Design, *, seed: int, checkpoint: Checkpoint | None = None,
                  progress: Callable[[str], None] | None = None) -> Allocation:
    """Baseline (a): t = lambda t_shipped."""
    tie = Tie(np.log(problem.start), np.ones((len(problem.names), 1)))
    return optimise(problem, settings, seed=seed, tie=tie, stream=STREAM_COMMON, checkpoint=checkpoint,
                    progress=progress)


def largest_sobol(problem: Problem, settings: Design, *, seed: int, checkpoint: Checkpoint | None = None,
                  progress: Callable[[str], None] | None = None) -> tuple[str, np.ndarray, Allocation]:
    """Baseline (b): (its variable, the total Sobol' indices, the allocation moving that variable alone)."""
    if problem.total_sobol is None:
        raise ValueError("baseline (b) needs the problem's total Sobol' indices")
    indices = problem.total_sobol()
    j = int(np.argmax(np.nan_to_num(indices, nan=-np.inf)))
    matrix = np.zeros((len(problem.names), 1))
    matrix[j, 0] = 1.0
    tie = Tie(np.log(problem.start), matrix)
    return problem.names[j], indices, optimise(problem, settings, seed=seed, tie=tie, stream=STREAM_SINGLE,
                                               checkpoint=checkpoint, progress=progress)
