"""The `flaptaichi` command's entry point: Ctrl-C while the command line is still importing (Taichi, NumPy, SciPy
take seconds) is one line and exit code 130, not a traceback."""
from __future__ import annotations

import os
import sys

INTERRUPTED = "flaptaichi: error: interrupted (Ctrl-C) while starting; nothing was written\n"


def main() -> None:
    try:
        from flaptaichi.cli.app import main as run
    except KeyboardInterrupt:
        sys.stderr.write(INTERRUPTED)
        sys.stderr.flush()
        # at once: a half-imported extension (Taichi) may re-raise the interrupt while the interpreter shuts down,
        # which ends the process by SIGINT (-2) instead of exit code 130; nothing of ours is open to flush
        os._exit(130)
    run()
