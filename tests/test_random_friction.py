"""A random friction coefficient (friction.mu_cov): its draws, the other inputs' draws left alone, the per-sample
friction table of the seizure kernel, and the stored inputs of a run."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from flaptaichi.calibration.parameters import apply
from flaptaichi.calibration.predict import predict
from flaptaichi.calibration.targets import TargetPoint
from flaptaichi.model import sampling
from flaptaichi.model.layout import P
from flaptaichi.run import engine
from flaptaichi.run.montecarlo import RunSpec
from flaptaichi.storage import store
from flaptaichi.studies.mc_job import run_mc

MU, COV = 0.19, 0.06


def test_mu_is_normal_with_its_cov_and_the_other_inputs_keep_their_draws(config):
    fixed = config.with_values(mu=MU)
    random = apply(fixed, {"friction.mu_cov": COV})
    a, b = sampling.sample_inputs(fixed, 5, 0, 20_000), sampling.sample_inputs(random, 5, 0, 20_000)
    assert "mu" not in a and set(b) == set(a) | {"mu"}
    for name in a:
        assert np.array_equal(a[name], b[name]), name
    z = (b["mu"] - MU) / (COV * MU)
    assert stats.kstest(z, "norm").pvalue > 1e-3
    assert abs(np.corrcoef(z, b["l1"])[0, 1]) < 4 / np.sqrt(z.size)   # its own stream: independent of l1
    chunked = sampling.sample_inputs(random, 5, 7000, 50)["mu"]           # keyed by (seed, i), not by chunk
    assert np.array_equal(chunked, b["mu"][7000:7050])
    assert np.array_equal(sampling.parameter_table(random, b)[:, P["mu"]], b["mu"])


def test_per_sample_friction_table_equals_separate_runs(taichi_cpu, small_config):
    cfg = apply(small_config.with_values(wear=0.012), {"friction.mu_cov": COV})
    settings = engine.run_settings(cfg)
    params = sampling.parameter_table(cfg, sampling.sample_inputs(cfg, seed=4, start=0, count=200))
    table = np.stack([params[:, P["mu"]] * f for f in (0.9, 1.0, 1.1)], axis=1)
    torques, status = engine.seizure_torque_multi_mu(params, settings, cfg.time.steps, table)
    for m in range(table.shape[1]):
        one = params.copy()
        one[:, P["mu"]] = table[:, m]
        separate = engine.limit_state_chunk(one, settings, cfg.time.steps, "seizure")
        assert np.array_equal(torques[:, m], separate.seizure_torque, equal_nan=True)
        assert np.array_equal(status[:, m], separate.status)


def test_a_run_stores_the_drawn_mu_only_when_it_is_random(tmp_path, taichi_cpu, small_config):
    random = apply(small_config.with_values(mu=MU), {"friction.mu_cov": COV})
    for cfg, name in ((small_config, "fixed.h5"), (random, "random.h5")):
        run_mc(RunSpec(cfg, samples=64, seed=2, chunk=32, threads=2, only="limit-states"), tmp_path / name)
    fixed, drawn = store.read_mc(tmp_path / "fixed.h5"), store.read_mc(tmp_path / "random.h5")
    assert "mu" not in fixed.inputs
    assert np.array_equal(drawn.inputs["mu"], sampling.sample_inputs(random, 2, 0, 64)["mu"])
    # the calibration's per-sample friction table gives the run's torques: same std, same failures at the median
    torque = drawn.outputs["seizure_torque"][drawn.status == 0]
    median = float(np.median(torque))
    target = TargetPoint("run", 1, "seizure", 0.0, MU, median, "reliability", 0.5, 64)
    value = predict(random, [target], 64, 2, random.time.steps, bandwidth=0.0).points[0]
    assert value.variable_std == pytest.approx(float(torque.std(ddof=1)), rel=1e-12, abs=0)
    assert value.crude.failures == np.count_nonzero(torque > median) > 0
