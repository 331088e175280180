"""Convergence of a Monte Carlo result versus the sample count (paper, Fig. 4).

For the first n valid samples (n log-spaced from 1e2 to N) it gives the coefficient of variation CV = std/mean
(sample std, ddof = 1) of the flap's deflection, angular velocity and angular acceleration, and each limit
state's reliability with its 95 % Clopper-Pearson band (`reliability.estimate_curve`).

Which per-sample outputs: the deflection is δ at the end position (`end_deflection_deg`). Our motion law is a
rest-to-rest cycloid, so the flap's ω and α at the end position are exactly 0 for every sample and their CV is
undefined; ω and α are therefore the peak values over the stroke, max |ω| (`peak_flap_omega`) and max |α|
(`peak_flap_alpha`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flaptaichi.model.config import Config
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.reliability import crude
from flaptaichi.reliability.intervals import ReliabilityCurve, estimate_curve
from flaptaichi.storage.store import MCResult, StoreError

#: Study variable -> (per-sample output, what it is).
CV_OUTPUTS: dict[str, tuple[str, str]] = {
    "deflection": ("end_deflection_deg", "δ at the end position"),
    "omega": ("peak_flap_omega", "peak |ω| over the stroke (ω = 0 at the end: rest-to-rest motion)"),
    "alpha": ("peak_flap_alpha", "peak |α| over the stroke (α = 0 at the end: rest-to-rest motion)"),
}


class StudyError(StoreError):
    """A result does not hold what a study needs (too few valid samples, no curves)."""


def _counted_flags(failed: np.ndarray, status: np.ndarray, config: Config) -> np.ndarray:
    """The failure flags of the samples R counts, in sample order (limits.unsimulated: a sample that did not
    simulate is a failure, or left out)."""
    flags, counted = crude.counted(failed, status, config.limits)
    return flags[counted]


def result_config(result: MCResult) -> Config:
    """The configuration a result was computed with (parsed once by the storage layer)."""
    return result.config


@dataclass
class ConvergenceStudy:
    """CV and reliability of the first n valid samples, for each n in `samples`."""

    samples: np.ndarray                        # n, increasing, int64
    cv: dict[str, np.ndarray]                  # 'deflection', 'omega', 'alpha' -> CV(n)
    final_cv: dict[str, float]                 # CV over all valid samples
    stable_from: dict[str, int | None]         # first n (of every n >= start) from which CV stays within tolerance
    reliability: dict[str, ReliabilityCurve]   # limit state -> R(n) and its Clopper-Pearson band
    tolerance: float = 0.01
    outputs: dict[str, str] | None = None      # study variable -> per-sample output used
    valid_samples: int = 0


def sample_counts(n_total: int, points: int = 60, start: int = 100) -> np.ndarray:
    """About `points` distinct integers, log-spaced from min(start, n_total) (at least 2) to n_total."""
    if n_total < 2:
        raise StudyError(f"a convergence study needs at least 2 valid samples, got {n_total}")
    lo = max(2, min(start, n_total))
    ns = np.unique(np.round(np.logspace(math.log10(lo), math.log10(n_total), max(points, 2))).astype(np.int64))
    ns[-1] = n_total
    return np.unique(np.clip(ns, lo, n_total))


def cumulative_cv(values: np.ndarray, ns: np.ndarray) -> np.ndarray:
    """std(values[:n], ddof=1) / mean(values[:n]) for each n (nan where the mean is 0)."""
    out = np.empty(len(ns))
    for i, n in enumerate(ns):
        head = values[:n]
        mean = head.mean()
        out[i] = head.std(ddof=1) / mean if mean != 0 else math.nan
    return out


def every_cv(values: np.ndarray, start: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, CV of the first n values) for every n from start to len(values): running sums about the overall mean
    (no cancellation: the deviations are small against the values)."""
    centre = float(values.mean())
    d = values - centre
    s1, s2 = np.cumsum(d), np.cumsum(d * d)
    n = np.arange(1, len(values) + 1, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = centre + s1 / n
        std = np.sqrt(np.maximum(s2 - s1 * s1 / n, 0.0) / (n - 1))
        cv = np.where(mean != 0, std / mean, math.nan)
    return np.arange(start, len(values) + 1), cv[start - 1:]


def stable_from(samples: np.ndarray, cv: np.ndarray, tolerance: float = 0.01) -> int | None:
    """The smallest n in `samples` from which every later CV is within tolerance * |final| of the final CV.

    The final CV is cv[-1]; None if it is 0 or not finite (no relative band exists).
    """
    final = float(cv[-1])
    if not math.isfinite(final) or final == 0.0:
        return None
    inside = np.abs(cv - final) <= tolerance * abs(final)
    outside = np.flatnonzero(~inside)
    first = 0 if outside.size == 0 else int(outside[-1]) + 1
    return int(samples[first])


def convergence_study(result: MCResult, points: int = 60, tolerance: float = 0.01) -> ConvergenceStudy:
    """CV of δ_end, peak |ω|, peak |α| and the reliabilities versus the first n valid samples of `result`."""
    valid = result.status == 0
    n_valid = int(np.count_nonzero(valid))
    ns = sample_counts(n_valid, points)
    try:
        series = {key: np.asarray(result.outputs[name], dtype=float)[valid] for key, (name, _) in CV_OUTPUTS.items()}
    except KeyError as exc:
        raise StudyError(f"file {str(result.path)!r}: no per-sample output {exc}") from None
    cv = {key: cumulative_cv(values, ns) for key, values in series.items()}
    every = {key: every_cv(values, int(ns[0])) for key, values in series.items()}  # the verdict: every n
    config = result_config(result)
    reliability = {name: estimate_curve(_counted_flags(ls.failed(result.outputs, config), result.status, config), ns,
                                        config.limits.confidence)
                   for name, ls in LIMIT_STATES.items()}
    return ConvergenceStudy(
        samples=ns, cv=cv, final_cv={key: float(values[-1]) for key, values in cv.items()},
        stable_from={key: stable_from(*every[key], tolerance) for key in cv},
        reliability=reliability, tolerance=tolerance,
        outputs={key: name for key, (name, _) in CV_OUTPUTS.items()}, valid_samples=n_valid)


def convergence_lines(study: ConvergenceStudy) -> list[str]:
    """A text table of the study (a row per sample count, as many as --points gave) and the n from which each CV
    is stable (computed on every n, so it does not depend on the table's points)."""
    picks = range(len(study.samples))
    header = f"{'n':>9} {'CV delta':>11} {'CV omega':>11} {'CV alpha':>11}"
    for name in study.reliability:
        header += f"  {'R ' + name:>34}"
    lines = ["coefficient of variation (std/mean) of the first n valid samples: delta = end_deflection_deg; "
             "omega, alpha = peak |.| over the stroke (peak_flap_omega, peak_flap_alpha), since the rest-to-rest "
             "motion ends with omega = alpha = 0", header]
    for i in picks:
        line = f"{study.samples[i]:>9d} " + " ".join(f"{study.cv[key][i]:>11.4e}" for key in CV_OUTPUTS)
        for curve in study.reliability.values():
            band = f"{curve.reliability[i]:.5f} [{curve.lower[i]:.5f}, {curve.upper[i]:.5f}]"
            line += f"  {band:>34}"
        lines.append(line)
    pct = f"{100 * study.tolerance:g} %"
    for key in CV_OUTPUTS:
        n = study.stable_from[key]
        where = f"from n = {n}" if n is not None else "undefined (final CV is 0 or not finite)"
        lines.append(f"CV {key} ({study.outputs[key]}) = {study.final_cv[key]:.4e}; "
                     f"stays within {pct} of its final value {where} (checked at every n from "
                     f"{study.samples[0]} to {study.valid_samples})")
    return lines
