"""The life-study file (`flaptaichi life`): R(n) per limit state and the mean wear, over the flight counts.

Layout (attrs `format = FORMAT`): `/flights` (a dimension scale, flights), `/reliability/<limit state>/
{reliability, ci_low, ci_high, failures, samples, unsimulated}` (failures and samples as limits.unsimulated counts
them), `/wear/<name>` (mean depths, m: `hinge_<h>`, `track`, `projected`); root attributes: the configuration
(TOML), seed, samples, model, method, block, evaluations, provenance. Written to PATH.tmp and renamed, so a finished
file is never half-written.
"""
from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from flaptaichi.storage import checkpoints, provenance
from flaptaichi.storage.formats import LIFE_RELIABILITY_UNITS
from flaptaichi.storage.outputs import data_bytes, h5_output
from flaptaichi.storage.store import FORMAT_VERSION, StoreError, open_h5

FORMAT = "flaptaichi-life"


def write_life(path: str | Path, attrs: dict[str, Any], flights: np.ndarray,
               reliability: dict[str, dict[str, np.ndarray]], wear: dict[str, np.ndarray],
               rare: dict[str, dict[str, np.ndarray]] | None = None) -> Path:
    """Write a life file; `reliability` (crude) and `rare` (a rare-event method's estimates: failure_probability,
    pf_lower, pf_upper, coefficient_of_variation, evaluations, converged) are limit state -> column ->
    (n_flights,), `wear` name -> (n_flights,) m."""
    path = Path(path)
    with h5_output(path, data_bytes(flights, reliability, wear, rare or {})) as tmp:
        with h5py.File(tmp, "w") as f:
            scale = f.create_dataset("flights", data=np.asarray(flights, dtype=np.int64))
            scale.attrs["units"] = "flights"
            scale.make_scale("flights")
            for name, columns in reliability.items():
                group = f.create_group(f"reliability/{name}")
                for column, values in columns.items():
                    ds = group.create_dataset(column, data=np.asarray(values))
                    ds.attrs["units"] = LIFE_RELIABILITY_UNITS[column]
                    ds.dims[0].attach_scale(scale)
            for name, columns in (rare or {}).items():
                group = f.create_group(f"rare/{name}")
                for column, values in columns.items():
                    group.create_dataset(column, data=np.asarray(values)).dims[0].attach_scale(scale)
            for name, values in wear.items():
                ds = f.create_dataset(f"wear/{name}", data=np.asarray(values, dtype=float))
                ds.attrs["units"] = "m"
                ds.dims[0].attach_scale(scale)
            for key, value in {"format": FORMAT, "format_version": FORMAT_VERSION, "created": provenance.created(),
                               "git_commit": provenance.git_commit(), **provenance.versions(), **attrs}.items():
                f.attrs[key] = value
    return path


def read_life(path: str | Path) -> tuple[dict[str, Any], np.ndarray, dict[str, dict[str, np.ndarray]],
                                         dict[str, np.ndarray], dict[str, dict[str, np.ndarray]]]:
    """(attrs, flights, reliability, wear, rare) of a life file, as write_life took them ({} without rare)."""
    with open_h5(path, FORMAT) as f:
        try:
            reliability = {name: {c: g[c][()] for c in g} for name, g in f["reliability"].items()}
            rare = {name: {c: g[c][()] for c in g} for name, g in f["rare"].items()} if "rare" in f else {}
            return dict(f.attrs), f["flights"][()], reliability, {n: f["wear"][n][()] for n in f["wear"]}, rare
        except KeyError as exc:
            raise StoreError(f"file {str(path)!r}: incomplete flaptaichi life file ({exc})") from None


RARE_STATE = 10**6   # checkpoint file indices of the rare-event estimates: state 2k, finished result 2k + 1
CHECKPOINT_INTERVAL_S = 2.0


class EstimateCheckpoint:
    """The state of rare-event estimate k of a life run in PATH.partial/ (reliability.streams.Checkpoint),
    written at most every CHECKPOINT_INTERVAL_S; `flush` writes a pending state (on Ctrl-C)."""

    def __init__(self, path: Path, k: int) -> None:
        self.path, self.index = Path(path), RARE_STATE + 2 * k
        self.written, self.pending = -math.inf, None

    def load(self) -> dict[str, np.ndarray] | None:
        return checkpoints.load_chunk(self.path, self.index)

    def save(self, arrays: dict[str, np.ndarray]) -> None:
        self.pending = arrays
        if time.monotonic() - self.written >= CHECKPOINT_INTERVAL_S:
            self.flush()

    def flush(self) -> None:
        if self.pending is not None:
            checkpoints.save_chunk(self.path, self.index, self.pending)
            self.pending, self.written = None, time.monotonic()

    def finished(self) -> dict[str, np.ndarray] | None:
        """The finished estimate's numbers, if this run already has them."""
        return checkpoints.load_chunk(self.path, self.index + 1)

    def finish(self, arrays: dict[str, np.ndarray]) -> None:
        checkpoints.save_chunk(self.path, self.index + 1, arrays)
