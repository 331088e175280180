"""Where a result came from: package versions, the git commit of an installed checkout, the creation time."""
from __future__ import annotations

import platform
import subprocess
from datetime import datetime, timezone
from pathlib import Path

import h5py
import numpy as np


def git_commit() -> str:
    """The commit of the source tree flaptaichi runs from, or '' outside a git checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).parent)
    except (OSError, subprocess.SubprocessError):
        return ""
    return out.stdout.strip() if out.returncode == 0 else ""


def versions() -> dict[str, str]:
    """flaptaichi, Taichi, NumPy, h5py and Python versions."""
    import taichi

    from flaptaichi import __version__

    return {"flaptaichi_version": __version__, "taichi_version": taichi.__version__,
            "numpy_version": np.__version__, "h5py_version": h5py.__version__,
            "python_version": platform.python_version()}


def created() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")
