"""One schema per flaptaichi file format, checked by store.open_h5 when a file is opened, before any reader uses it.

Every format: a known `format_version`, no soft or external links, no hard-link cycles, no external or virtual
storage, and a bound on the bytes its datasets declare (schema.check_links, `check_size`). Then the format's own
layout: attribute types and ranges (probabilities in [0, 1] or NaN where the estimator gives no number, lower <=
upper, counts whole numbers >= 0, choices from their lists) and every dataset's dtype and shape against the file's
own counts. A file that fails gets one StoreError line naming the file, where, and what was expected.
`mc` files keep their own schema (schema.check_mc); this module adds the other formats.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from flaptaichi import memory
from flaptaichi.display import shown, shown_path
from flaptaichi.model.layout import CHANNELS, HINGES
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.storage.errors import StoreError
from flaptaichi.storage.schema import _Bad, _group, _is_int, _is_real, check_links, nbytes

KNOWN_VERSIONS = (1,)   # format_version values this release reads
MAX_COUNT = 10**15      # evaluations, samples: whole numbers up to this
CLI_METHODS = ("crude", "form", "sorm", "is", "subset")
METHOD_LABELS = ("crude Monte Carlo", "FORM", "SORM", "importance sampling", "subset simulation")
SWEEP_PARAMETERS = ("wear", "friction")
DIAGNOSTIC_VALUES = 64  # a diagnostic array holds at most this many values per model evaluation (+1)
# the columns the studies write (studies.rare_sweep.COLUMNS, studies.life_table.RARE_COLUMNS; storage sits below
# the studies, so they are listed here and tests/test_hardening_readers.py checks they agree)
RARE_SWEEP_COLUMNS = ("value", "failure_probability", "pf_lower", "pf_upper", "coefficient_of_variation",
                      "evaluations", "reliability", "paper")
LIFE_RARE_COLUMNS = ("failure_probability", "pf_lower", "pf_upper", "coefficient_of_variation", "evaluations",
                     "converged")
PROBABILITY_NAMES = ("failure_probability", "pf_lower", "pf_upper", "reliability", "ci_low", "ci_high")


# ------------------------------------------------------------------------------------------------ attributes
def need(owner: h5py.Group | h5py.File, key: str, kind: str, *, required: bool = True, nan: bool = False,
         low: float = -math.inf, high: float = math.inf, choices: tuple[Any, ...] = ()) -> Any:
    """The attribute `key` checked as `kind` ('count', 'real', 'probability', 'text', 'flag', 'choice'); None
    if absent and not required. `nan`: NaN stands for "no number" and is accepted."""
    attrs = owner.attrs
    where = f"{'root' if owner.name == '/' else owner.name} attribute {key!r}"
    if key not in attrs:
        if required:
            raise _Bad(f"{where}: missing")
        return None
    value = attrs[key]
    value = value.item() if isinstance(value, np.generic) else value  # (shown as 2.0, not np.float64(2.0))
    if kind == "count":
        if not (_is_int(value) and max(low, 0) <= value <= min(high, MAX_COUNT)):
            raise _Bad(f"{where} = {shown(value)}: expected a whole number in [{max(low, 0):g}, "
                       f"{min(high, MAX_COUNT):g}]")
        return int(value)
    if kind in ("real", "probability"):
        low, high = (0.0, 1.0) if kind == "probability" else (low, high)
        is_nan = isinstance(value, (float, np.floating)) and math.isnan(value)
        if is_nan and nan:
            return math.nan
        if not (_is_real(value) and low <= float(value) <= high):
            allowed = f"a finite number in [{low:g}, {high:g}]" + (" or NaN (no estimate)" if nan else "")
            raise _Bad(f"{where} = {shown(value)}: expected {allowed}")
        return float(value)
    if kind == "flag":
        if not isinstance(value, (bool, np.bool_)):
            raise _Bad(f"{where} = {shown(value)}: expected True or False")
        return bool(value)
    if not isinstance(value, str):
        raise _Bad(f"{where} = {shown(value)}: expected text")
    if kind == "choice" and value not in choices:
        raise _Bad(f"{where} = {shown(value)}: expected one of {', '.join(map(str, choices))}")
    return value


def ordered(where: str, lower: float, value: float, upper: float) -> None:
    """lower <= value <= upper where each is a number (NaN: no number)."""
    finite = [v for v in (lower, value, upper) if not math.isnan(v)]
    if finite != sorted(finite):
        raise _Bad(f"{where}: interval [{lower:g}, {upper:g}] does not hold its estimate {value:g} "
                   "(expected lower <= estimate <= upper)")


# ------------------------------------------------------------------------------------------------ datasets
def array(group: h5py.Group, name: str, kind: str, shape: tuple[int | None, ...], *, required: bool = True,
          finite: bool = False, low: float = -math.inf, high: float = math.inf) -> np.ndarray | None:
    """The dataset `group/name` read and checked: kind 'f' (float or integer numbers), 'i' (integers) or 's'
    (text); shape with None for any length; values within [low, high] (NaN allowed unless `finite`)."""
    where = f"dataset {group.name.rstrip('/')}/{name}"
    if name not in group:
        if required:
            raise _Bad(f"{where}: missing")
        return None
    ds = group[name]
    if not isinstance(ds, h5py.Dataset):
        raise _Bad(f"{where}: is a group, expected a dataset")
    kinds = {"f": "fiub", "i": "iub", "s": "SOU"}[kind]
    if ds.dtype.kind not in kinds:
        raise _Bad(f"{where}: dtype {ds.dtype}, expected {dict(f='numbers', i='integers', s='text')[kind]}")
    if len(ds.shape) != len(shape) or any(n is not None and n != m for n, m in zip(shape, ds.shape, strict=True)):
        expected = tuple("any" if n is None else n for n in shape)
        raise _Bad(f"{where}: shape {ds.shape}, expected {expected}".replace("'", ""))
    try:
        values = ds[()]
    except OSError:
        raise _Bad(f"{where}: its data cannot be read (corrupt)") from None
    if kind == "s":
        return np.array([v.decode("utf-8", "replace") if isinstance(v, bytes) else str(v)
                         for v in np.ravel(values)], dtype=object).reshape(ds.shape)
    values = np.asarray(values, dtype=float)
    if finite and not np.all(np.isfinite(values)):
        raise _Bad(f"{where}: holds values that are not finite (NaN or infinite)")
    present = values[~np.isnan(values)]
    if present.size and (present.min() < low or present.max() > high):
        raise _Bad(f"{where}: values from {present.min():g} to {present.max():g}, expected [{low:g}, {high:g}]"
                   + ("" if finite else " or NaN"))
    return values


def whole(where: str, values: np.ndarray) -> None:
    """Counts stored as numbers: whole and >= 0."""
    if np.any(values < 0) or np.any(values != np.round(values)):
        raise _Bad(f"{where}: expected whole numbers >= 0")


def intervals(where: str, lower: np.ndarray, value: np.ndarray, upper: np.ndarray) -> None:
    for lo, v, hi in zip(lower, value, upper, strict=True):
        ordered(where, float(lo), float(v), float(hi))


# ------------------------------------------------------------------------------------------------ formats
def _estimate_attrs(group: h5py.Group) -> None:
    """The attributes of one ProbabilityResult (`/reliability/<limit state>` of a reliability file)."""
    need(group, "method", "choice", choices=METHOD_LABELS)
    pf = need(group, "failure_probability", "probability", nan=True)
    lower = need(group, "pf_lower", "probability", nan=True)
    upper = need(group, "pf_upper", "probability", nan=True)
    need(group, "reliability", "probability", nan=True)
    need(group, "coefficient_of_variation", "real", nan=True, low=0.0)
    need(group, "evaluations", "count")
    need(group, "unsimulated", "count", required=False)
    need(group, "confidence", "real", low=1e-12, high=1 - 1e-12)
    converged = need(group, "converged", "flag")
    need(group, "message", "text")
    need(group, "wall_time_s", "real", nan=True, low=0.0, required=False)
    if converged and math.isnan(pf):
        raise _Bad(f"{group.name}: converged = True but failure_probability is NaN")
    ordered(group.name, lower, pf, upper)


def _diagnostics(group: h5py.Group, evaluations: int) -> None:
    """Every diagnostic array numeric; the convergence history (samples, Pf, lower, upper) rows, one value at
    least; FORM's beta finite."""
    for name in group:
        if not isinstance(group[name], h5py.Dataset):
            raise _Bad(f"{group.name}/{name}: is a group, expected a dataset")
        if group[name].size > DIAGNOSTIC_VALUES * (evaluations + 1):
            raise _Bad(f"dataset {group.name}/{name}: {group[name].size:,} values, more than a diagnostic of "
                       f"{evaluations:,} evaluations holds")
        if name not in ("history", "beta"):
            array(group, name, "f", (None,) * group[name].ndim)
    history = array(group, "history", "f", (None, 4), required=False)
    if history is not None:
        if len(history) > max(evaluations, 1):
            raise _Bad(f"dataset {group.name}/history: {len(history)} rows, more than the {evaluations} evaluations")
        if len(history) and not np.any(np.isfinite(history[:, 1])):
            raise _Bad(f"dataset {group.name}/history: no finite estimate in any row")
    array(group, "beta", "f", (None,), required=False, finite=True)


def check_reliability(f: h5py.File) -> None:
    limit = need(f, "limit", "text", required=False)  # the run's limit state (an analytic one's name: library use)
    need(f, "method", "choice", required=False, choices=CLI_METHODS)
    for key in ("seed", "max_evaluations", "samples_per_level", "steps"):
        need(f, key, "count", required=False)
    for key in ("config_toml", "config_sha256", "command", "created"):
        need(f, key, "text", required=False)
    reliability = _group(f, "reliability")
    names = list(reliability)
    if len(names) != 1 or (limit is not None and names != [limit]) or (limit is None and names[0] not in LIMIT_STATES):
        expected = repr(limit) if limit is not None else f"one of {', '.join(LIMIT_STATES)}"
        raise _Bad(f"/reliability: holds {shown(names)}, expected the one limit state of the run ({expected})")
    limit = names[0]
    group = _group(f, f"reliability/{limit}")
    _estimate_attrs(group)
    _diagnostics(_group(f, f"reliability/{limit}/diagnostics"), int(group.attrs["evaluations"]))


def check_reliability_sweep(f: h5py.File) -> None:
    need(f, "parameter", "choice", choices=SWEEP_PARAMETERS)
    need(f, "limit_state", "choice", choices=tuple(LIMIT_STATES))
    need(f, "method", "choice", choices=CLI_METHODS)
    values = array(f, "value", "f", (None,), finite=True)
    n = len(values)
    if n == 0:
        raise _Bad("dataset /value: holds no point")
    cols = {}
    for name in f:
        if name != "value":
            cols[name] = array(f, name, "f", (n,), required=name in RARE_SWEEP_COLUMNS,
                               **({"low": 0.0, "high": 1.0} if name in PROBABILITY_NAMES + ("paper",) else {}))
    for name in RARE_SWEEP_COLUMNS[1:]:
        cols.setdefault(name, array(f, name, "f", (n,)))
    if np.any(cols["coefficient_of_variation"] < 0):
        raise _Bad("dataset /coefficient_of_variation: negative values")
    whole("dataset /evaluations", np.nan_to_num(cols["evaluations"]))
    intervals("/ (columns pf_lower, failure_probability, pf_upper)", cols["pf_lower"], cols["failure_probability"],
              cols["pf_upper"])


def check_sensitivity(f: h5py.File) -> None:
    outputs = need(f, "outputs", "text").split(",")
    base = need(f, "base_samples", "count", low=1)
    need(f, "valid_rows", "count", high=base)
    need(f, "dropped_rows", "count", high=base)
    need(f, "evaluations", "count")
    need(f, "bootstrap", "count")
    need(f, "confidence", "real", low=1e-12, high=1 - 1e-12)
    factors = array(f, "factor", "s", (None,))
    n = len(factors)
    if n == 0:
        raise _Bad("dataset /factor: holds no factor")
    array(f, "is_group", "i", (n,), low=0, high=1)
    from flaptaichi.storage.sensitivity_file import COLUMNS

    for output in outputs:
        g = _group(f, f"indices/{output}")
        need(g, "mean", "real", nan=True)
        need(g, "variance", "real", nan=True, low=0.0)
        need(g, "stable", "flag")
        for column in COLUMNS:
            array(g, column, "f", (n,))
    sizes = array(_group(f, "convergence"), "base_samples", "f", (None,), finite=True, low=1)
    for output in outputs:
        g = _group(f, f"convergence/{output}")
        for column in ("first_order", "total_order"):
            array(g, column, "f", (len(sizes), n))


def check_reliability_sensitivity(f: h5py.File) -> None:
    from flaptaichi.storage.sensitivity_file import SCORE_COLUMNS

    names = array(f, "input", "s", (None,))
    n = len(names)
    groups = [name for name in f if name != "input"]
    if not groups:
        raise _Bad("holds no limit state group")
    for name in groups:
        if name not in (*LIMIT_STATES, "series"):
            raise _Bad(f"/{name}: not a limit state (expected {', '.join(LIMIT_STATES)} or series)")
        g = _group(f, name)
        need(g, "failure_probability", "probability")
        need(g, "samples", "count", low=1)
        for column in g:
            array(g, column, "f", (n,), required=False)
        for column in SCORE_COLUMNS:
            array(g, column, "f", (n,))
        for key in g.attrs:
            if key.startswith("form_beta_"):
                need(g, key, "real")


def check_life(f: h5py.File) -> None:
    from flaptaichi.storage.life_file import RELIABILITY_UNITS

    need(f, "config_toml", "text")
    need(f, "samples", "count", low=1)
    need(f, "evaluations", "count")
    need(f, "method", "choice", required=False, choices=("crude", "is", "subset"))
    flights = array(f, "flights", "i", (None,), low=0)
    n = len(flights)
    if n == 0 or np.any(np.diff(flights) <= 0):
        raise _Bad("dataset /flights: expected flight counts in ascending order, one at least")
    reliability = _group(f, "reliability")
    if not len(reliability):
        raise _Bad("/reliability: holds no limit state")
    for name in reliability:
        if name not in LIMIT_STATES:
            raise _Bad(f"/reliability/{name}: not a limit state (expected {', '.join(LIMIT_STATES)})")
        g = _group(f, f"reliability/{name}")
        cols = {c: array(g, c, "f", (n,), **({"low": 0.0, "high": 1.0} if c in PROBABILITY_NAMES else {}))
                for c in RELIABILITY_UNITS}
        for c in ("failures", "samples", "unsimulated"):
            whole(f"dataset {g.name}/{c}", cols[c])
        if np.any(cols["failures"] > cols["samples"]) or np.any(cols["samples"] < 1):
            raise _Bad(f"{g.name}: expected 0 <= failures <= samples and samples >= 1 at every flight count")
        intervals(g.name, cols["ci_low"], cols["reliability"], cols["ci_high"])
    wear = _group(f, "wear")
    for name in (*(f"hinge_{h}" for h in HINGES), "track", "projected"):
        array(wear, name, "f", (n,), finite=True)
    for name in wear:
        array(wear, name, "f", (n,), finite=True)
    if "rare" in f:
        for name in _group(f, "rare"):
            if name not in reliability:
                raise _Bad(f"/rare/{name}: no /reliability/{name} beside it")
            g = _group(f, f"rare/{name}")
            cols = {c: array(g, c, "f", (n,), **({"low": 0.0, "high": 1.0} if c in PROBABILITY_NAMES else {}))
                    for c in LIFE_RARE_COLUMNS}
            whole(f"dataset {g.name}/evaluations", cols["evaluations"])
            intervals(g.name, cols["pf_lower"], cols["failure_probability"], cols["pf_upper"])


def check_nominal(f: h5py.File) -> None:
    steps = need(f, "steps", "count", low=1)
    array(f, "time", "f", (steps + 1,), finite=True)
    nominal = _group(f, "nominal")
    for name, _ in CHANNELS:
        array(nominal, name, "f", (steps + 1,))
    for sub in ("state", "unknowns"):
        group = _group(f, f"nominal/{sub}")
        for name in group:
            array(group, name, "f", (steps + 1,))


def check_sweep(f: h5py.File) -> None:
    need(f, "parameter", "choice", choices=SWEEP_PARAMETERS)
    values = array(f, "value", "f", (None,), finite=True)
    for name in f:
        if name not in ("value", "points"):
            array(f, name, "f", (len(values),))
    _group(f, "points")


CHECKS: dict[str, Callable[[h5py.File], None]] = {
    "flaptaichi-reliability": check_reliability,
    "flaptaichi-reliability-sweep": check_reliability_sweep,
    "flaptaichi-sensitivity": check_sensitivity,
    "flaptaichi-reliability-sensitivity": check_reliability_sensitivity,
    "flaptaichi-life": check_life,
    "flaptaichi-nominal": check_nominal,
    "flaptaichi-sweep": check_sweep,
}


def check_version(path: Path, f: h5py.File) -> None:
    """StoreError unless the file's format_version is one this release reads."""
    version = f.attrs.get("format_version")
    version = version.item() if isinstance(version, np.generic) else version
    if not (_is_int(version) and int(version) in KNOWN_VERSIONS):
        raise StoreError(f"file {shown_path(path)}: format_version = {shown(version)}: this flaptaichi reads "
                         f"version {', '.join(map(str, KNOWN_VERSIONS))}; use the flaptaichi that wrote it")


def check_size(path: Path, f: h5py.File) -> None:
    """StoreError if the datasets of the file declare more bytes than this machine's memory can hold."""
    needed = nbytes(f)
    if needed > memory.limit_bytes():
        raise StoreError(f"file {shown_path(path)}: reading it needs {memory.gib(needed)} of memory, more than the "
                         f"{memory.gib(memory.limit_bytes())} available")


def check_file(path: Path, f: h5py.File, kind: str) -> None:
    """The checks every format shares, then the format's own schema (CHECKS; `mc` files: schema.check_mc)."""
    check_links(path, f)
    check_version(path, f)
    check_size(path, f)
    if kind in CHECKS:
        try:
            CHECKS[kind](f)
        except _Bad as bad:
            raise StoreError(f"file {shown_path(path)}: {bad}") from None
