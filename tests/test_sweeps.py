"""Sweeps (paper Tables 2 and 3): monotone physics, agreement with docs/model.md's reference at reduced N, the
sweep file and its tables, resuming point by point, and the command line with its bad-input errors."""
from __future__ import annotations

import csv

import numpy as np
import pytest

from cli_helpers import cli_many
from flaptaichi.reliability.intervals import clopper_pearson
from flaptaichi.run.montecarlo import RunError
from flaptaichi.storage import store
from flaptaichi.studies import sweeps

STEPS = 100


def r_interval(reliability: float, n: int) -> tuple[float, float]:
    """95 % Clopper-Pearson interval of R for a Monte Carlo estimate `reliability` from n samples."""
    k = round((1.0 - reliability) * n)
    lo, hi = clopper_pearson(k, n)
    return 1.0 - hi, 1.0 - lo


def never(*args):
    raise AssertionError("a complete point was recomputed")
    yield  # pragma: no cover


@pytest.fixture(scope="module")
def wear_sweep(tmp_path_factory, taichi_cpu, config):
    out = tmp_path_factory.mktemp("sw") / "wear.h5"
    cfg = config.with_values(steps=STEPS, mu=0.05)
    return sweeps.run_sweep("wear", [0.008, 0.012, 0.016], cfg, 1000, 0, out, chunk=500, threads=2)


def test_reliability_falls_with_wear(wear_sweep):
    r = [p.reliability for p in wear_sweep.points]
    assert r[0] > r[1] > r[2]
    assert [p.paper for p in wear_sweep.points] == [0.98090, 0.84414, 0.48511]
    means = [p.mean for p in wear_sweep.points]
    assert means[0] < means[1] < means[2]  # the take-off error grows with wear (about 0.087 deg/mm)


def test_reliability_falls_with_friction(tmp_path, taichi_cpu, config):
    cfg = config.with_values(steps=STEPS, wear=0.012)
    table = sweeps.run_sweep("friction", [0.16, 0.18, 0.20], cfg, 1000, 0, tmp_path / "f.h5", chunk=500, threads=2)
    r = [p.reliability for p in table.points]
    assert r[0] > r[1] > r[2]
    assert table.limit_state == "seizure" and [p.paper for p in table.points] == [0.99456, 0.81690, 0.25962]
    assert table.points[0].mean < table.points[1].mean < table.points[2].mean  # T grows with mu


def test_sweep_file_tables_and_resume(wear_sweep, tmp_path, config):
    out = wear_sweep.path
    back = sweeps.read_sweep(out)
    assert back.parameter == "wear" and back.limit_state == "deflection_accuracy"
    for a, b in zip(back.rows, wear_sweep.rows, strict=False):
        assert a.keys() == b.keys() and a == pytest.approx(b)
    with store.open_h5(out, store.SWEEP_FORMAT) as f:
        assert f.attrs["parameter"] == "wear" and f.attrs["limit_state"] == "deflection_accuracy"
        assert len(f["points"]) == 3
        g = f["points/001"]
        assert g.attrs["value"] == 0.012 and g.attrs["failures"] == wear_sweep.points[1].estimate.failures
        assert g["samples/outputs/status"].shape == (1000,)
        assert "reliability/deflection_accuracy" in g
    with open(out.with_suffix(".csv")) as handle:
        rows = list(csv.reader(handle))
    assert tuple(rows[0]) == sweeps.CSV_COLUMNS and len(rows) == 4
    assert [float(r[0]) for r in rows[1:]] == [0.008, 0.012, 0.016] and rows[1][6] == "0.9809"
    md = out.with_suffix(".md").read_text().splitlines()
    assert md[0] == "| " + " | ".join(sweeps.CSV_COLUMNS) + " |" and len(md) == 5
    cfg = config.with_values(steps=STEPS, mu=0.05)
    with pytest.raises(RunError, match="already exists"):
        sweeps.run_sweep("wear", [0.008, 0.012, 0.016], cfg, 1000, 0, out, chunk=500, threads=2)
    # without the sweep file, complete points are reused (a source that computes anything fails)
    out.unlink()
    again = sweeps.run_sweep("wear", [0.012, 0.016], cfg, 1000, 0, out, chunk=500, threads=2, source=never)
    assert [p.estimate.failures for p in again.points] == [p.estimate.failures for p in wear_sweep.points[1:]]
    # a point made with other settings is refused, not silently reused
    with pytest.raises(RunError, match="differs"):
        out.unlink()
        sweeps.run_sweep("wear", [0.012], cfg, 500, 0, out, chunk=500, threads=2, source=never)


@pytest.mark.parametrize("parameter,values,fixed,reference,n_ref", [
    ("wear", [0.012, 0.016, 0.020], {"mu": 0.05}, [0.91323, 0.61314, 0.22335], 100_000),
    ("friction", [0.20], {"wear": 0.012}, [0.011], 20_000),
])
def test_tables_agree_with_the_reference(tmp_path, taichi_cpu, config, parameter, values, fixed, reference, n_ref):
    """Table 2 (Δ = 0.012, 0.016, 0.020) and Table 3 (μ = 0.20) at N = 4000, 100 steps, seed 0.

    μ = 0.18 is left out: there docs/model.md's reference (0.944) took T as the maximum over its 0.25 ms grid, which
    we measure 0.023 N m below the exact-edge T used here, and its T scatter is 3-4 % below ours (README,
    "What differs"); we measure 0.9285 at N = 1e5.

    Tolerance: the reference R of docs/model.md is itself a Monte Carlo estimate (N = 1e5 for Table 2, 2e4 for
    Table 3). Two estimates of the same R agree when their 95 % Clopper-Pearson intervals overlap. The points
    are those where R is neither 0 nor 1 at these N, so the check can fail (at Δ <= 0.008 or μ >= 0.22 both
    sides are within a few failures of 0 or N and any model passes).
    """
    cfg = config.with_values(steps=STEPS, **fixed)
    table = sweeps.run_sweep(parameter, values, cfg, 4000, 0, tmp_path / "t.h5", chunk=2000, threads=2)
    for point, ref in zip(table.points, reference, strict=False):
        lo_ref, hi_ref = r_interval(ref, n_ref)
        assert point.ci_low <= hi_ref and lo_ref <= point.ci_high, (point.value, point.row(), (lo_ref, hi_ref))


def test_cli_sweep_and_bad_input(tmp_path):
    out = tmp_path / "cli-wear.h5"
    calls = [("sweep", "wear", "--values", "0.008,0.016", "--samples", "200", "--steps", "40", "--threads", "1",
              "--chunk", "100", "--out", str(out), "--quiet"),
             ("sweep", "wear", "--values", "0:0.02"),
             ("sweep", "wear", "--values", "1:0:0.1"),
             ("sweep", "wear", "--values", "a,b"),
             ("sweep", "wear", "--values", "0,0.5"),
             ("sweep", "friction", "--values", "0.14:0.26"),
             ("sweep", "friction", "--values", "0.3:0.1:0.02"),
             ("sweep", "friction", "--values", "x"),
             ("sweep", "friction", "--values", "0.2", "--wear", "abc"),
             ("sweep", "wear", "--values", "0.01", "--samples", "0"),
             ("sweep", "wear", "--values", "0.01", "--mu", "2")]
    ok, *errors = cli_many(calls)
    assert ok.returncode == 0, ok.stderr
    assert "value" in ok.stdout and "mean takeoff_deflection_error_deg" in ok.stdout
    rows = list(csv.reader(open(out.with_suffix(".csv"))))
    assert tuple(rows[0]) == sweeps.CSV_COLUMNS and len(rows) == 3 and int(rows[1][5]) == 200
    assert out.with_suffix(".md").exists()
    words = ["--values"] * 8 + ["--samples", "--mu"]
    words[7] = "--wear"
    for r, w in zip(errors, words, strict=False):
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("flaptaichi: error: "), (r.args, r.stderr)
        assert w in lines[0], (w, lines[0])
    again = cli_many([("sweep", "wear", "--values", "0.008,0.016", "--samples", "200", "--steps", "40",
                       "--out", str(out), "--quiet"),
                      ("convergence", str(out))])
    for r, w in zip(again, ("already exists", "flaptaichi-sweep"), strict=False):
        assert r.returncode == 2 and w in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert np.isfinite(sweeps.read_sweep(out).points[0].std)
