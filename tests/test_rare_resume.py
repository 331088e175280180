"""Checkpoints of the rare-event estimators: an interrupted run resumed gives the same bits as one that ran
through (analytic limit state, real checkpoint files)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flaptaichi.reliability.estimate import run_method
from flaptaichi.reliability.model import AnalyticLimitFunction
from flaptaichi.storage import reliability_file
from flaptaichi.storage.checkpoints import partial_dir
from flaptaichi.storage.store import StoreError

D = 10
IDENTITY = {"format": reliability_file.FORMAT, "method": "x", "seed": 1}


def limit() -> AnalyticLimitFunction:
    a = np.ones(D) / math.sqrt(D)
    return AnalyticLimitFunction(D, lambda u: np.stack([4.0 - u @ a, 4.5 + u @ a], 1), 2)


class Interrupting(reliability_file.FileCheckpoint):
    """The file checkpoint writing every state it is offered; stops the run after `after` of them."""

    def __init__(self, path, after: int) -> None:
        super().__init__(path, interval=0.0)
        self.after = after

    def save(self, arrays) -> None:
        super().save(arrays)
        self.after -= 1
        if self.after == 0:
            raise KeyboardInterrupt


@pytest.mark.parametrize(("method", "after", "target_cov"), [("subset", 3, 0.15), ("subset", 9, 0.15),
                                                             ("is", 2, 0.02), ("crude", 2, 0.15)])
def test_resume_continues_bit_identically(tmp_path, method, after, target_cov):
    """Interrupted after `after` saves (mid-run: every target needs more batches or levels than that)."""
    kwargs = {"seed": 1, "target_cov": target_cov, "max_evaluations": 60_000, "samples_per_level": 500}
    through = run_method(limit(), method, **kwargs)
    out = tmp_path / "r.h5"
    with pytest.raises(KeyboardInterrupt):
        run_method(limit(), method, checkpoint=Interrupting(reliability_file.prepare(out, IDENTITY, False,
                                                                                     False).path, after), **kwargs)
    g = limit()
    resumed = run_method(g, method, checkpoint=reliability_file.prepare(out, IDENTITY, True, False), **kwargs)
    assert resumed.failure_probability == through.failure_probability
    assert resumed.coefficient_of_variation == through.coefficient_of_variation
    assert resumed.evaluations == through.evaluations
    if method != "is":  # IS re-runs FORM (deterministic): its evaluations recount
        assert g.evaluations < through.evaluations  # the saved part was not computed again
    np.testing.assert_array_equal(resumed.diagnostics["history"], through.diagnostics["history"])


def test_checkpoint_rules(tmp_path):
    out = tmp_path / "r.h5"
    reliability_file.prepare(out, IDENTITY, False, False)
    with pytest.raises(StoreError, match="--resume"):
        reliability_file.prepare(out, IDENTITY, False, False)
    with pytest.raises(StoreError, match="seed = 2"):
        reliability_file.prepare(out, {**IDENTITY, "seed": 2}, True, False)
    reliability_file.prepare(out, {**IDENTITY, "seed": 2}, False, True)  # --force starts again
    assert partial_dir(out).exists()


def test_file_round_trip(tmp_path):
    result = run_method(limit(), "subset", seed=1, target_cov=0.3, max_evaluations=20_000, samples_per_level=500)
    path = reliability_file.write_result(tmp_path / "r.h5", result, {"seed": 1, "limit": "g", "method": "subset"})
    back = reliability_file.read_result(path)
    assert back.failure_probability == result.failure_probability
    assert back.coefficient_of_variation == result.coefficient_of_variation
    assert back.evaluations == result.evaluations and back.method == result.method
    np.testing.assert_array_equal(back.diagnostics["levels"], result.diagnostics["levels"])


def test_state_written_at_most_once_per_interval_and_on_flush(tmp_path):
    out = tmp_path / "r.h5"
    checkpoint = reliability_file.prepare(out, IDENTITY, False, False)
    checkpoint.interval = 3600.0
    checkpoint.save({"level": np.array(1)})  # the first state is written at once
    checkpoint.save({"level": np.array(2)})  # within the interval: kept in memory only
    assert int(reliability_file.FileCheckpoint(out).load()["level"]) == 1
    checkpoint.flush()  # what Ctrl-C does before the command exits
    assert int(reliability_file.FileCheckpoint(out).load()["level"]) == 2
