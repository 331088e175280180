"""Benchmark: chunks as Dask tasks on local:N against the in-process engine, for a few chunk sizes.

    python bench/cluster.py [--workers 2] [--chunks 64,256,1024,4096] [--steps 200] [--seconds 6]
    python bench/cluster.py --jobs [--workers 2] [--steps 100]

--jobs: every long job (mc, life, sensitivity, a calibration objective, a rare-event sweep, crude reliability) in
this process with N threads against local:N, and the serialised bytes per unit (bench/cluster_jobs.py).

For each chunk size the same chunks go through montecarlo.in_process (one Taichi thread, then N threads) and
through cluster.dask_source('local:N') (N worker processes, one Taichi thread each; the cluster is started and
every worker warmed up, i.e. Taichi initialised and the kernel loaded, before timing). The chunk dicts are only
received, not saved, so the table shows the engine and the task round trip alone.

overhead/chunk = N * (cluster wall / chunks) - (one-thread in-process time / chunk): the worker-seconds each task
costs beyond its computation (serialisation, scheduling, transfer to the client, idle tail). It is negligible
from the chunk size where it drops below a few per cent of the chunk's compute time.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import time

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")

from flaptaichi.model.config import load_config  # noqa: E402
from flaptaichi.run import cluster, engine, montecarlo  # noqa: E402
from flaptaichi.run.montecarlo import RunSpec


def timed(source, spec, nominal, indices) -> float:
    t0 = time.perf_counter()
    n = sum(1 for _ in source(spec, nominal, indices))
    assert n == len(indices)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--chunks", default="64,256,1024,4096", help="chunk sizes (samples), comma-separated")
    parser.add_argument("--steps", type=int, default=None, help="time steps (default: the shipped config's)")
    parser.add_argument("--seconds", type=float, default=6.0,
                        help="aim for about this much one-thread compute per chunk size (at least 2N chunks)")
    parser.add_argument("--jobs", action="store_true", help="the per-job table instead (bench/cluster_jobs.py)")
    args = parser.parse_args()
    config = load_config()
    if args.steps:
        config = config.with_values(steps=args.steps)
    if args.jobs:
        import cluster_jobs

        print("\n".join(cluster_jobs.table(config, args.workers)))
        return
    sizes = [int(s) for s in args.chunks.split(",")]
    n = args.workers

    engine.init_taichi("cpu", 1)
    nominal = montecarlo.nominal_run(config)
    probe = RunSpec(config, samples=256, chunk=256, threads=1)
    montecarlo.compute_chunk(probe, nominal, 0)
    per_sample = timed(montecarlo.in_process, probe, nominal, [0]) / 256

    plan = {}
    for size in sizes:
        chunks = max(2 * n, round(args.seconds / (per_sample * size) / n) * n)
        plan[size] = (RunSpec(config, samples=size * chunks, chunk=size, threads=1), list(range(chunks)))
    t1 = {size: timed(montecarlo.in_process, spec, nominal, idx) for size, (spec, idx) in plan.items()}

    engine.init_taichi("cpu", n)  # a re-initialisation: load the kernel again before timing
    montecarlo.compute_chunk(RunSpec(config, samples=64, chunk=64, threads=n), nominal, 0)
    tn = {size: timed(montecarlo.in_process, dataclasses.replace(spec, threads=n), nominal, idx)
          for size, (spec, idx) in plan.items()}

    t0 = time.perf_counter()
    source = cluster.dask_source(f"local:{n}")
    source.client().wait_for_workers(n)
    start_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    warm = RunSpec(config, samples=64 * 4 * n, chunk=64, threads=1)
    timed(source, warm, nominal, list(range(warm.n_chunks)))  # every worker initialises Taichi, loads the kernel
    warm_s = time.perf_counter() - t0
    tc = {size: timed(source, spec, nominal, idx) for size, (spec, idx) in plan.items()}
    source.close()

    print(f"steps {config.time.steps}, local:{n} ({n} worker processes x 1 Taichi thread) vs in-process; "
          f"{os.cpu_count()} CPU cores; one-thread engine {per_sample * 1e3:.3f} ms/sample")
    print(f"cluster start {start_s:.1f} s, worker warm-up (Taichi init + kernel load) {warm_s:.1f} s "
          "(once per run, not in the table)")
    header = (f"{'chunk':>6} {'chunks':>6} | {'in-proc 1t':>10} {'in-proc ' + str(n) + 't':>10} | "
              f"{'local:' + str(n):>10} {'chunks/s':>9} | {'vs 1t':>6} {'vs ' + str(n) + 't':>6} | "
              f"{'overhead/chunk':>14} {'% of chunk':>10}")
    print(header)
    print(f"{'':>6} {'':>6} | {'samples/s':>10} {'samples/s':>10} | {'samples/s':>10} {'':>9} | "
          f"{'speed-up':>13} | {'ms':>14} {'':>10}")
    print("-" * len(header))
    for size, (spec, idx) in plan.items():
        chunks, samples = len(idx), spec.samples
        overhead = n * tc[size] / chunks - t1[size] / chunks
        print(f"{size:>6} {chunks:>6} | {samples / t1[size]:>10,.0f} {samples / tn[size]:>10,.0f} | "
              f"{samples / tc[size]:>10,.0f} {chunks / tc[size]:>9.1f} | {t1[size] / tc[size]:>5.2f}x "
              f"{tn[size] / tc[size]:>5.2f}x | {overhead * 1e3:>14.1f} {100 * overhead / (t1[size] / chunks):>9.1f}%")


if __name__ == "__main__":
    main()
