"""Running the installed `flaptaichi` command line from the tests (from the tests directory, so the source tree
is not what gets imported)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
ENV = {**os.environ, "TI_SKIP_VERSION_CHECK": "ON"}


def cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """One command line, run to completion."""
    return subprocess.run([sys.executable, "-m", "flaptaichi", *args], capture_output=True, text=True,
                          timeout=timeout, env=ENV, cwd=HERE)


def cli_background(*args: str) -> subprocess.Popen:
    """One command line, started and left running."""
    return subprocess.Popen([sys.executable, "-m", "flaptaichi", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=ENV, cwd=HERE)


def cli_many(calls: list[tuple[str, ...]], timeout: float = 120) -> list[subprocess.CompletedProcess]:
    """Several independent command lines at once."""
    procs = [cli_background(*args) for args in calls]
    out = []
    for args, proc in zip(calls, procs, strict=False):
        stdout, stderr = proc.communicate(timeout=timeout)
        out.append(subprocess.CompletedProcess(args, proc.returncode, stdout, stderr))
    return out


def assert_user_error(result: subprocess.CompletedProcess, *words: str) -> None:
    """Exit code 2 and one line on stderr, starting 'flaptaichi: error: ' and holding every word."""
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, (result.args, result.returncode, result.stderr)
    assert len(lines) == 1 and lines[0].startswith("flaptaichi: error: "), (result.args, result.stderr)
    assert "Traceback" not in result.stderr
    for word in words:
        assert word in lines[0], (word, lines[0])
