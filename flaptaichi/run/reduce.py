"""Mergeable reductions over samples: per-step count, mean, M2, min and max (Chan et al. pairwise merge).

The merge is associative, so chunks can be merged in any grouping; the Monte Carlo merges them in chunk order so
the statistics are the same numbers whatever order the chunks finished in.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class RunningStats:
    """Statistics over samples of arrays shaped `shape` (e.g. (steps + 1, channels))."""

    count: int
    mean: np.ndarray
    m2: np.ndarray
    min: np.ndarray
    max: np.ndarray

    @classmethod
    def empty(cls, shape: tuple[int, ...]) -> RunningStats:
        return cls(0, np.zeros(shape), np.zeros(shape), np.full(shape, np.inf), np.full(shape, -np.inf))

    @classmethod
    def of(cls, values: np.ndarray) -> RunningStats:
        """Statistics of values (samples along axis 0)."""
        if len(values) == 0:
            return cls.empty(values.shape[1:])
        mean = values.mean(axis=0)
        deviation = values - mean
        np.square(deviation, out=deviation)
        return cls(len(values), mean, deviation.sum(axis=0), values.min(axis=0), values.max(axis=0))

    def join(self, other: RunningStats) -> RunningStats:
        """Statistics of the same samples with other's quantities appended along the last axis."""
        if self.count != other.count:
            raise ValueError(f"join: counts differ ({self.count} vs {other.count})")
        return RunningStats(self.count, *(np.concatenate([a, b], axis=-1) for a, b in
                                          ((self.mean, other.mean), (self.m2, other.m2), (self.min, other.min),
                                           (self.max, other.max))))

    def merge(self, other: RunningStats) -> RunningStats:
        """The statistics of both sample sets together."""
        if other.count == 0:
            return self
        if self.count == 0:
            return other
        n = self.count + other.count
        delta = other.mean - self.mean
        return RunningStats(n, self.mean + delta * (other.count / n),
                            self.m2 + other.m2 + delta**2 * (self.count * other.count / n),
                            np.minimum(self.min, other.min), np.maximum(self.max, other.max))

    @property
    def std(self) -> np.ndarray:
        """Sample standard deviation (ddof = 1); NaN below two samples."""
        if self.count < 2:
            return np.full_like(self.mean, np.nan)
        return np.sqrt(self.m2 / (self.count - 1))

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {"count": np.array(self.count), "mean": self.mean, "m2": self.m2, "min": self.min, "max": self.max}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> RunningStats:
        return cls(int(arrays["count"]), arrays["mean"], arrays["m2"], arrays["min"], arrays["max"])
