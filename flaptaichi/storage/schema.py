"""What a `flaptaichi mc` result file must hold, checked when it is opened (store.open_h5), before any reader
uses it: no links to other files or objects, no external or virtual storage (checks.check_links), the attributes'
types and ranges, and every dataset's name, dtype and shape against the file's own `samples`, `steps` and
`family`. A file that fails gets one StoreError line naming the file, the attribute or dataset, and what was
expected.
"""
from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np

from flaptaichi.display import shown, shown_path
from flaptaichi.model.constraints import MAX_SAMPLES, MU, ONLY, STEPS, STORE, WEAR
from flaptaichi.model.layout import CHANNELS
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.storage.checks import Bad, is_int, is_real, limit_state_groups, need_group
from flaptaichi.storage.errors import StoreError

STAT_CHANNELS = tuple(name for name, _ in CHANNELS) + ("deflection_error_deg",)
STAT_UNITS = {**dict(CHANNELS), "deflection_error_deg": "deg"}  # unit of each curve of /nominal and /stats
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


def _check_attrs(attrs: h5py.AttributeManager) -> None:
    for key in _REQUIRED:
        if key not in attrs:
            raise Bad(f"attribute {key!r}: missing")
    for key, (low, high) in _INTEGERS.items():
        if key in attrs and not (is_int(attrs[key]) and low <= attrs[key] <= high):
            raise Bad(f"attribute {key!r} = {shown(attrs[key])}: expected a whole number in [{low}, {high}]")
    for key, (low, high) in _REALS.items():
        if key in attrs and not (is_real(attrs[key]) and low <= float(attrs[key]) <= high):
            raise Bad(f"attribute {key!r} = {shown(attrs[key])}: expected a finite number in [{low}, {high}]")
    for key in _TEXTS:
        if key in attrs and not isinstance(attrs[key], str):
            raise Bad(f"attribute {key!r} = {shown(attrs[key])}: expected text")
    for key, allowed in _CHOICES.items():
        if key in attrs and attrs[key] not in allowed:
            raise Bad(f"attribute {key!r} = {shown(attrs[key])}: expected one of {', '.join(allowed)}")


def _finite(ds: h5py.Dataset) -> None:
    """A curve the studies use as it is (time grid, nominal curves, mean curves) holds no NaN or infinity."""
    try:
        values = ds[()]
    except OSError:
        raise Bad(f"dataset {ds.name}: its data cannot be read (corrupt)") from None
    if not np.all(np.isfinite(values)):
        raise Bad(f"dataset {ds.name}: holds values that are not finite (NaN or infinite)")


def _datasets(group: h5py.Group, kind: str, shape: tuple[int, ...], names: tuple[str, ...] = (),
              skip: tuple[str, ...] = ()) -> None:
    """Every dataset of `group` (those in `names` required) is 1-D or 2-D numeric of `kind` ('f' float, 'i'
    integer) with the given shape."""
    for name in names:
        if name not in group:
            raise Bad(f"dataset {group.name}/{name}: missing")
    for name in group:
        if name in skip:
            continue
        ds = group[name]
        where = f"dataset {group.name}/{name}"
        if not isinstance(ds, h5py.Dataset):
            raise Bad(f"{where}: is a group, expected a dataset")
        if ds.dtype.kind not in (kind, "u" if kind == "i" else kind):
            raise Bad(f"{where}: dtype {ds.dtype}, expected {'a float' if kind == 'f' else 'an integer'} type")
        if ds.shape != shape:
            raise Bad(f"{where}: shape {ds.shape}, expected {shape}")


def _check_layout(f: h5py.File) -> None:
    a = f.attrs
    samples, steps = int(a["samples"]), int(a["steps"])
    only, kept = a.get("only", "all"), a.get("store", "all")
    if kept != "none":
        outputs = need_group(f, "samples/outputs")
        needed = tuple(LIMIT_STATES[n].output for n in LIMIT_STATES if "reliability" in f and n in f["reliability"])
        _datasets(outputs, "f", (samples,), needed, skip=("status",))
        _datasets(outputs, "i", (samples,), ("status",), skip=tuple(n for n in outputs if n != "status"))
    if kept == "all":
        _datasets(need_group(f, "samples/inputs"), "f", (samples,))
    if only == "all":
        if "time" not in f or not isinstance(f["time"], h5py.Dataset):
            raise Bad("dataset /time: missing")
        _datasets(f, "f", (steps + 1,), ("time",), skip=tuple(n for n in f if n != "time"))
        nominal = need_group(f, "nominal")
        _datasets(nominal, "f", (steps + 1,), tuple(n for n, _ in CHANNELS))
        stats = need_group(f, "stats")
        for name in STAT_CHANNELS:
            _datasets(need_group(f, f"stats/{name}"), "f", (steps + 1,), STAT_KEYS)
        for ds in (f["time"], *(nominal[n] for n, _ in CHANNELS), *(stats[n]["mean"] for n in STAT_CHANNELS)):
            _finite(ds)
        for name in stats:
            if name not in STAT_CHANNELS:
                raise Bad(f"/stats/{name}: not a channel of a flaptaichi result")
        members = min(int(a.get("family", 0)), samples)
        family = need_group(f, "family")
        _datasets(family, "f", (members, steps + 1), skip=DIMENSIONS)
    for name, group in limit_state_groups(f, "reliability"):
        r = group.attrs
        where = f"/reliability/{name}"
        for key in ("failures", "samples"):
            if key not in r or not is_int(r[key]):
                raise Bad(f"{where} attribute {key!r}: expected a whole number")
        if not 1 <= r["samples"] <= samples:
            raise Bad(f"{where} attribute 'samples' = {int(r['samples'])}: expected 1 to the file's {samples} "
                       "(no sample simulated?)")
        if not 0 <= r["failures"] <= r["samples"]:
            raise Bad(f"{where} attribute 'failures' = {int(r['failures'])}: expected 0 to its samples "
                       f"({int(r['samples'])})")
        if "confidence" not in r or not (is_real(r["confidence"]) and 0 < float(r["confidence"]) < 1):
            raise Bad(f"{where} attribute 'confidence' = {shown(r.get('confidence'))}: expected a number in (0, 1)")


def check_mc(f: h5py.File) -> None:
    """Bad unless the open file `f` is a well-formed `flaptaichi mc` result (attributes, then layout)."""
    _check_attrs(f.attrs)
    _check_layout(f)


def check_sweep_point(path: Path, group: h5py.Group) -> None:
    """StoreError unless the point `group` of a sweep file has 1-D per-sample outputs as long as its status."""
    try:
        outputs = need_group(group.file, f"{group.name}/samples/outputs".lstrip("/"))
        status = outputs.get("status")
        if not isinstance(status, h5py.Dataset) or status.ndim != 1:
            raise Bad(f"dataset {outputs.name}/status: missing or not 1-D")
        _datasets(outputs, "i", status.shape, ("status",), skip=tuple(n for n in outputs if n != "status"))
        _datasets(outputs, "f", status.shape, skip=("status",))
        if "reliability" in group:
            need_group(group.file, f"{group.name}/reliability".lstrip("/"))
    except Bad as bad:
        raise StoreError(f"file {shown_path(path)}: {bad}") from None


def read_dataset(path: Path, ds: h5py.Dataset) -> np.ndarray:
    """A dataset's values (StoreError naming it if its stored data does not decode: a corrupt compressed chunk)."""
    try:
        return ds[()]
    except OSError as exc:
        reason = " ".join(str(exc).split())[:120]
        raise StoreError(f"file {shown_path(path)}: dataset {ds.name}: its data cannot be read (corrupt: "
                         f"{reason})") from None


