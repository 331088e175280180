"""Terminal output of a run: the progress bar (flaptaichi.progress, shared with the Python API)."""
from __future__ import annotations

from flaptaichi.progress import bar as bar
