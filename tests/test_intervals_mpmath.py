"""Clopper-Pearson bounds against a 40-digit mpmath oracle, n up to 1e9, and the closed forms at k = 0 and n.

The oracle does not invert anything: at the computed bound p it evaluates the tail mass of the beta
distribution by 40-digit quadrature of its density and takes one exact Newton step, (mass - target) / density;
that step is p's error to first order (its square is below 1e-30).
"""
from __future__ import annotations

import mpmath
import pytest

from flaptaichi.reliability.intervals import ReliabilityEstimate, clopper_pearson

mpmath.mp.dps = 40
TOLERANCE = 1e-13   # relative
WIDTH = 60          # the quadrature spans the mode +- WIDTH standard deviations (the rest is below e^-1000)


def newton_error(a: int, b: int, p: float, target: mpmath.mpf, upper_tail: bool) -> float:
    """Relative error of p as the root of I_p(a, b) = target (or 1 - I_p(a, b) = target if upper_tail)."""
    x = mpmath.mpf(p)
    log_norm = mpmath.loggamma(a) + mpmath.loggamma(b) - mpmath.loggamma(a + b)

    def density(t):  # a or b = 1 drops its factor (0 * log 0 would be NaN at the ends)
        log_density = -log_norm
        if a != 1:
            log_density += (a - 1) * mpmath.log(t)
        if b != 1:
            log_density += (b - 1) * mpmath.log1p(-t)
        return mpmath.exp(log_density)

    mode = mpmath.mpf(a - 1) / (a + b - 2)
    sd = mpmath.sqrt(mpmath.mpf(a) * b / ((a + b) ** 2 * (a + b + 1)))
    lo, hi = max(mpmath.mpf(0), mode - WIDTH * sd), min(mpmath.mpf(1), mode + WIDTH * sd)
    inner = [x + j * sd for j in range(-WIDTH, WIDTH + 1, 4)]
    nodes = ([x, *[t for t in inner if x < t < hi], hi] if upper_tail else [lo, *[t for t in inner if lo < t < x], x])
    mass = mpmath.quad(density, nodes)
    step = (mass - target) / density(x)
    return float(abs(step) / x)


CASES = [(k, n) for n in (10, 1000, 10**6, 10**9) for k in (1, 3, n // 2, n - 1)]


@pytest.mark.parametrize("confidence", [0.95, 0.99])
@pytest.mark.parametrize(("k", "n"), CASES)
def test_bounds_match_the_mpmath_oracle(k, n, confidence):
    tail = (1.0 - confidence) / 2.0
    lower, upper = clopper_pearson(k, n, confidence)
    assert newton_error(k, n - k + 1, lower, mpmath.mpf(tail), upper_tail=False) <= TOLERANCE
    assert newton_error(k + 1, n - k, upper, mpmath.mpf(tail), upper_tail=True) <= TOLERANCE


@pytest.mark.parametrize("n", [1, 10, 10**6, 10**9])
@pytest.mark.parametrize("confidence", [0.95, 0.99])
def test_edges_are_the_closed_forms(n, confidence):
    tail = (1 - mpmath.mpf(confidence)) / 2
    lower, upper = clopper_pearson(0, n, confidence)
    assert lower == 0.0
    assert float(abs(upper - (1 - tail ** (mpmath.mpf(1) / n))) / upper) <= TOLERANCE
    lower, upper = clopper_pearson(n, n, confidence)
    assert upper == 1.0
    assert float(abs(lower - tail ** (mpmath.mpf(1) / n)) / lower) <= TOLERANCE
    one_sided = ReliabilityEstimate(0, n, confidence=confidence).pf_upper_bound
    closed = 1 - (1 - mpmath.mpf(confidence)) ** (mpmath.mpf(1) / n)
    assert float(abs(one_sided - closed) / closed) <= TOLERANCE


def test_the_oracle_sees_scipys_error_at_n_1e9():
    """The oracle resolves the 1e-12 errors that made SciPy's beta inverse unfit here (see intervals.py)."""
    from scipy.stats import beta

    scipy_upper = float(beta.isf(0.025, 2, 10**9 - 1))
    assert newton_error(2, 10**9 - 1, scipy_upper, mpmath.mpf(0.025), upper_tail=True) > 1e-12
