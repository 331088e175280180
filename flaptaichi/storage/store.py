"""Opening a flaptaichi result file, checked against its format's schema before any reader sees it (open_h5,
formats.py), and reading a `flaptaichi mc` result into NumPy arrays (read_mc, MCResult). The HDF5 layouts are
documented in docs/reference/files.md; the `mc` file is written by mc_writer.py from the run's checkpoints
(checkpoints.py)."""
from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from flaptaichi.display import printable, shown, shown_path
from flaptaichi.model.config import Config, ConfigError, config_from_toml
from flaptaichi.model.layout import STATUS
from flaptaichi.storage import formats
from flaptaichi.storage.errors import StoreError
from flaptaichi.storage.files import check_input_file
from flaptaichi.storage.schema import read_dataset

FORMAT = "flaptaichi-mc"
FORMAT_VERSION = 1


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


def read_group(group: h5py.Group, path: Path | None = None) -> dict[str, np.ndarray]:
    """Every dataset directly in `group`, read (StoreError naming a corrupt one)."""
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
    outputs = read_group(f["samples/outputs"], path) if store_kind != "none" else {}
    status = outputs.pop("status", None)
    family = read_group(f["family"], path) if full else {}
    family.pop("member", None)
    return MCResult(
        path=path,
        attrs=dict(f.attrs),
        time=read_dataset(path, f["time"]) if full else np.array([]),
        nominal=read_group(f["nominal"], path) if full else {},
        stats={name: read_group(f["stats"][name], path) for name in f["stats"]} if full else {},
        family=family,
        inputs=read_group(f["samples/inputs"], path) if store_kind == "all" else {},
        outputs=outputs,
        status=status if status is not None else np.zeros(0, np.int8),
    )


def read_attrs(path: str | Path, kind: str = FORMAT) -> dict[str, Any]:
    """The root attributes of a result file of format `kind` (StoreError if missing, corrupt or foreign)."""
    with open_h5(path, kind) as f:
        return dict(f.attrs)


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
