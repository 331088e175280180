"""The fitted parameters: any real-valued config key (dotted TOML path) with its bounds, and applying values."""
from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

from flaptaichi.calibration.targets import TargetError
from flaptaichi.model.config import Config, parse_config, to_toml

#: Keys every target sets itself (its wear, mu and threshold columns): fitting them is meaningless.
CONDITION_KEYS = ("wear.delta", "friction.mu", "limits.deflection_error_deg", "limits.seizure_torque")
#: Default bounds of a key given without LOW:HIGH: this fraction either side of its current value.
DEFAULT_SPAN = 0.5


@dataclass(frozen=True)
class Parameter:
    """One fitted config key, its bounds and its start value (the config's value, moved inside the bounds)."""

    key: str
    low: float
    high: float
    start: float

    def to_unit(self, value: float) -> float:
        """Position within the bounds, 0 at low and 1 at high."""
        return (value - self.low) / (self.high - self.low)

    def from_unit(self, z: float) -> float:
        return self.low + z * (self.high - self.low)


def _raw(config: Config) -> dict[str, Any]:
    return tomllib.loads(to_toml(config))


def current_value(config: Config, key: str) -> float:
    """The config's value of a real-valued dotted key; TargetError (for --vary) otherwise."""
    node: Any = _raw(config)
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise TargetError(f"--vary {key}: no such config key")
        node = node[part]
    if isinstance(node, bool) or not isinstance(node, float):
        raise TargetError(f"--vary {key}: value {node!r} is not a real number (only real-valued keys can be fitted)")
    if key in CONDITION_KEYS:
        raise TargetError(f"--vary {key}: set by every target (its wear, mu and threshold columns); "
                          "it cannot be fitted")
    return node


def _bound(key: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TargetError(f"--vary {key}={text}: bounds must be numbers, as KEY=LOW:HIGH") from None
    if not math.isfinite(value):
        raise TargetError(f"--vary {key}={text}: bounds must be finite numbers")
    return value


def parse_vary(text: str, config: Config) -> Parameter:
    """KEY or KEY=LOW:HIGH; without bounds, ±DEFAULT_SPAN of the current (non-zero) value."""
    key, _, bounds = text.partition("=")
    key = key.strip()
    value = current_value(config, key)
    if bounds:
        low_text, sep, high_text = bounds.partition(":")
        if not sep:
            raise TargetError(f"--vary {text}: bounds must be LOW:HIGH")
        low, high = _bound(key, low_text), _bound(key, high_text)
    elif value != 0.0:
        low, high = sorted((value * (1 - DEFAULT_SPAN), value * (1 + DEFAULT_SPAN)))
    else:
        raise TargetError(f"--vary {key}: its value is 0, give bounds as {key}=LOW:HIGH")
    if not low < high:
        raise TargetError(f"--vary {text}: need LOW < HIGH")
    for bound in (low, high):
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):  # an overflowing bound is refused below,
                warnings.simplefilter("ignore")                      # in one line, not with NumPy's warning
                apply(config, {key: bound})
        except ValueError as exc:
            raise TargetError(f"--vary {text}: bound {bound:g} is not allowed ({exc})") from None
    start = value if low <= value <= high else 0.5 * (low + high)
    return Parameter(key, low, high, start)


def apply(config: Config, values: dict[str, float]) -> Config:
    """A copy of config with the dotted keys set to values, validated like a file (ConfigError otherwise)."""
    raw = _raw(config)
    for key, value in values.items():
        *path, leaf = key.split(".")
        node = raw
        for part in path:
            node = node[part]
        node[leaf] = float(value)
    new = parse_config(raw)
    return dataclasses.replace(new, toml_text=to_toml(new))
