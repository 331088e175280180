"""Validation of command-line values: each problem is one line naming the option, the value and what is allowed."""
from __future__ import annotations

import math
import re

from flaptaichi.model.constraints import Range


class OptionError(ValueError):
    """A command-line option has a value outside what it allows."""


_COUNT = re.compile(r"^\s*(\d[\d_]*)(?:\.0*)?(?:[eE]\+?(\d+))?\s*$")


def count(option: str, text: str, low: int = 1, high: int = 10**9) -> int:
    """A whole number written as 100000, 100_000 or 1e5, with low <= n <= high."""
    match = _COUNT.match(text)
    allowed = f"must be a whole number in [{low}, {high:.0e}] (e.g. 1e5, 100000, 100_000)"
    if (not match or "__" in match.group(1) or match.group(1).endswith("_")
            or len(match.group(1)) > 24 or len(match.group(2) or "") > 2):
        raise OptionError(f"{option} = {text!r}: {allowed}")
    value = int(match.group(1).replace("_", "")) * 10 ** int(match.group(2) or 0)
    if not low <= value <= high:
        raise OptionError(f"{option} = {text!r}: {allowed}")
    return value


def number(option: str, text: str, allowed: Range) -> float:
    """A finite float within `allowed`."""
    message = f"must be a number in {allowed.text()}"
    try:
        value = float(text)
    except ValueError:
        raise OptionError(f"{option} = {text!r}: {message}") from None
    if not math.isfinite(value) or not allowed.contains(value):
        raise OptionError(f"{option} = {text!r}: {message}")
    return value


def choice(option: str, text: str, allowed: tuple[str, ...]) -> str:
    if text not in allowed:
        raise OptionError(f"{option} = {text!r}: must be one of {', '.join(allowed)}")
    return text


def value_range(option: str, text: str, allowed: Range) -> list[float]:
    """'start:stop:step' (inclusive stop) or 'a,b,c' -> values, each within `allowed`."""
    form = "must be START:STOP:STEP (STEP > 0, STOP >= START) or a comma-separated list of numbers"
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0] or not all(map(math.isfinite, parts)):
                raise ValueError
            start, stop, step = parts
            n = int(math.floor((stop - start) / step + 1e-9)) + 1
            if n > 1000:
                raise ValueError
            values = [round(start + i * step, 12) for i in range(n)]
        else:
            values = [float(p) for p in text.split(",") if p.strip()]
            if not values or not all(map(math.isfinite, values)):
                raise ValueError
    except ValueError:
        raise OptionError(f"{option} = {text!r}: {form}") from None
    for v in values:
        if not allowed.contains(v):
            raise OptionError(f"{option} = {text!r}: every value must be in {allowed.text()}")
    if len(set(values)) != len(values):
        raise OptionError(f"{option} = {text!r}: every value must appear once")
    return values
