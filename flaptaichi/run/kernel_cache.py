"""Small per-configuration kernel results kept on disk, so that a warm start traces no kernel for them.

A result is keyed by a digest of its input arrays and of the kernel sources (flaptaichi.kernels/*.py): any change
to either recomputes it. The folder is $FLAPTAICHI_CACHE, else ~/.cache/flaptaichi; an unwritable folder only
costs the recomputation.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

_SOURCES: dict[str, bytes] = {}


def _kernel_digest() -> bytes:
    if "digest" not in _SOURCES:
        spec = importlib.util.find_spec("flaptaichi.kernels")
        folder = Path(next(iter(spec.submodule_search_locations)))
        h = hashlib.sha256()
        for path in sorted(folder.glob("*.py")):
            h.update(path.name.encode() + path.read_bytes())
        _SOURCES["digest"] = h.digest()
    return _SOURCES["digest"]


def cache_dir() -> Path:
    return Path(os.environ.get("FLAPTAICHI_CACHE") or Path.home() / ".cache" / "flaptaichi")


def cached(kind: str, inputs: tuple[np.ndarray, ...], compute: Callable[[], np.ndarray]) -> np.ndarray:
    """compute()'s array, read from disk when the same kind, inputs and kernel sources were computed before.
    Only finite results are stored."""
    h = hashlib.sha256(kind.encode() + _kernel_digest())
    for a in inputs:
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    path = cache_dir() / f"{kind}-{h.hexdigest()[:32]}.npy"
    try:
        return np.load(path)
    except (OSError, ValueError):
        pass
    value = compute()
    if np.all(np.isfinite(value)):
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
            with open(tmp, "wb") as f:
                np.save(f, value)
            os.replace(tmp, path)
        except OSError:
            pass
    return value
