"""Sensitivity targets of issue 12, measured in one run.

1. Sobol' indices of the take-off error and of T (one Saltelli design, both outputs from each
   `limit_state_chunk` launch) at the given wear and mu: the base sample N doubles (the design is prefix-stable, so
   only the new rows are evaluated) until every index >= 0.05 has a bootstrap half-width <= 0.02, or N reaches
   --max-samples. Prints N, the evaluations, the wall time and the rate.
2. Score-function dPf/dsigma_i from one crude run against central finite differences of Pf (two
   common-random-number runs at sigma_i (1 +- h)) for the three most important inputs of each limit state: those of
   largest Sobol' total index in part 1, an independent design (ranking by the compared estimates themselves
   would pick the ones that came out high). The crude runs use --score-seed, a stream independent of --seed.

    python bench/sensitivity.py [--wear 0.012] [--mu 0.19] [--max-samples 16384] [--score-samples 20000] [--h 0.1]
                               [--seed 0] [--score-seed 1] [--skip-score]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from flaptaichi.model.config import load_config
from flaptaichi.model.sampling import input_space
from flaptaichi.run import engine
from flaptaichi.sensitivity import model as flap
from flaptaichi.sensitivity import score
from flaptaichi.sensitivity.sobol import analyse, evaluate

OUTPUTS = ("takeoff_deflection_error_deg", "seizure_torque")
LIMITS = ("deflection_accuracy", "seizure")
MIN_INDEX, MAX_HALF_WIDTH = 0.05, 0.02
START_SAMPLES = 1024
CHUNK = 256
RESAMPLES = 500


def target_met(res) -> tuple[bool, float]:
    """Every index >= MIN_INDEX has a half-width <= MAX_HALF_WIDTH; and the largest such half-width."""
    worst = 0.0
    for value, half in zip((res.first, res.total), res.half_widths(), strict=True):
        big = value >= MIN_INDEX
        if np.any(big):
            worst = max(worst, float(half[big].max()))
    return worst <= MAX_HALF_WIDTH, worst


def sobol_target(config, max_samples: int, seed: int) -> dict[str, list[str]]:
    """Run the Sobol' target; the three inputs of largest total index of each limit state's output."""
    model = flap.flap_model(config, OUTPUTS)
    design = flap.flap_design(config, max_samples, seed, groups=False)
    names = [f.name for f in design.factors]
    t0 = time.perf_counter()
    parts, done, n = [], 0, START_SAMPLES
    while True:
        parts.append(evaluate(design, model, CHUNK, rows=(done, n)))
        done = n
        res = analyse(np.concatenate(parts, axis=1), names, [False] * len(names), OUTPUTS, seed, RESAMPLES,
                      config.limits.confidence)
        met, worst = target_met(res)
        wall = time.perf_counter() - t0
        print(f"  N = {n:6d}: {res.evaluations:8,d} evaluations, {wall:7.1f} s, largest half-width of an index "
              f">= {MIN_INDEX}: {worst:.4f} ({'met' if met else 'not met'})", flush=True)
        if met or n >= max_samples:
            break
        n = min(2 * n, max_samples)
    print(f"Sobol' target {'MET' if met else 'NOT met'}: N = {n:,} base samples, {res.evaluations:,} evaluations "
          f"({len(names) + 2} blocks), {wall:.1f} s wall, {res.evaluations / wall:,.0f} evaluations/s, "
          f"{res.dropped_rows} base rows dropped, status {model.status_counts}")
    for k, output in enumerate(OUTPUTS):
        print(f"  {output}: variance {res.variance[k]:.4g}, sum S = {res.first[:, k].sum():.3f}, "
              f"sum S_T = {res.total[:, k].sum():.3f}, convergence {'stable' if res.stable[k] else 'NOT stable'}")
        hw_first, hw_total = res.half_widths()
        for i in res.ranking(k)[:6]:
            print(f"    {names[i]:<10} S = {res.first[i, k]:6.3f} ± {hw_first[i, k]:.3f}   "
                  f"S_T = {res.total[i, k]:6.3f} ± {hw_total[i, k]:.3f}")
    return {limit: [names[i] for i in res.ranking(k)[:3]] for k, limit in enumerate(LIMITS)}


def paired_comparison(config, seed: int, samples: int, limit: str, base: score.CrnRun, u: np.ndarray, name: str,
                      sigma: float, h: float) -> dict[str, float]:
    """Score-function and central-difference dPf/dsigma on the same samples, and their paired difference.

    Per sample j: score term I_j (u_j^2 - 1) / sigma, difference term (I_j(+h) - I_j(-h)) / (2 h sigma) from two
    common-random-number runs; the standard error of the difference comes from the paired per-sample differences
    (the two estimates share their samples, so their errors are correlated)."""
    plus = score.crn_run(config, seed, samples, limit, {name: 1.0 + h})
    minus = score.crn_run(config, seed, samples, limit, {name: 1.0 - h})
    ok = base.valid & plus.valid & minus.valid
    terms = {"score": base.failed[ok] * (u[ok] ** 2 - 1.0) / sigma,
             "fd": (plus.failed[ok].astype(float) - minus.failed[ok].astype(float)) / (2.0 * h * sigma)}
    terms["diff"] = terms["score"] - terms["fd"]
    n = np.count_nonzero(ok)
    out = {}
    for key, values in terms.items():
        out[key], out[f"{key}_se"] = float(values.mean()), float(values.std(ddof=1) / np.sqrt(n))
    return out


def score_target(config, samples: int, seed: int, h: float, top: dict[str, list[str]]) -> None:
    """Score function vs finite differences for the inputs `top[limit]` (chosen on the independent Sobol' design,
    so that the choice does not favour estimates that came out high on these samples)."""
    space = input_space(config)
    u = space.standard_normals(seed, 0, samples)
    for limit in LIMITS:
        t0 = time.perf_counter()
        run = score.crn_run(config, seed, samples, limit)
        sens = score.score_sensitivities(u[run.valid], run.failed[run.valid], space.sigmas, space.names, limit)
        print(f"{limit}: Pf = {sens.failure_probability:.4f} from {sens.samples:,} samples "
              f"({time.perf_counter() - t0:.1f} s); score function vs central differences (h = {h}):")
        if sens.failure_probability in (0.0, 1.0):
            print("  no failure (or no success): no derivative to compare")
            continue
        for name in top[limit]:
            i = space.names.index(name)
            c = paired_comparison(config, seed, samples, limit, run, u[:, i], space.names[i], space.sigmas[i], h)
            z = c["diff"] / c["diff_se"]
            print(f"  {space.names[i]:<10} score {c['score']:+10.4g} ± {c['score_se']:.3g}   finite difference "
                  f"{c['fd']:+10.4g} ± {c['fd_se']:.3g}   paired difference {c['diff']:+.3g} ± {c['diff_se']:.3g} "
                  f"= {z:+.2f} s.e. ({'agree' if abs(z) <= 2 else 'DISAGREE'} at 2 s.e.)")
        evaluations = (1 + 2 * len(top[limit])) * samples
        print(f"  {evaluations:,} model evaluations for this limit state ({time.perf_counter() - t0:.1f} s)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wear", type=float, default=0.012)
    ap.add_argument("--mu", type=float, default=0.19)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-samples", type=int, default=16384)
    ap.add_argument("--score-samples", type=int, default=20000)
    ap.add_argument("--h", type=float, default=0.1)
    ap.add_argument("--score-seed", type=int, default=1)
    ap.add_argument("--skip-score", action="store_true")
    args = ap.parse_args()
    config = load_config().with_values(wear=args.wear, mu=args.mu)
    engine.init_taichi("cpu")
    print(f"wear = {args.wear} m, mu = {args.mu}, {config.time.steps} steps; the limit-state kernel "
          "(engine.limit_state_chunk)")
    top = sobol_target(config, args.max_samples, args.seed)
    if not args.skip_score:
        score_target(config, args.score_samples, args.score_seed, args.h, top)


if __name__ == "__main__":
    main()
