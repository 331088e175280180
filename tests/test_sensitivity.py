"""The Sobol' estimator core on functions with known indices (Ishigami, linear-Gaussian), against SALib, and its
row handling (prefix-stable design, dropped rows, constant output)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flaptaichi.sensitivity.design import Factor, saltelli_design, single_factors, unit_points
from flaptaichi.sensitivity.model import standard_normal
from flaptaichi.sensitivity.sobol import analyse, evaluate, indices, sobol_indices

A_ISHIGAMI, B_ISHIGAMI = 7.0, 0.1


def ishigami(x: np.ndarray) -> np.ndarray:
    """Ishigami, Homma (1990), inputs uniform on [-pi, pi]^3; one output column."""
    y = np.sin(x[:, 0]) + A_ISHIGAMI * np.sin(x[:, 1]) ** 2 + B_ISHIGAMI * x[:, 2] ** 4 * np.sin(x[:, 0])
    return y[:, None]


def ishigami_indices() -> tuple[np.ndarray, np.ndarray]:
    """Analytic first-order and total indices."""
    a, b, pi = A_ISHIGAMI, B_ISHIGAMI, math.pi
    v1 = 0.5 * (1 + b * pi**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = b**2 * pi**8 * (1 / 18 - 1 / 50)
    v = v1 + v2 + v13
    return np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v


def uniform_pi(p: np.ndarray) -> np.ndarray:
    return -math.pi + 2 * math.pi * p


@pytest.mark.parametrize("sequence", ["random", "sobol"])
def test_ishigami_indices_match_the_analytic_values(sequence):
    design = saltelli_design(4096, 3, single_factors(["x1", "x2", "x3"]), uniform_pi, seed=3, sequence=sequence)
    res = sobol_indices(design, ishigami, ["y"], seed=3, chunk=1000, resamples=200)
    first, total = ishigami_indices()
    hw_first, hw_total = res.half_widths()
    assert np.all(hw_first[:, 0] < 0.05) and np.all(hw_total[:, 0] < 0.05)
    assert np.all(np.abs(res.first[:, 0] - first) <= 3 * hw_first[:, 0])
    assert np.all(np.abs(res.total[:, 0] - total) <= 3 * hw_total[:, 0])
    # interaction x1-x3: the total index of x1 exceeds its first-order index by about V13/V
    assert res.total[0, 0] - res.first[0, 0] > 0.15
    assert res.first[:, 0].sum() < 1.0 < res.total[:, 0].sum()
    assert res.evaluations == 4096 * 5 and res.stable[0]


def linear_problem():
    a = np.array([1.0, -2.0, 0.5, 3.0, 0.0])
    mean = np.array([1.0, 2.0, -1.0, 0.5, 4.0])
    sigma = np.array([2.0, 0.5, 1.0, 0.3, 1.0])
    return a, mean, sigma


def test_linear_gaussian_model_indices_are_shares_of_variance():
    a, mean, sigma = linear_problem()
    names = [f"x{i}" for i in range(5)]
    factors = [*single_factors(names), Factor("x0+x1", (0, 1))]
    design = saltelli_design(8192, 5, factors, lambda p: mean + sigma * standard_normal(p), seed=11)
    res = sobol_indices(design, lambda x: (x @ a)[:, None], ["y"], seed=11, resamples=200)
    share = a**2 * sigma**2 / np.sum(a**2 * sigma**2)
    expected = np.append(share, share[0] + share[1])
    hw_first, hw_total = res.half_widths()
    assert np.all(np.abs(res.first[:, 0] - expected) <= 3 * hw_first[:, 0] + 1e-12)
    assert np.all(np.abs(res.total[:, 0] - expected) <= 3 * hw_total[:, 0] + 1e-12)
    # additive model: indices of the single inputs sum to 1; an input with a = 0 has exactly zero total index
    assert abs(res.first[:5, 0].sum() - 1.0) < 0.05 and abs(res.total[:5, 0].sum() - 1.0) < 0.05
    assert res.total[4, 0] == 0.0 and res.first[4, 0] == pytest.approx(0.0, abs=1e-12)
    assert np.all(res.total >= 0.0)
    assert res.groups == (False,) * 5 + (True,)


def test_same_numbers_as_salib_on_the_same_design():
    from SALib.analyze import sobol as salib_sobol

    n, names = 1024, ["x1", "x2", "x3"]
    design = saltelli_design(n, 3, single_factors(names), uniform_pi, seed=5, sequence="sobol")
    y = evaluate(design, ishigami, chunk=n)
    # SALib's layout (calc_second_order=False): per base row A, AB_1..AB_D, B
    salib_y = np.stack([y[0, :, 0], *y[2:, :, 0], y[1, :, 0]], axis=1).ravel()
    problem = {"num_vars": 3, "names": names, "bounds": [[-math.pi, math.pi]] * 3}
    theirs = salib_sobol.analyze(problem, salib_y, calc_second_order=False, num_resamples=10, seed=1)
    first, total, _ = indices(y)
    np.testing.assert_allclose(first[:, 0], theirs["S1"], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(total[:, 0], theirs["ST"], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("sequence", ["random", "sobol"])
def test_design_rows_do_not_depend_on_the_base_size(sequence):
    small, large = unit_points(64, 4, seed=9, sequence=sequence), unit_points(256, 4, seed=9, sequence=sequence)
    np.testing.assert_array_equal(small, large[:64])
    assert not np.array_equal(unit_points(64, 4, seed=10, sequence=sequence), small)


def test_a_block_value_that_did_not_evaluate_drops_its_base_row_everywhere():
    design = saltelli_design(2048, 3, single_factors("abc"), uniform_pi, seed=2)

    def model(x):
        y = ishigami(x)
        y[x[:, 1] > 2.5] = np.nan  # this point "did not simulate"
        return y

    y = evaluate(design, model, chunk=300)
    res = analyse(y, list("abc"), [False] * 3, ["y"], seed=2, resamples=20)
    ok = np.all(np.isfinite(y), axis=(0, 2))
    assert 0 < res.dropped_rows == np.count_nonzero(~ok)
    first, total, _ = indices(y[:, ok])
    np.testing.assert_array_equal(res.first, first)
    np.testing.assert_array_equal(res.total, total)


def test_a_constant_output_has_no_index():
    design = saltelli_design(64, 2, single_factors("ab"), uniform_pi, seed=1)
    res = sobol_indices(design, lambda x: np.ones((len(x), 1)), ["c"], seed=1, resamples=10)
    assert np.all(np.isnan(res.first)) and np.all(np.isnan(res.total)) and not res.stable[0]


def test_chunking_of_the_evaluation_changes_no_number():
    design = saltelli_design(500, 3, single_factors("abc"), uniform_pi, seed=4)
    np.testing.assert_array_equal(evaluate(design, ishigami, chunk=7), evaluate(design, ishigami, chunk=500))


def test_sobol_sequence_needs_a_power_of_two():
    with pytest.raises(ValueError, match="power of two"):
        unit_points(100, 2, seed=0, sequence="sobol")


def test_stable_only_when_no_large_index_moved_more_than_its_half_width():
    from flaptaichi.sensitivity.design import saltelli_design, single_factors
    from flaptaichi.sensitivity.sobol import analyse, evaluate, stable_indices

    n = 2048
    design = saltelli_design(n, 2, single_factors(["x1", "x2"]), lambda p: p, seed=5)
    rows = np.arange(n)

    def drifting(x):  # the first half of the base rows sees x1 only, the second half x1 + x2: S_x2 drifts up
        return x[:, :1] + (design_row >= n // 2)[:, None] * x[:, 1:2]

    blocks = design.blocks(0, n)
    design_row = np.tile(rows, design.n_blocks)
    y = drifting(blocks.reshape(-1, 2)).reshape(design.n_blocks, n, 1)
    drift = analyse(y, ["x1", "x2"], [False, False], ["y"], seed=1, resamples=100)
    assert not drift.stable[0]
    steady = analyse(evaluate(design, lambda x: (x[:, 0] + x[:, 1])[:, None], n), ["x1", "x2"], [False, False],
                     ["y"], seed=1, resamples=100)
    assert steady.stable[0]
    # the rule itself: a 0.3 index moving 1.5 half-widths fails, 0.5 passes; a 0.03 index is not checked
    half = np.full((1, 1), 0.02)
    for path, expected in (([0.30, 0.33], False), ([0.30, 0.31], True), ([0.01, 0.04], True)):
        assert stable_indices(np.array(path)[:, None, None], half)[0, 0] == expected
