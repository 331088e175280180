"""Where a result came from: package versions, the git commit of an installed checkout, the creation time."""
from __future__ import annotations

import platform
import subprocess
from datetime import datetime, timezone
from pathlib import Path

import h5py
import numpy as np

PACKAGE_DIR = Path(__file__).resolve().parents[1]


def git_commit() -> str:
    """The commit of the source flaptaichi runs from: HEAD of its git checkout when it runs from one (an editable
    install), else the commit setuptools-scm recorded when it was built (pip install . from a clone); '' if neither."""
    head = _checkout_head()
    return head if head is not None else _built_commit()


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], capture_output=True, text=True, timeout=5, cwd=PACKAGE_DIR)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def _checkout_head() -> str | None:
    """HEAD of the checkout whose `flaptaichi/` folder this package is; None for an installed copy (which may sit
    inside some other repository, e.g. a virtual environment in a clone)."""
    top = _git("rev-parse", "--show-toplevel")
    if not top or (Path(top).resolve() / "flaptaichi") != PACKAGE_DIR:
        return None
    return _git("rev-parse", "HEAD")


def _built_commit() -> str:
    try:
        from flaptaichi._version import git_commit as commit
    except ImportError:  # built outside git, or not built at all
        return ""
    commit = str(commit or "")
    return commit[1:] if commit.startswith("g") else commit  # setuptools-scm writes git nodes as g<sha>


def versions() -> dict[str, str]:
    """flaptaichi, Taichi, NumPy, h5py and Python versions."""
    import taichi

    from flaptaichi.version import __version__

    return {"flaptaichi_version": __version__, "taichi_version": taichi.__version__,
            "numpy_version": np.__version__, "h5py_version": h5py.__version__,
            "python_version": platform.python_version()}


def created() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")
