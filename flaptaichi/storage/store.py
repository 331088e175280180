"""The only module that writes or reads result files.

While a run is going, every finished chunk is saved atomically (write to a temporary name, then rename) as one
`.npz` file in the directory `PATH.partial/`, beside `run.json` describing the run (checkpoints.py; the run
holds the exclusive lock `PATH.lock` throughout, lock.py). A killed run (Ctrl-C,
`kill -9`, power loss) keeps every finished chunk; `--resume` computes only the missing ones. When all chunks
exist, the HDF5 file is assembled chunk by chunk (bounded memory) into `PATH.tmp`, renamed to PATH, and the
partial directory is removed. (HDF5 files updated in place are not crash-safe: a kill during a metadata write can
make the whole file unreadable, which is why the checkpoints are separate files.) The HDF5 layout is documented
in docs/reference/files.md.
"""
from __future__ import annotations

import functools
import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from flaptaichi.display import printable, shown, shown_path
from flaptaichi.model.config import Config, ConfigError, config_from_toml
from flaptaichi.model.layout import CHANNELS, STATE_UNITS, STATUS, UNKNOWN_UNITS
from flaptaichi.run.reduce import RunningStats
from flaptaichi.storage import formats
from flaptaichi.storage.checkpoints import (  # noqa: F401  (re-exported: the store is the one entry point)
    checkpoint_bytes,
    discard,
    discard_checkpoint,
    done_chunks,
    iter_chunks,
    load_chunk,
    partial_dir,
    read_checkpoint_meta,
    save_chunk,
    start_checkpoint,
)
from flaptaichi.storage.errors import DiskFull, StoreError, is_disk_full  # noqa: F401  (re-exported)
from flaptaichi.storage.files import (  # noqa: F401  (require_space re-exported)
    atomic_file,
    atomic_write_text,
    check_input_file,
    fsync_replace,
    require_space,
)
from flaptaichi.storage.schema import (
    STAT_CHANNELS,
    check_sweep_point,
    read_dataset,
)

FORMAT = "flaptaichi-mc"
SWEEP_FORMAT = "flaptaichi-sweep"
FORMAT_VERSION = 1
CHANNEL_UNITS = dict(CHANNELS)
STAT_UNITS = {**CHANNEL_UNITS, "deflection_error_deg": "deg"}
NETCDF_DIMENSION_ONLY = "This is a netCDF dimension but not a netCDF variable. {size:10d}"


# ------------------------------------------------------------------------------------------------ HDF5 writing
def _dataset(group: h5py.Group, name: str, data: np.ndarray, unit: str | None = None, **attrs: Any) -> h5py.Dataset:
    data = np.asarray(data)
    kwargs: dict[str, Any] = {}
    if data.ndim >= 1 and data.size >= 64:
        kwargs = {"chunks": True, "compression": "gzip", "compression_opts": 4, "shuffle": True}
    ds = group.create_dataset(name, data=data, **kwargs)
    if unit is not None:
        ds.attrs["units"] = unit
    for key, value in attrs.items():
        ds.attrs[key] = value
    return ds


def _dimension(group: h5py.Group, name: str, size: int) -> h5py.Dataset:
    """A dimension without coordinate values, as netCDF-4 writes one (no storage is allocated for it)."""
    ds = group.create_dataset(name, shape=(size,), dtype="f4", chunks=(min(size, 65536),) if size else None)
    ds.make_scale(NETCDF_DIMENSION_ONLY.format(size=size))
    return ds


def _datasets(group: h5py.Group) -> Iterator[h5py.Dataset]:
    for item in group.values():
        if isinstance(item, h5py.Group):
            yield from _datasets(item)
        else:
            yield item


def _attach(ds: h5py.Dataset, *scales: h5py.Dataset) -> None:
    """Attach one scale per axis (a copy from another file carries a stale DIMENSION_LIST: dropped first)."""
    ds.attrs.pop("DIMENSION_LIST", None)
    for axis, scale in enumerate(scales):
        ds.dims[axis].attach_scale(scale)


def attach_dimensions(root: h5py.Group) -> None:
    """Give every axis of every dataset under `root` a named dimension scale, so that xarray (h5netcdf engine)
    opens each group: `time` (its values, s) for the curves, `member` for the family's rows and `sample` for
    the per-sample datasets. Idempotent in effect on groups copied from another result file."""
    if "time" in root:
        time = root["time"]
        time.attrs.pop("REFERENCE_LIST", None)
        time.make_scale("time")
        for group_name in ("nominal", "stats"):
            for ds in _datasets(root[group_name]) if group_name in root else ():
                _attach(ds, time)
        if "family" in root:
            family = [ds for ds in root["family"].values() if ds.ndim == 2]
            member = _dimension(root["family"], "member", family[0].shape[0] if family else 0)
            for ds in family:
                _attach(ds, member, time)
    if "samples" in root:
        per_sample = [ds for ds in _datasets(root["samples"]) if ds.name.rsplit("/", 1)[-1] != "sample"]
        if per_sample:
            sample = root["samples"].get("sample") or _dimension(root["samples"], "sample", per_sample[0].shape[0])
            for ds in per_sample:
                _attach(ds, sample)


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
        _dataset(self.file, "time", time, "s")
        g_nom = self.file.create_group("nominal")
        for name, values in nominal.items():
            _dataset(g_nom, name, values, STAT_UNITS.get(name))
        g_stats = self.file.create_group("stats")
        g_stats.attrs["count"] = stats.count
        for j, name in enumerate(STAT_CHANNELS):
            g = g_stats.create_group(name)
            for key, values in (("mean", stats.mean[:, j]), ("std", stats.std[:, j]), ("min", stats.min[:, j]),
                                ("max", stats.max[:, j])):
                _dataset(g, key, values, STAT_UNITS[name])
        g_fam = self.file.create_group("family")
        for j, (name, unit) in enumerate(CHANNELS):
            _dataset(g_fam, name, family[:, :, j], unit)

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


# ------------------------------------------------------------------------------------------------ reading
def open_datatree(path: str | Path) -> Any:
    """The whole file as an `xarray.DataTree` (h5netcdf engine; needs xarray and h5netcdf installed)."""
    try:
        import xarray
    except ImportError:
        raise StoreError("to_xarray needs xarray and h5netcdf: pip install xarray h5netcdf") from None
    return xarray.open_datatree(path, engine="h5netcdf")


@dataclass
class MCResult:
    """A Monte Carlo result file read into NumPy arrays."""

    path: Path
    attrs: dict[str, Any]
    time: np.ndarray
    nominal: dict[str, np.ndarray]
    stats: dict[str, dict[str, np.ndarray]]
    family: dict[str, np.ndarray]
    inputs: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    status: np.ndarray

    def to_xarray(self) -> Any:
        """The file as an xarray DataTree (every axis named: sample, member, time)."""
        return open_datatree(self.path)

    @functools.cached_property
    def config(self) -> Config:
        """The configuration the run used (its attrs['config_toml']), parsed once."""
        if "config_toml" not in self.attrs:
            raise StoreError(f"file {str(self.path)!r}: holds no configuration (config_toml)")
        try:
            return config_from_toml(str(self.attrs["config_toml"]))
        except ConfigError as exc:
            raise StoreError(f"file {str(self.path)!r}: its configuration is not valid now ({exc})") from None


def open_h5(path: str | Path, kind: str = FORMAT) -> h5py.File:
    """Open a result file for reading, with a clear StoreError if it is missing, corrupt, foreign or (an `mc`
    result) not of the expected layout (formats.check_file)."""
    path = Path(path)
    check_input_file(path)
    try:
        handle = h5py.File(path, "r")
    except OSError:
        raise StoreError(f"file {shown_path(path)}: not a readable HDF5 file "
                         "(corrupt, truncated or another format)") from None
    found = handle.attrs.get("format")
    if found != kind:
        handle.close()
        what = f"a {shown(found)} file" if found else "not written by flaptaichi (no 'format' attribute)"
        raise StoreError(f"file {shown_path(path)}: {what}; expected a {kind!r} file")
    try:
        formats.check_file(path, handle, kind)
    except BaseException:
        handle.close()
        raise
    return handle


def _read_group(group: h5py.Group, path: Path | None = None) -> dict[str, np.ndarray]:
    where = Path(group.file.filename) if path is None else path
    return {name: read_dataset(where, group[name]) for name in group if isinstance(group[name], h5py.Dataset)}


def read_mc(path: str | Path) -> MCResult:
    """Read a `flaptaichi mc` result (samples, curves, attributes) into NumPy arrays (StoreError if it would not
    fit in memory, or holds no sample that simulated)."""
    with open_h5(path) as f:
        try:
            result = _read_mc_group(Path(path), f)
        except KeyError as exc:
            raise StoreError(f"file {shown_path(path)}: incomplete flaptaichi result ({exc})") from None
    if result.status.size and not np.any(result.status == STATUS["ok"]):
        raise StoreError(f"file {shown_path(path)}: dataset /samples/outputs/status: no sample simulated "
                         "(no status 0)")
    return result


def _read_mc_group(path: Path, f: h5py.Group) -> MCResult:
    """A full run has every group; a limit-state run (`--only limit-states`) has no /time, /nominal, /stats or
    /family, and `--store outputs|none` leaves out /samples/inputs or all of /samples."""
    full = f.attrs.get("only", "all") == "all"
    store_kind = f.attrs.get("store", "all")
    outputs = _read_group(f["samples/outputs"], path) if store_kind != "none" else {}
    status = outputs.pop("status", None)
    family = _read_group(f["family"], path) if full else {}
    family.pop("member", None)
    return MCResult(
        path=path,
        attrs=dict(f.attrs),
        time=read_dataset(path, f["time"]) if full else np.array([]),
        nominal=_read_group(f["nominal"], path) if full else {},
        stats={name: _read_group(f["stats"][name], path) for name in f["stats"]} if full else {},
        family=family,
        inputs=_read_group(f["samples/inputs"], path) if store_kind == "all" else {},
        outputs=outputs,
        status=status if status is not None else np.zeros(0, np.int8),
    )


NOMINAL_FORMAT = "flaptaichi-nominal"


def write_nominal(path: Path, time: np.ndarray, channels: dict[str, np.ndarray], state: dict[str, np.ndarray],
                  unknowns: dict[str, np.ndarray], attrs: dict[str, Any]) -> None:
    """One nominal trajectory: /time, /nominal/<channel>, /nominal/state/<q>, /nominal/unknowns/<x>."""
    require_space(Path(path), sum(np.asarray(v).nbytes for d in (channels, state, unknowns) for v in d.values()))
    with atomic_file(path) as tmp, h5py.File(tmp, "w") as f:
        _dataset(f, "time", time, "s")
        g = f.create_group("nominal")
        for name, values in channels.items():
            _dataset(g, name, values, STAT_UNITS.get(name))
        for group_name, arrays, units in (("state", state, STATE_UNITS), ("unknowns", unknowns, UNKNOWN_UNITS)):
            sub = g.create_group(group_name)
            for name, values in arrays.items():
                _dataset(sub, name, values, units.get(name))
        attach_dimensions(f)
        for key, value in {"format": NOMINAL_FORMAT, "format_version": FORMAT_VERSION, **attrs}.items():
            f.attrs[key] = value


# ------------------------------------------------------------------------------------------------ sweeps
SWEEP_COPIED = ("time", "nominal", "stats", "samples/outputs", "reliability")


def read_attrs(path: str | Path, kind: str = FORMAT) -> dict[str, Any]:
    """The root attributes of a result file of format `kind` (StoreError if missing, corrupt or foreign)."""
    with open_h5(path, kind) as f:
        return dict(f.attrs)


def write_text(path: str | Path, text: str) -> Path:
    """Write a small text file (a CSV or Markdown table) atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, text)
    return path


def write_sweep(path: str | Path, attrs: dict[str, Any], points: list[tuple[str, Path, dict[str, Any]]],
                table: dict[str, np.ndarray]) -> Path:
    """A sweep file: root attrs (format = SWEEP_FORMAT, parameter, limit state, ...), the table over the swept
    values (`/value`, a dimension scale, and one dataset per column of `table`), one group per point.

    Each point is (group name, its complete `mc` result file, extra attrs). The group `points/<name>` holds a
    copy of that file's /time, /nominal, /stats, /samples/outputs (per-sample outputs and status) and
    /reliability (attrs per limit state); its attrs are the MC file's root attrs plus the extra ones. The
    per-sample inputs and family curves stay in the point files (they follow from the seed).
    """
    path = Path(path)
    require_space(Path(path), sum(Path(file).stat().st_size for _, file, _ in points))
    with atomic_file(path) as tmp, h5py.File(tmp, "w") as f:
        value = f.create_dataset("value", data=np.asarray(table["value"], dtype=float))
        value.make_scale("value")
        for column, values in table.items():
            if column != "value":
                f.create_dataset(column, data=np.asarray(values)).dims[0].attach_scale(value)
        group = f.create_group("points")
        for name, point_file, extra in points:
            g = group.create_group(name)
            with open_h5(point_file) as src:
                for item in SWEEP_COPIED:
                    if item in src:
                        parent = g.require_group(item.rsplit("/", 1)[0]) if "/" in item else g
                        src.copy(src[item], parent, name=item.rsplit("/", 1)[-1])
                for key, value in src.attrs.items():
                    g.attrs[key] = value
            for key, value in extra.items():
                g.attrs[key] = value
            attach_dimensions(g)
        for key, value in {"format": SWEEP_FORMAT, "format_version": FORMAT_VERSION, **attrs}.items():
            f.attrs[key] = value
    return path


@dataclass
class SweepPointData:
    """One point of a sweep file as stored: group attrs, reliability attrs per limit state, outputs, status."""

    name: str
    attrs: dict[str, Any]
    reliability: dict[str, dict[str, Any]]
    outputs: dict[str, np.ndarray]
    status: np.ndarray


def read_sweep_file(path: str | Path) -> tuple[dict[str, Any], list[SweepPointData]]:
    """Root attrs and the points (in stored order) of a sweep file written by write_sweep."""
    with open_h5(path, SWEEP_FORMAT) as f:
        try:
            points = []
            for name in sorted(f["points"]):
                g = f["points"][name]
                check_sweep_point(Path(path), g)
                outputs = _read_group(g["samples/outputs"], Path(path))
                status = outputs.pop("status")
                points.append(SweepPointData(
                    name, dict(g.attrs), {ls: dict(g["reliability"][ls].attrs) for ls in g["reliability"]},
                    outputs, status))
            return dict(f.attrs), points
        except (KeyError, TypeError) as exc:
            raise StoreError(f"file {shown_path(path)}: incomplete flaptaichi sweep ({exc})") from None


def file_format(path: str | Path) -> str:
    """The `format` attribute of a flaptaichi HDF5 file (e.g. FORMAT, SWEEP_FORMAT), with a clear StoreError if
    the file is missing, not a regular file, unreadable or not written by flaptaichi."""
    path = Path(path)
    check_input_file(path)
    try:
        with h5py.File(path, "r") as f:
            found = f.attrs.get("format")
    except OSError:
        raise StoreError(f"file {shown_path(path)}: not a readable HDF5 file "
                         "(corrupt, truncated or another format)") from None
    if not found:
        raise StoreError(f"file {shown_path(path)}: not written by flaptaichi (no 'format' attribute)")
    return printable(str(found))
