"""Per-configuration kernel results on disk (run.kernel_cache): the same numbers as computed, recomputed when
the configuration changes or the file is damaged."""
from __future__ import annotations

import numpy as np

from flaptaichi.run import engine


def test_crank_angles_come_back_from_disk_unchanged(taichi_cpu, config, tmp_path, monkeypatch):
    monkeypatch.setenv("FLAPTAICHI_CACHE", str(tmp_path))
    computed = engine.run_settings(config)
    files = list(tmp_path.glob("crank_angles-*.npy"))
    assert len(files) == 1
    again = engine.run_settings(config)
    assert (again.th1_takeoff, again.th1_full) == (computed.th1_takeoff, computed.th1_full)
    other = engine.run_settings(config.with_values(wear=0.012))  # wear does not move the unworn nominal's angles
    assert other.th1_takeoff == computed.th1_takeoff and len(list(tmp_path.glob("crank_angles-*.npy"))) == 1
    files[0].write_bytes(b"damaged")
    repaired = engine.run_settings(config)
    assert repaired.th1_takeoff == computed.th1_takeoff
    assert np.load(files[0]).shape == (2,)


def test_branch_positions_come_back_from_disk_unchanged(taichi_cpu, small_config, tmp_path, monkeypatch):
    monkeypatch.setenv("FLAPTAICHI_CACHE", str(tmp_path))
    monkeypatch.setattr(engine, "_SEEDS", {})
    settings = engine.run_settings(small_config)
    computed = engine.branch_positions(settings, 40)
    monkeypatch.setattr(engine, "_SEEDS", {})
    assert np.array_equal(engine.branch_positions(settings, 40), computed)
    assert len(list(tmp_path.glob("branch_positions-*.npy"))) == 1
    finer = engine.branch_positions(settings, 50)  # another grid, another file; the same take-off position
    assert np.array_equal(finer[-1], computed[-1]) and np.array_equal(finer[0], computed[0])
    assert len(list(tmp_path.glob("branch_positions-*.npy"))) == 2
