"""The kernel's 28-unknown solve (4x4 accelerations, explicit centroid rows, 5x5 force core, substitutions)
against numpy.linalg.solve of the full 28x28 system of docs/model.md ("Rows"), at random kinematic states and
friction."""
from __future__ import annotations

import numpy as np

from flaptaichi.model import sampling
from flaptaichi.model.layout import N_STATE, SET, P, S, X
from flaptaichi.reference import numpy_model as reference
from flaptaichi.run import engine


def random_states(config, settings, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Sampled mechanisms with mu in [0, 0.3], assembled at random grid instants of the stroke, with random
    rates and crank law values of either sign (the system is linear in them; a tenth with the carriage at rest)."""
    rng = np.random.default_rng(seed)
    params = sampling.parameter_table(config, sampling.sample_inputs(config, seed, 0, n))
    params[:, P["mu"]] = rng.uniform(0.0, 0.3, n)
    k = rng.integers(0, 41, n)
    states = np.empty((n, N_STATE))
    states[:, S["th1"]] = reference.motion(settings.array, k * settings.array[SET["stroke_time"]] / 40)[0]
    q, converged = reference.solve_positions(params, states[:, S["th1"]], engine.branch_positions(settings, 40)[k],
                                             settings.array)
    assert np.all(converged)
    for j, name in enumerate(("th2", "th3", "th5", "s")):
        states[:, S[name]] = q[:, j]
    for name, bound in (("omega1", 10.0), ("alpha1", 100.0), ("omega2", 10.0), ("omega3", 10.0), ("omega5", 10.0),
                        ("s_dot", 5.0)):  # rad/s, rad/s^2, m/s: up to 20x the stroke's, so that FN < 0 occurs
        states[:, S[name]] = rng.uniform(-bound, bound, n)
    states[: n // 10, S["s_dot"]] = 0.0
    return params, states


def test_solve_matches_numpy_at_random_states(taichi_cpu, config):
    settings = engine.run_settings(config)
    params, states = random_states(config, settings, 4000, seed=5)
    x, ok = engine.dynamics_at(params, states, settings)
    x_ref = reference.solve_dynamics(params, states, settings.array)
    assert np.all(ok) and np.all(np.isfinite(x_ref))
    assert np.count_nonzero(x_ref[:, X["FN"]] < 0.0) > 100  # the sgn(FN) = -1 re-solve is exercised
    scale = np.maximum(1.0, np.abs(x_ref))
    assert np.max(np.abs(x - x_ref) / scale) <= 1e-9
