"""The storage layer's errors (below every other layer, so any module may raise or catch them)."""
from __future__ import annotations

import errno

_FULL = (errno.ENOSPC, errno.EDQUOT)


class StoreError(ValueError):
    """A result or checkpoint file is missing, corrupt, foreign, or does not match the run."""


class DiskFull(StoreError):
    """The device of an output ran out of space (or quota); what was finished before is kept."""


def is_disk_full(exc: BaseException) -> bool:
    """True for ENOSPC / EDQUOT, also when h5py reports it only in its message."""
    if isinstance(exc, OSError) and exc.errno in _FULL:
        return True
    text = str(exc)
    return isinstance(exc, (OSError, RuntimeError)) and ("No space left" in text or "Disk quota" in text)
