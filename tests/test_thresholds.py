"""`flaptaichi reliability --thresholds A:B:N`: one file of P_f at N thresholds, each the run a single-threshold
`reliability` would make there; finished thresholds are reused; bad values are one line, exit 2."""
from __future__ import annotations

import numpy as np
import pytest

from cli_helpers import cli
from flaptaichi.reliability.estimate import estimate
from flaptaichi.storage import thresholds_file
from flaptaichi.storage.store import StoreError
from flaptaichi.studies.thresholds import point_path, run_thresholds, with_threshold

KW = {"seed": 2, "target_cov": 0.25, "max_evaluations": 5000, "samples_per_level": 500}


def test_each_threshold_is_the_single_run_there_and_pf_falls_with_the_threshold(tmp_path, taichi_cpu, small_config):
    out = tmp_path / "tail.h5"
    xs = np.array([1.0, 1.5])
    results = run_thresholds(small_config, "deflection_accuracy", "is", xs, out, command="test", force=False, **KW)
    attrs, columns = thresholds_file.read_thresholds(out)
    np.testing.assert_array_equal(columns["threshold"], xs)
    single = estimate(with_threshold(small_config, "deflection_accuracy", 1.5), "deflection_accuracy", "is", **KW)
    assert columns["failure_probability"][1] == single.failure_probability == results[1].failure_probability
    assert columns["pf_upper"][1] < columns["pf_lower"][0]      # a higher threshold is exceeded less often
    assert not point_path(out, 0).exists()                     # the partial points are gone once the file is whole
    with pytest.raises(StoreError, match="--force"):
        run_thresholds(small_config, "deflection_accuracy", "is", xs, out, command="test", force=False, **KW)


@pytest.mark.parametrize("args, needle", [
    (["--thresholds", "2:1:3"], "--thresholds = '2:1:3': must be A:B:N with 0 < A < B"),
    (["--thresholds", "1:2:1"], "N a whole number in [2, 50]"),
    (["--thresholds", "1:2:3", "--method", "form"], "--method = 'form': with --thresholds must be one of is, subset"),
])
def test_bad_thresholds_are_one_line(tmp_path, args, needle):
    result = cli("reliability", "--limit", "deflection_accuracy", "--out", str(tmp_path / "t.h5"), *args)
    assert result.returncode == 2 and needle in result.stderr and result.stderr.count("\n") == 1, result.stderr
    assert not (tmp_path / "t.h5").exists()


def test_an_interrupted_run_is_finished_with_resume_only(tmp_path, taichi_cpu, small_config):
    """Stopped after its first threshold: refused without --resume (or --force) and with both; --resume computes
    only the second threshold and gives the numbers of an uninterrupted run."""
    from interrupted_runs import Interrupt

    xs = np.array([1.0, 1.5])
    whole = run_thresholds(small_config, "deflection_accuracy", "is", xs, tmp_path / "whole.h5", command="test",
                           force=False, **KW)
    out = tmp_path / "cut.h5"

    def stop_after_first(message: str) -> None:
        if message.startswith("threshold "):
            raise Interrupt
    with pytest.raises(Interrupt):
        run_thresholds(small_config, "deflection_accuracy", "is", xs, out, command="test", force=False,
                       progress=stop_after_first, **KW)
    assert point_path(out, 0).exists() and not point_path(out, 1).exists()
    for flags, words in (({}, "interrupted run .* use --resume to finish it or --force"),
                         ({"resume": True, "force": True}, "--resume and --force")):
        with pytest.raises(StoreError, match=words):
            run_thresholds(small_config, "deflection_accuracy", "is", xs, out, command="test",
                           **{"force": False, **flags}, **KW)
    messages: list[str] = []
    done = run_thresholds(small_config, "deflection_accuracy", "is", xs, out, command="test", force=False,
                          resume=True, progress=messages.append, **KW)
    assert [m for m in messages if m.startswith("threshold ")] == [f"threshold 1.5: {done[1].summary()}"]
    assert [r.failure_probability for r in done] == [r.failure_probability for r in whole]
    assert [r.evaluations for r in done] == [r.evaluations for r in whole]
