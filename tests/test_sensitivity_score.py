"""Score-function reliability sensitivities and the re-weighted what-if on a linear-Gaussian limit state, where
Pf = Phi(-beta), beta = (c - sum a_i mu_i) / s, s = sqrt(sum a_i^2 sigma_i^2), and
dPf/dmu_i = phi(beta) a_i / s, dPf/dsigma_i = phi(beta) beta a_i^2 sigma_i / s^2."""
from __future__ import annotations

import numpy as np
from scipy.stats import norm

from flaptaichi.sensitivity import score

A = np.array([1.0, -2.0, 0.5, 0.0])
MU = np.array([0.2, -0.1, 1.0, 3.0])
SIGMA = np.array([0.5, 0.4, 1.0, 2.0])
C = 2.5
N = 400_000


def closed_form(sigma: np.ndarray = SIGMA):
    s = np.sqrt(np.sum(A**2 * sigma**2))
    beta = (C - A @ MU) / s
    pf = norm.cdf(-beta)
    d_mean = norm.pdf(beta) * A / s
    d_sigma = norm.pdf(beta) * beta * A**2 * sigma / s**2
    return pf, d_mean, d_sigma


def samples(seed: int = 1):
    u = np.random.default_rng(seed).standard_normal((N, len(A)))
    failed = (MU + SIGMA * u) @ A > C
    return u, failed


def test_score_function_derivatives_match_the_closed_form():
    u, failed = samples()
    sens = score.score_sensitivities(u, failed, SIGMA, ("a", "b", "c", "d"), "linear")
    pf, d_mean, d_sigma = closed_form()
    assert abs(sens.failure_probability - pf) < 4 * np.sqrt(pf * (1 - pf) / N)
    assert np.all(np.abs(sens.d_mean - d_mean) <= 4 * sens.d_mean_se)
    assert np.all(np.abs(sens.d_sigma - d_sigma) <= 4 * sens.d_sigma_se)
    # the estimator is informative: standard errors well below the derivatives that are not zero
    big = np.abs(d_sigma) > 0
    assert np.all(sens.d_sigma_se[big] < 0.1 * np.abs(d_sigma[big]))
    np.testing.assert_allclose(sens.elasticity, SIGMA * sens.d_sigma / sens.failure_probability, rtol=1e-12)
    assert sens.ranking()[0] == int(np.argmax(np.abs(d_sigma * SIGMA)))


def test_standard_errors_are_the_scatter_over_independent_runs():
    runs = [score.score_sensitivities(*samples(seed), SIGMA, ("a", "b", "c", "d")) for seed in range(2, 10)]
    scatter = np.std([r.d_sigma for r in runs], axis=0, ddof=1)
    se = np.mean([r.d_sigma_se for r in runs], axis=0)
    assert np.all((scatter[:3] > 0.4 * se[:3]) & (scatter[:3] < 2.0 * se[:3]))


def test_reweighted_what_if_matches_the_closed_form_of_the_scaled_tolerances():
    u, failed = samples()
    factors = np.array([0.7, 1.0, 1.2, 1.0])
    result = score.reweighted(u, failed, factors, "linear", 0.95)
    pf_new, _, _ = closed_form(SIGMA * factors)
    se = result.diagnostics["standard_error"]
    assert abs(result.failure_probability - pf_new) <= 4 * se
    assert result.pf_lower < pf_new < result.pf_upper
    assert result.diagnostics["ess_fraction"] > score.ESS_THRESHOLD
    assert result.evaluations == 0


def test_weights_of_a_strongly_widened_tolerance_are_not_usable():
    u, _ = samples()
    weights = score.likelihood_ratio(u, np.array([3.0, 1.0, 1.0, 1.0]))
    assert score.effective_sample_size(weights) / N < score.ESS_THRESHOLD
    assert not score.reweighting_usable(np.array([1.5, 1.0, 1.0, 1.0]), 0.5)  # infinite weight variance
    assert score.reweighting_usable(np.array([0.5, 1.2, 1.0, 1.0]), 0.5)
    # no scaling: every weight is 1 and the ESS is N
    ones = score.likelihood_ratio(u, np.ones(4))
    np.testing.assert_allclose(ones, 1.0)
    assert score.effective_sample_size(ones) == N


def test_scale_names_must_be_random_inputs():
    import pytest

    with pytest.raises(ValueError, match="not a random input"):
        score.scale_vector(("l1", "l2"), {"l9": 0.5})
    np.testing.assert_array_equal(score.scale_vector(("l1", "l2"), {"l2": 0.5}), [1.0, 0.5])
