"""The crude sweep file (`flaptaichi sweep`): the table over the swept values and, per point, a copy of its `mc`
result's curves, per-sample outputs and reliability (the inputs and family curves stay in the point files)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from flaptaichi.display import shown_path
from flaptaichi.storage.errors import StoreError
from flaptaichi.storage.files import atomic_file, require_space
from flaptaichi.storage.h5_datasets import attach_dimensions
from flaptaichi.storage.schema import check_sweep_point
from flaptaichi.storage.store import FORMAT_VERSION, open_h5, read_group

FORMAT = "flaptaichi-sweep"
COPIED = ("time", "nominal", "stats", "samples/outputs", "reliability")


def write_sweep(path: str | Path, attrs: dict[str, Any], points: list[tuple[str, Path, dict[str, Any]]],
                table: dict[str, np.ndarray]) -> Path:
    """A sweep file: root attrs (format = FORMAT, parameter, limit state, ...), the table over the swept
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
                for item in COPIED:
                    if item in src:
                        parent = g.require_group(item.rsplit("/", 1)[0]) if "/" in item else g
                        src.copy(src[item], parent, name=item.rsplit("/", 1)[-1])
                for key, value in src.attrs.items():
                    g.attrs[key] = value
            for key, value in extra.items():
                g.attrs[key] = value
            attach_dimensions(g)
        for key, value in {"format": FORMAT, "format_version": FORMAT_VERSION, **attrs}.items():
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
    with open_h5(path, FORMAT) as f:
        try:
            points = []
            for name in sorted(f["points"]):
                g = f["points"][name]
                check_sweep_point(Path(path), g)
                outputs = read_group(g["samples/outputs"], Path(path))
                status = outputs.pop("status")
                points.append(SweepPointData(
                    name, dict(g.attrs), {ls: dict(g["reliability"][ls].attrs) for ls in g["reliability"]},
                    outputs, status))
            return dict(f.attrs), points
        except (KeyError, TypeError) as exc:
            raise StoreError(f"file {shown_path(path)}: incomplete flaptaichi sweep ({exc})") from None
