"""Calibration targets: a CSV table of measured reliabilities or output statistics at stated conditions.

Format (one header line; lines starting with '#' are comments), one target per row:

    limit_state,wear,mu,threshold,statistic,value,samples

- limit_state: `deflection_accuracy` (variable: take-off deflection error, deg) or `seizure` (variable: the
  largest drive torque T in the seizure window, N m).
- wear (m) and mu: the condition (wear.delta and friction.mu of that point).
- threshold: the limit state's allowed value ([Δθ] in deg or [T] in N m); required for `reliability`, ignored
  (may be empty) for `mean` and `std`.
- statistic: `reliability` (value in [0, 1]), `mean` or `std` (of the limit state's variable, in its unit).
- samples: how many trials the measured value comes from (its sampling error enters the fit's weights).
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from flaptaichi.display import shown, shown_path
from flaptaichi.model.config import Config, ConfigError
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.storage.text_files import TextFileError, read_small_text

COLUMNS = ("limit_state", "wear", "mu", "threshold", "statistic", "value", "samples")
STATISTICS = ("reliability", "mean", "std")
SHIPPED = ("paper_table2", "paper_table3")
MAX_TARGETS = 1000   # rows of one target file: each is a model condition simulated at --samples samples


class TargetError(ValueError):
    """A target file is missing, malformed, or states a condition the configuration cannot express."""


@dataclass(frozen=True)
class TargetPoint:
    """One measured value: `statistic` of `limit_state` at (wear m, mu), from `samples` trials."""

    source: str
    line: int
    limit_state: str
    wear: float
    mu: float
    threshold: float
    statistic: str
    value: float
    samples: int

    @property
    def label(self) -> str:
        """E.g. 'paper_table2.csv:3 deflection_accuracy reliability at wear 0.004, mu 0.05'."""
        return (f"{self.source}:{self.line} {self.limit_state} {self.statistic} at wear {self.wear:g}, "
                f"mu {self.mu:g}")


def shipped_path(name: str) -> Path:
    """The shipped target table `name` (paper_table2 or paper_table3)."""
    return Path(str(resources.files("flaptaichi.configs").joinpath("targets", f"{name}.csv")))


def resolve(path: str | Path) -> Path:
    """An existing file, or a shipped table's name (`paper_table2`, `paper_table3.csv`)."""
    path = Path(path)
    if path.exists():
        return path
    name = path.name.removesuffix(".csv")
    if path.parent == Path(".") and name in SHIPPED:
        return shipped_path(name)
    raise TargetError(f"--target {str(path)!r}: no such file (shipped tables: {', '.join(SHIPPED)})")


def _number(where: str, column: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TargetError(f"{where}: {column} = {shown(text)}: must be a number") from None
    if not math.isfinite(value):
        raise TargetError(f"{where}: {column} = {shown(text)}: must be a finite number")
    return value


def _samples(where: str, text: str) -> int:
    value = _number(where, "samples", text)
    if value < 2 or value != int(value):
        raise TargetError(f"{where}: samples = {text!r}: must be an integer >= 2")
    return int(value)


def _point(source: str, line: int, row: dict[str, str]) -> TargetPoint:
    where = f"{source}:{line}"
    name, statistic = row["limit_state"].strip(), row["statistic"].strip()
    if name not in LIMIT_STATES:
        raise TargetError(f"{where}: limit_state = {name!r}: allowed {', '.join(LIMIT_STATES)}")
    if statistic not in STATISTICS:
        raise TargetError(f"{where}: statistic = {statistic!r}: allowed {', '.join(STATISTICS)}")
    value = _number(where, "value", row["value"])
    threshold = math.nan
    if statistic == "reliability":
        if not 0.0 <= value <= 1.0:
            raise TargetError(f"{where}: value = {row['value']!r}: a reliability must be in [0, 1]")
        threshold = _number(where, "threshold", row["threshold"])
        if threshold <= 0:
            raise TargetError(f"{where}: threshold = {row['threshold']!r}: must be > 0")
    elif statistic == "std" and value <= 0:
        raise TargetError(f"{where}: value = {row['value']!r}: a std must be > 0")
    return TargetPoint(source, line, name, _number(where, "wear", row["wear"]), _number(where, "mu", row["mu"]),
                       threshold, statistic, value, _samples(where, row["samples"]))


def _rows(path: Path, text: str) -> list[tuple[int, list[str]]]:
    """(line number, cells) of every row that is not blank or a comment; a quoted field may not span lines."""
    rows = []
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        for cells in reader:
            line = reader.line_num
            if not any(c.strip() for c in cells) or cells[0].lstrip().startswith("#"):
                continue
            if any("\n" in c or "\r" in c for c in cells):
                raise TargetError(f"{shown(path.name)}:{line}: a quoted field spans lines; one row per line")
            rows.append((line, cells))
            if len(rows) > MAX_TARGETS + 1:
                raise TargetError(f"--target {shown_path(path)}: more than {MAX_TARGETS} target rows (each row is "
                                  "one model condition to simulate); split the table")
    except csv.Error as exc:
        raise TargetError(f"{shown(path.name)}:{reader.line_num}: not a CSV row ({exc})") from None
    return rows


def read_targets(path: str | Path) -> list[TargetPoint]:
    """The targets of one CSV file (format in the module docstring); TargetError naming file, line and column.
    The file is a regular file of at most MAX_TEXT_BYTES (storage.text_files), with each column once and at most
    MAX_TARGETS rows."""
    path = resolve(path)
    try:
        text = read_small_text(path, "--target")
    except TextFileError as exc:
        raise TargetError(str(exc)) from None
    rows = _rows(path, text)
    if not rows:
        raise TargetError(f"--target {shown_path(path)}: no header line (need columns {','.join(COLUMNS)})")
    header = [c.strip() for c in rows[0][1]]
    twice = sorted({c for c in header if header.count(c) > 1})
    if twice:
        raise TargetError(f"--target {shown_path(path)}: column {shown(twice[0])} appears more than once")
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise TargetError(f"--target {shown_path(path)}: missing columns {', '.join(missing)} "
                          f"(need {','.join(COLUMNS)})")
    points = []
    for line, cells in rows[1:]:
        if len(cells) != len(header):
            raise TargetError(f"{shown(path.name)}:{line}: {len(header)} columns expected, {len(cells)} found")
        points.append(_point(path.name, line, dict(zip(header, cells, strict=True))))
    if not points:
        raise TargetError(f"--target {shown_path(path)}: no target rows")
    return points


def check_expressible(points: list[TargetPoint], config: Config) -> None:
    """TargetError for the first point whose condition the configuration cannot take (wear or mu out of range)."""
    for point in points:
        try:
            config.with_values(mu=point.mu, wear=point.wear)
        except ConfigError as exc:
            raise TargetError(f"{point.source}:{point.line}: condition wear = {point.wear:g}, mu = {point.mu:g} "
                              f"cannot be expressed: {exc}") from None
