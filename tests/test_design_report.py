"""The design file in the report: its section and the trade-off figure (cost falls as the required P_f rises)."""
from __future__ import annotations

import numpy as np

from cli_helpers import cli
from flaptaichi.report import markdown as report
from flaptaichi.run.montecarlo import RunSpec
from flaptaichi.storage.design_file import read_design
from flaptaichi.studies.mc_job import run_mc

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_report_shows_the_design_and_its_tradeoff_front(tmp_path, taichi_cpu, small_config):
    design = tmp_path / "design.h5"
    run = cli("design", "--require", "deflection_accuracy:pf<=1e-6", "--front", "1e-5,1e-6,1e-7,1e-8",
              "--steps", "40", "--samples", "2000", "--out", str(design), "--quiet")
    assert run.returncode == 0, run.stderr
    front = read_design(design)["front"]
    levels = np.array([p["level"] for p in front])
    costs = np.array([p["cost"] for p in front])
    assert all(p["converged"] for p in front)
    assert np.all(np.diff(costs[np.argsort(levels)]) < 0), (levels, costs)  # a looser requirement costs less
    mc = tmp_path / "mc.h5"
    run_mc(RunSpec(small_config, samples=300, seed=1, chunk=150, family=30, threads=2), mc)
    text = report.write_report(mc, [design], tmp_path / "report").read_text()
    assert "## Tolerance design" in text and "verified" in text and "optimum / (a)" in text
    png = tmp_path / "report" / "design_tradeoff_1.png"
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    assert "(design_tradeoff_1.png)" in text
