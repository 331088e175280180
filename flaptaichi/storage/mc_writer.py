"""The `flaptaichi mc` result file assembled from the run's checkpoints: per-sample datasets filled chunk by
chunk into PATH.tmp (bounded memory), the curves, the reliability attributes, then renamed to PATH.

The crash-safe protocol: while a run is going, every finished chunk is saved atomically as one `.npz` file in
`PATH.partial/` beside `run.json` (checkpoints.py; the run holds the exclusive lock `PATH.lock` throughout,
lock.py). A killed run (Ctrl-C, `kill -9`, power loss) keeps every finished chunk; `--resume` computes only the
missing ones. When all chunks exist, this writer assembles the HDF5 file and the partial directory is removed.
(HDF5 files updated in place are not crash-safe: a kill during a metadata write can make the whole file
unreadable, which is why the checkpoints are separate files.)
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from flaptaichi.model.layout import CHANNELS, STATUS
from flaptaichi.run.reduce import RunningStats
from flaptaichi.storage.errors import DiskFull, StoreError, is_disk_full
from flaptaichi.storage.files import fsync_replace
from flaptaichi.storage.h5_datasets import attach_dimensions, dataset
from flaptaichi.storage.schema import STAT_CHANNELS, STAT_UNITS


@dataclass(frozen=True)
class KeptSamples:
    """Which per-sample datasets a result file keeps (name -> unit); status is kept with the outputs."""

    inputs: dict[str, str]
    outputs: dict[str, str]


@dataclass
class ResultWriter:
    """Assembles the final HDF5 file; per-sample datasets are filled chunk by chunk."""

    path: Path
    samples: int
    kept: KeptSamples

    def __enter__(self) -> ResultWriter:
        self.tmp = self.path.with_name(self.path.name + ".tmp")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.file = h5py.File(self.tmp, "w")
        self._h5chunk = min(self.samples, 65536)
        self._pending: dict[str, list[np.ndarray]] = {}
        self._next = self._flushed = 0
        if not self.kept.outputs:
            return self
        g = self.file.create_group("samples")
        opts = {"chunks": (self._h5chunk,), "compression": "gzip", "compression_opts": 4, "shuffle": True}
        for group_name, units in (("inputs", self.kept.inputs), ("outputs", self.kept.outputs)):
            if not units:
                continue
            sub = g.create_group(group_name)
            for name, unit in units.items():
                ds = sub.create_dataset(name, shape=(self.samples,), dtype="f8", **opts)
                ds.attrs["units"] = unit
        status = g["outputs"].create_dataset("status", shape=(self.samples,), dtype="i1", **opts)
        status.attrs["codes"] = json.dumps(STATUS)
        for code_name, code in STATUS.items():
            status.attrs[f"code_{code}"] = code_name
        return self

    def write_samples(self, start: int, inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray],
                      status: np.ndarray) -> None:
        """Queue one chunk's per-sample values (chunks arrive in sample order); whole HDF5 chunks are written
        as they fill, so no compressed chunk is rewritten (memory: one HDF5 chunk of every dataset)."""
        if start != self._next:
            raise StoreError(f"samples {start}.. arrived before {self._next}..: chunks must come in order")
        paths = {**{f"samples/inputs/{n}": v for n, v in inputs.items()},
                 **{f"samples/outputs/{n}": v for n, v in outputs.items()}, "samples/outputs/status": status}
        for key, values in paths.items():
            self._pending.setdefault(key, []).append(np.asarray(values))
        self._next += len(status)
        ready = (self._next - self._flushed) // self._h5chunk * self._h5chunk
        if ready:
            self._flush(ready)

    def _flush(self, count: int) -> None:
        for key, parts in self._pending.items():
            values = np.concatenate(parts)
            self.file[key][self._flushed:self._flushed + count] = values[:count]
            self._pending[key] = [values[count:]]
        self._flushed += count

    def write_curves(self, time: np.ndarray, nominal: dict[str, np.ndarray], stats: RunningStats,
                     family: np.ndarray) -> None:
        """/time, /nominal/<channel>, /stats/<channel>/{mean,std,min,max}, /family/<channel>."""
        dataset(self.file, "time", time, "s")
        g_nom = self.file.create_group("nominal")
        for name, values in nominal.items():
            dataset(g_nom, name, values, STAT_UNITS.get(name))
        g_stats = self.file.create_group("stats")
        g_stats.attrs["count"] = stats.count
        for j, name in enumerate(STAT_CHANNELS):
            g = g_stats.create_group(name)
            for key, values in (("mean", stats.mean[:, j]), ("std", stats.std[:, j]), ("min", stats.min[:, j]),
                                ("max", stats.max[:, j])):
                dataset(g, key, values, STAT_UNITS[name])
        g_fam = self.file.create_group("family")
        for j, (name, unit) in enumerate(CHANNELS):
            dataset(g_fam, name, family[:, :, j], unit)

    def write_reliability(self, name: str, attrs: dict[str, Any]) -> None:
        """/reliability/<limit state> with the estimate's attributes (None written as '')."""
        g = self.file.require_group("reliability").create_group(name)
        for key, value in attrs.items():
            g.attrs[key] = "" if value is None else value

    def set_attrs(self, attrs: dict[str, Any]) -> None:
        for key, value in attrs.items():
            self.file.attrs[key] = value

    def _finish(self) -> None:
        if self._next > self._flushed:
            self._flush(self._next - self._flushed)
        attach_dimensions(self.file)
        self.file.close()
        fsync_replace(self.tmp, self.path)

    def __exit__(self, exc_type, exc, tb) -> None:
        error = exc
        if error is None:
            try:
                self._finish()
                return
            except BaseException as failure:  # noqa: BLE001  (re-raised below, after the clean-up)
                error = failure
        _abandon(self.file, self.tmp)
        if is_disk_full(error):
            raise DiskFull(f"no space left on the device of {str(self.path)!r}") from None
        if error is not exc:
            raise error


def _abandon(handle: h5py.File, tmp: Path) -> None:
    """Close a half-written HDF5 file whatever state it is in, and remove it."""
    try:
        handle.close()
    except Exception:  # noqa: BLE001  (the file is being thrown away)
        pass
    tmp.unlink(missing_ok=True)
