"""The Monte Carlo job: chunks of samples through the engine, checkpointed, reduced, written to HDF5.

Sample i's inputs depend on (seed, i) only (flaptaichi.sampling), so the chunk size, the thread count, the order
in which chunks finish and resuming never change a per-sample number.
"""
from __future__ import annotations

import hashlib
import json
import math
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flaptaichi import memory
from flaptaichi.model.config import Config
from flaptaichi.model.layout import (
    CHANNELS,
    N_CHANNELS,
    N_OUTPUTS,
    N_STATE,
    N_UNKNOWNS,
    SAMPLE_OUTPUTS,
    STATUS,
    C,
    O,
)
from flaptaichi.model.limit_states import LIMIT_STATES, LimitState
from flaptaichi.model.sampling import (
    INPUT_UNITS,
    input_names,
    nominal_inputs,
    parameter_table,
    physical,
    sample_inputs,
)
from flaptaichi.reliability import crude
from flaptaichi.reliability.intervals import ReliabilityEstimate
from flaptaichi.run import engine
from flaptaichi.run.chunk import Chunk
from flaptaichi.run.reduce import RunningStats
from flaptaichi.storage import provenance, store
from flaptaichi.storage.files import check_output_path
from flaptaichi.storage.lock import output_lock
from flaptaichi.storage.schema import MAX_SAMPLES, ONLY, STORE  # noqa: F401  (MAX_SAMPLES re-exported)

OUTPUT_UNITS: dict[str, str] = {
    "takeoff_deflection_error_deg": "deg",  # against the nominal design at the same crank angle
    **{name: unit for name, unit in SAMPLE_OUTPUTS if name != "retracted_th3"},
}
WORKING_COPIES = 3  # copies of a chunk's curves held at once while it is reduced (memory_bytes)
INPUTS_NOTE = ("sample i's inputs are flaptaichi.model.sampling.sample_inputs(config, seed, i, 1) for the stored "
               "config_toml and seed (Philox keyed by seed, blocks of 1024 samples)")


class RunError(RuntimeError):
    """The run cannot start or continue (an existing result, a mismatching checkpoint)."""


@dataclass(frozen=True)
class RunSpec:
    """Everything that decides the numbers of a run (and what --resume must match)."""

    config: Config
    samples: int
    seed: int = 0
    chunk: int = 4096
    family: int = 100
    arch: str = "cpu"
    threads: int | None = None
    only: str = "all"
    limit: str = "both"
    store: str = "all"

    def __post_init__(self) -> None:
        for name, value, allowed in (("only", self.only, ONLY), ("limit", self.limit, engine.LIMIT_SELECTIONS),
                                     ("store", self.store, STORE)):
            if value not in allowed:
                raise RunError(f"--{name} {value!r}: allowed {', '.join(allowed)}")
        if self.only == "all" and self.limit != "both":
            raise RunError(f"--limit {self.limit}: only with --only limit-states (a full run evaluates both)")

    @property
    def steps(self) -> int:
        return self.config.time.steps

    @property
    def limit_states(self) -> dict[str, LimitState]:
        """The limit states this run evaluates, in report order."""
        return {name: ls for name, ls in LIMIT_STATES.items() if self.limit in ("both", name)}

    @property
    def output_units(self) -> dict[str, str]:
        """The per-sample outputs a chunk holds (name -> unit): all of them, or the limit states' own."""
        if self.only == "all":
            return OUTPUT_UNITS
        return {ls.output: OUTPUT_UNITS[ls.output] for ls in self.limit_states.values()}

    @property
    def n_chunks(self) -> int:
        return math.ceil(self.samples / self.chunk)

    def chunk_range(self, index: int) -> tuple[int, int]:
        start = index * self.chunk
        return start, min(self.chunk, self.samples - start)

    def memory_bytes(self) -> int:
        """An estimate of the most memory the run holds at once (bytes): a chunk's curves in WORKING_COPIES
        (the kernel's output, the valid rows, the error curves), its per-sample arrays, the family and the nominal
        trace; a limit-state run holds no curves."""
        f8, per_step = 8, self.steps + 1
        per_sample = (N_OUTPUTS + len(input_names(self.config)) + N_UNKNOWNS) * f8 * 4
        curves = WORKING_COPIES * self.chunk * per_step * N_CHANNELS * f8 if self.only == "all" else 0
        family = min(self.family, self.samples) * per_step * N_CHANNELS * f8 * 2
        nominal = per_step * (N_CHANNELS + N_STATE + N_UNKNOWNS) * f8
        return curves + family + nominal + self.chunk * per_sample

    def check_memory(self) -> None:
        """RunError (one line, with the estimate and the limit) if the run cannot fit in this machine's memory."""
        need, limit = self.memory_bytes(), memory.limit_bytes()
        if need > limit:
            raise RunError(f"--samples {self.samples} --chunk {self.chunk} --steps {self.steps} --family "
                           f"{self.family}: needs about {memory.gib(need)} of memory, more than the "
                           f"{memory.gib(limit)} available; use a smaller --chunk, --steps or --family")

    def identity(self) -> dict[str, Any]:
        """What a resumed run must share with the interrupted one."""
        return {"format": store.FORMAT, "config_sha256": config_digest(self.config), "samples": self.samples,
                "seed": self.seed, "chunk": self.chunk, "family": self.family, "steps": self.steps,
                "only": self.only, "limit": self.limit, "store": self.store}


def config_digest(config: Config) -> str:
    """SHA-256 of the configuration's values (not of its comments)."""
    return hashlib.sha256(repr(config).encode()).hexdigest()


@dataclass
class NominalRun:
    """The design mechanism (no scatter, no wear): reference of the error curves and the take-off error."""

    settings: engine.RunSettings
    channels: np.ndarray          # (steps + 1, N_CHANNELS)
    takeoff_deflection_deg: float
    trace_state: np.ndarray
    trace_x: np.ndarray


def nominal_run(config: Config, wear: bool = False) -> NominalRun:
    """Simulate the nominal mechanism (the unworn design unless wear=True) with its full trace."""
    cfg = config if wear else config.with_values(wear=0.0)
    settings = engine.run_settings(config)
    result = engine.run_chunk(parameter_table(cfg, nominal_inputs(cfg)), settings, config.time.steps, n_trace=1)
    if result.status[0] != STATUS["ok"]:
        raise engine.EngineError(f"the nominal mechanism did not simulate (status {int(result.status[0])})")
    return NominalRun(settings, result.channels[0], float(result.outputs[0, O["takeoff_deflection_deg"]]),
                      result.trace_state[0], result.trace_x[0])


def _mark_invalid(status: np.ndarray, inputs: dict[str, np.ndarray]) -> np.ndarray:
    """The kernel's status codes with STATUS["invalid_input"] for the samples outside physical bounds."""
    return np.where(physical(inputs), status, STATUS["invalid_input"]).astype(status.dtype)


def compute_chunk(spec: RunSpec, nominal: NominalRun, index: int) -> Chunk:
    """Simulate chunk `index` and reduce it: per-sample values (as --store keeps them), status and failure counts,
    and for full runs the per-step statistics and family rows."""
    engine.init_taichi(spec.arch, spec.threads)
    start, count = spec.chunk_range(index)
    inputs = sample_inputs(spec.config, spec.seed, start, count)
    params = parameter_table(spec.config, inputs)
    stats, family = None, np.zeros((0, spec.steps + 1, N_CHANNELS))
    if spec.only == "all":
        result = engine.run_chunk(params, nominal.settings, spec.steps)
        out, status = result.outputs, _mark_invalid(result.status, inputs)
        outputs = {"takeoff_deflection_error_deg": out[:, O["takeoff_deflection_deg"]] - nominal.takeoff_deflection_deg,
                   **{name: out[:, O[name]] for name in OUTPUT_UNITS if name in O}}
        ok = status == STATUS["ok"]
        valid = result.channels if ok.all() else result.channels[ok]
        error = valid[:, :, C["deflection_deg"]] - nominal.channels[None, :, C["deflection_deg"]]
        stats = RunningStats.of(valid).join(RunningStats.of(error[:, :, None]))
        family = result.channels[:max(0, min(spec.family - start, count))]
    else:
        fast = engine.limit_state_chunk(params, nominal.settings, spec.steps, spec.limit)
        status = _mark_invalid(fast.status, inputs)
        outputs = {"takeoff_deflection_error_deg": fast.takeoff_deflection_deg - nominal.takeoff_deflection_deg,
                   "seizure_torque": fast.seizure_torque}
    valid = status == STATUS["ok"]
    failures = [np.count_nonzero(ls.failed(outputs, spec.config) & valid) for ls in spec.limit_states.values()]
    names = input_names(spec.config)
    kept = count if spec.store != "none" else 0
    return Chunk(
        index=index, start=start, samples=count,
        inputs=np.stack([inputs[name] for name in names], axis=1) if spec.store == "all" else
        np.zeros((0, len(names))),
        outputs=np.stack([outputs[name] for name in spec.output_units], axis=1)[:kept],
        status=status[:kept],
        status_counts=np.bincount(status.astype(np.int64), minlength=len(STATUS)).astype(np.int64),
        failures=np.array(failures, dtype=np.int64), family=family, stats=stats)


def chunk_schema(spec: RunSpec, index: int) -> store.Schema:
    """Name -> (dtype, shape) of every array of chunk `index` as compute_chunk makes it (checked on resume)."""
    start, count = spec.chunk_range(index)
    kept = count if spec.store != "none" else 0
    f8, i8 = np.dtype("f8").str, np.dtype("i8").str
    schema = {"index": (i8, ()), "start": (i8, ()), "samples": (i8, ()),
              "inputs": (f8, (count if spec.store == "all" else 0, len(input_names(spec.config)))),
              "outputs": (f8, (kept, len(spec.output_units))), "status": (np.dtype("i1").str, (kept,)),
              "status_counts": (i8, (len(STATUS),)), "failures": (i8, (len(spec.limit_states),)),
              "family": (f8, (max(0, min(spec.family - start, count)) if spec.only == "all" else 0,
                              spec.steps + 1, N_CHANNELS))}
    if spec.only == "all":
        curves = (f8, (spec.steps + 1, N_CHANNELS + 1))
        schema.update({"stats_count": (i8, ()), "stats_mean": curves, "stats_m2": curves, "stats_min": curves,
                       "stats_max": curves})
    return schema


def outputs_of(spec: RunSpec, chunk: Chunk) -> dict[str, np.ndarray]:
    """The per-sample outputs a chunk kept, by name."""
    return {name: chunk.outputs[:, j] for j, name in enumerate(spec.output_units)}


# ------------------------------------------------------------------------------------------------ executors
ChunkSource = Callable[[RunSpec, NominalRun, list[int]], Iterator[Chunk]]


def in_process(spec: RunSpec, nominal: NominalRun, indices: list[int]) -> Iterator[Chunk]:
    """Compute the chunks one after another in this process."""
    for index in indices:
        yield compute_chunk(spec, nominal, index)


# ------------------------------------------------------------------------------------------------ the job
@dataclass
class MCSummary:
    path: Path
    samples: int
    ok: int
    failed: int
    wall_time_s: float
    computed_samples: int
    reliability: dict[str, ReliabilityEstimate] = field(default_factory=dict)

    @property
    def samples_per_second(self) -> float:
        return self.computed_samples / self.wall_time_s if self.wall_time_s > 0 else math.nan


def check_output(spec: RunSpec | Any, out: Path, resume: bool, force: bool) -> bool:
    """Check the output path before any work; True if an interrupted run is to be resumed. `spec`: anything with
    `identity()`, the dict a checkpoint records (a RunSpec, a life study's spec)."""
    partial = store.partial_dir(out)
    if out.exists() and not force:
        raise RunError(f"--out {str(out)!r}: a result already exists; use --force to overwrite it")
    if not partial.exists() or force:
        return False
    if not resume:
        raise RunError(f"--out {str(out)!r}: an interrupted run exists in {str(partial)!r}; "
                       "use --resume to finish it or --force to start again")
    meta = store.read_checkpoint_meta(out)
    for key, value in spec.identity().items():
        if meta.get(key) != value:
            raise RunError(f"--resume: {key} = {value!r} differs from the interrupted run's "
                           f"{meta.get(key)!r}; repeat its command line or use --force")
    return True


def open_checkpoint(spec: RunSpec, out: Path, resuming: bool, force: bool) -> set[int]:
    """The chunks already done (resuming), or a fresh checkpoint; the old result stays until replaced."""
    if resuming:
        return store.done_chunks(out, spec.n_chunks, lambda i: chunk_schema(spec, i))
    if force:
        store.discard_checkpoint(out)
    store.start_checkpoint(out, spec.identity())
    return set()


def run_mc(spec: RunSpec, out: str | Path, *, resume: bool = False, force: bool = False,
           source: ChunkSource = in_process, progress: Callable[[int], None] | None = None,
           command: str = "") -> MCSummary:
    """Run the Monte Carlo of `spec` into the HDF5 file `out` (see store.py for the crash-safe protocol)."""
    out = Path(out)
    check_output_path(out)
    spec.check_memory()
    if resume and force:
        raise RunError("--resume and --force: use one of them (--resume finishes the interrupted run, --force "
                       "discards it and starts again)")
    with output_lock(out):
        return _run_locked(spec, out, resume, force, source, progress, command)


def _run_locked(spec: RunSpec, out: Path, resume: bool, force: bool, source: ChunkSource,
                progress: Callable[[int], None] | None, command: str) -> MCSummary:
    t0 = time.perf_counter()
    resuming = check_output(spec, out, resume, force)
    engine.init_taichi(spec.arch, spec.threads)
    nominal = nominal_run(spec.config)
    done = open_checkpoint(spec, out, resuming, force)
    if progress:
        progress(sum(spec.chunk_range(i)[1] for i in done))
    todo = [i for i in range(spec.n_chunks) if i not in done]
    computed = 0
    try:
        for chunk in source(spec, nominal, todo):
            store.save_chunk(out, chunk.index, chunk.to_arrays())
            computed += chunk.samples
            if progress:
                progress(chunk.samples)
        summary = _assemble(spec, out, nominal, command, time.perf_counter() - t0)
    except store.DiskFull as exc:
        raise store.DiskFull(f"{exc}; the finished chunks are kept in {str(store.partial_dir(out))!r}; free space "
                             "and run the same command with --resume") from None
    summary.computed_samples = computed
    return summary


def _assemble(spec: RunSpec, out: Path, nominal: NominalRun, command: str, wall: float) -> MCSummary:
    """Merge the saved chunks in index order into the HDF5 file; remove the checkpoint."""
    steps = spec.steps
    stats = RunningStats.empty((steps + 1, N_CHANNELS + 1))
    family = np.full((min(spec.family, spec.samples), steps + 1, N_CHANNELS), np.nan)
    counts = np.zeros(len(STATUS), dtype=np.int64)
    failures = np.zeros(len(spec.limit_states), dtype=np.int64)
    names = input_names(spec.config)
    kept = store.KeptSamples(inputs={n: INPUT_UNITS[n] for n in names} if spec.store == "all" else {},
                             outputs=spec.output_units if spec.store != "none" else {})
    store.require_space(out, store.checkpoint_bytes(out, spec.n_chunks))
    with store.ResultWriter(out, spec.samples, kept) as writer:
        for _, arrays in store.iter_chunks(out, spec.n_chunks, lambda i: chunk_schema(spec, i)):
            chunk = Chunk.from_arrays(arrays)
            if spec.store != "none":
                inputs = {n: chunk.inputs[:, j] for j, n in enumerate(names)} if spec.store == "all" else {}
                writer.write_samples(chunk.start, inputs, outputs_of(spec, chunk), chunk.status)
            if chunk.stats is not None:
                stats = stats.merge(chunk.stats)
            family[chunk.start:chunk.start + len(chunk.family)] = chunk.family
            failures += chunk.failures
            counts += chunk.status_counts
        if spec.only == "all":
            nominal_curves = {name: nominal.channels[:, j] for j, (name, _) in enumerate(CHANNELS)}
            writer.write_curves(engine.time_grid(spec.config), nominal_curves, stats, family)
        ok = int(counts[STATUS["ok"]])
        status_counts = {name: int(counts[code]) for name, code in STATUS.items()}
        if ok == 0:
            raise RunError(f"no sample of {str(out)!r} simulated (status counts {status_counts}); check the config")
        rel = {name: crude.from_counts(int(k), ok, spec.samples, spec.config.limits)
               for name, k in zip(spec.limit_states, failures, strict=True)}
        for name, est in rel.items():
            writer.write_reliability(name, est.to_dict())
        writer.set_attrs({
            "format": store.FORMAT, "format_version": store.FORMAT_VERSION,
            "config_toml": spec.config.toml_text, "config_sha256": config_digest(spec.config),
            "seed": spec.seed, "samples": spec.samples, "chunk": spec.chunk, "family": spec.family,
            "steps": steps, "mu": spec.config.friction.mu, "wear": spec.config.wear.delta,
            "stroke": spec.config.motion.stroke,
            "only": spec.only, "limit": spec.limit, "store": spec.store, "inputs_reproducible": INPUTS_NOTE,
            "th1_takeoff_deg": math.degrees(nominal.settings.th1_takeoff),
            "th1_full_deg": math.degrees(nominal.settings.th1_full),
            "nominal_takeoff_deflection_deg": nominal.takeoff_deflection_deg,
            "command": command or " ".join(sys.argv), "arch": spec.arch, "threads": spec.threads or 0,
            "git_commit": provenance.git_commit(), "wall_time_s": wall,
            "created": provenance.created(),
            "status_counts": json.dumps(status_counts),
            **provenance.versions(),
        })
    store.discard_checkpoint(out)
    return MCSummary(out, spec.samples, ok, spec.samples - ok, wall, 0, rel)


def run_nominal(config: Config, out: str | Path, *, arch: str = "cpu", threads: int | None = None,
                force: bool = False) -> Path:
    """Simulate the nominal mechanism of `config` (wear applied) and store its full trajectory."""
    out = Path(out)
    check_output_path(out)
    with output_lock(out):
        if out.exists() and not force:
            raise RunError(f"--out {str(out)!r}: a result already exists; use --force to overwrite it")
        return _write_nominal(config, out, arch, threads)


def _write_nominal(config: Config, out: Path, arch: str, threads: int | None) -> Path:
    from flaptaichi.model.layout import STATE_NAMES, UNKNOWNS

    engine.init_taichi(arch, threads)
    run = nominal_run(config, wear=True)
    store.write_nominal(
        out, engine.time_grid(config),
        {name: run.channels[:, j] for j, (name, _) in enumerate(CHANNELS)},
        {name: run.trace_state[:, j] for j, name in enumerate(STATE_NAMES)},
        {name: run.trace_x[:, j] for j, name in enumerate(UNKNOWNS)},
        {"config_toml": config.toml_text, "config_sha256": config_digest(config), "steps": config.time.steps,
         "takeoff_deflection_deg": run.takeoff_deflection_deg, "arch": arch,
         "git_commit": provenance.git_commit(), "created": provenance.created(), **provenance.versions()})
    return out
