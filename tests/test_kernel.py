"""The Taichi kernel against the laws of mechanics, the NumPy reference and docs/model.md's reference figures."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from flaptaichi.model import sampling
from flaptaichi.model.layout import CHANNELS, SAMPLE_OUTPUTS, SET, STATUS, C, O, P, S, X
from flaptaichi.reference import numpy_model as reference
from flaptaichi.run import engine

STEPS = 200
N_RANDOM = 100


@pytest.fixture(scope="module", params=[0.05, 0.19], ids=["mu0.05", "mu0.19"])
def random_run(request, taichi_cpu, config):
    """100 sampled mechanisms (plus the nominal as row 0) with full traces, kernel and reference."""
    cfg = config.with_values(mu=request.param)
    inputs = sampling.sample_inputs(cfg, seed=7, start=0, count=N_RANDOM)
    nominal = sampling.nominal_inputs(cfg)
    inputs = {k: np.concatenate([nominal[k], v]) for k, v in inputs.items()}
    params = sampling.parameter_table(cfg, inputs)
    settings = engine.run_settings(cfg)
    kernel = engine.run_chunk(params, settings, STEPS, n_trace=len(params))
    ref = reference.simulate(params, settings.array, STEPS)
    return params, settings, kernel, ref


def test_all_samples_simulate(random_run):
    _, _, kernel, ref = random_run
    assert np.all(kernel.status == STATUS["ok"])
    assert np.all(ref["status"] == STATUS["ok"])


def test_power_balance_every_interior_step(random_run):
    """M w1 = dKE/dt + dPE/dt + mu |FN| |s_dot| - F_aero . v_K, from the kernel's own state and solution."""
    params, _, kernel, _ = random_run
    residual, scale = reference.power_residual(params, kernel.trace_state, kernel.trace_x)
    interior = slice(1, -1)
    assert np.all(scale[:, interior] > 0)
    assert np.max(np.abs(residual[:, interior]) / scale[:, interior]) <= 1e-9


def test_solve_matches_numpy_for_the_same_state(random_run):
    """The in-kernel elimination against numpy.linalg.solve on the states the kernel visited."""
    params, settings, kernel, _ = random_run
    n, steps, _ = kernel.trace_state.shape
    flat_params = np.repeat(params, steps, axis=0)
    x_ref = reference.solve_dynamics(flat_params, kernel.trace_state.reshape(n * steps, -1), settings.array)
    x_kernel = kernel.trace_x.reshape(n * steps, -1)
    scale = np.maximum(1.0, np.abs(x_ref))
    assert np.max(np.abs(x_kernel - x_ref) / scale) <= 1e-9


def test_channels_match_reference(random_run):
    """Exact position analysis (reference) vs RK4 + projection (kernel): same channels to 1e-8 of their scale."""
    _, _, kernel, ref = random_run
    for j, (name, _) in enumerate(CHANNELS):
        if name == "loop_residual":
            continue
        scale = max(1.0, np.max(np.abs(ref["channels"][..., j])))
        assert np.max(np.abs(kernel.channels[..., j] - ref["channels"][..., j])) <= 1e-8 * scale, name


def test_sample_outputs_match_reference(random_run):
    _, _, kernel, ref = random_run
    for j, (name, _) in enumerate(SAMPLE_OUTPUTS):
        if name == "max_loop_residual":
            continue
        scale = max(1.0, np.max(np.abs(ref["outputs"][:, j])))
        assert np.max(np.abs(kernel.outputs[:, j] - ref["outputs"][:, j])) <= 1e-8 * scale, name


def test_loop_closure_along_the_stroke(random_run):
    _, _, kernel, _ = random_run
    assert np.max(kernel.channels[..., C["loop_residual"]]) <= 1e-9
    assert np.max(kernel.outputs[:, O["max_loop_residual"]]) <= 1e-9


def test_velocities_are_derivatives_of_positions(random_run):
    """Central differences of the traced positions against the integrated rates (error O(h^2))."""
    _, settings, kernel, _ = random_run
    h = settings.array[SET["stroke_time"]] / STEPS
    for q, rate in (("th2", "omega2"), ("th3", "omega3"), ("th5", "omega5"), ("s", "s_dot")):
        pos = kernel.trace_state[:, :, S[q]]
        fd = (pos[:, 2:] - pos[:, :-2]) / (2 * h)
        exact = kernel.trace_state[:, 1:-1, S[rate]]
        assert np.max(np.abs(fd - exact)) <= 2e-3 * np.max(np.abs(exact)), q


def test_solved_accelerations_are_derivatives_of_velocities(random_run):
    """The kinematic rows of the 28x28 solve (which power balance cannot see) against central differences."""
    _, settings, kernel, _ = random_run
    h = settings.array[SET["stroke_time"]] / STEPS
    params = random_run[0]
    u = np.stack([np.cos(params[:, P["alpha"]]), -np.sin(params[:, P["alpha"]])], axis=1)
    s_dd = kernel.trace_x[:, :, X["xc_dd"]] * u[:, None, 0] + kernel.trace_x[:, :, X["yc_dd"]] * u[:, None, 1]
    pairs = (("omega2", kernel.trace_x[:, :, X["alpha2"]]), ("omega3", kernel.trace_x[:, :, X["alpha3"]]),
             ("omega5", kernel.trace_x[:, :, X["alpha5"]]), ("s_dot", s_dd))
    for rate, acc in pairs:
        vel = kernel.trace_state[:, :, S[rate]]
        fd = (vel[:, 2:] - vel[:, :-2]) / (2 * h)
        assert np.max(np.abs(fd - acc[:, 1:-1])) <= 5e-3 * np.max(np.abs(acc)), rate
    # the carriage stays on its track: (xc_dd, yc_dd) is along u
    normal = -kernel.trace_x[:, :, X["xc_dd"]] * u[:, None, 1] + kernel.trace_x[:, :, X["yc_dd"]] * u[:, None, 0]
    assert np.max(np.abs(normal)) <= 1e-9 * np.max(np.abs(s_dd))


def centroids(params: np.ndarray, state: np.ndarray) -> dict[str, np.ndarray]:
    """Centroid positions (N, steps, 2) of the crank, link 2, flap (K) and link 5, from the traced angles."""
    def col(name):
        return params[:, P[name]][:, None, None]

    def e(angle):
        return np.stack([np.cos(angle), np.sin(angle)], axis=-1)

    def eps(h):
        return np.stack([params[:, P[f"ex_{h}"]], params[:, P[f"ey_{h}"]]], axis=-1)[:, None, :]

    th1, th2, th3, th5 = (state[:, :, S[n]] for n in ("th1", "th2", "th3", "th5"))
    a_prime = eps("O") + col("l1") * e(th1) + eps("A")
    c = a_prime + col("l2") * e(th2) + eps("B") + col("l3") * e(th3)
    phi = col("theta_k")[..., 0] + th3 + col("theta_c")[..., 0] - np.pi
    e_prime = np.stack([params[:, P["w1"]], -params[:, P["w2"]]], axis=-1)[:, None, :] + eps("E")
    return {"a1": eps("O") + col("rc1") * e(th1), "a2": a_prime + col("rc2") * e(th2),
            "a3": c + col("rc3") * e(phi), "a5": e_prime + col("rc5") * e(th5)}


def test_centroid_accelerations_are_second_derivatives_of_positions(random_run):
    """The centroid rows of the 28x28 solve against second differences of the centroid positions."""
    params, settings, kernel, _ = random_run
    h = settings.array[SET["stroke_time"]] / STEPS
    for body, position in centroids(params, kernel.trace_state).items():
        fd = (position[:, 2:] - 2 * position[:, 1:-1] + position[:, :-2]) / h**2
        solved = np.stack([kernel.trace_x[:, 1:-1, X[f"{body}x"]], kernel.trace_x[:, 1:-1, X[f"{body}y"]]], axis=-1)
        assert np.max(np.abs(fd - solved)) <= 5e-3 * np.max(np.abs(solved)), body


@pytest.mark.parametrize("integrator, order", [("rk4", 4.0), ("taylor", 1.0)])
def test_free_integration_error_falls_at_the_scheme_order(taichi_cpu, config, integrator, order):
    """Without projection, the position error against the exact assembly falls 2^order per halved step."""
    cfg = dataclasses.replace(config, numerics=dataclasses.replace(config.numerics, integrator=integrator,
                                                                   project=False))
    params = sampling.parameter_table(cfg, sampling.nominal_inputs(cfg))
    settings = engine.run_settings(cfg)
    errors = []
    for steps in (25, 50, 100):
        run = engine.run_chunk(params, settings, steps, n_trace=1)
        columns = [S["th2"], S["th3"], S["th5"], S["s"]]
        exact = reference.simulate(params, settings.array, steps)["state"][0][:, columns]
        errors.append(np.max(np.abs(run.trace_state[0][:, columns] - exact)))
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert all(order - 0.5 < measured < order + 0.6 for measured in orders), (errors, orders)


def test_nominal_facts_of_model_md(taichi_cpu, config):
    settings = engine.run_settings(config)
    assert math.degrees(settings.th1_takeoff) == pytest.approx(-67.87, abs=0.05)
    assert math.degrees(settings.th1_full) == pytest.approx(-37.95, abs=0.05)
    run = engine.nominal(config, steps=400)
    ch = run.channels[0]
    assert ch[:, C["hinge_B_force"]].max() == pytest.approx(113, rel=0.02)
    assert ch[:, C["hinge_C_force"]].max() == pytest.approx(202, rel=0.02)
    assert ch[:, C["hinge_D_force"]].max() == pytest.approx(58, rel=0.02)
    assert ch[:, C["track_force"]].max() == pytest.approx(295, rel=0.02)
    assert ch[:, C["drive_torque"]].min() == pytest.approx(-40.9, rel=0.02)
    assert ch[:, C["drive_torque"]].max() == pytest.approx(6.6, rel=0.02)
    assert run.outputs[0, O["takeoff_deflection_deg"]] == pytest.approx(20.0, abs=1e-6)
    assert ch[-1, C["deflection_deg"]] == pytest.approx(38.0, abs=1e-6)


def test_seizure_torque_does_not_depend_on_the_step(taichi_cpu, config):
    """T includes M at the exact window edges: halving the step changes it by < 0.01 N m."""
    cfg = config.with_values(mu=0.18, wear=0.012)
    inputs = sampling.sample_inputs(cfg, seed=3, start=0, count=20)
    coarse = engine.simulate(cfg, inputs, steps=100).outputs[:, O["seizure_torque"]]
    fine = engine.simulate(cfg, inputs, steps=200).outputs[:, O["seizure_torque"]]
    assert np.max(np.abs(coarse - fine)) < 0.01


def test_unassemblable_sample_is_flagged_not_nan_passed(taichi_cpu, config):
    inputs = sampling.nominal_inputs(config)
    inputs["l2"] = np.array([0.2])  # link AB far too short to close loop 1
    run = engine.simulate(config, inputs, steps=20)
    assert run.status[0] == STATUS["failed_to_assemble"]
    assert np.all(np.isnan(run.outputs[0])) and np.all(np.isnan(run.channels[0]))


def test_same_inputs_same_numbers(taichi_cpu, config):
    inputs = sampling.sample_inputs(config, seed=11, start=0, count=16)
    a = engine.simulate(config, inputs, steps=40)
    b = engine.simulate(config, inputs, steps=40)
    assert np.array_equal(a.outputs, b.outputs) and np.array_equal(a.channels, b.channels)
