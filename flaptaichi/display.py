"""Text that came from outside (a command line, a config file, a result file) made safe to print on one line."""
from __future__ import annotations

from typing import Any

SHOWN_CHARS = 80   # an offending value is echoed up to this many characters
PATH_CHARS = 300   # a file name, up to this many


def printable(text: str) -> str:
    """`text` with newlines, tabs, terminal escape sequences and other control characters written as escapes."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def shown(value: Any, limit: int = SHOWN_CHARS) -> str:
    """repr(value) for an error message: control characters escaped, cut to `limit` characters."""
    if isinstance(value, str):
        text = printable(repr(value[:limit + 1]))  # (a 50 MB value is not copied whole)
        if len(value) <= limit and len(text) <= limit + 2:
            return text
        return f"{text[:limit]}... ({len(value)} characters)"
    try:
        full = repr(value)
    except RecursionError:
        return f"<a {type(value).__name__} nested too deeply to print>"
    text = printable(full)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(full)} characters)"


def shown_path(path: Any) -> str:
    """A file name for an error message: quoted, escaped, cut to PATH_CHARS."""
    return shown(str(path), PATH_CHARS)
