"""The flap's series system: it fails where either limit state fails (`reliability --limit both`).

Its components are the limit states' margins, each divided by its threshold (dimensionless, so that the
intermediate levels of subset simulation and the FORM search see comparable margins); the system margin is their
minimum, negative exactly where one of the limit states fails. Both outputs come from one limit-state kernel call.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from flaptaichi.model.config import Config
from flaptaichi.model.limit_states import DEFLECTION_ACCURACY, SEIZURE, limit_state
from flaptaichi.model.sampling import parameter_table
from flaptaichi.reliability.model import FlapLimitFunction
from flaptaichi.run import engine

SERIES = "series"  # the limit-state name of the series system in files and summaries


def failed(limit: str, outputs: Mapping[str, np.ndarray], config: Config) -> np.ndarray:
    """Per-sample failure flags of a limit state, or of the series system (either limit state fails) from both
    limit states' outputs."""
    if limit == SERIES:
        return DEFLECTION_ACCURACY.failed(outputs, config) | SEIZURE.failed(outputs, config)
    return limit_state(limit).failed(outputs, config)


class SeriesLimitFunction(FlapLimitFunction):
    """Deflection accuracy (two components) or seizure (one): three dimensionless margins per point."""

    def __init__(self, config: Config) -> None:
        super().__init__(config, DEFLECTION_ACCURACY.name)  # (the nominal take-off deflection: the error's origin)
        self.n_components = 3

    def _components(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        params = parameter_table(self.config, self.space.to_inputs(u))
        chunk = engine.limit_state_chunk(params, self.settings, self.steps, limit="both")
        error = chunk.takeoff_deflection_deg - self.nominal_takeoff_deg
        dtheta = DEFLECTION_ACCURACY.threshold(self.config.limits)
        torque = SEIZURE.threshold(self.config.limits)
        margins = np.stack([(dtheta - error) / dtheta, (dtheta + error) / dtheta,
                            (torque - chunk.seizure_torque) / torque], axis=1)
        valid = (chunk.status == 0) & np.isfinite(error) & np.isfinite(chunk.seizure_torque)
        return margins, valid
