"""First-order and total Sobol' indices from a Saltelli design: estimators, bootstrap intervals, convergence.

Estimators (over the base rows j, with f centred by the mean of every evaluation, V = Var[f(A), f(B)]):

- first order, Saltelli et al. (2010): S_F = mean_j f(B)_j (f(A_B^F)_j - f(A)_j) / V. Of the estimators that
  use only A, B and A_B^F it has the smallest error in Saltelli 2010's comparison (Table 2 there), and it needs
  no B_A blocks, so one design gives both indices with N (2 + factors) evaluations.
- total, Jansen (1999): ST_F = mean_j (f(A)_j - f(A_B^F)_j)^2 / (2 V). Non-negative by construction, and the
  estimator Saltelli 2010 recommends for the total index (smaller error than Homma-Saltelli / Sobol' 2007).

For a group F the same formulas give the closed first-order index of the group and its total index. The model
is any batched function of an (n, d) array of inputs returning (n, k) outputs (NaN where a point did not
evaluate); each call of `evaluate` sends all blocks of a chunk of base rows in one call. A base row with any
non-finite output in any block is dropped from every block (so the estimators stay paired), and counted.
Bootstrap intervals resample the valid base rows with replacement (generator keyed by the seed, percentile
intervals); the convergence check repeats the estimate on the first N/8, N/4, N/2 and N base rows.
"""
from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from flaptaichi.sensitivity.design import SaltelliDesign

#: (n, d) inputs -> (n, k) outputs, NaN where a point did not evaluate
Model = Callable[[np.ndarray], np.ndarray]

#: base-sample fractions of the convergence check
CONVERGENCE_FRACTIONS = (1 / 8, 1 / 4, 1 / 2, 1.0)
#: an index is stable when |index(N) - index(N/2)| is at most this many bootstrap half-widths at N: the N/2 rows
#: are a prefix of the N rows, so Var(S_N - S_N/2) = Var(S_N/2) - Var(S_N) ~ Var(S_N) and one half-width
#: (1.96 standard deviations) is a two-sided 5 % test of "no drift over the last doubling"
STABLE_HALF_WIDTHS = 1.0
#: indices below this (at N and N/2) are not checked: their movement changes no ranking that matters
STABLE_MIN_INDEX = 0.05
#: bootstrap stream of the seed (the design uses Philox counter 0)
BOOTSTRAP_COUNTER = (0, 0, 1, 0)


def evaluate(design: SaltelliDesign, model: Model, chunk: int, progress: Callable[[int], None] | None = None,
             rows: tuple[int, int] | None = None) -> np.ndarray:
    """f of every block: (n_blocks, rows, k) for base rows `rows` (default all); one model call per `chunk` base
    rows (all blocks of those rows)."""
    first, last = rows or (0, design.base_samples)
    parts = []
    for start in range(first, last, chunk):
        stop = min(start + chunk, last)
        x = design.blocks(start, stop)
        y = np.asarray(model(x.reshape(-1, x.shape[-1])), dtype=float)
        parts.append(y.reshape(design.n_blocks, stop - start, -1))
        if progress:
            progress(design.n_blocks * (stop - start))
    return np.concatenate(parts, axis=1)


def valid_rows(y: np.ndarray) -> np.ndarray:
    """Base rows whose outputs are finite in every block: (N,) bool."""
    return np.all(np.isfinite(y), axis=(0, 2))


def indices(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(first (m, k), total (m, k), variance (k,)) of f values y (2 + m, n, k), all finite. NaN where V = 0."""
    yc = y - y.mean(axis=(0, 1))
    a, b, ab = yc[0], yc[1], yc[2:]
    variance = np.var(np.concatenate([a, b]), axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(variance > 0.0, 1.0 / variance, np.nan)
        first = np.mean(b * (ab - a), axis=1) * scale
        total = 0.5 * np.mean((a - ab) ** 2, axis=1) * scale
    return first, total, variance


def bootstrap(y: np.ndarray, resamples: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Bootstrap replicates (resamples, m, k) of the first and total indices, resampling base rows of y."""
    n = y.shape[1]
    gen = np.random.Generator(np.random.Philox(key=seed, counter=list(BOOTSTRAP_COUNTER)))
    first = np.empty((resamples, y.shape[0] - 2, y.shape[2]))
    total = np.empty_like(first)
    for r in range(resamples):
        first[r], total[r], _ = indices(y[:, gen.integers(0, n, n)])
    return first, total


@dataclass(frozen=True)
class SobolIndices:
    """Indices of m factors for k outputs, with bootstrap percentile intervals at `confidence`.

    Arrays are (m, k); `convergence_*` are (levels, m, k) at base sizes `convergence_samples` (prefixes).
    `stable` (k,): no index >= STABLE_MIN_INDEX moved by more than STABLE_HALF_WIDTHS of its half-widths between
    N/2 and N.
    """

    factors: tuple[str, ...]
    groups: tuple[bool, ...]
    outputs: tuple[str, ...]
    first: np.ndarray
    first_low: np.ndarray
    first_high: np.ndarray
    total: np.ndarray
    total_low: np.ndarray
    total_high: np.ndarray
    mean: np.ndarray
    variance: np.ndarray
    base_samples: int
    valid_rows: int
    evaluations: int
    bootstrap: int
    confidence: float
    convergence_samples: np.ndarray
    convergence_first: np.ndarray
    convergence_total: np.ndarray
    stable: np.ndarray

    @property
    def dropped_rows(self) -> int:
        return self.base_samples - self.valid_rows

    def half_widths(self) -> tuple[np.ndarray, np.ndarray]:
        """Half the interval widths of the first and total indices, (m, k) each."""
        return (self.first_high - self.first_low) / 2, (self.total_high - self.total_low) / 2

    def ranking(self, output: int = 0) -> list[int]:
        """Factor positions by decreasing total index of output `output` (NaN last)."""
        total = np.nan_to_num(self.total[:, output], nan=-np.inf)
        return sorted(range(len(self.factors)), key=lambda i: -total[i])


def convergence(y: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices on the first N/8, N/4, N/2, N base rows (valid rows only): sizes, first, total (levels, m, k)."""
    n = y.shape[1]
    sizes = np.array(sorted({max(2, int(round(f * n))) for f in CONVERGENCE_FRACTIONS}))
    firsts, totals = [], []
    for size in sizes:
        keep = ok[:size]
        first, total, _ = indices(y[:, :size][:, keep])
        firsts.append(first)
        totals.append(total)
    return sizes, np.array(firsts), np.array(totals)


def stable_indices(path: np.ndarray, half_width: np.ndarray) -> np.ndarray:
    """(m, k) bool: the index did not move by more than STABLE_HALF_WIDTHS half-widths over the last doubling,
    or is below STABLE_MIN_INDEX at N and N/2. `path` (levels, m, k): the index on the prefixes."""
    if len(path) < 2:
        return np.ones(path.shape[1:], dtype=bool)
    last, before = path[-1], path[-2]
    small = (np.abs(last) < STABLE_MIN_INDEX) & (np.abs(before) < STABLE_MIN_INDEX)
    with np.errstate(invalid="ignore"):
        return small | (np.abs(last - before) <= STABLE_HALF_WIDTHS * half_width)


def analyse(y: np.ndarray, factors: Sequence[str], groups: Sequence[bool], outputs: Sequence[str], seed: int,
            resamples: int = 500, confidence: float = 0.95) -> SobolIndices:
    """Indices, bootstrap intervals and the convergence check from the block values y (2 + m, N, k)."""
    if y.ndim != 3 or y.shape[0] != len(factors) + 2 or y.shape[2] != len(outputs):
        raise ValueError(f"block values of shape {y.shape}: expected (2 + {len(factors)}, N, {len(outputs)})")
    ok = valid_rows(y)
    if np.count_nonzero(ok) < 2:
        raise ValueError(f"only {np.count_nonzero(ok)} of {y.shape[1]} base rows evaluated in every block")
    good = y[:, ok]
    first, total, variance = indices(good)
    boot_first, boot_total = bootstrap(good, resamples, seed)
    tail = 100 * (1 - confidence) / 2
    with warnings.catch_warnings():  # an output of zero variance has only NaN replicates
        warnings.simplefilter("ignore", RuntimeWarning)
        low_high = [np.nanpercentile(b, [tail, 100 - tail], axis=0) for b in (boot_first, boot_total)]
    sizes, conv_first, conv_total = convergence(y, ok)
    half = [(hi - lo) / 2 for lo, hi in low_high]
    checks = [stable_indices(c, h) for c, h in ((conv_first, half[0]), (conv_total, half[1]))]
    stable = np.all(checks[0] & checks[1], axis=0)
    return SobolIndices(
        factors=tuple(factors), groups=tuple(groups), outputs=tuple(outputs), first=first,
        first_low=low_high[0][0], first_high=low_high[0][1], total=total, total_low=low_high[1][0],
        total_high=low_high[1][1], mean=good.mean(axis=(0, 1)), variance=variance, base_samples=y.shape[1],
        valid_rows=int(np.count_nonzero(ok)), evaluations=y.shape[0] * y.shape[1], bootstrap=resamples,
        confidence=confidence, convergence_samples=sizes, convergence_first=conv_first,
        convergence_total=conv_total, stable=stable & np.isfinite(variance) & (variance > 0))


def sobol_indices(design: SaltelliDesign, model: Model, outputs: Sequence[str], seed: int, *, chunk: int = 256,
                  resamples: int = 500, confidence: float = 0.95,
                  progress: Callable[[int], None] | None = None) -> SobolIndices:
    """Evaluate the design with the batched `model` and analyse it (the generic entry point)."""
    y = evaluate(design, model, chunk, progress)
    return analyse(y, [f.name for f in design.factors], [f.is_group for f in design.factors], outputs, seed,
                   resamples, confidence)
