"""Writing HDF5 datasets the way every flaptaichi file does: compressed with their units, and every axis named by
a dimension scale (netCDF-4 style), so that xarray's h5netcdf engine opens each group."""
from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import h5py
import numpy as np

NETCDF_DIMENSION_ONLY = "This is a netCDF dimension but not a netCDF variable. {size:10d}"


def dataset(group: h5py.Group, name: str, data: np.ndarray, unit: str | None = None, **attrs: Any) -> h5py.Dataset:
    """The dataset `group/name` holding `data` (gzip-compressed from 64 values on), with its `units` and `attrs`."""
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


def dimension(group: h5py.Group, name: str, size: int) -> h5py.Dataset:
    """A dimension without coordinate values, as netCDF-4 writes one (no storage is allocated for it)."""
    ds = group.create_dataset(name, shape=(size,), dtype="f4", chunks=(min(size, 65536),) if size else None)
    ds.make_scale(NETCDF_DIMENSION_ONLY.format(size=size))
    return ds


def _datasets(group: h5py.Group) -> Iterator[h5py.Dataset]:
    """Every dataset below `group`."""
    for item in group.values():
        if isinstance(item, h5py.Group):
            yield from _datasets(item)
        else:
            yield item


def attach(ds: h5py.Dataset, *scales: h5py.Dataset) -> None:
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
                attach(ds, time)
        if "family" in root:
            family = [ds for ds in root["family"].values() if ds.ndim == 2]
            member = dimension(root["family"], "member", family[0].shape[0] if family else 0)
            for ds in family:
                attach(ds, member, time)
    if "samples" in root:
        per_sample = [ds for ds in _datasets(root["samples"]) if ds.name.rsplit("/", 1)[-1] != "sample"]
        if per_sample:
            sample = root["samples"].get("sample") or dimension(root["samples"], "sample", per_sample[0].shape[0])
            for ds in per_sample:
                attach(ds, sample)
