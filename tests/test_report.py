"""`flaptaichi report`: every figure is written as a real PNG, report.md holds its tables, bad input exits 2."""
from __future__ import annotations

import struct
from pathlib import Path

import h5py
import pytest

from cli_helpers import cli
from flaptaichi.report import markdown as report
from flaptaichi.run.montecarlo import RunSpec, run_mc
from flaptaichi.sensitivity.model import flap_sobol
from flaptaichi.storage import sensitivity_file
from flaptaichi.studies import sweeps

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
FIGURES = ("fig4_convergence", "fig5_error_curves", "fig6_hinge_forces", "fig7_track_force", "fig8_drive_torque",
           "fig9_wear_projection")


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) from a PNG's IHDR chunk, after checking the signature."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path.name} is not a PNG"
    assert data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    return width, height


@pytest.fixture(scope="module")
def mc_file(tmp_path_factory, taichi_cpu, small_config):
    path = tmp_path_factory.mktemp("report") / "mc.h5"
    run_mc(RunSpec(small_config, samples=300, seed=1, chunk=150, family=30, threads=2), path)
    return path


@pytest.fixture(scope="module")
def sweep_files(tmp_path_factory, taichi_cpu, small_config):
    root = tmp_path_factory.mktemp("sweeps")
    wear = sweeps.run_sweep("wear", [0.0, 0.016], small_config, samples=100, seed=2, out=root / "wear.h5",
                            chunk=100, threads=2)
    friction = sweeps.run_sweep("friction", [0.18, 0.20], small_config.with_values(wear=0.012), samples=100, seed=2,
                                out=root / "friction.h5", chunk=100, threads=2)
    return wear.path, friction.path


@pytest.fixture(scope="module")
def sobol_file(tmp_path_factory, taichi_cpu, small_config):
    """A small Sobol' file of the seizure torque at 12 mm of wear (16 base samples: a report input, not a study)."""
    cfg = small_config.with_values(wear=0.012)
    res, _model = flap_sobol(cfg, ["seizure_torque"], 16, seed=3, resamples=50)
    path = tmp_path_factory.mktemp("sobol") / "sobol.h5"
    sensitivity_file.write_sobol(path, res, {"seed": 3})
    return path, res


@pytest.fixture(scope="module")
def rare_files(tmp_path_factory, taichi_cpu, small_config):
    """IS and subset estimates of deflection accuracy at 8 mm of wear, as `flaptaichi reliability` writes them."""
    from flaptaichi.reliability.estimate import estimate
    from flaptaichi.storage import reliability_file

    root = tmp_path_factory.mktemp("rare")
    cfg = small_config.with_values(wear=0.008)
    results = [estimate(cfg, "deflection_accuracy", m, seed=1, target_cov=0.2, max_evaluations=50_000,
                        samples_per_level=500) for m in ("is", "subset")]
    return [reliability_file.write_result(root / f"{r.method}.h5", r, {"seed": 1}) for r in results], results


@pytest.fixture(scope="module")
def rare_sweep(tmp_path_factory, taichi_cpu, small_config):
    """Table 2 by importance sampling at wear 0 and 0.008 (`flaptaichi sweep wear --method is`)."""
    from flaptaichi.studies.rare_sweep import run_rare_sweep

    out = tmp_path_factory.mktemp("rare_sweep") / "wear-is.h5"
    return out, run_rare_sweep("wear", [0.0, 0.008], small_config, "is", seed=3, target_cov=0.2, out=out)


@pytest.fixture(scope="module")
def written(tmp_path_factory, mc_file, sweep_files, sobol_file, rare_files, rare_sweep):
    out = tmp_path_factory.mktemp("out") / "report"
    return report.write_report(mc_file, [*sweep_files, sobol_file[0], *rare_files[0], rare_sweep[0]], out)


def test_rare_event_sweep_section_holds_the_sweep_s_estimates(written, rare_sweep):
    """The report's Table 2 by IS lists every point's P_f and interval as the sweep computed them, and the paper's R
    at those wear values."""
    _path, table = rare_sweep
    section = written.read_text().split("## Table 2 by is", 1)[1].split("\n## ", 1)[0]
    rows = [line.split("|")[1:-1] for line in section.splitlines() if line.startswith("| 0")]
    assert len(rows) == len(table.points) == 2
    for row, point in zip(rows, table.points, strict=True):
        r = point.result
        assert float(row[0]) == point.value
        assert row[1].strip() == f"{r.failure_probability:.4g}"
        assert row[2].strip() == f"[{r.pf_lower:.3g}, {r.pf_upper:.3g}]"
        assert float(row[6]) == point.paper


def test_every_figure_is_a_sensible_png(written):
    out = written.parent
    for name in (*FIGURES, "table2_wear_sweep", "fig10_friction_sweep"):
        path = out / f"{name}.png"
        assert path.exists(), name
        width, height = png_size(path)
        assert 600 <= width <= 2500 and 400 <= height <= 1600, (name, width, height)
        assert path.stat().st_size > 20_000, name     # a drawn figure, not an empty canvas


def test_report_holds_the_tables_and_embeds_every_png(written, mc_file):
    text = written.read_text()
    for heading in ("## Run summary", "## Reliability", "## Convergence (Fig. 4)", "## Error curves (Fig. 5)",
                    "## Forces and torque (Figs. 6–8)", "## Wear projection (Fig. 9)", "## Table 2", "## Table 3",
                    "## Sensitivity", "### seizure_torque"):
        assert heading in text, heading
    for name in (*FIGURES, "table2_wear_sweep", "fig10_friction_sweep", "sensitivity_1_seizure_torque"):
        assert f"]({name}.png)" in text, name
    assert "| deflection_accuracy |" in text and "| seizure |" in text
    assert "stable from n" in text and "reference (docs/model.md)" in text and "paper R" in text
    # the paper's Table 2 value at zero wear and Table 3's at mu = 0.18 appear in the sweep tables
    assert "0.99995" in text and "0.81690" in text
    # Markdown tables: every row of a table has as many cells as its header
    for block in text.split("\n\n"):
        rows = [line for line in block.splitlines() if line.startswith("|")]
        if rows:
            cells = {len(line.replace("\\|", "").split("|")) for line in rows}
            assert len(cells) == 1, block


def test_sensitivity_section_ranks_the_file_s_indices(written, sobol_file):
    """The report's Sensitivity table lists the file's inputs in the order of their total index, with the values
    the file holds (read back, not recomputed)."""
    _path, res = sobol_file
    section = written.read_text().split("### seizure_torque", 1)[1].split("\n## ", 1)[0]
    rows = [line.split("|") for line in section.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert len(rows) == min(report.SENSITIVITY_TOP, len(res.factors))
    order = res.ranking(0)
    for row, i in zip(rows, order, strict=False):
        assert row[2].strip().removesuffix(" (group)") == res.factors[i]
        assert row[4].strip().startswith(f"{res.total[i, 0]:.3f} [")


def test_rare_events_section_shows_each_file_s_estimate(written, rare_files):
    """One P_f-versus-evaluations figure for the limit state, each file's P_f and evaluations (read back), and the
    design points IS started from."""
    _paths, results = rare_files
    section = written.read_text().split("## Rare events", 1)[1].split("\n## ", 1)[0]
    assert "](rare_deflection_accuracy.png)" in written.read_text()
    for r in results:
        assert f"| {r.method} | {r.failure_probability:.4g} |" in section and f"{r.evaluations:,}" in section
    beta = results[0].diagnostics["form_beta"]
    assert "Design points (importance sampling)" in section and f"{beta[0]:.4f}" in section


def test_plots_leave_no_pyplot_figures(written):
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []


def test_cli_report_without_sweeps(tmp_path, mc_file):
    result = cli("report", str(mc_file), "--out", str(tmp_path / "cli"))
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"report written to {tmp_path / 'cli' / 'report.md'}"
    assert sorted(p.stem for p in (tmp_path / "cli").glob("*.png")) == sorted(FIGURES)
    text = (tmp_path / "cli" / "report.md").read_text()
    assert "## Wear projection (Fig. 9)" in text and "## Table 2" not in text


@pytest.mark.parametrize("case", ["missing", "not_hdf5", "mc_as_sweep", "foreign_hdf5"])
def test_cli_report_bad_input(tmp_path, mc_file, case):
    text_file = tmp_path / "notes.h5"
    text_file.write_text("not an HDF5 file\n")
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = [1.0]
    args = {
        "missing": [str(tmp_path / "nope.h5")],
        "not_hdf5": [str(text_file)],
        "mc_as_sweep": [str(mc_file), str(mc_file)],
        "foreign_hdf5": [str(mc_file), str(foreign)],
    }[case]
    out = tmp_path / "out"
    result = cli("report", *args, "--out", str(out))
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("flaptaichi: error: "), result.stderr
    assert not out.exists()   # nothing is written before every input has been read
