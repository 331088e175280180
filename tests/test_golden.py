"""Identity across refactors: a small run must reproduce the per-sample numbers of tests/data/golden_mc.npz.

The file was written by the code before the package was split into sub-packages (commit 3937797), with
`load_config().with_values(steps=40, wear=0.004, mu=0.17)`, 256 samples, seed 11, chunk 100, family 8.
Inputs and status are compared bit for bit. Outputs and per-step statistics were bit-identical through the
kernel's phase refactor; since the structured 28-unknown solve (kernels/dynamics.py: 4x4 accelerations and a 5x5
force core instead of the 28x28 block elimination) they agree to round-off, so they are compared to 1e-9 of each
array's scale; the loop residual (round-off of the position solves, itself ~1e-14 m) to the Newton tolerance.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from flaptaichi.run.montecarlo import RunSpec
from flaptaichi.storage import store
from flaptaichi.studies.mc_job import run_mc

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
        expected = golden[key]
        if group in ("inputs", "status"):
            assert np.array_equal(got, expected, equal_nan=True), key
        elif "loop_residual" in name:
            assert np.all(np.abs(got - expected) <= cfg.numerics.newton_tol), key
        else:
            scale = np.nanmax(np.abs(expected))
            assert np.array_equal(np.isnan(got), np.isnan(expected)), key
            assert np.nanmax(np.abs(got - expected)) <= 1e-9 * scale, key
