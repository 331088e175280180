"""Small, valid files of every flaptaichi format but `mc`, written by the package's own writers from synthetic
numbers (no model run), for the hostile-file tests to tamper with."""
from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from flaptaichi.model.config import load_config
from flaptaichi.model.layout import CHANNELS, HINGES, STATE_NAMES, UNKNOWNS
from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.sensitivity.sobol import SobolIndices
from flaptaichi.storage import life_file, nominal_file, reliability_file, sensitivity_file
from flaptaichi.studies.rare_sweep import COLUMNS as RARE_COLUMNS

FACTORS = ("l1", "l2", "l3")
POINTS = 3


def reliability(path: Path) -> Path:
    config = load_config().with_values(steps=40)
    history = np.array([[100.0, 0.02, 0.01, 0.04], [200.0, 0.015, 0.009, 0.025]])
    result = ProbabilityResult("deflection_accuracy", "crude Monte Carlo", 0.015, 0.009, 0.025, 0.3, 200,
                               converged=True, message="", diagnostics={"history": history,
                                                                        "invalid_evaluations": 3})
    identity = reliability_file.identity(config, "deflection_accuracy", "crude", 0, 0.1, 1000, 2000)
    return reliability_file.write_result(path, result, reliability_file.run_attributes(config, identity, "test"))


def rare_sweep(path: Path) -> Path:
    columns = {key: [0.1 * (i + 1) for i in range(POINTS)] for key in RARE_COLUMNS}
    columns.update(value=[0.0, 0.004, 0.008], pf_lower=[0.05, 0.15, 0.25], failure_probability=[0.1, 0.2, 0.3],
                   pf_upper=[0.15, 0.25, 0.35], reliability=[0.9, 0.8, 0.7], evaluations=[100, 200, 300],
                   paper=[None, 0.8, None])
    return reliability_file.write_sweep(path, columns, {"parameter": "wear", "limit_state": "deflection_accuracy",
                                                        "method": "subset", "seed": 0})


def sobol(path: Path) -> Path:
    m, levels = len(FACTORS), 2
    a = np.full((m, 1), 0.3)
    res = SobolIndices(FACTORS, (False,) * m, ("seizure_torque",), a, a - 0.1, a + 0.1, a, a - 0.1, a + 0.1,
                       np.array([1.0]), np.array([2.0]), 64, 64, 320, 20, 0.95, np.array([32, 64]),
                       np.full((levels, m, 1), 0.3), np.full((levels, m, 1), 0.3), np.array([True]))
    sensitivity_file.write_sobol(path, res, {"seed": 0})
    return path


def reliability_sensitivity(path: Path) -> Path:
    n = len(FACTORS)
    v = np.linspace(0.1, 0.3, n)
    sens = SimpleNamespace(limit_state="seizure", names=FACTORS, sigmas=v, failure_probability=0.01, samples=1000,
                           d_mean=v, d_mean_se=v, d_sigma=v, d_sigma_se=v, elasticity=v, elasticity_se=v)
    sensitivity_file.write_reliability_sensitivity(path, sens, {"limit": "seizure"})
    return path


def life(path: Path) -> Path:
    flights = np.array([0, 1000, 2000])
    n = len(flights)
    rel = {"reliability": np.array([1.0, 0.99, 0.98]), "ci_low": np.array([0.97, 0.95, 0.93]),
           "ci_high": np.array([1.0, 1.0, 0.995]), "failures": np.array([0, 1, 2]), "samples": np.full(n, 100),
           "unsimulated": np.zeros(n, dtype=int)}
    wear = {name: np.linspace(0, 1e-4, n) for name in (*(f"hinge_{h}" for h in HINGES), "track", "projected")}
    attrs = {"config_toml": load_config().toml_text, "samples": 100, "evaluations": 300, "method": "crude",
             "seed": 0}
    return life_file.write_life(path, attrs, flights, {"seizure": rel}, wear)


def nominal(path: Path) -> Path:
    steps = 10
    curve = np.linspace(0, 1, steps + 1)
    nominal_file.write_nominal(path, curve, {name: curve for name, _ in CHANNELS}, {q: curve for q in STATE_NAMES},
                        {x: curve for x in UNKNOWNS}, {"steps": steps, "config_toml": "", "created": "now"})
    return path


WRITERS = {"flaptaichi-reliability": reliability, "flaptaichi-reliability-sweep": rare_sweep,
           "flaptaichi-sensitivity": sobol, "flaptaichi-reliability-sensitivity": reliability_sensitivity,
           "flaptaichi-life": life, "flaptaichi-nominal": nominal}
NAN = math.nan
