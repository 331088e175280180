"""The design's table (Markdown and CSV) and its TOML overlay (the designed tolerances, usable as --config)."""
from __future__ import annotations

import csv
import io

import numpy as np

from flaptaichi.design.optimiser import Allocation
from flaptaichi.design.problem import Problem
from flaptaichi.model.config_toml import toml_value
from flaptaichi.model.cost_model import CLEARANCE
from flaptaichi.model.sampling import INPUT_UNITS

COLUMNS = ("input", "unit", "shipped tolerance", "designed tolerance", "ratio", "cost before", "cost after")


def rows(problem: Problem, optimum: Allocation) -> list[list[str]]:
    """One row per design variable, then the total; α² columns per requirement (FORM at the optimum)."""
    before, after = problem.costs(problem.start), problem.costs(optimum.tolerances)
    out = []
    for v, name in enumerate(problem.names):
        unit = "m" if name == CLEARANCE else INPUT_UNITS.get(name, "")
        out.append([name, unit, f"{problem.start[v]:.4g}", f"{optimum.tolerances[v]:.4g}",
                    f"{optimum.tolerances[v] / problem.start[v]:.3f}", f"{before[v]:.4g}", f"{after[v]:.4g}",
                    *(f"{s.importance[v]:.3f}" for s in optimum.requirements)])
    out.append(["total", "", "", "", "", f"{before.sum():.4g}", f"{after.sum():.4g}",
                *("" for _ in optimum.requirements)])
    return out


def header(optimum: Allocation) -> list[str]:
    return [*COLUMNS, *(f"α² ({s.label})" for s in optimum.requirements)]


def markdown_table(problem: Problem, optimum: Allocation) -> str:
    """The table as Markdown."""
    head = header(optimum)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in rows(problem, optimum)]
    return "\n".join(lines) + "\n"


def csv_table(problem: Problem, optimum: Allocation) -> str:
    """The table as CSV."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header(optimum))
    writer.writerows(rows(problem, optimum))
    return buffer.getvalue()


def overlay_text(problem: Problem, optimum: Allocation, base: str, summary: list[str]) -> str:
    """TOML overlay of the designed tolerances (over `base`, the config the design was made on)."""
    lines = [f"# flaptaichi design: designed tolerances over {base}; use this file as --config.",
             *(f"# {line}" for line in summary), "", "[mechanism]"]
    for name, t0, t in zip(problem.names, problem.start, optimum.tolerances, strict=True):
        if name != CLEARANCE:
            lines.append(f"{name}.tolerance = {toml_value(float(np.round(t, 9)))}  # shipped {t0:g}")
    if CLEARANCE in problem.names:
        v = problem.names.index(CLEARANCE)
        value = toml_value(float(np.round(optimum.tolerances[v], 9)))
        lines += ["", "[clearance]", f"tolerance = {value}  # shipped {problem.start[v]:g}"]
    return "\n".join(lines) + "\n"
