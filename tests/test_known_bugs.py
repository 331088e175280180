"""Bugs the suite once missed (issue 17): each test here fails on its mutant in bench/mutants.py.

The friction re-solve for FN < 0, the singular-pivot check, the two-sided deflection limit state, the count of
valid samples, common random numbers in sweeps, and the sampling blocks.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flaptaichi.model import sampling
from flaptaichi.model.config import to_toml
from flaptaichi.model.layout import STATUS, O, P, X
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.reference import numpy_model as reference
from flaptaichi.reliability.crude import reliabilities
from flaptaichi.run import engine
from flaptaichi.run.montecarlo import RunSpec
from flaptaichi.storage import store
from flaptaichi.studies import sweeps
from flaptaichi.studies.mc_job import run_mc

STEPS = 40
UPWARD_GRAVITY = -40.0  # m/s^2: lifts the carriage off its track, so FN < 0 along the whole stroke


# ------------------------------------------------------------------------------------------------ kernel
def test_negative_track_force_is_resolved_with_friction_reversed(taichi_cpu, config):
    """With FN < 0 the kernel re-solves with sgn(FN) = -1: friction mu |FN| still opposes the motion.

    Nominal mechanism, mu = 0.19, g = -40 m/s^2, 40 steps: FN < 0 at every step (measured -1109..-1563 N).
    Measured: power residual 6e-16 relative, T equal to the reference's to 3e-12 N m. Without the re-solve the
    residual is 0.67 and T is off by 208 N m.
    """
    cfg = config.with_values(mu=0.19, steps=STEPS)
    params = sampling.parameter_table(cfg, sampling.nominal_inputs(cfg))
    params[:, P["g"]] = UPWARD_GRAVITY
    settings = engine.run_settings(cfg)
    run = engine.run_chunk(params, settings, STEPS, n_trace=1)
    assert run.status[0] == STATUS["ok"]
    assert np.all(run.trace_x[0, :, X["FN"]] < 0.0)  # the case under test is reached
    residual, scale = reference.power_residual(params, run.trace_state, run.trace_x)
    assert np.max(np.abs(residual[:, 1:-1]) / scale[:, 1:-1]) <= 1e-9
    ref = reference.simulate(params, settings.array, STEPS)
    assert ref["status"][0] == STATUS["ok"]
    torque = run.outputs[0, O["seizure_torque"]]
    assert torque == pytest.approx(ref["outputs"][0, O["seizure_torque"]], abs=1e-8)
    np.testing.assert_allclose(run.trace_x[0, :, X["M"]], ref["x"][0, :, X["M"]], rtol=0, atol=1e-8)


def test_limit_state_kernel_resolves_negative_track_force_too(taichi_cpu, config):
    """The limit-state kernel's own FN < 0 re-solve (drive_torque on the friction line): its T equals the full
    kernel's on the upward-gravity case above, where FN < 0 at every instant."""
    cfg = config.with_values(mu=0.19, steps=STEPS)
    params = sampling.parameter_table(cfg, sampling.nominal_inputs(cfg))
    params[:, P["g"]] = UPWARD_GRAVITY
    settings = engine.run_settings(cfg)
    full = engine.run_chunk(params, settings, STEPS)
    fast = engine.limit_state_chunk(params, settings, STEPS, "seizure")
    assert fast.status[0] == STATUS["ok"]
    assert fast.seizure_torque[0] == pytest.approx(full.outputs[0, O["seizure_torque"]], abs=1e-8)


def test_a_singular_pivot_gives_status_singular_system(taichi_cpu, config):
    """Every pivot of the 28x28 elimination is below pivot_tol = 1e300: the sample is flagged, not passed."""
    numerics = dataclasses.replace(config.numerics, pivot_tol=1e300)
    cfg = dataclasses.replace(config, numerics=numerics).with_values(steps=STEPS)
    run = engine.nominal(cfg)
    assert run.status[0] == STATUS["singular_system"]
    assert np.all(np.isnan(run.outputs[0]))


# ------------------------------------------------------------------------------------------------ limit states
def test_deflection_limit_state_is_two_sided_and_strict(config):
    """g = [dtheta] - |err|: an error of -2 deg fails like +2 deg; |err| = [dtheta] exactly is not a failure."""
    ls = LIMIT_STATES["deflection_accuracy"]
    limit = config.limits.deflection_error_deg
    assert limit == 1.5
    err = np.array([-2.0, -1.5, -1.0, 0.0, 1.0, 1.5, 2.0, np.nan])
    np.testing.assert_array_equal(ls.margin_of(err, config.limits), [-0.5, 0.0, 0.5, 1.5, 0.5, 0.0, -0.5, np.nan])
    failed = ls.failed({ls.output: err}, config)
    np.testing.assert_array_equal(failed, [True, False, False, False, False, False, True, False])


def test_seizure_limit_state_is_one_sided_and_strict(config):
    """g = [T] - T: a large negative torque is no seizure; T = [T] exactly is not a failure."""
    ls = LIMIT_STATES["seizure"]
    torque = np.array([-20.0, 0.0, 9.0, 9.5, np.nan])
    np.testing.assert_array_equal(ls.margin_of(torque, config.limits), [29.0, 9.0, 0.0, -0.5, np.nan])
    np.testing.assert_array_equal(ls.failed({ls.output: torque}, config), [False, False, False, True, False])


# ------------------------------------------------------------------------------------------------ counting
def with_unsimulated(config, policy: str):
    """`config` with limits.unsimulated = policy (and its TOML text to match)."""
    changed = dataclasses.replace(config, limits=dataclasses.replace(config.limits, unsimulated=policy))
    return dataclasses.replace(changed, toml_text=to_toml(changed))


@pytest.mark.parametrize("policy, expected", [("exclude", (2, 5)), ("fail", (2 + 5, 10))])
def test_reliabilities_count_samples_that_did_not_simulate_as_the_config_says(config, policy, expected):
    """Samples with status != 0 are left out of both counts ("exclude") or are failures ("fail", the default),
    NaN outputs or not; the valid ones count by their outputs alone."""
    status = np.array([0, 0, 0, 0, 0, 1, 2, 3, 4, 4])
    err = np.array([2.0, -2.0, 0.1, -0.3, 1.5, np.nan, 5.0, np.nan, -3.0, np.nan])
    torque = np.array([9.5, 3.0, 4.0, 12.0, 8.0, np.nan, 20.0, np.nan, 30.0, np.nan])
    rel = reliabilities({"takeoff_deflection_error_deg": err, "seizure_torque": torque}, status,
                        with_unsimulated(config, policy))
    assert (rel["deflection_accuracy"].failures, rel["deflection_accuracy"].samples) == expected
    assert (rel["seizure"].failures, rel["seizure"].samples) == expected
    assert rel["seizure"].unsimulated == 5


def _doctor(status: np.ndarray, takeoff: np.ndarray, torque: np.ndarray) -> None:
    """In place, by row: every third sample failed (status non_finite), half of those with NaN outputs and half
    still carrying failing outputs; every sixth sample (from row 1) valid with a take-off error near -3 deg."""
    status[::3] = STATUS["non_finite"]
    takeoff[::6] = torque[::6] = np.nan
    takeoff[3::6] += 5.0
    torque[3::6] = 30.0
    takeoff[1::6] -= 3.0


@pytest.fixture
def failing_engine(monkeypatch):
    """The engine, with the outputs and statuses of its chunks doctored as `_doctor` says (the nominal run, a
    single row, is left alone)."""
    real_run, real_limit = engine.run_chunk, engine.limit_state_chunk

    def run_chunk(params, settings, steps, n_trace=0):
        result = real_run(params, settings, steps, n_trace)
        if len(params) > 1:
            out = result.outputs
            _doctor(result.status, out[:, O["takeoff_deflection_deg"]], out[:, O["seizure_torque"]])
        return result

    def limit_state_chunk(params, settings, steps, limit="both"):
        result = real_limit(params, settings, steps, limit)
        _doctor(result.status, result.takeoff_deflection_deg, result.seizure_torque)
        return result

    monkeypatch.setattr(engine, "run_chunk", run_chunk)
    monkeypatch.setattr(engine, "limit_state_chunk", limit_state_chunk)


@pytest.mark.parametrize("only", ["all", "limit-states"])
def test_the_mc_job_counts_only_samples_that_simulated(tmp_path, taichi_cpu, small_config, failing_engine, only):
    """The job's own chunk-by-chunk counts (written to the file) count samples with status != 0 as failures
    whatever their outputs (never by them), and equal the count over the stored samples."""
    spec = RunSpec(small_config, samples=60, seed=2, chunk=25, family=0, threads=2, only=only)
    summary = run_mc(spec, tmp_path / "doctored.h5")
    rows = np.arange(60) % 25  # row within its chunk
    ok = rows % 3 != 0
    n_ok, expect_failures = int(np.count_nonzero(ok)), int(np.count_nonzero(ok & (rows % 6 == 1)))
    assert summary.ok == n_ok and 0 < expect_failures < n_ok < 60
    deflection, seizure = summary.reliability["deflection_accuracy"], summary.reliability["seizure"]
    unsimulated = 60 - n_ok  # limits.unsimulated = "fail" (the default): each is a failure
    assert (deflection.failures, deflection.samples) == (expect_failures + unsimulated, 60)
    assert (seizure.failures, seizure.samples) == (unsimulated, 60)  # unworn, mu = 0.05: T far below [T]
    stored = store.read_mc(tmp_path / "doctored.h5")
    np.testing.assert_array_equal(stored.status == 0, ok)
    again = reliabilities(stored.outputs, stored.status, small_config)
    for name, est in summary.reliability.items():
        assert (again[name].failures, again[name].samples) == (est.failures, est.samples), name


# ------------------------------------------------------------------------------------------------ sampling
def test_sweep_points_see_common_random_numbers(tmp_path, taichi_cpu, small_config):
    """Every point of a sweep simulates the same samples: stored inputs equal, w3 shifted by the wear only."""
    table = sweeps.run_sweep("wear", [0.004, 0.012], small_config, 30, 4, tmp_path / "crn.h5", chunk=30, threads=2)
    a, b = (store.read_mc(p.file).inputs for p in table.points)
    for name in sampling.INPUT_NAMES:
        if name == "w3":
            np.testing.assert_allclose(a[name] - b[name], 0.008, rtol=0, atol=1e-12)
        else:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_sampling_blocks_are_all_different(config):
    """4096 rows (four Philox blocks of 1024): no two equal, and row 0 differs from row 1024."""
    inputs = sampling.sample_inputs(config, seed=0, start=0, count=4096)
    rows = np.stack([inputs[name] for name in sampling.INPUT_NAMES], axis=1)
    assert len(np.unique(rows, axis=0)) == 4096
    assert np.all(rows[0] != rows[1024])
    later = sampling.sample_inputs(config, seed=0, start=1024, count=1)
    np.testing.assert_array_equal(np.stack([later[n] for n in sampling.INPUT_NAMES], axis=1)[0], rows[1024])


def test_sampled_inputs_do_not_depend_on_the_chunking(config):
    """Chunks of 700 rows (straddling the 1024-row blocks) are slices of one 3000-row draw."""
    whole = sampling.sample_inputs(config, seed=3, start=0, count=3000)
    for start in range(0, 3000, 700):
        count = min(700, 3000 - start)
        part = sampling.sample_inputs(config, seed=3, start=start, count=count)
        for name in sampling.INPUT_NAMES:
            np.testing.assert_array_equal(part[name], whole[name][start:start + count], err_msg=(name, start))


def test_sampled_inputs_scatter_as_tolerance_over_three(config):
    """Mean = nominal and std = tolerance / 3 (paper, Table 1) for every random input, from 4096 samples.

    Tolerances: the sample std of n normals has a relative std of 1 / sqrt(2 (n - 1)) = 1.1 %, allowed 5 %; the
    mean is within 4 sigma / sqrt(n) of the nominal. sigma = tolerance / 2 would be 50 % high.
    """
    n = 4096
    space = sampling.input_space(config)
    inputs = sampling.sample_inputs(config, seed=1, start=0, count=n)
    mech = config.mechanism
    for name in space.names:
        if name.startswith("e"):
            nominal, sigma = 0.0, config.clearance.tolerance / 3
        else:
            nominal, sigma = getattr(mech, name).nominal, getattr(mech, name).tolerance / 3
        x = inputs[name]
        assert abs(x.std(ddof=1) / sigma - 1.0) < 0.05, name
        assert abs(x.mean() - nominal) < 4 * sigma / np.sqrt(n), name
