"""Per-job numbers of bench/cluster.py --jobs: each long job in this process and on local:N, and its unit sizes.

Each job runs its real entry point (run_mc, run_life, flap_sobol, predict, run_rare_sweep, estimate) once to warm
up (Taichi initialised, kernels loaded: in this process and on every worker) and once timed, in this process with
N Taichi threads and on local:N (N worker processes x 1 thread). A recording executor (the units in this process,
each (task, shared, unit) and each result pickled with cloudpickle, as Dask sends them) gives the bytes per unit.
"""
from __future__ import annotations

import dataclasses
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import cloudpickle
import numpy as np

from flaptaichi.model.config import Config
from flaptaichi.run import cluster, montecarlo
from flaptaichi.run.units import IN_PROCESS
from flaptaichi.studies import mc_job


class Recorder:
    """The in-process executor, recording the pickled size of what a task sends and returns (bytes)."""

    def __init__(self, slots: int = 2) -> None:
        self.slots = slots  # as many pieces as the cluster would cut (reliability.split)
        self.sent: list[int] = []
        self.returned: list[int] = []

    def map(self, task: Callable[..., Any], units, shared: tuple = (), what: str = "unit") -> Iterator[tuple[int, Any]]:
        for position, (_, value) in zip(range(len(units)), IN_PROCESS.map(task, units, shared), strict=True):
            self.sent.append(len(cloudpickle.dumps((task, shared, units[position]))))
            self.returned.append(len(cloudpickle.dumps(value)))
            yield position, value

    def chunks(self, spec, nominal, indices):
        """As a montecarlo.ChunkSource (what DaskSource.__call__ sends)."""
        shared = (cluster.worker_threads(spec), cluster.slim_nominal(nominal))
        for _, chunk in self.map(montecarlo.compute_chunk, indices, shared):
            yield chunk


@dataclasses.dataclass
class Job:
    name: str
    command: str
    run: Callable[[Any, Path, bool], None]  # (executor, scratch directory, small) -> None


def jobs(config: Config, threads: int) -> list[Job]:
    from flaptaichi.calibration.predict import predict
    from flaptaichi.calibration.targets import read_targets
    from flaptaichi.reliability.model import FlapLimitFunction
    from flaptaichi.reliability.split import SplitLimitFunction
    from flaptaichi.sensitivity.model import flap_sobol
    from flaptaichi.studies import life
    from flaptaichi.studies.rare_sweep import run_rare_sweep

    def mc(executor, tmp: Path, small: bool) -> None:
        spec = montecarlo.RunSpec(config, samples=1024 * (2 * threads if small else 8), chunk=1024, threads=threads)
        source = executor.chunks if isinstance(executor, Recorder) else (
            montecarlo.in_process if executor is IN_PROCESS else executor)
        mc_job.run_mc(spec, tmp / "mc.h5", source=source, force=True)

    def life_job(executor, tmp: Path, small: bool) -> None:
        spec = life.LifeSpec(config, tuple(range(0, 120_001, 10_000)), 128 * (2 * threads if small else 8),
                             chunk=128, threads=threads)
        life.run_life(spec, tmp / "life.h5", force=True, executor=executor)

    def sobol(executor, tmp: Path, small: bool) -> None:
        flap_sobol(config, ["takeoff_deflection_error_deg"], 256 * (2 * threads if small else 16), 0, chunk=256,
                   resamples=50, executor=executor)

    points = read_targets("paper_table2") + read_targets("paper_table3")

    def calibration(executor, tmp: Path, small: bool) -> None:
        predict(config, points, 100_000 if small else 200_000, 0, config.time.steps, executor=executor, block=50_000)

    def rare(executor, tmp: Path, small: bool) -> None:
        run_rare_sweep("wear", [0.008, 0.01] if small else [0.006, 0.008, 0.010, 0.012], config.with_values(mu=0.05),
                       "subset", out=tmp / "rare.h5", force=True, executor=executor)

    def calls(size: int) -> Callable[[Any, Path, bool], None]:
        """Model calls of `size` points (2^18 points in all), split in 2 pieces on a cluster (reliability.split)."""
        g = FlapLimitFunction(config, "deflection_accuracy")
        u = g.standard_normals(0, 0, size)

        def run(executor, tmp: Path, small: bool) -> None:
            model = g if executor is IN_PROCESS else SplitLimitFunction(g, executor, min_rows=size // 2)
            for _ in range(2 * threads if small else max(2, 2**18 // size)):
                model(u)

        return run

    return [Job("mc (full stroke)", "mc --samples 8192 --chunk 1024", mc),
            Job("life", "life --samples 1024 --chunk 128 (13 flight counts)", life_job),
            Job("sensitivity", "sensitivity --output takeoff_deflection_error_deg --samples 4096 --chunk 256", sobol),
            Job("calibration (1 objective)", "one predict of Tables 2+3, 2e5 samples, blocks of 5e4", calibration),
            Job("sweep --method subset", "sweep wear --values 0.006:0.012:0.002 --method subset", rare),
            *(Job(f"model calls of {size:,}", f"reliability: calls of {size} points in 2 pieces", calls(size))
              for size in (8192, 32768, 131072))]


def timed(job: Job, executor, tmp: Path) -> float:
    job.run(executor, tmp, True)  # warm-up: Taichi and this job's kernels on every process
    t0 = time.perf_counter()
    job.run(executor, tmp, False)
    return time.perf_counter() - t0


def table(config: Config, n: int) -> list[str]:
    from flaptaichi.run import engine

    engine.init_taichi("cpu", n)
    rows = []
    with tempfile.TemporaryDirectory() as scratch, cluster.dask_source(f"local:{n}") as source:
        tmp = Path(scratch)
        source.client().wait_for_workers(n)
        for job in jobs(config, n):
            recorder = Recorder(n)
            job.run(recorder, tmp, False)
            here = timed(job, IN_PROCESS, tmp)
            there = timed(job, source, tmp)
            units = len(recorder.sent)
            rows.append((job, here, there, units, np.mean(recorder.sent) if units else 0.0,
                         np.mean(recorder.returned) if units else 0.0))
    lines = [f"steps {config.time.steps}; in-process: {n} Taichi threads; local:{n}: {n} worker processes x 1 thread",
             f"{'job':<28} {'units':>6} {'in-proc s':>9} {'local s':>8} {'ratio':>6} {'s/unit':>7} "
             f"{'sent B/unit':>11} {'back B/unit':>11}"]
    for job, here, there, units, sent, back in rows:
        per_unit = n * here / units if units else float("nan")
        lines.append(f"{job.name:<28} {units:>6} {here:>9.2f} {there:>8.2f} {there / here:>5.2f}x {per_unit:>7.3f} "
                     f"{sent:>11,.0f} {back:>11,.0f}")
    lines.append("s/unit: N x in-process wall / units, the worker-seconds of one unit (one thread)")
    return lines
