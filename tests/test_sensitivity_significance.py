"""Reliability sensitivities separate signal from noise: entries within 2 s.e. of 0 are marked and ranked last,
one unit convention in header and footnote, and too few failures give one line and exit 2."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from cli_helpers import assert_user_error, cli
from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.report.text_sensitivity import reliability_lines
from flaptaichi.run.montecarlo import RunSpec
from flaptaichi.sensitivity.score import ScoreSensitivities, score_sensitivities
from flaptaichi.studies.mc_job import run_mc


def _sens(elasticity, elasticity_se) -> ScoreSensitivities:
    e, se = np.array(elasticity, float), np.array(elasticity_se, float)
    names = tuple(f"x{i}" for i in range(len(e)))
    ones = np.ones(len(e))
    return ScoreSensitivities("g", names, ones, 0.01, 1000, 0.01 * e, 0.01 * se, 0.01 * e, 0.01 * se, e, se)


def test_noise_is_ranked_after_every_significant_entry():
    # x0, x1: large but within 2 s.e. of zero (the ey_D, ey_A); x2: smaller and significant (its l4)
    s = _sens([0.9, -0.7, 0.3, 0.05], [0.5, 0.4, 0.05, 0.01])
    assert s.significant().tolist() == [False, False, True, True]
    assert s.ranking() == [2, 3, 0, 1]


def test_the_table_marks_noise_and_states_one_unit_convention():
    s = _sens([0.9, 0.3], [0.5, 0.05])
    study = SimpleNamespace(score=s, path=Path("mc.h5"), limit="g", invalid=0, design_points=(), what_if=None,
                            baseline=ProbabilityResult("g", "crude Monte Carlo", 0.01, 0.009, 0.011, 0.05, 1000),
                            config=SimpleNamespace(limits=SimpleNamespace(unsimulated="fail")))
    lines = reliability_lines(study)
    header = next(line for line in lines if line.startswith("input"))
    assert "sigma dPf/dmu" in header and "sigma dPf/dsigma" in header
    footnote = next(line for line in lines if line.startswith("(sigma dPf/dmu, sigma dPf/dsigma: "))
    assert "per one-sigma change" in footnote
    rows = [line for line in lines if line.startswith("x")]
    assert rows[0].startswith("x1") and "not distinguishable" not in rows[0]
    assert rows[1].startswith("x0") and rows[1].endswith("not distinguishable from 0")


def test_a_zero_input_of_a_linear_gaussian_limit_state_is_not_significant():
    rng = np.random.Generator(np.random.Philox(key=3))
    u = rng.standard_normal((200_000, 3))
    a = np.array([0.8, 0.6, 0.0])
    s = score_sensitivities(u, 2.5 - u @ a < 0, np.ones(3), ("a", "b", "zero"))
    assert s.significant()[:2].all()
    assert s.ranking()[:2] == [0, 1]


@pytest.fixture(scope="module")
def unworn_mc(tmp_path_factory, taichi_cpu, small_config):
    """Wear 0, mu 0.05: the deflection limit state fails about 6e-6 of the time, so never in 300 samples."""
    path = tmp_path_factory.mktemp("few") / "mc.h5"
    run_mc(RunSpec(small_config.with_values(wear=0.0, mu=0.05), samples=300, seed=2, chunk=256, family=0,
                   threads=1), path)
    return path


def test_too_few_failures_give_one_line_and_exit_2(unworn_mc):  # fewer than MIN_FAILURES
    done = cli("sensitivity", "--reliability", str(unworn_mc), "--limit", "deflection_accuracy")
    assert_user_error(done, "0 failures in 300 samples", "too few for reliability sensitivities",
                      "run more samples or use --method is")
    assert "elasticity" not in done.stdout and "nan" not in done.stdout
