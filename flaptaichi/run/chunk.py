"""One finished chunk of a Monte Carlo run: what a worker returns, what a checkpoint `.npz` holds.

A chunk carries everything the final file needs from its samples, so the assembly never re-reads outputs to
count failures: the per-sample arrays it keeps (none, outputs, or inputs and outputs, as `--store` says), its
status counts and failure counts per limit state, and, for full-stroke runs, its per-step statistics and the
family rows it holds.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flaptaichi.run.reduce import RunningStats

STATS_KEYS = ("count", "mean", "m2", "min", "max")


@dataclass
class Chunk:
    """Samples start .. start + n - 1 of a run.

    inputs (n, n_inputs) or (0, n_inputs) when not stored; outputs (n, n_outputs) or (0, n_outputs); status (n,)
    int8 or (0,); status_counts (n_status_codes,) int64 indexed by status code; failures (n_limit_states,) int64
    in the run's limit-state order; stats None for limit-state runs; family (k, steps + 1, n_channels).
    """

    index: int
    start: int
    samples: int
    inputs: np.ndarray
    outputs: np.ndarray
    status: np.ndarray
    status_counts: np.ndarray
    failures: np.ndarray
    family: np.ndarray
    stats: RunningStats | None = None

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Flat arrays for `np.savez` (the checkpoint) and for shipping between processes."""
        arrays = {"index": np.array(self.index), "start": np.array(self.start), "samples": np.array(self.samples),
                  "inputs": self.inputs, "outputs": self.outputs, "status": self.status,
                  "status_counts": self.status_counts, "failures": self.failures, "family": self.family}
        if self.stats is not None:
            arrays.update({f"stats_{key}": value for key, value in self.stats.to_arrays().items()})
        return arrays

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> Chunk:
        """Inverse of `to_arrays` (KeyError if an array is missing)."""
        stats = None
        if "stats_count" in arrays:
            stats = RunningStats.from_arrays({key: arrays[f"stats_{key}"] for key in STATS_KEYS})
        return cls(index=int(arrays["index"]), start=int(arrays["start"]), samples=int(arrays["samples"]),
                   inputs=arrays["inputs"], outputs=arrays["outputs"], status=arrays["status"],
                   status_counts=arrays["status_counts"], failures=arrays["failures"], family=arrays["family"],
                   stats=stats)
