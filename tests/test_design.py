"""Tolerance allocation (flaptaichi design): the analytic Lagrange optimum, the CRN gradient, determinism, and
one-line refusals of bad requirements and bounds."""
from __future__ import annotations

import numpy as np
import pytest
from design_problems import linear_problem

from cli_helpers import assert_user_error, cli
from flaptaichi.design.crn import draw_sample
from flaptaichi.design.optimiser import optimise
from flaptaichi.design.problem import Problem
from flaptaichi.design.requirements import parse_requirement, parse_requirements
from flaptaichi.model.constraints import OptionError
from flaptaichi.model.cost_model import CostLaw
from flaptaichi.reliability.form import form


@pytest.mark.parametrize("k", [1.0, 2.0])
def test_linear_limit_state_reciprocal_costs_reach_the_lagrange_optimum(config, k):
    problem, optimum = linear_problem(1e-6, k)
    found = optimise(problem, config.design, seed=3)
    assert found.converged, found.message
    np.testing.assert_allclose(found.tolerances, optimum, rtol=0.02)
    assert abs(found.cost / problem.cost(optimum) - 1.0) <= 0.02
    # the optimum holds at the confidence, and not by a wide margin: the true Pf is near the target
    exact = problem.requirements[0].exact_pf(found.tolerances)
    assert 0.85e-6 <= exact <= 1.0e-6
    assert found.requirements[0].met


def test_crn_gradient_is_the_derivative_of_the_reweighted_estimate():
    problem, optimum = linear_problem(1e-6)
    req = problem.requirements[0]
    g = req.limit_function(optimum)
    _, points = form(g)
    sample = draw_sample(g, points, req.owners(g), optimum, seed=5, stream=(1, 1), samples=3000)
    log_t = np.log(optimum) + np.array([0.05, -0.03, 0.02, 0.0])
    e = sample.estimate(log_t)
    for v in range(4):
        step = np.zeros(4)
        step[v] = 1e-5
        up, down = sample.estimate(log_t + step), sample.estimate(log_t - step)
        assert e.d_pf[v] == pytest.approx((up.pf - down.pf) / 2e-5, rel=1e-4)
        assert e.d_se[v] == pytest.approx((up.se - down.se) / 2e-5, rel=1e-3)
        assert e.d_ess[v] == pytest.approx((up.ess - down.ess) / 2e-5, rel=1e-3, abs=1e-6)
    # and the re-weighted Pf follows the exact one as the tolerances move (common random numbers)
    for shift in (-0.1, 0.0, 0.1):
        t = optimum * np.exp(shift)
        assert sample.estimate(np.log(t)).pf == pytest.approx(req.exact_pf(t), rel=0.1)


def test_same_seed_same_design_another_seed_another_sample(config):
    problem, _ = linear_problem(1e-5)
    a, b = optimise(problem, config.design, seed=11), optimise(problem, config.design, seed=11)
    c = optimise(problem, config.design, seed=12)
    np.testing.assert_array_equal(a.tolerances, b.tolerances)
    assert a.cost == b.cost and a.evaluations == b.evaluations
    assert not np.array_equal(a.tolerances, c.tolerances)
    np.testing.assert_allclose(a.tolerances, c.tolerances, rtol=0.03)


def test_requirements_parse_with_their_conditions():
    r = parse_requirement("seizure:pf<=1e-7@mu=0.16,wear=0.012")
    assert (r.limit, r.target_pf, r.mu, r.wear, r.flights) == ("seizure", 1e-7, 0.16, 0.012, 0)
    life = parse_requirement("deflection_accuracy:R>=0.999@flights=60000")
    assert life.flights == 60000 and life.target_pf == pytest.approx(1e-3)


@pytest.mark.parametrize("text, words", [
    ("deflection:pf<=1e-6", ("limit 'deflection'", "deflection_accuracy, seizure")),
    ("seizure:pf<1e-6", ("must be LIMIT:pf<=P",)),
    ("seizure:pf<=0", ("pf = 0", "[1e-15, 1)")),
    ("seizure:pf<=1e-6@mu=1.5", ("mu = '1.5'", "[0.0, 1.0)")),
    ("seizure:pf<=1e-6@flights=5", ("condition 'flights=5'",)),
    ("seizure:R>=0.999", ("@flights=N",)),
    ("seizure:R>=0.999@flights=1.5", ("@flights=N",)),
])
def test_bad_requirement_is_one_line(text, words):
    with pytest.raises(OptionError) as exc:
        parse_requirement(text)
    assert all(w in str(exc.value) for w in words), str(exc.value)
    with pytest.raises(OptionError, match="given twice"):
        parse_requirements(["seizure:pf<=1e-6", "seizure:pf<=1e-6"])


def test_cli_refuses_bad_requirements_and_bounds(tmp_path):
    out = str(tmp_path / "d.h5")
    assert_user_error(cli("design", "--require", "seizure:pf<=2", "--out", out), "--require", "pf = 2")
    layer = tmp_path / "bounds.toml"
    layer.write_text('[design]\ncost.l2 = { law = "reciprocal", a = 0.2, b = 0.008, exponent = 1.0, '
                     'lower = 0.02, upper = 0.01 }\n')
    assert_user_error(cli("design", "--require", "seizure:pf<=1e-6", "--config", str(layer), "--out", out),
                      "design.cost.l2", "lower = 0.02", "upper = 0.01")
    layer.write_text('[design]\nvariables = ["l2", "wheel"]\n')
    assert_user_error(cli("design", "--require", "seizure:pf<=1e-6", "--config", str(layer), "--out", out),
                      "design.variables", "clearance")
    assert not (tmp_path / "d.h5").exists()


def test_requirements_beyond_the_lower_bounds_are_reported_infeasible(config):
    problem, optimum = linear_problem(1e-6)
    laws = tuple(CostLaw(law.law, law.a, law.b, law.exponent, 1.5 * o, 100.0 * o)
                 for law, o in zip(problem.laws, optimum, strict=True))
    tight = Problem(problem.names, problem.start, laws, problem.requirements)
    found = optimise(tight, config.design, seed=3)
    assert not found.converged
    assert found.message.startswith("infeasible: with every free tolerance at its lower bound"), found.message


class _Interrupting:
    """An in-memory checkpoint that raises KeyboardInterrupt after its `after`-th save (a Ctrl-C)."""

    def __init__(self, after: int) -> None:
        self.state, self.saves, self.after = None, 0, after

    def load(self):
        return self.state

    def save(self, arrays):
        self.state = arrays
        self.saves += 1
        if self.saves == self.after:
            raise KeyboardInterrupt


def test_an_interrupted_optimisation_resumes_to_the_same_design(config):
    problem, _ = linear_problem(1e-6)
    whole = optimise(problem, config.design, seed=7)
    checkpoint = _Interrupting(after=2)
    with pytest.raises(KeyboardInterrupt):
        optimise(problem, config.design, seed=7, checkpoint=checkpoint)
    resumed = optimise(problem, config.design, seed=7, checkpoint=checkpoint)
    assert checkpoint.saves > 2
    np.testing.assert_array_equal(resumed.tolerances, whole.tolerances)
    assert resumed.evaluations == whole.evaluations and resumed.message == whole.message


def test_the_95_percent_claim_holds_over_replicated_seeds(config):
    """Replication: over 12 seeds the exact P_f of the found optimum is at most the target in at least 10 (a
    95 % one-sided claim fails this with probability ~2 %), and the margin it buys is small (mean >= 0.9 target)."""
    problem, _ = linear_problem(1e-6)
    exact = np.array([problem.requirements[0].exact_pf(optimise(problem, config.design, seed=s).tolerances)
                      for s in range(100, 112)])
    assert np.count_nonzero(exact <= 1e-6) >= 10, exact
    assert exact.mean() >= 0.9e-6, exact
