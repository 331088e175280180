"""Allowed ranges of the values that both the config schema and the command line accept (one definition each)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """low <= v <= high (v < high when high_open)."""

    low: float
    high: float
    high_open: bool = False

    def contains(self, value: float) -> bool:
        return self.low <= value and (value < self.high if self.high_open else value <= self.high)

    def text(self) -> str:
        return f"[{self.low}, {self.high}{')' if self.high_open else ']'}"


MU = Range(0.0, 1.0, high_open=True)      # friction.mu, --mu, sweep friction --values
WEAR = Range(0.0, 0.1)                    # wear.delta (m), --wear, sweep wear --values
STEPS = Range(4, 1_000_000)              # time.steps, --steps
WORKER_TIMEOUT = Range(0.1, 86_400)     # --worker-timeout (s)
