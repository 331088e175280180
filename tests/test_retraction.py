"""The retraction stroke (the crank law run back from full to retracted) against mechanics and the NumPy reference."""
from __future__ import annotations

import numpy as np
import pytest

from flaptaichi.model import sampling
from flaptaichi.model.layout import CHANNELS, SAMPLE_OUTPUTS, STATUS, C, O, S
from flaptaichi.reference import numpy_model as reference
from flaptaichi.run import engine

STEPS = 60
N_RANDOM = 30


@pytest.fixture(scope="module")
def retraction(taichi_cpu, config):
    """30 sampled mechanisms and the nominal (row 0) retracting at mu = 0.19, kernel (full traces) and reference."""
    cfg = config.with_values(mu=0.19, stroke="retraction")
    inputs = sampling.sample_inputs(cfg, seed=5, start=0, count=N_RANDOM)
    nominal = sampling.nominal_inputs(cfg)
    inputs = {k: np.concatenate([nominal[k], v]) for k, v in inputs.items()}
    params = sampling.parameter_table(cfg, inputs)
    settings = engine.run_settings(cfg)
    kernel = engine.run_chunk(params, settings, STEPS, n_trace=len(params))
    return params, kernel, reference.simulate(params, settings.array, STEPS)


def test_retraction_runs_from_full_deflection_back_to_the_retracted_position(retraction):
    _, kernel, _ = retraction
    assert np.all(kernel.status == STATUS["ok"])
    delta = kernel.channels[0, :, C["deflection_deg"]]
    assert delta[0] == pytest.approx(38.0, abs=1e-6) and abs(delta[-1]) <= 1e-9
    assert np.all(np.diff(delta) < 0.0)
    s_dot = kernel.trace_state[:, 1:-1, S["s_dot"]]
    assert np.all(s_dot < 0.0)  # the carriage runs forward: friction now acts aft


def test_power_balance_every_interior_step_of_the_retraction(retraction):
    """M w1 = dKE/dt + dPE/dt + mu |FN| |s_dot| - F_aero . v_K: friction must oppose the reversed velocity."""
    params, kernel, _ = retraction
    residual, scale = reference.power_residual(params, kernel.trace_state, kernel.trace_x)
    assert np.max(np.abs(residual[:, 1:-1]) / scale[:, 1:-1]) <= 1e-9


def test_retraction_channels_and_outputs_match_the_reference(retraction):
    _, kernel, ref = retraction
    assert np.all(ref["status"] == STATUS["ok"])
    for j, (name, _) in enumerate(CHANNELS):
        if name != "loop_residual":
            scale = max(1.0, np.max(np.abs(ref["channels"][..., j])))
            assert np.max(np.abs(kernel.channels[..., j] - ref["channels"][..., j])) <= 1e-8 * scale, name
    for j, (name, _) in enumerate(SAMPLE_OUTPUTS):
        if name != "max_loop_residual":
            scale = max(1.0, np.max(np.abs(ref["outputs"][:, j])))
            assert np.max(np.abs(kernel.outputs[:, j] - ref["outputs"][:, j])) <= 1e-8 * scale, name


def test_retraction_takeoff_deflection_is_the_extension_one(taichi_cpu, config, retraction):
    """Position analysis does not depend on the direction of travel: the same δ at the take-off crank angle."""
    params, kernel, _ = retraction
    extension = engine.run_chunk(params, engine.run_settings(config.with_values(mu=0.19)), STEPS)
    assert np.max(np.abs(kernel.outputs[:, O["takeoff_deflection_deg"]]
                         - extension.outputs[:, O["takeoff_deflection_deg"]])) <= 1e-9


def test_limit_state_kernel_refuses_the_retraction(taichi_cpu, config):
    cfg = config.with_values(stroke="retraction")
    params = sampling.parameter_table(cfg, sampling.nominal_inputs(cfg))
    with pytest.raises(engine.EngineError, match="extension"):
        engine.limit_state_chunk(params, engine.run_settings(cfg), 40)
