"""The life-study file (`flaptaichi life`): R(n) per limit state and the mean wear, over the flight counts.

Layout (attrs `format = FORMAT`): `/flights` (a dimension scale, flights), `/reliability/<limit state>/
{reliability, ci_low, ci_high, failures, samples, unsimulated}` (failures and samples as limits.unsimulated counts
them), `/wear/<name>` (mean depths, m: `hinge_<h>`, `track`, `projected`); root attributes: the configuration
(TOML), seed, samples, model, method, block, evaluations, provenance. Written to PATH.tmp and renamed, so a finished
file is never half-written.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from flaptaichi.storage import provenance
from flaptaichi.storage.store import FORMAT_VERSION, StoreError, open_h5

FORMAT = "flaptaichi-life"
RELIABILITY_UNITS = {"reliability": "1", "ci_low": "1", "ci_high": "1", "failures": "samples", "samples": "samples",
                     "unsimulated": "samples"}


def write_life(path: str | Path, attrs: dict[str, Any], flights: np.ndarray,
               reliability: dict[str, dict[str, np.ndarray]], wear: dict[str, np.ndarray]) -> Path:
    """Write a life file; `reliability` is limit state -> column -> (n_flights,), `wear` name -> (n_flights,) m."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with h5py.File(tmp, "w") as f:
            scale = f.create_dataset("flights", data=np.asarray(flights, dtype=np.int64))
            scale.attrs["units"] = "flights"
            scale.make_scale("flights")
            for name, columns in reliability.items():
                group = f.create_group(f"reliability/{name}")
                for column, values in columns.items():
                    ds = group.create_dataset(column, data=np.asarray(values))
                    ds.attrs["units"] = RELIABILITY_UNITS[column]
                    ds.dims[0].attach_scale(scale)
            for name, values in wear.items():
                ds = f.create_dataset(f"wear/{name}", data=np.asarray(values, dtype=float))
                ds.attrs["units"] = "m"
                ds.dims[0].attach_scale(scale)
            for key, value in {"format": FORMAT, "format_version": FORMAT_VERSION, "created": provenance.created(),
                               "git_commit": provenance.git_commit(), **provenance.versions(), **attrs}.items():
                f.attrs[key] = value
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read_life(path: str | Path) -> tuple[dict[str, Any], np.ndarray, dict[str, dict[str, np.ndarray]],
                                         dict[str, np.ndarray]]:
    """(attrs, flights, reliability, wear) of a life file, as write_life took them."""
    with open_h5(path, FORMAT) as f:
        try:
            reliability = {name: {c: g[c][()] for c in g} for name, g in f["reliability"].items()}
            return dict(f.attrs), f["flights"][()], reliability, {n: f["wear"][n][()] for n in f["wear"]}
        except KeyError as exc:
            raise StoreError(f"file {str(path)!r}: incomplete flaptaichi life file ({exc})") from None
