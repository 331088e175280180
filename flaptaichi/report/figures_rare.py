"""Rare-event figures and tables: Pf estimate vs model evaluations with confidence bands; beta, Pf and
importance factors as a Markdown table. Inputs are `ProbabilityResult`s (their diagnostics["history"] rows are
(evaluations, Pf, lower, upper) after each batch, level sweep or replica)."""
from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.report.figures import new_figure

COLOURS = {"crude Monte Carlo": "tab:grey", "importance sampling": "tab:blue", "subset simulation": "tab:red"}
TOP_FACTORS = 5  # importance factors listed per design point


def convergence_figure(results: Sequence[ProbabilityResult], reference: float | None = None,
                       title: str = "") -> Figure:
    """Pf estimate (log) vs model evaluations (log) of each result's history, with its confidence band."""
    fig = new_figure(7.0, 4.5)
    ax = fig.add_subplot()
    for result in results:
        history = np.asarray(result.diagnostics.get("history", np.empty((0, 4))), dtype=float).reshape(-1, 4)
        keep = history[:, 1] > 0
        if not keep.any():
            continue
        n, pf, lower, upper = history[keep].T
        colour = COLOURS.get(result.method)
        ax.plot(n, pf, marker="o", ms=3, color=colour, label=f"{result.method}")
        lower = np.maximum(lower, pf * 1e-3)  # a lower end at 0 has no place on a log axis
        ax.fill_between(n, lower, upper, color=colour, alpha=0.2)
        ax.errorbar(n[-1:], pf[-1:], yerr=[pf[-1:] - lower[-1:], upper[-1:] - pf[-1:]], color=colour, capsize=3)
    if reference is not None:
        ax.axhline(reference, color="k", lw=0.8, ls="--", label=f"reference {reference:.3g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("model evaluations")
    ax.set_ylabel("failure probability Pf")
    level = results[0].confidence if results else 0.95
    ax.set_title(title or f"Pf estimates with {100 * level:g} % bands")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _factors(names: Sequence[str], factors: np.ndarray) -> str:
    order = np.argsort(-factors)[:TOP_FACTORS]
    return ", ".join(f"{names[i]} {factors[i]:.3f}" for i in order)


def input_names(stored: Any) -> list[str]:
    """The input names of a design point as a list, whether stored as a list, an array or a file's JSON text."""
    if isinstance(stored, bytes):
        stored = stored.decode()
    if isinstance(stored, str):
        stored = json.loads(stored)
    return [str(name) for name in stored]


def design_point_table(result: ProbabilityResult) -> str:
    """Markdown: per design point beta, Phi(-beta) and the largest importance factors alpha_i^2; then the
    system's Pf. Reads the FORM diagnostics (also those IS stores with the prefix form_)."""
    d = result.diagnostics
    prefix = "" if "beta" in d else "form_"
    names = input_names(d.get(f"{prefix}input_names", d.get("input_names", [])))
    rows = ["| design point | beta | Pf = Phi(-beta) | largest importance factors alpha_i^2 |",
            "|---|---|---|---|"]
    for k, (beta, pf, factors) in enumerate(zip(d[f"{prefix}beta"], d[f"{prefix}component_pf"],
                                               d[f"{prefix}importance_factors"], strict=True)):
        rows.append(f"| {k + 1} | {beta:.4f} | {pf:.4g} | {_factors(names, np.asarray(factors))} |")
    pf = "no estimate" if result.failure_probability is None else f"{result.failure_probability:.4g}"
    rows.append(f"| system ({result.method}) | | {pf} | {result.evaluations:,} model evaluations |")
    return "\n".join(rows)


def estimates_table(results: Sequence[ProbabilityResult]) -> str:
    """Markdown: method, Pf, interval, c.o.v., generalized beta, evaluations (or why there is no number)."""
    rows = ["| method | Pf | interval | c.o.v. | beta | evaluations |", "|---|---|---|---|---|---|"]
    for r in results:
        if r.failure_probability is None:
            rows.append(f"| {r.method} | no estimate: {r.message} | | | | {r.evaluations:,} |")
            continue
        interval = "—" if r.pf_lower is None else f"[{r.pf_lower:.3g}, {r.pf_upper:.3g}]"
        cov = "—" if r.coefficient_of_variation is None else f"{100 * r.coefficient_of_variation:.1f} %"
        beta = r.generalized_reliability_index
        rows.append(f"| {r.method} | {r.failure_probability:.4g} | {interval} | {cov} | "
                    f"{'—' if beta is None else f'{beta:.3f}'} | {r.evaluations:,} |")
    return "\n".join(rows)
