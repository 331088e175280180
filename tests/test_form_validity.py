"""FORM and SORM say when their number cannot be trusted (reliability.validity, reliability.checked)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

from flaptaichi.cli.reliability_command import approximation_caveats, with_method
from flaptaichi.reliability import form as form_module
from flaptaichi.reliability.estimate import run_method
from flaptaichi.reliability.model import AnalyticLimitFunction
from flaptaichi.reliability.validity import BETA_LIMIT

D = 20
DIRECTION = np.ones(D) / math.sqrt(D)


def linear(beta: float) -> AnalyticLimitFunction:
    return AnalyticLimitFunction(D, lambda u: beta - u @ DIRECTION)


def parabolic(beta: float, kappa: float) -> AnalyticLimitFunction:
    return AnalyticLimitFunction(D, lambda u: beta - u[:, -1] + 0.5 * kappa * (u[:, :-1] ** 2).sum(axis=1))


def decoy() -> AnalyticLimitFunction:
    """g(0)'s gradient points to +u1, where failure is 12 standard deviations out; a dip of g on the other side
    fails for u1 in (-4.37, -2.50): the search from the origin finds the far design point, the restart from
    u1 = -1 reaches the dip's surface (its far edge, at 4.37)."""
    return AnalyticLimitFunction(2, lambda u: 6.0 - 0.5 * u[:, 0] - 12.0 * np.exp(-0.5 * (u[:, 0] + 3.5) ** 2)
                                 + 0.0 * u[:, 1])


@pytest.mark.parametrize("method", ["form", "sorm"])
def test_no_warning_on_a_linear_limit_state(method):
    result = run_method(linear(float(-norm.ppf(1e-6))), method)
    assert result.approximation and result.warnings == []
    assert f"({method.upper()} approximation)" in result.summary() and "CANNOT" not in result.summary()
    assert result.coefficient_of_variation is None and result.pf_lower is None


@pytest.mark.parametrize("method", ["form", "sorm"])
def test_beta_above_the_limit_is_flagged(method):
    result = run_method(linear(BETA_LIMIT + 1.0), method)
    assert result.failure_probability == pytest.approx(norm.sf(BETA_LIMIT + 1.0), rel=1e-5)
    assert len(result.warnings) == 1 and "beta = 9.0 > 8" in result.warnings[0]
    assert "CANNOT BE TRUSTED" in result.summary()
    assert result.attributes()["validity_warnings"] == 1 and result.attributes()["approximation"]


@pytest.mark.parametrize("method", ["form", "sorm"])
def test_form_and_sorm_a_factor_apart_are_flagged(method):
    kappa = 0.05  # FORM is 7x off here: (1 + beta kappa)^(-19/2) = 0.13
    result = run_method(parabolic(float(-norm.ppf(1e-6)), kappa), method)
    assert any("differ by a factor" in w for w in result.warnings), result.warnings
    mild = run_method(parabolic(float(-norm.ppf(1e-6)), 0.005), method)  # a factor 1.24: no warning
    assert mild.warnings == []


@pytest.mark.parametrize("method", ["form", "sorm"])
def test_a_second_design_point_with_a_larger_contribution_is_flagged(method):
    result = run_method(decoy(), method)
    assert result.diagnostics["beta"][0] > 10  # the search from the origin went to the far side
    second = [w for w in result.warnings if "second design point" in w]
    assert len(second) == 1 and "distance 4.37" in second[0], result.warnings  # the region's far edge: < 12


def test_the_iteration_limit_gives_no_number_and_suggests_sampling(monkeypatch, capsys):
    monkeypatch.setattr(form_module, "MAX_ITERATIONS", 1)
    result = run_method(parabolic(4.0, 0.3), "form")
    assert not result.converged and result.failure_probability is None
    assert "did not converge in 1 iterations" in result.summary()
    approximation_caveats(result, ["reliability", "--limit", "seizure", "--method", "form", "--out", "a.h5"])
    err = capsys.readouterr().err
    assert "flaptaichi reliability --limit seizure --method subset --out a.h5" in err


def test_the_warning_gives_the_sampling_command(capsys):
    result = run_method(linear(BETA_LIMIT + 1.0), "form")
    approximation_caveats(result, ["reliability", "--limit", "seizure", "--method=form", "--out", "a.h5"])
    err = capsys.readouterr().err
    assert "beta = 9.0 > 8" in err
    assert "check it by sampling: flaptaichi reliability --limit seizure --method=is --out a.h5" in err
    assert with_method(["--method", "sorm", "--wear", "0.01"], "is") == "flaptaichi --method is --wear 0.01"


def test_sampling_results_carry_no_approximation_flag():
    result = run_method(linear(3.0), "is", seed=1, target_cov=0.2, max_evaluations=20_000)
    assert not result.approximation and not result.attributes()["approximation"]
    assert result.summary().startswith("g (importance sampling): Pf = ")
