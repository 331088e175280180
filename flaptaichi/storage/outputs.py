"""The output checks every writer goes through (those `mc` has had since its hardening): before any work, the
result path and the files written beside it name regular files or nothing yet (not '', '/', a directory, a device,
a FIFO or a socket, with or without --force); before any HDF5 write, the device has room for the file's bound
(libhdf5 can crash the process when the disk fills under it); the file appears whole (PATH.tmp, renamed) or not.
"""
from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from flaptaichi.storage.files import atomic_file, check_output_path, require_space


def check_outputs(out: Path, beside: Iterable[Path] = (), option: str = "--out") -> None:
    """StoreError (one line) unless `out` and every file written `beside` it can be written as a result."""
    check_output_path(Path(out), option)
    for path in beside:
        check_output_path(Path(path), f"{option} (a file written beside it)")


def data_bytes(*values: Any) -> int:
    """Bytes of raw data in arrays, lists of numbers or (nested) dicts of them: the bound of an HDF5 file's data."""
    total = 0
    for value in values:
        if isinstance(value, dict):
            total += data_bytes(*value.values())
        else:
            total += np.asarray(value).nbytes
    return total


@contextmanager
def h5_output(path: Path, raw_bytes: int) -> Iterator[Path]:
    """The temporary file to write the HDF5 file `path` through, once the free space for `raw_bytes` of data is
    checked (DiskFull, one line, otherwise); renamed to `path` when the block ends, removed if it fails."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    require_space(path, raw_bytes)
    with atomic_file(path) as tmp:
        yield tmp
