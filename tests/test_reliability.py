"""Tests of flaptaichi.reliability: intervals against reference values, coverage, estimator, validation.

Hard-coded references were computed with mpmath (40 digits) from the binomial tail sums, and agree with
scipy.stats.beta.ppf / isf to ~1e-13.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from flaptaichi.reliability.intervals import (
    ReliabilityEstimate,
    clopper_pearson,
    estimate,
    estimate_curve,
    wilson,
)

REL = 1e-12


@pytest.mark.parametrize(("failures", "n", "confidence", "expected"), [
    (0, 100, 0.95, (0.0, 0.0362166926451764188)),
    (5, 100_000, 0.95, (1.62350568170578592e-05, 1.16679430420277049e-04)),
    (10, 100, 0.95, (0.0490046892214859584, 0.176222597740022681)),
    (18, 100_000, 0.95, (1.06682785535600739e-04, 2.84462741797757183e-04)),
    (3, 50, 0.90, (0.0165518591892313543, 0.147837176364181241)),
])
def test_clopper_pearson_reference_values(failures, n, confidence, expected):
    assert clopper_pearson(failures, n, confidence) == pytest.approx(expected, rel=REL, abs=0.0)


def test_clopper_pearson_edge_cases():
    for n in (1, 7, 100, 10**6):
        for confidence in (0.5, 0.95, 0.999):
            tail = (1.0 - confidence) / 2.0
            lower, upper = clopper_pearson(0, n, confidence)
            assert lower == 0.0
            assert upper == pytest.approx(1.0 - tail ** (1.0 / n), rel=1e-12)
            lower, upper = clopper_pearson(n, n, confidence)
            assert upper == 1.0
            assert lower == pytest.approx(tail ** (1.0 / n), rel=1e-12)


def test_clopper_pearson_symmetry():
    for n in (2, 10, 333, 100_000):
        for k in sorted({0, 1, 2, n // 7, n // 2, n - 3, n - 1, n} & set(range(n + 1))):
            lower, upper = clopper_pearson(k, n)
            mirror_lower, mirror_upper = clopper_pearson(n - k, n)
            assert math.isclose(lower, 1.0 - mirror_upper, rel_tol=1e-12, abs_tol=1e-14)
            assert math.isclose(upper, 1.0 - mirror_lower, rel_tol=1e-12, abs_tol=1e-14)


def test_clopper_pearson_matches_scipy():
    stats = pytest.importorskip("scipy.stats")
    for n in (1, 3, 40, 1000, 12_345, 100_000):
        for k in sorted({0, 1, 2, 5, 17, n // 3, n // 2, n - 1, n} & set(range(n + 1))):
            for confidence in (0.5, 0.9, 0.95, 0.99, 0.999999):
                tail = (1.0 - confidence) / 2.0
                lower, upper = clopper_pearson(k, n, confidence)
                ref_lower = stats.beta.ppf(tail, k, n - k + 1) if k > 0 else 0.0
                ref_upper = stats.beta.isf(tail, k + 1, n - k) if k < n else 1.0
                assert lower == pytest.approx(ref_lower, rel=1e-11, abs=0.0)
                assert upper == pytest.approx(ref_upper, rel=1e-11, abs=0.0)


@pytest.mark.parametrize(("failures", "n", "confidence", "expected"), [
    (10, 100, 0.95, (0.0552291370606750851, 0.174365661504913463)),
    (0, 100, 0.95, (0.0, 0.0369934982069856847)),
    (5, 100_000, 0.95, (2.13571944683857326e-05, 1.17052076803395599e-04)),
    (3, 50, 0.99, (0.0152948400092157352, 0.207799000702296897)),
])
def test_wilson_reference_values(failures, n, confidence, expected):
    assert wilson(failures, n, confidence) == pytest.approx(expected, rel=REL, abs=0.0)


def test_wilson_all_failures_has_upper_one():
    lower, upper = wilson(100, 100)
    assert upper == 1.0
    assert lower == pytest.approx(1.0 - 0.0369934982069856847, rel=1e-12)


def test_coverage_on_simulated_binomial():
    p, n, replications = 0.02, 200, 20_000
    counts = np.random.default_rng(20240611).binomial(n, p, size=replications)
    pmf = np.array([math.comb(n, k) * p**k * (1.0 - p) ** (n - k) for k in range(n + 1)])

    def covers(interval):
        covered = np.array([lo <= p <= hi for lo, hi in (interval(k, n) for k in range(n + 1))])
        return covered[counts].mean(), pmf[covered].sum()

    cp_simulated, cp_exact = covers(clopper_pearson)
    wilson_simulated, wilson_exact = covers(wilson)
    sd = math.sqrt(0.95 * 0.05 / replications)
    assert cp_exact >= 0.95 and cp_simulated >= 0.95
    # Wilson's coverage oscillates with p; at this (p, n) it is 0.933, near the bottom of the band.
    assert 0.93 <= wilson_exact <= 0.97
    assert abs(wilson_simulated - wilson_exact) < 4.0 * sd
    assert abs(cp_simulated - cp_exact) < 4.0 * sd


def test_linear_gaussian_limit_state():
    exact_pf = 0.5 * math.erfc(1.5)  # Phi(-3 / sqrt(2)) for g = R - S, R ~ N(5, 1), S ~ N(2, 1)
    assert exact_pf == pytest.approx(0.016947426762344636, rel=1e-14)
    rng = np.random.default_rng(7)
    replications, n = 20, 100_000
    g = rng.normal(5.0, 1.0, (replications, n)) - rng.normal(2.0, 1.0, (replications, n))
    results = [estimate(row <= 0.0) for row in g]

    first = results[0]
    assert first.samples == n and first.method == "crude Monte Carlo"
    lower, upper = first.pf_interval
    assert lower <= exact_pf <= upper
    r_lower, r_upper = first.reliability_interval
    assert r_lower <= 1.0 - exact_pf <= r_upper
    assert np.mean([r.pf_interval[0] <= exact_pf <= r.pf_interval[1] for r in results]) >= 0.8

    pf_hats = np.array([r.failure_probability for r in results])
    empirical_cov = pf_hats.std(ddof=1) / exact_pf
    predicted_cov = np.mean([r.coefficient_of_variation for r in results])
    assert predicted_cov == pytest.approx(math.sqrt((1 - exact_pf) / (n * exact_pf)), rel=0.05)
    assert 0.6 < empirical_cov / predicted_cov < 1.4


def test_zero_failures_conventions():
    result = ReliabilityEstimate(0, 100_000)
    assert result.failure_probability == 0.0 and result.reliability == 1.0
    assert result.coefficient_of_variation is None
    assert result.pf_upper_bound == pytest.approx(1.0 - 0.05 ** (1.0 / 100_000), rel=1e-12)
    assert result.pf_upper_bound * 100_000 == pytest.approx(3.0, rel=0.01)  # rule of three
    assert result.pf_interval == (0.0, pytest.approx(1.0 - 0.025 ** (1.0 / 100_000), rel=1e-12))
    row = result.to_dict()
    assert all(v is None or isinstance(v, str) or (math.isfinite(v) and v != -1) for v in row.values())
    assert "inf" not in result.summary() and "nan" not in result.summary()


def test_pf_upper_bound_is_one_sided_clopper_pearson():
    result = ReliabilityEstimate(18, 100_000, confidence=0.95)
    # one-sided 95 % bound = upper end of the two-sided 90 % interval
    assert result.pf_upper_bound == pytest.approx(clopper_pearson(18, 100_000, 0.90)[1], rel=1e-12)


def test_summary_and_dict():
    result = ReliabilityEstimate(18, 100_000)
    assert result.summary() == "R = 0.99982 [0.99972, 0.99989] (95 % Clopper-Pearson), 18 failures / 100000"
    assert ReliabilityEstimate(1, 1000, confidence=0.99).summary().endswith(
        "(99 % Clopper-Pearson), 1 failure / 1000")
    row = result.to_dict()
    assert row["failures"] == 18 and row["samples"] == 100_000
    assert row["failure_probability"] == 18e-5 and row["reliability"] == 1 - 18e-5
    assert (row["pf_lower"], row["pf_upper"]) == result.pf_interval
    assert (row["reliability_lower"], row["reliability_upper"]) == result.reliability_interval
    assert (row["wilson_lower"], row["wilson_upper"]) == result.wilson_interval
    assert row["coefficient_of_variation"] == pytest.approx(math.sqrt((1 - 18e-5) / 18), rel=1e-14)


def test_estimate_counts_valid_samples_only():
    failed = np.array([True, True, False, False, True, False])
    valid = np.array([True, False, True, True, False, True])
    result = estimate(failed, valid, confidence=0.9)
    assert (result.failures, result.samples, result.confidence) == (1, 4, 0.9)
    assert estimate(failed).failures == 3


def test_estimate_curve_matches_pointwise_estimates():
    failed = np.random.default_rng(3).random(100_000) < 0.017
    ns = np.unique(np.geomspace(1, failed.size, 100).astype(np.int64))
    curve = estimate_curve(failed, ns)
    assert curve.samples.shape == curve.reliability.shape == curve.lower.shape == curve.upper.shape
    for i in (0, len(ns) // 2, len(ns) - 1):
        point = ReliabilityEstimate(int(failed[: ns[i]].sum()), int(ns[i]))
        assert curve.failures[i] == point.failures
        assert curve.reliability[i] == point.reliability
        assert (curve.lower[i], curve.upper[i]) == pytest.approx(point.reliability_interval, rel=1e-15)
    assert np.all(curve.lower <= curve.reliability) and np.all(curve.reliability <= curve.upper)


@pytest.mark.parametrize(("call", "match"), [
    (lambda: clopper_pearson(0, 0), r"^n must be an integer with n >= 1, got 0$"),
    (lambda: clopper_pearson(-1, 10), r"^failures must be .*0 <= failures <= n \(= 10\), got -1$"),
    (lambda: clopper_pearson(11, 10), r"^failures must be .*got 11$"),
    (lambda: clopper_pearson(1.5, 10), r"^failures must be an integer.*got 1\.5$"),
    (lambda: wilson(1, 10, 1.0), r"^confidence must be a number with 0 < confidence < 1, got 1\.0$"),
    (lambda: wilson(1, 10, 0.0), r"^confidence .*got 0\.0$"),
    (lambda: clopper_pearson(1, 10, float("nan")), r"^confidence .*got nan$"),
    (lambda: ReliabilityEstimate(1, 0), r"^samples must be an integer with samples >= 1, got 0$"),
    (lambda: ReliabilityEstimate(5, 4), r"^failures must be .*<= samples \(= 4\), got 5$"),
    (lambda: estimate(np.array([1, 0])), r"^failed must be a 1-D boolean array, got dtype int"),
    (lambda: estimate(np.ones(3, bool), np.ones(2, bool)), r"^valid must have the shape of failed"),
    (lambda: estimate(np.ones(3, bool), np.zeros(3, bool)), r"^failed must hold at least 1 valid sample"),
    (lambda: estimate_curve(np.ones(3, bool), [1, 4]),
     r"^ns must hold 1 <= n <= len\(failed\) \(= 3\), got min 1 and max 4$"),
    (lambda: estimate_curve(np.ones(3, bool), np.full(200, 0.5)),
     r"^ns must be a non-empty 1-D integer array, got dtype float64 and shape \(200,\)$"),
])
def test_validation_errors(call, match):
    with pytest.raises(ValueError, match=match) as info:
        call()
    assert "\n" not in str(info.value)
