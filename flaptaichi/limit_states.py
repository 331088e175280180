"""The paper's two limit states and their reliability estimates over a set of samples."""
from __future__ import annotations

import numpy as np

from .config import Config
from .reliability import ReliabilityEstimate, estimate

LIMIT_STATES = ("deflection_accuracy", "seizure")


def failed(name: str, outputs: dict[str, np.ndarray], config: Config) -> np.ndarray:
    """Failure indicator per sample: |take-off deflection error| > [dtheta] (deg), or T > [T] (N m)."""
    if name == "deflection_accuracy":
        return np.abs(outputs["takeoff_deflection_error_deg"]) > config.limits.deflection_error_deg
    if name == "seizure":
        return outputs["seizure_torque"] > config.limits.seizure_torque
    raise ValueError(f"limit state {name!r}: allowed {', '.join(LIMIT_STATES)}")


def reliabilities(outputs: dict[str, np.ndarray], status: np.ndarray,
                  config: Config) -> dict[str, ReliabilityEstimate]:
    """Crude Monte Carlo estimate of each limit state over the samples that simulated (status 0)."""
    valid = status == 0
    return {name: estimate(failed(name, outputs, config) & valid, valid, config.limits.confidence)
            for name in LIMIT_STATES}
