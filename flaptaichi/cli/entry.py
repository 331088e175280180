"""The `flaptaichi` command's entry point: Ctrl-C while the command line is still importing (Taichi, NumPy, SciPy
take seconds) is one line and exit code 130, not a traceback."""
from __future__ import annotations

import sys

INTERRUPTED = "flaptaichi: error: interrupted (Ctrl-C) while starting; nothing was written\n"


def main() -> None:
    try:
        from flaptaichi.cli.app import main as run
    except KeyboardInterrupt:
        sys.stderr.write(INTERRUPTED)
        sys.exit(130)
    run()
