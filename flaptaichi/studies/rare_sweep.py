"""Table 2 (wear) and Table 3 (friction) by a rare-event estimator: Pf with its interval and c.o.v. at every point,
also where crude Monte Carlo sees no failure (`flaptaichi sweep wear|friction --method is|subset`).

Each point is one `reliability.estimate.estimate` run with the same seed, kept as a reliability file
`PATH.points/<parameter>-<value>.h5` (`storage.reliability_file`): a finished point of the same settings is not
recomputed and an interrupted one resumes from its checkpoint, so running the same command again finishes a
killed sweep. Then the sweep file PATH (format `reliability_file.SWEEP_FORMAT`: one dataset per column over
`/value`) and PATH.csv / PATH.md with the columns `COLUMNS`. A point whose estimator did not converge has no
number (NaN in the files, "no estimate" and the reason on the terminal).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flaptaichi.model.config import Config
from flaptaichi.reliability.estimate import estimate
from flaptaichi.reliability.model import check_config
from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.reliability.subset import SAMPLES_PER_LEVEL
from flaptaichi.run.montecarlo import config_digest
from flaptaichi.storage import provenance, reliability_file, store
from flaptaichi.storage.lock import output_lock
from flaptaichi.studies.sweeps import PARAMETERS, paper_value, point_config, point_file, points_dir

COLUMNS = ("value", "failure_probability", "pf_lower", "pf_upper", "coefficient_of_variation", "evaluations",
           "reliability", "paper")


@dataclass
class RarePoint:
    """One swept value, its estimate, and the paper's reliability where it gives one."""

    value: float
    result: ProbabilityResult
    paper: float | None = None

    def row(self) -> dict[str, Any]:
        r = self.result
        return {"value": self.value, "failure_probability": r.failure_probability, "pf_lower": r.pf_lower,
                "pf_upper": r.pf_upper, "coefficient_of_variation": r.coefficient_of_variation,
                "evaluations": r.evaluations, "reliability": r.reliability, "paper": self.paper}


@dataclass
class RareSweepTable:
    """A rare-event sweep's table, one RarePoint per value in the order swept."""

    parameter: str
    limit_state: str
    method: str
    points: list[RarePoint]
    attrs: dict[str, Any] = field(default_factory=dict)

    def _cells(self, row: dict[str, Any]) -> list[str]:
        def number(key: str, spec: str) -> str:
            return "" if row[key] is None else format(row[key], spec)

        return [f"{row['value']:g}", *(number(k, ".4g") for k in ("failure_probability", "pf_lower", "pf_upper")),
                number("coefficient_of_variation", ".3f"), str(row["evaluations"]), number("reliability", ".10f"),
                number("paper", "g")]

    def csv_text(self) -> str:
        rows = [",".join(self._cells(p.row())) for p in self.points]
        return "\n".join([",".join(COLUMNS), *rows]) + "\n"

    def markdown_text(self) -> str:
        lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
        for p in self.points:
            cells = self._cells(p.row())
            if not p.result.converged:
                cells[1] = f"no estimate: {p.result.message}"
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def lines(self) -> list[str]:
        """One line per point for the terminal: the estimate's summary, or why there is none."""
        head = (f"sweep of {self.parameter} by {self.method}, limit state {self.limit_state}; seed "
                f"{self.attrs.get('seed', '?')}, target c.o.v. {self.attrs.get('target_cov', '?')}")
        out = [head]
        for p in self.points:
            paper = "" if p.paper is None else f" (paper R = {p.paper:g})"
            out.append(f"  {self.parameter} = {p.value:g}: {p.result.summary()}{paper}")
        return out


def run_rare_sweep(parameter: str, values: list[float], config: Config, method: str, *, seed: int = 0,
                   target_cov: float = 0.1, max_evaluations: int = 100_000, samples_per_level: int = SAMPLES_PER_LEVEL,
                   out: str | Path, force: bool = False, command: str = "",
                   progress: Callable[[str], None] | None = None) -> RareSweepTable:
    """Estimate the sweep's limit state at every value by `method` and write the sweep file `out` (+ .csv, .md).

    `config` holds the fixed settings (mu for a wear sweep, wear for a friction sweep, steps). Resumable point
    by point unless `force` (which recomputes every point).
    """
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter {parameter!r}: allowed {', '.join(PARAMETERS)}")
    check_config(config)
    out = Path(out)
    limit = PARAMETERS[parameter]["limit_state"]
    if force:
        store.discard(out)
    points = []
    with output_lock(out):  # one writer per sweep, as the crude sweeps
        points_dir(out).mkdir(parents=True, exist_ok=True)
        for value in values:
            cfg = point_config(parameter, value, config)
            result = _point(cfg, limit, method, seed, target_cov, max_evaluations, samples_per_level,
                            point_file(out, parameter, value), force, command, progress)
            points.append(RarePoint(float(value), result, paper_value(parameter, value, cfg)))
            if progress:
                progress(f"{parameter} = {value:g}: {result.summary()}")
    attrs = {"parameter": parameter, "limit_state": limit, "method": method, "seed": seed, "target_cov": target_cov,
             "max_evaluations": max_evaluations, "samples_per_level": samples_per_level, "steps": config.time.steps,
             "config_toml": config.toml_text, "config_sha256": config_digest(config), "command": command,
             "git_commit": provenance.git_commit()}
    table = RareSweepTable(parameter, limit, method, points, attrs)
    reliability_file.write_sweep(out, {key: [p.row()[key] for p in points] for key in COLUMNS}, attrs)
    out.with_suffix(".csv").write_text(table.csv_text())
    out.with_suffix(".md").write_text(table.markdown_text())
    return table


def _point(config: Config, limit: str, method: str, seed: int, target_cov: float, max_evaluations: int,
           samples_per_level: int, path: Path, force: bool, command: str,
           progress: Callable[[str], None] | None) -> ProbabilityResult:
    """The point's estimate: read from its finished file, or computed (resumed from its checkpoint)."""
    run = reliability_file.identity(config, limit, method, seed, target_cov, max_evaluations, samples_per_level)
    if path.exists() and not force and reliability_file.matches(path, run):
        return reliability_file.read_result(path)
    resume = store.partial_dir(path).exists() and not force
    checkpoint = reliability_file.prepare(path, run, resume=resume, force=force)
    result = estimate(config, limit, method, seed=seed, target_cov=target_cov, max_evaluations=max_evaluations,
                      samples_per_level=samples_per_level, checkpoint=checkpoint, progress=progress)
    reliability_file.write_result(path, result, reliability_file.run_attributes(config, run, command))
    return result
