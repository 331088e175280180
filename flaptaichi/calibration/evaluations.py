"""The objective evaluations of a calibration kept on disk as they finish, so a killed `calibrate` resumes.

The fit (scipy's least_squares) is deterministic given its objective's values, so a resumed fit asks for the same
parameter points in the same order: each one already evaluated is read back (the model's value, std, sample
count and crude count at every target) instead of computed, and the fit ends where the uninterrupted one does.
Files: `storage.checkpoints`, one chunk per evaluation, in PATH.partial/ of the overlay PATH.
"""
from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from flaptaichi.calibration.parameters import Parameter
from flaptaichi.calibration.predict import PointValue, Prediction
from flaptaichi.calibration.targets import TargetPoint
from flaptaichi.model.config import Config
from flaptaichi.reliability.intervals import ReliabilityEstimate
from flaptaichi.storage import checkpoints

FORMAT = "flaptaichi-calibration-evaluations"


def identity(config: Config, points: list[TargetPoint], params: list[Parameter], samples: int, seed: int,
             steps: int, bandwidth: float) -> dict[str, Any]:
    """What a resumed calibration must share with the interrupted one."""
    def digest(value: Any) -> str:
        return hashlib.sha256(repr(value).encode()).hexdigest()

    return {"format": FORMAT, "config_sha256": digest(config), "targets_sha256": digest(points),
            "parameters": digest(params), "samples": samples, "seed": seed, "steps": steps, "bandwidth": bandwidth}


class EvaluationStore:
    """The evaluations saved under `out` (an open checkpoint), by parameter point z in [0, 1]^p."""

    def __init__(self, out: Path) -> None:
        self.out = Path(out)
        self.saved: dict[bytes, Prediction] = {}
        while (arrays := checkpoints.load_chunk(self.out, len(self.saved))) is not None:
            self.saved[arrays["z"].tobytes()] = _prediction(arrays)

    def get(self, z: np.ndarray) -> Prediction | None:
        return self.saved.get(np.asarray(z, dtype=float).tobytes())

    def put(self, z: np.ndarray, prediction: Prediction) -> None:
        z = np.asarray(z, dtype=float)
        checkpoints.save_chunk(self.out, len(self.saved), {"z": z, **_arrays(prediction)})
        self.saved[z.tobytes()] = prediction


def _arrays(prediction: Prediction) -> dict[str, np.ndarray]:
    crude = [v.crude for v in prediction.points]
    return {"value": np.array([v.value for v in prediction.points]),
            "variable_std": np.array([v.variable_std for v in prediction.points]),
            "samples": np.array([v.samples for v in prediction.points], dtype=np.int64),
            "crude_failures": np.array([-1 if c is None else c.failures for c in crude], dtype=np.int64),
            "crude_samples": np.array([-1 if c is None else c.samples for c in crude], dtype=np.int64),
            "confidence": np.array([np.nan if c is None else c.confidence for c in crude]),
            "evaluations": np.array(prediction.evaluations, dtype=np.int64)}


def _prediction(a: dict[str, np.ndarray]) -> Prediction:
    points = [PointValue(float(value), None if k < 0 else ReliabilityEstimate(int(k), int(n), confidence=float(c)),
                         float(std), int(samples))
              for value, std, samples, k, n, c in zip(a["value"], a["variable_std"], a["samples"], a["crude_failures"],
                                                      a["crude_samples"], a["confidence"], strict=True)]
    return Prediction(points, int(a["evaluations"]))
