"""Saltelli's sampling design for first-order and total Sobol' indices.

Two independent base matrices A and B (N rows, d columns) come from one (N, 2d) matrix of points in the unit
hypercube: pseudo-random (NumPy Philox keyed by the seed) or a scrambled Sobol' sequence (`scipy.stats.qmc`). For
each factor F (one input, or a group of inputs), the block A_B^(F) is A with the columns of F taken from B. The
design is generic: a problem's `transform` maps unit points to its own inputs (uniform on [-pi, pi] for Ishigami,
x = mean + sigma Phi^-1(p) for the flap mechanism).

Row j of every block depends only on (seed, sequence, j): a prefix of the base rows is the design of a smaller N
(used by the convergence check), and the chunking of the evaluation never changes a number.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

SEQUENCES = ("random", "sobol")

#: unit points (n, d) in [0, 1) -> model inputs (n, d)
Transform = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Factor:
    """One index of the analysis: a single input (one column) or a group of inputs (closed/total group index)."""

    name: str
    columns: tuple[int, ...]

    @property
    def is_group(self) -> bool:
        return len(self.columns) > 1


def single_factors(names: Sequence[str]) -> list[Factor]:
    """One factor per input column."""
    return [Factor(name, (j,)) for j, name in enumerate(names)]


def unit_points(n: int, dimension: int, seed: int, sequence: str = "random") -> np.ndarray:
    """(n, 2 dimension) points in [0, 1): columns 0..d-1 give A, d..2d-1 give B."""
    if sequence not in SEQUENCES:
        raise ValueError(f"sequence {sequence!r}: allowed {', '.join(SEQUENCES)}")
    if sequence == "sobol":
        if n & (n - 1):
            raise ValueError(f"a Sobol' sequence needs a power of two base samples, not {n}")
        return qmc.Sobol(d=2 * dimension, scramble=True, seed=seed).random(n)
    return np.random.Generator(np.random.Philox(key=seed)).random((n, 2 * dimension))


@dataclass(frozen=True)
class SaltelliDesign:
    """The base matrices A, B (N, d) of model inputs and the factors; blocks are built per row range."""

    a: np.ndarray
    b: np.ndarray
    factors: tuple[Factor, ...]

    @property
    def base_samples(self) -> int:
        return self.a.shape[0]

    @property
    def n_blocks(self) -> int:
        """A, B and one A_B block per factor."""
        return 2 + len(self.factors)

    @property
    def evaluations(self) -> int:
        return self.base_samples * self.n_blocks

    def blocks(self, start: int, stop: int) -> np.ndarray:
        """(n_blocks, rows, d): A, B, then A_B^(F) for each factor, of base rows start .. stop - 1."""
        a, b = self.a[start:stop], self.b[start:stop]
        out = np.empty((self.n_blocks, *a.shape))
        out[0], out[1] = a, b
        for k, factor in enumerate(self.factors):
            out[2 + k] = a
            cols = list(factor.columns)
            out[2 + k][:, cols] = b[:, cols]
        return out


def saltelli_design(n: int, dimension: int, factors: Sequence[Factor], transform: Transform, seed: int,
                    sequence: str = "random") -> SaltelliDesign:
    """The design of N base samples: A and B are `transform` of the two halves of the unit points."""
    for factor in factors:
        if not factor.columns or min(factor.columns) < 0 or max(factor.columns) >= dimension:
            raise ValueError(f"factor {factor.name!r}: columns {factor.columns} outside 0..{dimension - 1}")
    points = unit_points(n, dimension, seed, sequence)
    return SaltelliDesign(transform(points[:, :dimension]), transform(points[:, dimension:]), tuple(factors))
