"""Benchmark: the limit-state kernel against the full-stroke engine, in one run on this machine.

Prints samples/s of the limit-state kernel (deflection accuracy alone, both limit states) end to end (sampling +
parameter table + kernel, with the split), of the full-stroke engine, their ratios, the cost of a 7-value
friction sweep against one point, the full stroke's us per sample-step, the agreement of the two kernels and the
28-unknown solve against numpy.linalg.solve at random states.
Every timing is the median of --repeats runs (the machine may be shared).

    python bench/limit_states.py                      # 2e5 limit-state samples, 1e4 per agreement condition
    python bench/limit_states.py --samples 5e4 --agree 2e3 --repeats 3
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")

from flaptaichi.model import sampling  # noqa: E402
from flaptaichi.model.config import load_config  # noqa: E402
from flaptaichi.model.layout import STATUS, O, P, X  # noqa: E402
from flaptaichi.reference import numpy_model as reference  # noqa: E402
from flaptaichi.run import engine  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_dynamics_solve import random_states  # noqa: E402

CHUNK = 65536
TABLE3_MU = np.array([0.14, 0.16, 0.18, 0.20, 0.22, 0.24, 0.26])


def median_time(fn, repeats: int) -> float:
    """Median wall time (s) of fn() over repeats calls."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def row(label: str, *cells: str) -> str:
    return f"{label:<52s}" + "".join(f"{c:>14s}" for c in cells)


def end_to_end(config, settings, n: int, limit: str, repeats: int) -> tuple[float, float]:
    """(sampling + table s, kernel s) for n samples in CHUNK-sized chunks, medians."""
    def sample():
        return [sampling.parameter_table(config, sampling.sample_inputs(config, 0, s, min(CHUNK, n - s)))
                for s in range(0, n, CHUNK)]

    tables = sample()
    t_sample = median_time(sample, repeats)
    t_kernel = median_time(lambda: [engine.limit_state_chunk(t, settings, config.time.steps, limit)
                                    for t in tables], repeats)
    return t_sample, t_kernel


def agreement(config, n: int) -> tuple[float, float, int, int]:
    """Max |delta| (deg) and |T| (N m) differences to the full kernel, status mismatches, ok samples."""
    settings = engine.run_settings(config)
    params = sampling.parameter_table(config, sampling.sample_inputs(config, 21, 0, n))
    full = engine.run_chunk(params, settings, config.time.steps)
    limit = engine.limit_state_chunk(params, settings, config.time.steps)
    ok = full.status == STATUS["ok"]
    d_delta = np.max(np.abs(limit.takeoff_deflection_deg[ok] - full.outputs[ok, O["takeoff_deflection_deg"]]))
    d_torque = np.max(np.abs(limit.seizure_torque[ok] - full.outputs[ok, O["seizure_torque"]]))
    return float(d_delta), float(d_torque), int(np.count_nonzero(limit.status != full.status)), int(ok.sum())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", default="2e5", help="limit-state samples per timing")
    ap.add_argument("--full-samples", default="4096", help="full-stroke samples per timing")
    ap.add_argument("--agree", default="1e4", help="samples per agreement condition (0: skip)")
    ap.add_argument("--states", default="1e5", help="random states of the solve check against numpy (0: skip)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    n, n_full, repeats = int(float(args.samples)), int(float(args.full_samples)), args.repeats
    engine.init_taichi("cpu", args.threads)
    config = load_config()
    steps = config.time.steps
    settings = engine.run_settings(config)
    print(f"flaptaichi limit-state benchmark: {steps} steps, {args.threads} threads, {os.cpu_count()} cores, "
          f"medians of {repeats}")

    full_params = sampling.parameter_table(config, sampling.sample_inputs(config, 0, 0, n_full))
    engine.run_chunk(full_params[:8], settings, steps)
    t_full = median_time(lambda: engine.run_chunk(full_params, settings, steps), repeats)
    full_rate = n_full / t_full
    print(row("full-stroke engine (kernel only): smp/s, us/smp-step", f"{full_rate:,.0f}",
              f"{t_full / (n_full * steps) * 1e6:.3f}"))

    print(row("limit states", "sampling s", "kernel s", "end-to-end", "kernel only", "e2e / full"))
    rates = {}
    for limit in ("deflection_accuracy", "both"):
        engine.limit_state_chunk(full_params[:8], settings, steps, limit)
        t_sample, t_kernel = end_to_end(config, settings, n, limit, repeats)
        rates[limit] = n / (t_sample + t_kernel)
        print(row(f"  {limit} ({n:,} samples)", f"{t_sample:.3f}", f"{t_kernel:.3f}",
                  f"{rates[limit]:,.0f}/s", f"{n / t_kernel:,.0f}/s", f"x{rates[limit] / full_rate:.1f}"))

    params = sampling.parameter_table(config, sampling.sample_inputs(config, 0, 0, min(n, CHUNK)))
    t_one = median_time(lambda: engine.limit_state_chunk(params, settings, steps, "seizure"), repeats)
    t_sweep = median_time(lambda: engine.seizure_torque_multi_mu(params, settings, steps, TABLE3_MU), repeats)
    t_separate = median_time(lambda: [engine.limit_state_chunk(np.where(np.arange(params.shape[1]) == P["mu"], mu,
                                                                        params), settings, steps, "seizure")
                                      for mu in TABLE3_MU], 1)
    print(row(f"friction sweep, 7 mu ({len(params):,} samples): one point", f"{t_one:.3f} s"))
    print(row("  7 values in one pass / 7 separate runs", f"{t_sweep:.3f} s", f"{t_separate:.3f} s",
              f"x{t_sweep / t_one:.2f} of one"))

    n_agree = int(float(args.agree))
    if n_agree:
        print(row(f"agreement with the full kernel ({n_agree:,} samples each)", "max|d delta|", "max|d T|",
                  "status diff", "ok"))
        for mu in (0.05, 0.19):
            for wear in (0.0, 0.012):
                d_delta, d_torque, mismatch, ok = agreement(config.with_values(mu=mu, wear=wear), n_agree)
                print(row(f"  mu {mu}, wear {wear}", f"{d_delta:.1e} deg", f"{d_torque:.1e} Nm", f"{mismatch}",
                          f"{ok}"))
    n_states = int(float(args.states))
    if n_states:
        params, states = random_states(config, settings, n_states, seed=9)
        x, ok = engine.dynamics_at(params, states, settings)
        x_ref = reference.solve_dynamics(params, states, settings.array)
        worst = np.max(np.abs(x - x_ref) / np.maximum(1.0, np.abs(x_ref)))
        print(row(f"28-unknown solve vs numpy.linalg.solve, {n_states:,} random states", f"{worst:.1e} rel",
                  f"{np.count_nonzero(~ok)} singular", f"{np.count_nonzero(x_ref[:, X['FN']] < 0)} FN<0"))
    print(f"deflection-only/full-stroke: x{rates['deflection_accuracy'] / full_rate:.1f}; "
          f"both/full-stroke: x{rates['both'] / full_rate:.1f}; sweep/one point: x{t_sweep / t_one:.2f}")


if __name__ == "__main__":
    main()
