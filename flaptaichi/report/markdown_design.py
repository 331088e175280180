"""The report's design section (a `flaptaichi design` file): table, verification, baselines, trade-off figure."""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

from flaptaichi.report.figures_design import tradeoff_figure


def design_section(design: dict[str, Any], path: str, emit: Callable[..., list[str]],
                   index: int = 0) -> list[str]:
    """Markdown lines of one design file; emits the trade-off figure when the file has a front."""
    attrs, o = design["attrs"], design["optimum"]
    lines = ["## Tolerance design", "",
             f"From `{path}` ({attrs['status']}): {o['message']}; cost {o['cost']:.4g} against "
             f"{float(attrs['shipped_cost']):.4g} for the shipped tolerances, {int(o['evaluations']):,} model "
             f"evaluations (seed {attrs['seed']}, {attrs['steps']} steps).", "",
             "| input | shipped | designed | ratio |", "|---|---|---|---|"]
    for name, t0, t in zip(o["names"], design["shipped"], o["tolerances"], strict=True):
        lines.append(f"| {name} | {t0:.4g} | {t:.4g} | {t / t0:.3f} |")
    lines += ["", "| requirement | design pf (one-sided upper bound) | verification pf [interval] | c.o.v. | "
              "evaluations | verdict |", "|---|---|---|---|---|---|"]
    for label, pf, up, v in zip(o["labels"], o["pf"], o["upper"], design["verification"], strict=True):
        lines.append(f"| {label} | {pf:.3g} ({up:.3g}) | {v['pf']:.3g} [{v['pf_lower']:.3g}, {v['pf_upper']:.3g}] "
                     f"({100 * v['confidence']:g} %) | {100 * v['cov']:.1f} % | {int(v['evaluations']):,} | "
                     f"{v['verdict']} |")
    a, b = design["common_factor"], design["largest_sobol"]
    lines += ["", f"Baselines: (a) one common factor on every tolerance, cost {a['cost']:.4g} ({a['message']}), "
              f"optimum / (a) = {o['cost'] / a['cost']:.3f}; (b) only {b['variable']} (largest total Sobol' index), "
              f"cost {b['cost']:.4g} ({b['message']}), optimum / (b) = {o['cost'] / b['cost']:.3f}.", ""]
    if design["front"]:
        conditions = f"seed {attrs['seed']}, {attrs['steps']} steps, {attrs['status']}"
        lines += emit(f"design_tradeoff_{index + 1}", "Tolerance design — cost versus required P_f",
                      tradeoff_figure(design), conditions)
    return lines
