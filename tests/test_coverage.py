"""The reduced CI form of bench/coverage.py: subset simulation's claimed c.o.v. against the spread of independent
replications on the 20-D linear limit state at Pf 1e-6, and calibration's standard errors on a closed-form model
(fewer replications and wider acceptance than the bench's [0.92, 0.98] coverage and [0.8, 1.25] ratio, still able
to fail: bench/mutants.py's subset_gamma_dropped, subset_cov_from_one_replica_formula and
calibration_se_without_model_noise make it fail)."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from scipy.stats import norm

ROOT = Path(__file__).resolve().parent.parent


def _load():
    spec = importlib.util.spec_from_file_location("bench_coverage", ROOT / "bench" / "coverage.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


COVERAGE = _load()
ANALYTIC = COVERAGE._analytic()
BETA = ANALYTIC.BETAS["1e-6"]
EXACT = float(norm.sf(BETA))


def test_subset_interval_covers_and_its_cov_matches_the_spread():
    (row,) = COVERAGE.sampling_rows("subset", "linear 1e-6", lambda: ANALYTIC.linear(BETA), EXACT, 40,
                                    target_cov=0.2, seed0=500)
    # 40 replications: coverage >= 0.85 fails with probability 1 % at the nominal 0.95; the ratio's own spread
    # (a standard deviation of 40 values) is about 12 %
    assert row.failures(coverage=(0.85, 1.0), ratio=(0.7, 1.45), bias_sigmas=3.0) == [], row


def test_subset_one_replica_au_beck_cov_is_a_close_lower_bound():
    """Au & Beck's per-replica c.o.v. (with its chain correlation 1 + gamma) is 0.90 x the spread here (bench:
    R = 300); without (1 + gamma) it would be 0.59 x."""
    row = COVERAGE.subset_replica_row("linear 1e-6", lambda: ANALYTIC.linear(BETA), EXACT, 200, seed0=900)
    assert row.failures(lower_bound_ratio=(0.72, 1.1)) == [], row


def test_calibration_standard_errors_cover_the_generating_parameters():
    """calibration.fit on the closed-form linear-Gaussian model with independent draws per target (the
    independence its weights assume): 60 fits, targets of 8000 trials, 4000 model samples. Without the model's
    own sampling error in the weights chi2 / dof is 3 (the residuals' ratio 0.58) and the sqrt(chi2 / dof)
    rescaling of the standard errors, noisy at 3 degrees of freedom, brings the coverage to about 0.85."""
    rows = COVERAGE.calibration_rows(60, common=False, seed0=77)
    for row in rows:
        # 60 fits: coverage >= 0.85 fails with probability 0.2 % at the nominal 0.95; the ratio's spread ~ 9 %
        assert row.failures(coverage=(0.85, 1.0), ratio=(0.75, 1.45), bias_sigmas=3.0) == [], row
