"""The values an option takes, parsed and checked for the Python API and the command line alike: each problem is one
line (OptionError) naming the option, the value and what is allowed."""
from __future__ import annotations

import math
import re

from flaptaichi.display import shown
from flaptaichi.model.constraints import OptionError as OptionError  # (raised by the run layer too)
from flaptaichi.model.constraints import Range

MAX_VALUES = 1000  # values of one range
MIN_STEP = 1e-12   # values are rounded to 12 decimals, so a finer step would repeat values
_COUNT = re.compile(r"^\s*(\d[\d_]*)(?:\.0*)?(?:[eE]\+?(\d+))?\s*$")


def count(option: str, text: str, low: int = 1, high: int = 10**9) -> int:
    """A whole number written as 100000, 100_000 or 1e5, with low <= n <= high."""
    match = _COUNT.match(text)
    allowed = f"must be a whole number in [{low}, {high:.0e}] (e.g. 1e5, 100000, 100_000)"
    if (not match or "__" in match.group(1) or match.group(1).endswith("_")
            or len(match.group(1)) > 24 or len(match.group(2) or "") > 2):
        raise OptionError(f"{option} = {shown(text)}: {allowed}")
    value = int(match.group(1).replace("_", "")) * 10 ** int(match.group(2) or 0)
    if not low <= value <= high:
        raise OptionError(f"{option} = {shown(text)}: {allowed}")
    return value


def number(option: str, text: str, allowed: Range) -> float:
    """A finite float within `allowed`."""
    message = f"must be a number in {allowed.text()}"
    try:
        value = float(text)
    except ValueError:
        raise OptionError(f"{option} = {shown(text)}: {message}") from None
    if not math.isfinite(value) or not allowed.contains(value):
        raise OptionError(f"{option} = {shown(text)}: {message}")
    return value


def choice(option: str, text: str, allowed: tuple[str, ...]) -> str:
    if text not in allowed:
        raise OptionError(f"{option} = {shown(text)}: must be one of {', '.join(allowed)}")
    return text


def value_range(option: str, text: str, allowed: Range) -> list[float]:
    """'start:stop:step' (inclusive stop) or 'a,b,c' -> values, each within `allowed`; at most MAX_VALUES."""
    form = "must be START:STOP:STEP (STEP > 0, STOP >= START) or a comma-separated list of numbers"
    too_many = (f"must be START:STOP:STEP with STEP >= {MIN_STEP:g} giving at most {MAX_VALUES} values, or a list "
                f"of at most {MAX_VALUES} (values are kept to 12 decimals)")
    try:
        parts = [float(p) for p in text.split(":")] if ":" in text else [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise OptionError(f"{option} = {shown(text)}: {form}") from None
    if not parts or not all(map(math.isfinite, parts)) or (":" in text and (
            len(parts) != 3 or parts[1] < parts[0])):
        raise OptionError(f"{option} = {shown(text)}: {form}")
    if ":" in text:
        start, stop, step = parts
        n_float = (stop - start) / step + 1e-9 if step > 0 else math.inf
        if not step >= MIN_STEP or not n_float < MAX_VALUES:  # (a denormal step may read as 0 under flush-to-zero)
            raise OptionError(f"{option} = {shown(text)}: {too_many}")
        values = [round(start + i * step, 12) for i in range(int(math.floor(n_float)) + 1)]
    else:
        values = parts
        if len(values) > MAX_VALUES:
            raise OptionError(f"{option} = {shown(text)}: {too_many}")
    for v in values:
        if not allowed.contains(v):
            raise OptionError(f"{option} = {shown(text)}: every value must be in {allowed.text()}")
    if len(set(values)) != len(values):
        raise OptionError(f"{option} = {shown(text)}: every value must appear once")
    return values


SAMPLES_MEANING = "Model samples (random mechanisms)"  # what --samples counts, in every command's help


def refuse_resume_with_force(resume: bool, force: bool, error: type[Exception] = OptionError,
                             what: str = "run", instead: str = "discards it and starts again") -> None:
    """--resume with --force: one line naming both (raised as `error`, the caller's kind of input error)."""
    if resume and force:
        raise error(f"--resume and --force: use one of them (--resume finishes the interrupted {what}, --force "
                    f"{instead})")
