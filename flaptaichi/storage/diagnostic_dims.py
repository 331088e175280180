"""Named dimensions for a reliability file's diagnostics, so that `xarray.open_datatree(path, engine="h5netcdf")`
opens it without a phony_dims warning: every axis of every diagnostics dataset gets a dimension scale, kept in
the limit state's group (so the diagnostics group holds only the estimator's own datasets). `input` carries the
input names and the column axes carry their column names; the other axes are plain netCDF dimensions."""
from __future__ import annotations

import json
from typing import Any

import h5py
import numpy as np

from flaptaichi.storage.h5_datasets import attach, dimension

HISTORY_COLUMNS = ("evaluations", "pf", "pf_lower", "pf_upper")
POINT_AXES = ("design_point", "input")
AXES = {"history": ("history_step", "history_column"), "centres_u": ("centre", "input"),
        "mixture_weights": ("centre",), "levels": ("level", "level_column"),
        "replicas": ("replica", "replica_column"), "beta": ("design_point",), "component_pf": ("design_point",),
        "iterations": ("design_point",), "alpha": POINT_AXES, "importance_factors": POINT_AXES,
        "design_points_u": POINT_AXES, "design_points_physical": POINT_AXES}


def _names(value: Any) -> list[str] | None:
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str):
        try:
            value = json.loads(value)
        except ValueError:
            return None
    return [str(v) for v in value] if isinstance(value, list) else None


def _axes(name: str, ds: h5py.Dataset) -> tuple[str, ...]:
    known = AXES.get(name.removeprefix("form_"))
    if known is not None and len(known) == ds.ndim:
        return known
    return tuple(f"{name}_axis{i}" for i in range(ds.ndim))


def name_dimensions(group: h5py.Group, diagnostics: h5py.Group) -> None:
    """Attach a named dimension scale (created in `group`) to every axis of the datasets in `diagnostics`."""
    attrs = dict(diagnostics.attrs)
    labels = {"input": _names(attrs.get("form_input_names", attrs.get("input_names"))),
              "history_column": list(HISTORY_COLUMNS), "level_column": _names(attrs.get("level_keys"))}
    scales: dict[tuple[str, int], h5py.Dataset] = {}
    for name, ds in list(diagnostics.items()):
        chosen = []
        for axis, size in zip(_axes(name, ds), ds.shape, strict=True):
            key = axis if (axis, size) in scales or all(a != axis for a, _ in scales) else f"{name}_{axis}"
            if (key, size) not in scales:
                values = labels.get(axis)
                if values is not None and len(values) == size and key == axis:
                    scale = group.create_dataset(key, data=np.array(values, dtype=h5py.string_dtype()))
                    scale.make_scale(key)
                else:
                    scale = dimension(group, key, size)
                scales[(key, size)] = scale
            chosen.append(scales[(key, size)])
        attach(ds, *chosen)
