"""The paper's two limit states as objects: what each reads, its threshold, its margin g (g < 0: failure).

A `LimitState` is the one place that knows how a per-sample output turns into failure; the Monte Carlo job,
the studies, the figures, the report and every estimator read it from `LIMIT_STATES`.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from flaptaichi.model.config import Config, Limits


@dataclass(frozen=True)
class LimitState:
    """A limit state on one per-sample output y with threshold c from `config.limits`.

    margin g = c - |y| (two-sided) or c - y; the sample fails when g < 0, i.e. |y| > c or y > c (strict, as
    the paper's "exceeds"). NaN outputs (samples that did not simulate) have NaN margins and never count as
    failures here: the valid mask is the caller's.
    """

    name: str
    label: str
    output: str
    unit: str
    threshold_field: str
    two_sided: bool
    symbol: str

    def threshold(self, limits: Limits) -> float:
        """The allowed value [dtheta] (deg) or [T] (N m)."""
        return float(getattr(limits, self.threshold_field))

    def margin_of(self, values: np.ndarray, limits: Limits) -> np.ndarray:
        """g for an array of the output's values (same unit as the output)."""
        values = np.asarray(values, dtype=float)
        return self.threshold(limits) - (np.abs(values) if self.two_sided else values)

    def margin(self, outputs: Mapping[str, np.ndarray], config: Config) -> np.ndarray:
        """g per sample from the per-sample outputs (name -> array)."""
        return self.margin_of(outputs[self.output], config.limits)

    def failed(self, outputs: Mapping[str, np.ndarray], config: Config) -> np.ndarray:
        """Failure flag per sample: g < 0 (False for NaN)."""
        return self.margin(outputs, config) < 0.0

    def title(self, limits: Limits) -> str:
        """Label with its threshold, e.g. 'deflection accuracy (|err| ≤ 1.5°)'."""
        unit = "°" if self.unit == "deg" else f" {self.unit.replace(' ', '·')}"
        return f"{self.label} ({self.symbol} ≤ {self.threshold(limits):g}{unit})"


DEFLECTION_ACCURACY = LimitState(
    name="deflection_accuracy", label="deflection accuracy", output="takeoff_deflection_error_deg", unit="deg",
    threshold_field="deflection_error_deg", two_sided=True, symbol="|err|")
SEIZURE = LimitState(
    name="seizure", label="seizure", output="seizure_torque", unit="N m",
    threshold_field="seizure_torque", two_sided=False, symbol="T")

#: Every limit state by name, in report order.
LIMIT_STATES: dict[str, LimitState] = {ls.name: ls for ls in (DEFLECTION_ACCURACY, SEIZURE)}


def limit_state(name: str) -> LimitState:
    """The limit state called `name`; ValueError naming the allowed ones otherwise."""
    try:
        return LIMIT_STATES[name]
    except KeyError:
        raise ValueError(f"limit state {name!r}: allowed {', '.join(LIMIT_STATES)}") from None
