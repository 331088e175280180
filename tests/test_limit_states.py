"""The limit-state kernel (engine.limit_state_chunk) against the full-stroke kernel: same numbers, same status,
same assembly branch; the friction sweep (engine.seizure_torque_multi_mu) against separate runs."""
from __future__ import annotations

import numpy as np
import pytest

from flaptaichi.model import sampling
from flaptaichi.model.layout import SET, STATUS, C, O, P
from flaptaichi.reference import numpy_model as reference
from flaptaichi.run import engine

N_AGREE = 2000  # per condition; bench/limit_states.py runs 1e4


@pytest.fixture(scope="module", params=[(0.05, 0.0), (0.05, 0.012), (0.19, 0.0), (0.19, 0.012)],
                ids=["mu0.05-wear0", "mu0.05-wear0.012", "mu0.19-wear0", "mu0.19-wear0.012"])
def both_kernels(request, taichi_cpu, small_config):
    mu, wear = request.param
    cfg = small_config.with_values(mu=mu, wear=wear)
    settings = engine.run_settings(cfg)
    params = sampling.parameter_table(cfg, sampling.sample_inputs(cfg, seed=21, start=0, count=N_AGREE))
    full = engine.run_chunk(params, settings, cfg.time.steps)
    return params, settings, cfg.time.steps, full, engine.limit_state_chunk(params, settings, cfg.time.steps)


def test_limit_states_agree_with_the_full_kernel(both_kernels):
    _, _, _, full, limit = both_kernels
    assert np.array_equal(limit.status, full.status)
    assert np.count_nonzero(full.status == STATUS["ok"]) >= 0.99 * N_AGREE
    ok = full.status == STATUS["ok"]
    d_takeoff = np.abs(limit.takeoff_deflection_deg[ok] - full.outputs[ok, O["takeoff_deflection_deg"]])
    d_torque = np.abs(limit.seizure_torque[ok] - full.outputs[ok, O["seizure_torque"]])
    assert np.max(d_takeoff) <= 1e-9 and np.max(d_torque) <= 1e-8
    assert np.all(np.isnan(limit.takeoff_deflection_deg[~ok])) and np.all(np.isnan(limit.seizure_torque[~ok]))


def assert_matches_the_reference(params: np.ndarray, settings: engine.RunSettings, steps: int) -> dict:
    """The limit-state kernel's take-off deflection and T equal the NumPy model's (reference.simulate, which
    marches the whole stroke and locates the window edges itself) for every row of params, all ok. T to 1e-7 N m:
    each locates a window edge to locate_tol = 1e-10 rad of δ, where M falls ~220 N m/rad (~2e-8 N m each, 2.2e-8
    seen); the take-off deflection, a direct solve at th1_takeoff, to 1e-9 deg. Returns the reference's run."""
    ref = reference.simulate(params, settings.array, steps)
    limit = engine.limit_state_chunk(params, settings, steps)
    assert np.all(ref["status"] == STATUS["ok"]) and np.all(limit.status == STATUS["ok"])
    np.testing.assert_allclose(limit.seizure_torque, ref["outputs"][:, O["seizure_torque"]], rtol=0, atol=1e-7)
    np.testing.assert_allclose(limit.takeoff_deflection_deg, ref["outputs"][:, O["takeoff_deflection_deg"]],
                               rtol=0, atol=1e-9)
    return ref


@pytest.mark.parametrize("mu", [0.05, 0.19])
def test_limit_states_match_the_numpy_reference(taichi_cpu, config, mu):
    """Independent of the full kernel: 20 sampled worn mechanisms against the NumPy model (measured agreement
    3e-13 N m). At mu = 0.05 M < 0 across the window, at 0.19 it changes sign there."""
    cfg = config.with_values(mu=mu, wear=0.012)
    params = sampling.parameter_table(cfg, sampling.sample_inputs(cfg, seed=5, start=0, count=20))
    assert_matches_the_reference(params, engine.run_settings(cfg), 100)


def test_a_sample_ahead_of_the_nominal_is_scanned_back_to_below_the_window(taichi_cpu, config):
    """The window scan starts at the nominal's last grid instant below 8 deg and must first go down while the
    sample's δ is inside the window. Mechanisms worn by 0.03 m against the unworn nominal's seeds lead it by
    ~2.5 deg there (δ ~ 10.4 deg at the nominal's k_start = 53 of 100 steps, ~8.3 deg two steps earlier)."""
    unworn = engine.run_settings(config)
    worn = config.with_values(wear=0.03)
    params = sampling.parameter_table(worn, sampling.sample_inputs(worn, seed=6, start=0, count=10))
    ref = assert_matches_the_reference(params, unworn, 100)
    th3 = engine.branch_positions(unworn, 100)[:101, 1]
    k_start = np.flatnonzero(np.degrees(th3[0] - th3) < config.limits.seizure_window_deg[0])[-1]
    # the case under test: every sample is inside the window already at the grid instant before k_start
    assert np.all(ref["channels"][:, k_start - 1, C["deflection_deg"]] > config.limits.seizure_window_deg[0])


@pytest.mark.parametrize("steps", [40, 41])
def test_nominal_limit_states_are_model_mds_figures(taichi_cpu, config, steps):
    """The nominal mechanism at mu = 0.05 on two grids: take-off deflection 20 deg (th1_takeoff is the crank angle
    where the nominal reaches it) and T = M at the 8 deg window edge, -5.8 N m (docs/model.md, "Seizure": M falls
    across the window, so its largest value is at the exactly located lower edge, whatever the grid)."""
    settings = engine.run_settings(config)
    limit = engine.limit_state_chunk(sampling.parameter_table(config, sampling.nominal_inputs(config)), settings,
                                     steps)
    assert limit.status[0] == STATUS["ok"]
    assert limit.takeoff_deflection_deg[0] == pytest.approx(config.motion.takeoff_deflection_deg, abs=1e-9)
    assert limit.seizure_torque[0] == pytest.approx(-5.8, abs=0.05)


def test_one_limit_state_alone_gives_the_same_numbers(both_kernels):
    """deflection_accuracy skips the dynamics, seizure the take-off solve; neither changes the other's number."""
    params, settings, steps, _, limit = both_kernels
    rows = slice(0, 300)
    deflection = engine.limit_state_chunk(params[rows], settings, steps, "deflection_accuracy")
    seizure = engine.limit_state_chunk(params[rows], settings, steps, "seizure")
    assert np.array_equal(deflection.takeoff_deflection_deg, limit.takeoff_deflection_deg[rows])
    assert np.array_equal(seizure.seizure_torque, limit.seizure_torque[rows])
    assert np.all(np.isnan(deflection.seizure_torque)) and np.all(np.isnan(seizure.takeoff_deflection_deg))


def test_unassemblable_sample_gets_the_full_kernels_status(taichi_cpu, small_config):
    inputs = sampling.nominal_inputs(small_config)
    inputs["l2"] = np.array([0.2])  # link AB far too short to close loop 1
    params = sampling.parameter_table(small_config, inputs)
    settings = engine.run_settings(small_config)
    full = engine.run_chunk(params, settings, small_config.time.steps)
    for limit in engine.LIMIT_SELECTIONS:
        result = engine.limit_state_chunk(params, settings, small_config.time.steps, limit)
        assert result.status[0] == full.status[0] == STATUS["failed_to_assemble"]
        assert np.isnan(result.takeoff_deflection_deg[0]) and np.isnan(result.seizure_torque[0])


def test_a_singular_friction_line_gives_the_full_kernels_singular_system(taichi_cpu, small_config):
    """drive_torque's own singular check: FN = FN0 / (1 + mu sgn(FN) zFN) has no solution at mu = -1/zFN, where
    the full kernel's 5x5 force core is singular too. The nominal mechanism at its first grid instant inside the
    seizure window, where its limit-state position is the nominal seed (zFN = 1.07, FN0 = 284 N measured, so
    mu = -0.94): at mu = -1/zFN and at 1 + mu zFN = pivot_tol / 2 both kernels give singular_system; at
    10 pivot_tol both are ok (|1 + mu zFN| <= pivot_tol, not == 0, flags it, as the full kernel's pivot test).
    At 1 + mu zFN = -pivot_tol / 2 the first solve is singular with FN hugely negative: both kernels re-solve with
    sgn(FN) = -1, a regular system, and are ok with the same torque."""
    settings = engine.run_settings(small_config)
    steps = small_config.time.steps
    params = sampling.parameter_table(small_config, sampling.nominal_inputs(small_config))
    seeds = engine.branch_positions(settings, steps)
    delta = -(seeds[:steps + 1, 1] - seeds[0, 1])
    k = np.flatnonzero((settings.array[SET["window_lo"]] <= delta) & (delta <= settings.array[SET["window_hi"]]))[0]
    instant = np.array([k * (settings.array[SET["stroke_time"]] / steps)])  # t_k as the kernel computes it
    line, solved = engine.force_line_at(params, instant, seeds[k:k + 1], settings)
    fn0, z_fn = line[0, 0], line[0, 2]
    assert solved[0] and fn0 > 0.0  # the sgn(FN) = +1 solve is the first (and, singular, the final) one
    pivot_tol = settings.array[SET["pivot_tol"]]
    mus = -(1.0 - np.array([0.0, pivot_tol / 2, 10 * pivot_tol, -pivot_tol / 2])) / z_fn
    torques, status = engine.seizure_torque_multi_mu(params, settings, steps, mus)
    singular, ok = STATUS["singular_system"], STATUS["ok"]
    np.testing.assert_array_equal(status[0], [singular, singular, ok, ok])
    assert np.all(np.isnan(torques[0, :2])) and np.all(np.isfinite(torques[0, 2:]))
    for m, mu in enumerate(mus):
        one = params.copy()
        one[:, P["mu"]] = mu
        assert engine.limit_state_chunk(one, settings, steps, "seizure").status[0] == status[0, m]
        full = engine.run_chunk(one, settings, steps)
        assert full.status[0] == status[0, m], mu
        if status[0, m] == ok:
            full_torque = full.outputs[0, O["seizure_torque"]]
            assert abs(torques[0, m] - full_torque) <= 1e-8 * max(1.0, abs(full_torque)), mu


def test_a_seed_that_leads_to_another_branch_falls_back_to_the_full_kernels_branch(taichi_cpu, small_config):
    """Grossly distorted mechanisms (lengths +-35 %) for which plain Newton from the nominal position lands on
    another assembly mode at the retracted crank angle: the kernel's branch check must send them to the
    continuation, so that they agree with the full kernel (angles compared modulo a turn)."""
    settings = engine.run_settings(small_config)
    steps = small_config.time.steps
    rng = np.random.default_rng(1)
    params = np.repeat(settings.seed_params, 1000, axis=0)
    for name in ("l1", "l2", "l3", "l4", "l5", "w1", "w2", "w3"):
        params[:, P[name]] *= 1.0 + rng.uniform(-0.35, 0.35, len(params))
    full = engine.run_chunk(params, settings, steps)
    nominal_retracted = engine.branch_positions(settings, steps)[0]
    q, converged = reference.solve_positions(params, settings.array[SET["th1_retracted"]],
                                             np.repeat(nominal_retracted[None], len(params), axis=0),
                                             settings.array)
    wrong = converged & (full.status == STATUS["ok"]) & (np.abs(q[:, 1] - full.outputs[:, O["retracted_th3"]]) > 1e-3)
    assert np.count_nonzero(wrong) >= 10
    limit = engine.limit_state_chunk(params[wrong], settings, steps)
    assert np.all(limit.status == STATUS["ok"])
    turns = (limit.takeoff_deflection_deg - full.outputs[wrong, O["takeoff_deflection_deg"]]) / 360.0
    assert np.max(np.abs(turns - np.round(turns))) * 360.0 <= 1e-9
    torque = full.outputs[wrong, O["seizure_torque"]]
    assert np.max(np.abs(limit.seizure_torque - torque) / np.maximum(1.0, np.abs(torque))) <= 1e-8


def test_friction_sweep_is_bit_identical_to_separate_runs(taichi_cpu, small_config):
    cfg = small_config.with_values(wear=0.012)
    settings = engine.run_settings(cfg)
    params = sampling.parameter_table(cfg, sampling.sample_inputs(cfg, seed=4, start=0, count=300))
    mus = np.array([0.05, 0.14, 0.19, 0.26])
    torques, status = engine.seizure_torque_multi_mu(params, settings, cfg.time.steps, mus)
    assert torques.shape == status.shape == (300, 4) and status.dtype == np.int8
    for m, mu in enumerate(mus):
        one = params.copy()
        one[:, P["mu"]] = mu
        for limit in ("seizure", "both"):
            separate = engine.limit_state_chunk(one, settings, cfg.time.steps, limit)
            assert np.array_equal(torques[:, m], separate.seizure_torque, equal_nan=True), (mu, limit)
            assert np.array_equal(status[:, m], separate.status), (mu, limit)
    assert np.all(np.diff(torques, axis=1) > 0)  # more friction, more torque to drive the flap out
