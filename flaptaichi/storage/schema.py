"""What a `flaptaichi mc` result file must hold, checked when it is opened (store.open_h5), before any reader
uses it: no links to other files or objects, no external or virtual storage, the attributes' types and ranges,
and every dataset's name, dtype and shape against the file's own `samples`, `steps` and `family`. A file that
fails gets one StoreError line naming the file, the attribute or dataset, and what was expected.
"""
from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from flaptaichi.display import shown, shown_path
from flaptaichi.model.constraints import MAX_SAMPLES, MU, ONLY, STEPS, STORE, WEAR
from flaptaichi.model.layout import CHANNELS
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.storage.errors import StoreError

STAT_CHANNELS = tuple(name for name, _ in CHANNELS) + ("deflection_error_deg",)
STAT_KEYS = ("mean", "std", "min", "max")
DIMENSIONS = ("sample", "member")    # dimension-only datasets (netCDF), no values

_INTEGERS = {"samples": (1, MAX_SAMPLES), "seed": (0, 2**63 - 1), "chunk": (1, MAX_SAMPLES),
             "family": (0, MAX_SAMPLES), "steps": (int(STEPS.low), int(STEPS.high)), "threads": (0, 1024)}
_REALS = {"mu": (MU.low, MU.high), "wear": (WEAR.low, WEAR.high), "wall_time_s": (0.0, math.inf),
          "th1_takeoff_deg": (-math.inf, math.inf), "th1_full_deg": (-math.inf, math.inf),
          "nominal_takeoff_deflection_deg": (-math.inf, math.inf)}
_TEXTS = ("config_toml", "config_sha256", "status_counts", "arch", "created", "command", "git_commit", "limit")
_CHOICES = {"only": ONLY, "store": STORE}
_REQUIRED = ("samples", "seed", "steps", "config_toml")


class _Bad(Exception):
    """A check failed: where (attribute or dataset) and what was expected."""


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_real(value: Any) -> bool:
    return (_is_int(value) or isinstance(value, (float, np.floating))) and math.isfinite(float(value))


def _check_attrs(attrs: h5py.AttributeManager) -> None:
    for key in _REQUIRED:
        if key not in attrs:
            raise _Bad(f"attribute {key!r}: missing")
    for key, (low, high) in _INTEGERS.items():
        if key in attrs and not (_is_int(attrs[key]) and low <= attrs[key] <= high):
            raise _Bad(f"attribute {key!r} = {shown(attrs[key])}: expected a whole number in [{low}, {high}]")
    for key, (low, high) in _REALS.items():
        if key in attrs and not (_is_real(attrs[key]) and low <= float(attrs[key]) <= high):
            raise _Bad(f"attribute {key!r} = {shown(attrs[key])}: expected a finite number in [{low}, {high}]")
    for key in _TEXTS:
        if key in attrs and not isinstance(attrs[key], str):
            raise _Bad(f"attribute {key!r} = {shown(attrs[key])}: expected text")
    for key, allowed in _CHOICES.items():
        if key in attrs and attrs[key] not in allowed:
            raise _Bad(f"attribute {key!r} = {shown(attrs[key])}: expected one of {', '.join(allowed)}")


def _walk(group: h5py.Group, seen: set | None = None) -> Iterator[tuple[str, h5py.Group | h5py.Dataset]]:
    """Every object below `group`, refusing soft and external links (which could lead anywhere) and a group
    reached twice (a hard link back up the tree would make the walk endless)."""
    seen = {group.id} if seen is None else seen
    for name in group:
        link = group.get(name, getlink=True)
        path = f"{group.name.rstrip('/')}/{name}"
        if isinstance(link, (h5py.ExternalLink, h5py.SoftLink)):
            raise _Bad(f"{path}: is a {type(link).__name__}; a result file holds its data itself")
        item = group[name]
        if isinstance(item, h5py.Dataset) and (item.external or item.is_virtual):
            raise _Bad(f"dataset {path}: stored outside the file (external or virtual); not accepted")
        yield path, item
        if isinstance(item, h5py.Group):
            if item.id in seen:
                raise _Bad(f"{path}: a hard link to a group already in the file (a cycle); not accepted")
            seen.add(item.id)
            yield from _walk(item, seen)


def _group(f: h5py.File, path: str) -> h5py.Group:
    if path not in f:
        raise _Bad(f"/{path}: missing")
    if not isinstance(f[path], h5py.Group):
        raise _Bad(f"/{path}: is a dataset, expected a group")
    return f[path]


def _finite(ds: h5py.Dataset) -> None:
    """A curve the studies use as it is (time grid, nominal curves, mean curves) holds no NaN or infinity."""
    try:
        values = ds[()]
    except OSError:
        raise _Bad(f"dataset {ds.name}: its data cannot be read (corrupt)") from None
    if not np.all(np.isfinite(values)):
        raise _Bad(f"dataset {ds.name}: holds values that are not finite (NaN or infinite)")


def _datasets(group: h5py.Group, kind: str, shape: tuple[int, ...], names: tuple[str, ...] = (),
              skip: tuple[str, ...] = ()) -> None:
    """Every dataset of `group` (those in `names` required) is 1-D or 2-D numeric of `kind` ('f' float, 'i'
    integer) with the given shape."""
    for name in names:
        if name not in group:
            raise _Bad(f"dataset {group.name}/{name}: missing")
    for name in group:
        if name in skip:
            continue
        ds = group[name]
        where = f"dataset {group.name}/{name}"
        if not isinstance(ds, h5py.Dataset):
            raise _Bad(f"{where}: is a group, expected a dataset")
        if ds.dtype.kind not in (kind, "u" if kind == "i" else kind):
            raise _Bad(f"{where}: dtype {ds.dtype}, expected {'a float' if kind == 'f' else 'an integer'} type")
        if ds.shape != shape:
            raise _Bad(f"{where}: shape {ds.shape}, expected {shape}")


def _check_layout(f: h5py.File) -> None:
    a = f.attrs
    samples, steps = int(a["samples"]), int(a["steps"])
    only, kept = a.get("only", "all"), a.get("store", "all")
    if kept != "none":
        outputs = _group(f, "samples/outputs")
        needed = tuple(LIMIT_STATES[n].output for n in LIMIT_STATES if "reliability" in f and n in f["reliability"])
        _datasets(outputs, "f", (samples,), needed, skip=("status",))
        _datasets(outputs, "i", (samples,), ("status",), skip=tuple(n for n in outputs if n != "status"))
    if kept == "all":
        _datasets(_group(f, "samples/inputs"), "f", (samples,))
    if only == "all":
        if "time" not in f or not isinstance(f["time"], h5py.Dataset):
            raise _Bad("dataset /time: missing")
        _datasets(f, "f", (steps + 1,), ("time",), skip=tuple(n for n in f if n != "time"))
        nominal = _group(f, "nominal")
        _datasets(nominal, "f", (steps + 1,), tuple(n for n, _ in CHANNELS))
        stats = _group(f, "stats")
        for name in STAT_CHANNELS:
            _datasets(_group(f, f"stats/{name}"), "f", (steps + 1,), STAT_KEYS)
        for ds in (f["time"], *(nominal[n] for n, _ in CHANNELS), *(stats[n]["mean"] for n in STAT_CHANNELS)):
            _finite(ds)
        for name in stats:
            if name not in STAT_CHANNELS:
                raise _Bad(f"/stats/{name}: not a channel of a flaptaichi result")
        members = min(int(a.get("family", 0)), samples)
        family = _group(f, "family")
        _datasets(family, "f", (members, steps + 1), skip=DIMENSIONS)
    reliability = _group(f, "reliability")
    if not len(reliability):
        raise _Bad("/reliability: holds no limit state")
    for name in reliability:
        if name not in LIMIT_STATES:
            raise _Bad(f"/reliability/{name}: not a limit state (expected {', '.join(LIMIT_STATES)})")
        r = _group(f, f"reliability/{name}").attrs
        where = f"/reliability/{name}"
        for key in ("failures", "samples"):
            if key not in r or not _is_int(r[key]):
                raise _Bad(f"{where} attribute {key!r}: expected a whole number")
        if not 1 <= r["samples"] <= samples:
            raise _Bad(f"{where} attribute 'samples' = {int(r['samples'])}: expected 1 to the file's {samples} "
                       "(no sample simulated?)")
        if not 0 <= r["failures"] <= r["samples"]:
            raise _Bad(f"{where} attribute 'failures' = {int(r['failures'])}: expected 0 to its samples "
                       f"({int(r['samples'])})")
        if "confidence" not in r or not (_is_real(r["confidence"]) and 0 < float(r["confidence"]) < 1):
            raise _Bad(f"{where} attribute 'confidence' = {shown(r.get('confidence'))}: expected a number in (0, 1)")


def check_mc(path: Path, f: h5py.File) -> None:
    """StoreError (one line) unless the open file `f` is a well-formed `flaptaichi mc` result."""
    check_links(path, f)
    try:
        _check_attrs(f.attrs)
        _check_layout(f)
    except _Bad as bad:
        raise StoreError(f"file {shown_path(path)}: {bad}") from None


def check_links(path: Path, f: h5py.File) -> None:
    """StoreError (one line) if the file links elsewhere (soft or external links, external or virtual storage)."""
    try:
        for _ in _walk(f):
            pass
    except _Bad as bad:
        raise StoreError(f"file {shown_path(path)}: {bad}") from None


def check_sweep_point(path: Path, group: h5py.Group) -> None:
    """StoreError unless the point `group` of a sweep file has 1-D per-sample outputs as long as its status."""
    try:
        outputs = _group(group.file, f"{group.name}/samples/outputs".lstrip("/"))
        status = outputs.get("status")
        if not isinstance(status, h5py.Dataset) or status.ndim != 1:
            raise _Bad(f"dataset {outputs.name}/status: missing or not 1-D")
        _datasets(outputs, "i", status.shape, ("status",), skip=tuple(n for n in outputs if n != "status"))
        _datasets(outputs, "f", status.shape, skip=("status",))
        if "reliability" in group:
            _group(group.file, f"{group.name}/reliability".lstrip("/"))
    except _Bad as bad:
        raise StoreError(f"file {shown_path(path)}: {bad}") from None


def read_dataset(path: Path, ds: h5py.Dataset) -> np.ndarray:
    """A dataset's values (StoreError naming it if its stored data does not decode: a corrupt compressed chunk)."""
    try:
        return ds[()]
    except OSError as exc:
        reason = " ".join(str(exc).split())[:120]
        raise StoreError(f"file {shown_path(path)}: dataset {ds.name}: its data cannot be read (corrupt: "
                         f"{reason})") from None


def nbytes(group: h5py.Group) -> int:
    """Bytes that reading every dataset below `group` takes in memory."""
    return sum(item.size * item.dtype.itemsize for _, item in _walk(group) if isinstance(item, h5py.Dataset))
