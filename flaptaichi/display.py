"""Text that came from outside (a command line, a config file, a result file) made safe to print on one line."""
from __future__ import annotations

from typing import Any

SHOWN_CHARS = 80  # an offending value is echoed up to this many characters


def printable(text: str) -> str:
    """`text` with newlines, tabs, terminal escape sequences and other control characters written as escapes."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def shown(value: Any, limit: int = SHOWN_CHARS) -> str:
    """repr(value) for an error message: control characters escaped, cut to `limit` characters."""
    try:
        text = printable(repr(value))
    except RecursionError:
        return f"<a {type(value).__name__} nested too deeply to print>"
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"
