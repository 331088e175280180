"""The lines `flaptaichi sensitivity` prints: the Sobol' table with its run figures and convergence check, and
the score-function table of a limit state with FORM's importance factors and the what-if."""
from __future__ import annotations

import math
from typing import Any

from flaptaichi.reliability.series import SERIES
from flaptaichi.sensitivity.score import ESS_THRESHOLD

TABLE_ROWS = 12  # inputs shown in the score-function table (the file and CSV hold them all)
UNSIMULATED_WORDS = {"fail": "counted as failures", "exclude": "excluded"}


def _interval(value: float, low: float, high: float) -> str:
    return f"{value:7.3f} [{low:6.3f}, {high:6.3f}]"


def sobol_lines(res: Any, status_counts: dict[str, int], wall: float, selection: str | None) -> list[str]:
    """The terminal table of a `sensitivity.sobol.SobolIndices` (ranked by total index) and the run's figures:
    evaluations, wall time (s), statuses, dropped rows, convergence of the top inputs and the convergence check."""
    lines = [f"Sobol' indices of {res.outputs[0]} ({100 * res.confidence:g} % bootstrap intervals, "
             f"{res.bootstrap} resamples), ranked by total index:",
             f"{'rank':>4}  {'input':<16} {'first order S_i':<25} {'total S_Ti':<25}"]
    for rank, i in enumerate(res.ranking(0), start=1):
        name = res.factors[i] + (" (group)" if res.groups[i] else "")
        lines.append(f"{rank:>4}  {name:<16} {_interval(res.first[i, 0], res.first_low[i, 0], res.first_high[i, 0])}"
                     f"   {_interval(res.total[i, 0], res.total_low[i, 0], res.total_high[i, 0])}")
    singles = [i for i, g in enumerate(res.groups) if not g]
    lines.append(f"sum over inputs: S = {res.first[singles, 0].sum():.3f}, S_T = {res.total[singles, 0].sum():.3f}")
    bad = sum(v for k, v in status_counts.items() if k != "ok")
    lines.append(f"{res.evaluations:,} model evaluations (N = {res.base_samples:,} base samples x "
                 f"{len(res.factors) + 2} blocks, engine {'limit_state_chunk' if selection else 'run_chunk'}) in "
                 f"{wall:.1f} s, {res.evaluations / wall:,.0f} evaluations/s")
    lines.append(f"{bad} evaluations with status != 0 ({status_counts}); {res.dropped_rows} base rows dropped "
                 "from every block")
    top = res.ranking(0)[:3]
    lines.append("convergence (total index of the top inputs vs base samples): " + "; ".join(
        f"N = {size}: " + ", ".join(f"{res.factors[i]} {res.convergence_total[j, i, 0]:.3f}" for i in top)
        for j, size in enumerate(res.convergence_samples)))
    lines.append("convergence check: " + ("stable (no index >= 0.05 moved by more than its half-width from N/2 to N)"
                                          if res.stable[0] else "NOT stable: an index >= 0.05 moved by more than "
                                          "its half-width from N/2 to N; increase --samples"))
    return lines


def reliability_lines(study: Any) -> list[str]:
    """Baseline Pf, the score-function table (ranked by |elasticity|) and the what-if of a
    `sensitivity.from_result.ReliabilitySensitivity`."""
    s = study.score
    lines = [f"{study.path}: {study.baseline.summary()}",
             f"score-function sensitivities of {study.limit} from {s.samples:,} samples ({study.invalid} with "
             f"status != 0, {UNSIMULATED_WORDS[study.config.limits.unsimulated]} as limits.unsimulated says), no "
             "extra model evaluation; ranked by |elasticity|, the ones within 2 s.e. of 0 last:",
             f"{'input':<10} {'sigma':>10} {'sigma dPf/dmu':>22} {'sigma dPf/dsigma':>24} {'elasticity':>20}"
             + "".join(f"{f'FORM alpha^2 ({k + 1})':>18}" for k in range(len(study.design_points)))]
    significant = s.significant()
    for i in s.ranking()[:TABLE_ROWS]:
        sig = s.sigmas[i]
        lines.append(f"{s.names[i]:<10} {sig:10.4g} {sig * s.d_mean[i]:+10.4g} ± {sig * s.d_mean_se[i]:.3g}"
                     f" {sig * s.d_sigma[i]:+12.4g} ± {sig * s.d_sigma_se[i]:.3g} {s.elasticity[i]:+9.3f} ± "
                     f"{s.elasticity_se[i]:.3f}"
                     + "".join(f"{p.importance_factors[i]:18.4f}" for p in study.design_points)
                     + ("" if significant[i] else "  not distinguishable from 0"))
    lines.append("(sigma dPf/dmu, sigma dPf/dsigma: the change of Pf per one-sigma change of the input's mean or "
                 "sigma, sigma in the input's unit, m, deg or N; elasticity = sigma/Pf dPf/dsigma; "
                 "'not distinguishable from 0': |elasticity| < 2 s.e.)")
    for k, p in enumerate(study.design_points):
        state = "converged" if p.converged else f"NOT converged ({p.message}): its alpha^2 is not a design point's"
        lines.append(f"FORM design point {k + 1}: beta = {p.beta:.4f}, Phi(-beta) = {p.failure_probability:.4g}, "
                     f"{p.iterations} iterations, {state}")
    if study.design_points:
        lines.append(f"(FORM: {study.form_evaluations:,} model evaluations of the limit-state kernel)")
    if study.limit == SERIES:
        lines.append("(series system: a sample fails where either limit state fails; no FORM alpha^2 of its own: "
                     "its design points are those of the limit states)")
    w = study.what_if
    if w is not None:
        scaled = ", ".join(f"{k} x {v:g}" for k, v in w.scale.items())
        lines.append(f"what-if sigma {scaled}: {w.result.summary()}")
        ess = "n/a" if not math.isfinite(w.ess_fraction) else f"{w.ess_fraction:.3f}"
        lines.append(f"  method: {w.method} (ESS/N of the re-weighting = {ess}; re-weighting is "
                     f"used when >= {ESS_THRESHOLD} and every factor < sqrt(2)); change of Pf on paired samples: "
                     f"{w.change:+.4g} ± {w.change_se:.2g} (s.e.)")
    return lines
