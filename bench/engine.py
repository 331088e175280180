"""Benchmark: the Taichi engine against the NumPy reference, compile times, threads, the step's cost split,
and the accuracy bought. Prints a table; the last line is `engine/reference speed-up: X.Y`.

    python bench/engine.py                     # sizes 1e3, 1e4, 1e5 (reference on <= 2000 samples, scaled)
    python bench/engine.py --sizes 1e3,1e4 --reference-max 1000 --mc 0
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")

from flaptaichi.model import sampling  # noqa: E402
from flaptaichi.model.config import load_config  # noqa: E402
from flaptaichi.model.layout import C, O  # noqa: E402
from flaptaichi.reference import numpy_model as reference
from flaptaichi.run import engine
from flaptaichi.run.montecarlo import RunSpec, compute_chunk, nominal_run
from flaptaichi.run.reduce import RunningStats  # noqa: E402
from flaptaichi.studies.mc_job import run_mc

HERE = Path(__file__).resolve().parent


def child_compile(cache: str, arch: str) -> dict:
    """In a fresh process: Taichi init, the two kernels' first launches (compile or cache load), one sample."""
    os.environ["TI_OFFLINE_CACHE_FILE_PATH"] = cache
    os.environ["FLAPTAICHI_CACHE"] = cache  # cold: no crank angles on disk either
    t0 = time.perf_counter()
    engine.init_taichi(arch, 2)
    t1 = time.perf_counter()
    config = load_config()
    settings = engine.run_settings(config)
    t2 = time.perf_counter()
    params = sampling.parameter_table(config, sampling.nominal_inputs(config))
    engine.run_chunk(params, settings, config.time.steps)
    t3 = time.perf_counter()
    engine.run_chunk(params, settings, config.time.steps)
    t4 = time.perf_counter()
    return {"init": t1 - t0, "compile": (t2 - t1) + (t3 - t2) - 2 * (t4 - t3)}


def child_rate(threads: int, samples: int, arch: str) -> dict:
    engine.init_taichi(arch, threads)
    config = load_config()
    settings = engine.run_settings(config)
    params = sampling.parameter_table(config, sampling.sample_inputs(config, 0, 0, samples))
    engine.run_chunk(params[:8], settings, config.time.steps)
    t = time.perf_counter()
    engine.run_chunk(params, settings, config.time.steps)
    return {"samples_per_s": samples / (time.perf_counter() - t)}


def run_child(*args: str, env: dict | None = None) -> dict:
    out = subprocess.run([sys.executable, __file__, "--child", *args], capture_output=True, text=True,
                         env={**os.environ, **(env or {})}, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def row(label: str, *cells: str) -> str:
    return f"{label:<44s}" + "".join(f"{c:>16s}" for c in cells)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1e3,1e4,1e5")
    ap.add_argument("--reference-max", type=int, default=2000, help="largest reference run; larger sizes scale")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--arch", default="cpu")
    ap.add_argument("--mc", default="1e5", help="samples of the end-to-end `mc` run (0: skip)")
    ap.add_argument("--child", nargs="*")
    args = ap.parse_args()
    if args.child:
        kind, *rest = args.child
        result = child_compile(rest[0], args.arch) if kind == "compile" else child_rate(int(rest[0]), int(rest[1]),
                                                                                         args.arch)
        print(json.dumps(result))
        return

    config = load_config()
    steps = config.time.steps
    print(f"flaptaichi engine benchmark: {steps} steps, integrator {config.numerics.integrator}, arch {args.arch}, "
          f"{args.threads} threads, {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as cache:
        cold = run_child("compile", cache)
        warm = run_child("compile", cache)
    print(row("compile, cold (empty offline cache) / warm", f"{cold['compile']:.2f} s", f"{warm['compile']:.2f} s"))
    one = run_child("rate", "1", "2000")["samples_per_s"]
    two = run_child("rate", "2", "2000")["samples_per_s"]
    print(row("1 thread vs 2 threads (samples/s)", f"{one:,.0f}", f"{two:,.0f}", f"x{two / one:.2f}"))

    engine.init_taichi(args.arch, args.threads)
    settings = engine.run_settings(config)
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    print(row("samples", "engine s", "engine smp/s", "smp-steps/s", "reference s", "ratio"))
    ratio = float("nan")
    for n in sizes:
        params = sampling.parameter_table(config, sampling.sample_inputs(config, 0, 0, n))
        engine.run_chunk(params[:8], settings, steps)
        t = time.perf_counter()
        for start in range(0, n, 8192):
            engine.run_chunk(params[start:start + 8192], settings, steps)
        t_engine = time.perf_counter() - t
        m = min(n, args.reference_max)
        t = time.perf_counter()
        reference.simulate(params[:m], settings.array, steps)
        t_ref = (time.perf_counter() - t) * n / m
        ratio = t_ref / t_engine
        note = "" if m == n else f" (ref: {m} run, scaled)"
        print(row(f"{n:,}{note}", f"{t_engine:.2f}", f"{n / t_engine:,.0f}", f"{n * steps / t_engine:.3g}",
                  f"{t_ref:.1f}", f"{ratio:.1f}"))

    print("time per sample-step, by part (probe kernels, state held fixed; us on all threads):")
    sys.path.insert(0, str(HERE))
    import probes

    n_probe, reps = 4000, 200
    params = sampling.parameter_table(config, sampling.sample_inputs(config, 1, 0, n_probe))
    out = np.zeros(n_probe)
    for label, probe in probes.PROBES.items():
        probe(params[:8], settings.array, 2, out[:8])
        t = time.perf_counter()
        probe(params, settings.array, reps, out)
        print(row(f"  {label}", f"{(time.perf_counter() - t) / n_probe / reps * 1e6:.3f}"))
    spec = RunSpec(config, samples=4096, seed=0, chunk=4096, family=100, arch=args.arch, threads=args.threads)
    nominal = nominal_run(config)
    t = time.perf_counter()
    result = engine.run_chunk(sampling.parameter_table(config, sampling.sample_inputs(config, 0, 0, 4096)),
                              settings, steps)
    t_kernel = time.perf_counter() - t
    t = time.perf_counter()
    RunningStats.of(result.channels)
    t_reduce = time.perf_counter() - t
    t = time.perf_counter()
    compute_chunk(spec, nominal, 0)
    t_chunk = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as tmp:
        small = RunSpec(config, samples=8192, seed=0, chunk=4096, family=100, arch=args.arch, threads=args.threads)
        t = time.perf_counter()
        run_mc(small, Path(tmp) / "b.h5")
        t_mc = time.perf_counter() - t
    per = 4096 * steps
    print(row("  whole kernel step (4096 samples)", f"{t_kernel / per * 1e6:.3f}"))
    print(row("  reductions (per-step stats, NumPy)", f"{t_reduce / per * 1e6:.3f}"))
    print(row("  sampling + reductions + chunk overhead", f"{(t_chunk - t_kernel) / per * 1e6:.3f}"))
    print(row("  checkpoint + HDF5 + nominal (8192 smp run)", f"{(t_mc - 2 * t_chunk) / (2 * per) * 1e6:.3f}"))

    print(f"accuracy bought at {steps} steps, against a converged run ({2 * steps} steps), 200 samples:")
    inputs = sampling.sample_inputs(config, 2, 0, 200)
    coarse = engine.simulate(config, inputs, steps)
    fine = engine.simulate(config, inputs, 2 * steps)
    d_delta = np.max(np.abs(coarse.channels[:, :, C["deflection_deg"]] - fine.channels[:, ::2, C["deflection_deg"]]))
    d_m = np.max(np.abs(coarse.channels[:, :, C["drive_torque"]] - fine.channels[:, ::2, C["drive_torque"]]))
    d_to = np.max(np.abs(coarse.outputs[:, O["takeoff_deflection_deg"]] - fine.outputs[:, O["takeoff_deflection_deg"]]))
    d_t = np.max(np.abs(coarse.outputs[:, O["seizure_torque"]] - fine.outputs[:, O["seizure_torque"]]))
    d_peak = np.max(np.abs(coarse.outputs[:, O["peak_hinge_C_force"]] - fine.outputs[:, O["peak_hinge_C_force"]]))
    print(row("  max |delta error| on the grid (deg)", f"{d_delta:.1e}"))
    print(row("  max |M error| on the grid (N m)", f"{d_m:.1e}"))
    print(row("  take-off delta (deg) / seizure T (N m)", f"{d_to:.1e}", f"{d_t:.1e}"))
    print(row("  peak hinge C force (N, grid maximum)", f"{d_peak:.1e}"))

    n_mc = int(float(args.mc))
    if n_mc:
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            run_mc(RunSpec(config, samples=n_mc, seed=0, arch=args.arch, threads=args.threads), Path(tmp) / "mc.h5")
            t_mc = time.perf_counter() - t
            size = (Path(tmp) / "mc.h5").stat().st_size
        print(row(f"mc --samples {n_mc:.0e}: wall, samples/s, file", f"{t_mc:.1f} s", f"{n_mc / t_mc:,.0f}",
                  f"{size / 2**20:.1f} MiB"))
    print(f"engine/reference speed-up: {ratio:.1f}")


if __name__ == "__main__":
    main()
