"""The report from reliability files alone (no mc file needed): distinct labels and the conditions of every row,
unconverged runs shown as such, the evaluation count drawn, report.html self-contained, --force and the
manifest, `info` on every format. Fake results with real files: no model runs."""
from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest

from cli_helpers import cli
from flaptaichi.model.config import load_config
from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.report import markdown as report
from flaptaichi.report.figures_rare import convergence_figure
from flaptaichi.storage import reliability_file, store

HISTORY = np.array([[250, 3e-4, 1e-4, 5e-4], [500, 2.4e-4, 1.6e-4, 3.2e-4], [1000, 2.1e-4, 1.7e-4, 2.5e-4]])


def _is(pf: float, evaluations: int = 1355) -> ProbabilityResult:
    return ProbabilityResult("seizure", "importance sampling", pf, 0.8 * pf, 1.2 * pf, 0.1, evaluations,
                             message="interval: normal approximation", diagnostics={"history": HISTORY})


def _unconverged() -> ProbabilityResult:
    return ProbabilityResult("seizure", "subset simulation", None, None, None, None, 4000, converged=False,
                             message="c.o.v. 35.2 % above the target 10 % at max evaluations (4,000): not converged",
                             diagnostics={"history": np.array([[2000, 3.3e-4, 1e-4, 6e-4], [4000, 3.3e-4, 1e-4, 6e-4]]),
                                          "unconverged_estimate": 3.3e-4})


def _write(path, result, mu):
    cfg = load_config().with_values(wear=0.012, mu=mu, steps=40)
    method = {"importance sampling": "is", "subset simulation": "subset"}[result.method]  # the command's --method
    run = reliability_file.identity(cfg, result.limit_state, method, 0, 0.1, 10_000, 1000)
    return reliability_file.write_result(path, result, reliability_file.run_attributes(cfg, run, "flaptaichi test"))


@pytest.fixture
def rare_only(tmp_path):
    """Two IS files of the same method at mu 0.16 and 0.18 and an unconverged subset run."""
    return [_write(tmp_path / "a.h5", _is(2e-4), 0.16), _write(tmp_path / "b.h5", _is(0.07), 0.18),
            _write(tmp_path / "c.h5", _unconverged(), 0.16)]


def _section_rows(text: str) -> list[list[str]]:
    section = text.split("### seizure", 1)[1].split("\n## ", 1)[0]
    return [re.split(r"(?<!\\)\|", line)[1:-1] for line in section.splitlines()
            if line.startswith("| ") and not line.startswith("| method")]


def test_two_files_of_one_method_have_distinct_labels_and_their_conditions(tmp_path, rare_only):
    text = report.write_report(rare_only[0], rare_only[1:], tmp_path / "r").read_text()
    rows = _section_rows(text)
    labels = [row[0].strip() for row in rows]
    assert len(set(labels)) == 3, labels
    assert labels[0] == "importance sampling (μ 0.16)" and labels[1] == "importance sampling (μ 0.18)"
    for row in rows:  # every row names the limit state's threshold, the wear, mu and steps it ran at
        assert "T ≤ 9 N·m" in row[-1] and "wear Δ 12 mm" in row[-1] and "steps 40" in row[-1], row
    assert "## Run summary" not in text  # no mc file: no mc sections, and no error


def test_an_unconverged_run_is_never_an_estimate(tmp_path, rare_only):
    text = report.write_report(rare_only[0], rare_only[1:], tmp_path / "r").read_text()
    row = _section_rows(text)[2]
    assert row[1].strip().startswith("not converged (c.o.v. 35 % at 4,000 evaluations)")
    assert row[2].strip() == row[3].strip() == row[4].strip() == ""   # no interval, c.o.v. or beta as a result
    assert "3.3e-04" not in text and "0.00033" not in text             # its running value is not printed


def test_the_figure_draws_each_run_at_the_evaluations_it_reports():
    """IS's history leaves out the FORM search; the drawn last point is at the result's count (1,355, not 1,000);
    the unconverged run is hollow and says so."""
    fig = convergence_figure([_is(2e-4), _unconverged()], labels=["is", "subset"])
    ax = fig.axes[0]
    lines = {line.get_label().split(":")[0]: line for line in ax.lines}
    solid, hollow = lines["is"], lines["subset"]
    assert solid.get_xdata()[-1] == 1355 and hollow.get_xdata()[-1] == 4000
    assert hollow.get_markerfacecolor() == "none" and hollow.get_linestyle() == "--"
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "subset: not converged (c.o.v. 35 % at 4,000 evaluations)" in legend


def test_report_html_is_self_contained_with_a_working_table_of_contents(tmp_path, rare_only):
    out = tmp_path / "r"
    md = report.write_report(rare_only[0], rare_only[1:], out).read_text()
    page = (out / "report.html").read_text()
    assert not re.search(r"<script|<link|https?://|src=\"(?!data:)", page)
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    assert len(images) == md.count("](") >= 1
    assert all(base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n" for data in images)
    ids = set(re.findall(r' id="([^"]+)"', page))
    links = re.findall(r'<a href="#([^"]+)"', page)
    assert links and set(links) <= ids
    assert page.count('<aside class="conditions">') == md.count("> **Conditions:**") >= 1
    assert "Provenance of the input files" in page and "flaptaichi test" in page


def test_an_existing_report_is_replaced_only_with_force_and_no_stale_figure_survives(tmp_path, rare_only):
    out = tmp_path / "r"
    report.write_report(rare_only[0], rare_only[1:], out)
    assert {"rare_seizure.png", "report.md", "report.html"} <= set(json.loads((out / "manifest.json")
                                                                              .read_text())["files"])
    (out / "notes.txt").write_text("mine\n")
    with pytest.raises(store.StoreError, match="--force"):
        report.write_report(rare_only[0], [], out)
    other = _write(tmp_path / "d.h5", ProbabilityResult("deflection_accuracy", "importance sampling", 1e-3, 8e-4,
                                                        1.2e-3, 0.1, 900, diagnostics={"history": HISTORY}), 0.05)
    report.write_report(other, [], out, force=True)
    assert not (out / "rare_seizure.png").exists()          # the earlier report's figure is gone
    assert (out / "rare_deflection_accuracy.png").exists() and (out / "notes.txt").read_text() == "mine\n"


def test_cli_report_refuses_an_existing_folder_in_one_line(tmp_path, rare_only):
    out = tmp_path / "r"
    out.mkdir()
    (out / "old.png").write_bytes(b"x")
    result = cli("report", str(rare_only[0]), "--out", str(out))
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "--force" in result.stderr
    assert (out / "old.png").read_bytes() == b"x"


def test_info_summarises_a_reliability_file(tmp_path, rare_only):
    result = cli("info", str(rare_only[2]))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[1] == "format: flaptaichi-reliability"
    assert "μ 0.16" in lines[2] and "T ≤ 9 N·m" in lines[2] and "wear Δ 12 mm" in lines[2]
    assert lines[3] == "seizure (subset simulation): not converged (c.o.v. 35 % at 4,000 evaluations)"
    assert lines[4].startswith("provenance: flaptaichi ") and lines[4].endswith("command: flaptaichi test")


def test_a_reliability_sensitivity_file_gets_its_table_with_conditions_significance_and_interval(tmp_path):
    """`flaptaichi sensitivity --reliability` files are report inputs: one section per limit state with its
    conditions, the inputs ranked by |elasticity| (the one within 2 s.e. of 0 marked and last), FORM's alpha^2
    beside them, and the crude Pf of the samples with its Clopper-Pearson interval (scipy's beta quantiles)."""
    from scipy.stats import beta as beta_distribution

    from flaptaichi.report.inputs import FormPoint
    from flaptaichi.sensitivity.score import ScoreSensitivities
    from flaptaichi.storage import sensitivity_file

    cfg = load_config().with_values(wear=0.012, mu=0.18)
    sens = ScoreSensitivities("seizure", ("l2", "w3", "l5"), np.array([0.0033, 0.00067, 0.0023]), 0.0745, 4000,
                              d_mean=np.array([30.0, -50.0, 20.0]), d_mean_se=np.array([2.0, 7.0, 2.0]),
                              d_sigma=np.array([35.0, 5.0, 10.0]), d_sigma_se=np.array([3.6, 11.0, 3.1]),
                              elasticity=np.array([1.6, 0.05, 0.32]), elasticity_se=np.array([0.14, 0.1, 0.1]))
    path = tmp_path / "sens-seizure.h5"
    sensitivity_file.write_reliability_sensitivity(
        path, sens, {"source": "worn.h5", "limit": "seizure", "samples": 4000, "config_toml": cfg.toml_text,
                     "command": "flaptaichi sensitivity --reliability worn.h5 --limit seizure"},
        [FormPoint(1.439, np.array([0.53, 0.07, 0.15]))])
    text = report.write_report(path, out_dir=tmp_path / "report").read_text()
    section = text[text.index("### What drives the failures: seizure"):text.index("## Provenance")]
    assert "limit state seizure (T ≤ 9 N·m)" in section and "wear Δ 12 mm" in section and "μ 0.18" in section
    rows = [line for line in section.splitlines() if line.startswith("| ") and "σ_i" not in line]
    assert [row.split(" | ")[0] for row in rows] == ["| l2", "| l5", "| w3"]
    assert [row.count("not distinguishable from 0") for row in rows] == [0, 0, 1]
    assert rows[0].endswith("+1.600 ± 0.140 | 0.5300 |") and "FORM α_i² (1, β = 1.439)" in section
    low, high = beta_distribution.ppf(0.025, 298, 4000 - 298 + 1), beta_distribution.ppf(0.975, 299, 4000 - 298)
    assert f"Pf = 0.0745 [{low:.4g}, {high:.4g}] (95 % Clopper–Pearson)" in section
    assert "298 failures in 4,000 samples" in section
    html = (tmp_path / "report" / "report.html").read_text()
    assert "What drives the failures: seizure" in html and "not distinguishable from 0" in html
