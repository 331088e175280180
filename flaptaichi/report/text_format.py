"""Number and table formatting shared by the report's Markdown sections."""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from flaptaichi.display import printable


def fmt(value: Any, spec: str = ".4g") -> str:
    """`value` formatted with `spec`; '–' for None, NaN or infinity; text as it is."""
    if value is None:
        return "–"
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(v):
        return "–"
    return format(v, spec)


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A Markdown pipe table (pipes in cells escaped)."""
    lines = ["| " + " | ".join(h.replace("|", "\\|") for h in header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(lines)


def attr_text(attrs: dict[str, Any], key: str, default: Any = "–") -> Any:
    """The attribute `key` as text safe in Markdown (no control characters, no code spans), `default` if absent."""
    value = attrs.get(key, default)
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, np.ndarray):
        value = ".".join(str(v) for v in value.tolist())
    return printable(str(value)).replace("`", "'")  # text from the file: no control characters, no code spans


def digits(n: int) -> int:
    """Decimal places that show a reliability estimated from `n` samples (3 at least)."""
    return max(3, math.ceil(math.log10(max(n, 10))))
