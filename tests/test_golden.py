"""Bit-identity across refactors: a small run must reproduce the per-sample numbers of tests/data/golden_mc.npz.

The file was written by the code before the package was split into sub-packages (commit 3937797), with
`load_config().with_values(steps=40, wear=0.004, mu=0.17)`, 256 samples, seed 11, chunk 100, family 8.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from flaptaichi.run.montecarlo import RunSpec, run_mc
from flaptaichi.storage import store

GOLDEN = Path(__file__).parent / "data" / "golden_mc.npz"


def test_per_sample_results_are_bit_identical_to_the_stored_run(tmp_path, taichi_cpu, config):
    cfg = config.with_values(steps=40, wear=0.004, mu=0.17)
    path = tmp_path / "golden.h5"
    run_mc(RunSpec(cfg, samples=256, seed=11, chunk=100, family=8, threads=2), path)
    result = store.read_mc(path)
    golden = np.load(GOLDEN)
    assert len(golden.files) == 64
    for key in golden.files:
        group, _, name = key.partition("/")
        if group == "outputs":
            got = result.outputs[name]
        elif group == "inputs":
            got = result.inputs[name]
        elif group == "stats":
            channel, _, stat = name.partition("/")
            got = result.stats[channel][stat]
        else:
            got = result.status
        assert np.array_equal(got, golden[key], equal_nan=True), key
