"""Wear life: reliability R(n) against the number of flights n, from Archard wear of the simulated loads.

docs/model.md, "Wear life", states the model. Per sample i (its tolerances, clearances and load as in `mc`, its
wear coefficients K from `sampling.wear_coefficients`, both keyed by (seed, i), so every flight count sees the
same samples: common random numbers):

1. wear rates per flight from full-stroke passes (extension and retraction, `wear_life.rate_steps` steps) of the
   sample's worn geometry: hinge depth K_h/(2 b_h) W_h per stroke along the stroke's wear direction g_h, track
   depth K_t/A_t W_t, summed over `wear_life.strokes_per_flight`;
2. the wear state advances linearly within a block of `wear_life.block_flights` flights, and the rates are
   recomputed on the worn geometry at each block start (wear changes the loads that cause it);
3. at each flight count the worn geometry goes through the limit-state kernel: `projection` lowers w3 by the
   paper's Δ = Δ1 + Δ2 (Fig. 9: hinge C's wear vector projected on the track's inward normal, plus the track
   depth); `vector` offsets every hinge by its own wear vector (the clearance offset moves by -depth g_h) and
   lowers w3 by the track depth.

Work is done in chunks of samples (each sample's whole life in one chunk), checkpointed like `mc`, so a killed
run resumes and the numbers do not depend on the chunk size.
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flaptaichi.model.config import Config, Limits, config_from_toml
from flaptaichi.model.layout import HINGES, SET, STATUS, STROKES, O, P
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.model.sampling import nominal_inputs, parameter_table, sample_inputs, wear_coefficients
from flaptaichi.reliability import crude
from flaptaichi.reliability.intervals import ReliabilityEstimate
from flaptaichi.run import engine
from flaptaichi.run.montecarlo import RunError, config_digest, nominal_run
from flaptaichi.storage import life_file, store
from flaptaichi.storage.lock import output_lock

MODELS = ("projection", "vector")
METHODS = ("crude",)
TRACK_WEAR_TARGET = 0.012  # m: Table 3's wear Δ, reached by the mean projected wear at the service goal
N_HINGES = len(HINGES)


@dataclass(frozen=True)
class LifeSpec:
    """Everything that decides the numbers of a life study (and what --resume must match)."""

    config: Config
    flights: tuple[int, ...]
    samples: int
    seed: int = 0
    model: str = "projection"
    limit: str = "both"
    chunk: int = 4096
    block: int | None = None
    threads: int | None = None

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise RunError(f"--model {self.model!r}: allowed {', '.join(MODELS)}")
        if self.limit not in engine.LIMIT_SELECTIONS:
            raise RunError(f"--limit {self.limit!r}: allowed {', '.join(engine.LIMIT_SELECTIONS)}")
        if list(self.flights) != sorted(set(self.flights)) or not self.flights or self.flights[0] < 0:
            raise RunError(f"--flights {list(self.flights)}: must be distinct whole numbers >= 0, ascending")
        if self.config.motion.stroke != STROKES[0]:
            raise RunError(f"motion.stroke = {self.config.motion.stroke!r}: the life study runs both strokes "
                           "itself and evaluates the limit states on the extension; leave it 'extension'")

    @property
    def block_flights(self) -> int:
        return self.block or self.config.wear_life.block_flights

    @property
    def limit_states(self) -> tuple[str, ...]:
        return tuple(name for name in LIMIT_STATES if self.limit in ("both", name))

    @property
    def n_chunks(self) -> int:
        return math.ceil(self.samples / self.chunk)

    def chunk_range(self, index: int) -> tuple[int, int]:
        start = index * self.chunk
        return start, min(self.chunk, self.samples - start)

    def identity(self) -> dict[str, Any]:
        return {"format": life_file.FORMAT, "config_sha256": config_digest(self.config), "samples": self.samples,
                "seed": self.seed, "chunk": self.chunk, "model": self.model, "limit": self.limit,
                "block": self.block_flights, "flights": list(self.flights)}


# ------------------------------------------------------------------------------------------------ the wear model
@dataclass
class WearState:
    """Accumulated wear of n samples: hinge depth (n, 6) m (the Archard depth, summed over strokes), hinge wear
    vector (n, 6, 2) m (depth along each stroke's wear direction, summed), track depth (n,) m."""

    hinge_depth: np.ndarray
    hinge_vector: np.ndarray
    track_depth: np.ndarray

    @classmethod
    def zero(cls, n: int) -> WearState:
        return cls(np.zeros((n, N_HINGES)), np.zeros((n, N_HINGES, 2)), np.zeros(n))

    def plus(self, rate: WearState, flights: float) -> WearState:
        """This state after `flights` more flights at the per-flight `rate`."""
        return WearState(self.hinge_depth + flights * rate.hinge_depth,
                         self.hinge_vector + flights * rate.hinge_vector, self.track_depth + flights * rate.track_depth)

    def projected(self, params: np.ndarray) -> np.ndarray:
        """The paper's Δ = Δ1 + Δ2 (m): hinge C's wear vector on the track's inward normal -(sin α, cos α), plus
        the track depth (docs/model.md, "Wear projection")."""
        alpha = params[:, P["alpha"]]
        e = self.hinge_vector[:, HINGES.index("C")]
        return -(e[:, 0] * np.sin(alpha) + e[:, 1] * np.cos(alpha)) + self.track_depth


def worn_parameters(base: np.ndarray, state: WearState, model: str) -> np.ndarray:
    """Kernel parameter rows of the worn mechanisms: `projection` lowers w3 by Δ; `vector` moves every hinge's
    clearance offset by minus its wear vector and lowers w3 by the track depth."""
    params = base.copy()
    if model == "projection":
        params[:, P["w3"]] -= state.projected(base)
        return params
    for j, h in enumerate(HINGES):
        params[:, P[f"ex_{h}"]] -= state.hinge_vector[:, j, 0]
        params[:, P[f"ey_{h}"]] -= state.hinge_vector[:, j, 1]
    params[:, P["w3"]] -= state.track_depth
    return params


@dataclass(frozen=True)
class StrokeSettings:
    """Kernel settings: the extension of the limit states, the two strokes of the wear-rate passes (assembled in
    coarser crank steps), and the time steps of each."""

    extension: engine.RunSettings
    rate_extension: engine.RunSettings
    rate_retraction: engine.RunSettings
    rate_steps: int
    limit_steps: int

    @classmethod
    def of(cls, config: Config) -> StrokeSettings:
        """The configured extension for the limit states (motion.assembly_increment_deg), and both strokes for the
        rate passes, assembled in wear_life.rate_assembly_increment_deg steps."""
        extension = engine.run_settings(config)
        retraction = engine.run_settings(config.with_values(stroke=STROKES[1]))
        return cls(extension, _coarse(extension, config), _coarse(retraction, config), config.wear_life.rate_steps,
                   config.time.steps)


def _coarse(settings: engine.RunSettings, config: Config) -> engine.RunSettings:
    array = settings.array.copy()
    array[SET["assembly_increment"]] = math.radians(config.wear_life.rate_assembly_increment_deg)
    return dataclasses.replace(settings, array=array)


def wear_rates(params: np.ndarray, coefficients: np.ndarray, config: Config,
               strokes: StrokeSettings) -> tuple[WearState, int]:
    """Per-flight wear rates (m per flight, a WearState) of the mechanisms `params` with coefficients (n, 7),
    from one full-stroke pass per stroke kind flown; NaN rates for a sample whose pass failed. Also returns the
    number of stroke simulations run."""
    life = config.wear_life
    n = params.shape[0]
    rate = WearState.zero(n)
    hinge_factor = coefficients[:, :N_HINGES] / (2.0 * np.array([life.bushing_length[h] for h in HINGES]))
    track_factor = coefficients[:, N_HINGES] / life.track_contact_area
    runs = 0
    for stroke, settings in ((STROKES[0], strokes.rate_extension), (STROKES[1], strokes.rate_retraction)):
        count = life.strokes_per_flight[stroke]
        if count == 0:
            continue
        result = engine.run_chunk(params, settings, strokes.rate_steps)
        runs += n
        out = np.where((result.status == STATUS["ok"])[:, None], result.outputs, np.nan)
        work = np.stack([out[:, O[f"wear_work_{h}"]] for h in HINGES], axis=1)
        direction = np.radians(np.stack([out[:, O[f"wear_direction_{h}_deg"]] for h in HINGES], axis=1))
        depth = count * hinge_factor * work
        rate.hinge_depth += depth
        rate.hinge_vector += depth[:, :, None] * np.stack([np.cos(direction), np.sin(direction)], axis=-1)
        rate.track_depth += count * track_factor * out[:, O["track_wear_work"]]
    return rate, runs


def service_goal_coefficients(config: Config) -> dict[str, float]:
    """The mean wear coefficients (m^2/N) of the service-goal rule (docs/model.md, "Wear life"): with the unworn
    nominal mechanism's per-flight wear rates, half of TRACK_WEAR_TARGET projected from hinge C (Δ1) and half
    from the track (Δ2) at wear_life.service_goal_flights; every hinge gets hinge C's K."""
    params = parameter_table(config, nominal_inputs(config))
    ones = np.ones((1, N_HINGES + 1))
    rate, _ = wear_rates(params, ones, config, StrokeSettings.of(config))
    goal = config.wear_life.service_goal_flights
    hinge_projected = WearState(rate.hinge_depth, rate.hinge_vector, np.zeros(1)).projected(params)[0]
    return {"hinge": 0.5 * TRACK_WEAR_TARGET / (goal * hinge_projected),
            "track": 0.5 * TRACK_WEAR_TARGET / (goal * rate.track_depth[0])}


# ------------------------------------------------------------------------------------------------ one chunk
@dataclass
class LifeChunk:
    """Counts of one chunk at every flight count: failures (n_flights, n_limit_states), valid samples
    (n_flights,), sums over valid samples of the hinge depths (n_flights, 6), track depth and projected Δ
    (n_flights,), and the model evaluations (stroke simulations and limit-state evaluations)."""

    index: int
    failures: np.ndarray
    valid: np.ndarray
    hinge_depth_sum: np.ndarray
    track_depth_sum: np.ndarray
    projected_sum: np.ndarray
    stroke_runs: int
    limit_runs: int

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {"index": np.array(self.index), "failures": self.failures, "valid": self.valid,
                "hinge_depth_sum": self.hinge_depth_sum, "track_depth_sum": self.track_depth_sum,
                "projected_sum": self.projected_sum, "stroke_runs": np.array(self.stroke_runs),
                "limit_runs": np.array(self.limit_runs)}

    @classmethod
    def from_arrays(cls, a: dict[str, np.ndarray]) -> LifeChunk:
        return cls(int(a["index"]), a["failures"], a["valid"], a["hinge_depth_sum"], a["track_depth_sum"],
                   a["projected_sum"], int(a["stroke_runs"]), int(a["limit_runs"]))


def life_chunk(spec: LifeSpec, strokes: StrokeSettings, nominal_takeoff_deg: float, index: int) -> LifeChunk:
    """The whole wear life of the samples of chunk `index`: rates at each block start, limit states at each n."""
    engine.init_taichi("cpu", spec.threads)
    config = spec.config
    start, count = spec.chunk_range(index)
    base = parameter_table(config, sample_inputs(config, spec.seed, start, count))
    coefficients = wear_coefficients(config, spec.seed, start, count)
    n_f, n_ls = len(spec.flights), len(spec.limit_states)
    chunk = LifeChunk(index, np.zeros((n_f, n_ls), dtype=np.int64), np.zeros(n_f, dtype=np.int64),
                      np.zeros((n_f, N_HINGES)), np.zeros(n_f), np.zeros(n_f), 0, 0)
    block = spec.block_flights
    state, block_start = WearState.zero(count), 0
    rate, runs = wear_rates(base, coefficients, config, strokes)
    chunk.stroke_runs += runs
    for j, flights in enumerate(spec.flights):
        while flights > block_start + block:
            state, block_start = state.plus(rate, block), block_start + block
            rate, runs = wear_rates(worn_parameters(base, state, spec.model), coefficients, config, strokes)
            chunk.stroke_runs += runs
        now = state.plus(rate, flights - block_start)
        params = worn_parameters(base, now, spec.model)
        finite = np.all(np.isfinite(params), axis=1)
        fast = engine.limit_state_chunk(np.where(finite[:, None], params, base), strokes.extension,
                                        strokes.limit_steps, spec.limit)
        chunk.limit_runs += count
        valid = (fast.status == STATUS["ok"]) & finite
        outputs = {"takeoff_deflection_error_deg": fast.takeoff_deflection_deg - nominal_takeoff_deg,
                   "seizure_torque": fast.seizure_torque}
        for m, name in enumerate(spec.limit_states):
            chunk.failures[j, m] = np.count_nonzero(LIMIT_STATES[name].failed(outputs, config) & valid)
        chunk.valid[j] = np.count_nonzero(valid)
        chunk.hinge_depth_sum[j] = now.hinge_depth[valid].sum(axis=0)
        chunk.track_depth_sum[j] = now.track_depth[valid].sum()
        chunk.projected_sum[j] = now.projected(base)[valid].sum()
    return chunk


# ------------------------------------------------------------------------------------------------ the table
@dataclass(frozen=True)
class Crossing:
    """The flights at which R falls below a target: point estimate and the bounds from the pointwise interval
    band (None where the curve does not cross within the flight counts; `before_first` if R(first) < target)."""

    target: float
    flights: float | None
    low: float | None
    high: float | None
    before_first: bool = False

    def text(self, last: int) -> str:
        if self.before_first:
            return f"R < {self.target:g} already at the first flight count"

        def fmt(v: float | None) -> str:
            return f"> {last:,}" if v is None else f"{v:,.0f}"

        return f"R < {self.target:g} from {fmt(self.flights)} flights (band {fmt(self.low)} .. {fmt(self.high)})"


def _first_crossing(flights: np.ndarray, values: np.ndarray, target: float) -> float | None:
    """Linear interpolation of the first flight count where values fall below target (None if never)."""
    below = np.flatnonzero(values < target)
    if below.size == 0:
        return None
    j = int(below[0])
    if j == 0:
        return float(flights[0])
    v0, v1 = values[j - 1], values[j]
    return float(flights[j - 1] + (v0 - target) / (v0 - v1) * (flights[j] - flights[j - 1]))


@dataclass
class LifeTable:
    """R(n) per limit state with Clopper-Pearson intervals and the mean wear per hinge vs n."""

    flights: np.ndarray
    estimates: dict[str, list[ReliabilityEstimate]]
    mean_hinge_depth: np.ndarray          # (n_flights, 6), m
    mean_track_depth: np.ndarray          # (n_flights,), m
    mean_projected_wear: np.ndarray       # (n_flights,), m
    evaluations: int
    attrs: dict[str, Any] = field(default_factory=dict)

    def column(self, name: str, what: str) -> np.ndarray:
        """'reliability', 'ci_low', 'ci_high', 'failures', 'samples', 'unsimulated' of limit state `name` per
        flight count (failures and samples as counted under limits.unsimulated)."""
        get = {"reliability": lambda e: e.reliability, "ci_low": lambda e: e.reliability_interval[0],
               "ci_high": lambda e: e.reliability_interval[1], "failures": lambda e: e.failures,
               "samples": lambda e: e.samples, "unsimulated": lambda e: e.unsimulated}[what]
        return np.array([get(e) for e in self.estimates[name]])

    def crossing(self, name: str, target: float) -> Crossing:
        r = self.column(name, "reliability")
        if r[0] < target:
            return Crossing(target, None, None, None, before_first=True)
        return Crossing(target, _first_crossing(self.flights, r, target),
                        _first_crossing(self.flights, self.column(name, "ci_low"), target),
                        _first_crossing(self.flights, self.column(name, "ci_high"), target))

    @property
    def target(self) -> float:
        return float(self.attrs.get("target", 0.999))

    def _cells(self, row: dict[str, Any]) -> list[str]:
        digits = max(5, math.ceil(math.log10(max(row["samples"], 10))))
        return [str(row["flights"]), row["limit_state"],
                *(f"{row[k]:.{digits}f}" for k in ("reliability", "ci_low", "ci_high")), str(row["failures"]),
                str(row["samples"]), f"{row['mean_projected_wear_m']:.6f}"]

    def csv_text(self) -> str:
        return "\n".join([",".join(CSV_COLUMNS), *(",".join(self._cells(r)) for r in self.rows())]) + "\n"

    def crossing_lines(self) -> list[str]:
        last = int(self.flights[-1])
        return [f"{name}: {self.crossing(name, self.target).text(last)}" for name in self.estimates]

    def wear_header(self) -> list[str]:
        return ["flights", *(f"hinge {h} (mm)" for h in HINGES), "track (mm)", "projected Δ (mm)"]

    def wear_cells(self, j: int) -> list[str]:
        values = [*self.mean_hinge_depth[j], self.mean_track_depth[j], self.mean_projected_wear[j]]
        return [f"{int(self.flights[j])}", *(f"{1e3 * v:.3f}" for v in values)]

    def markdown_text(self) -> str:
        """R(n) per limit state, the target crossings and the mean wear per hinge."""
        a = self.attrs
        lines = [f"Wear life ({a.get('model', '?')} model, {a.get('method', 'crude')} Monte Carlo, "
                 f"{a.get('samples', '?')} samples, seed {a.get('seed', '?')}, common random numbers; wear rates "
                 f"updated every {a.get('block_flights', '?')} flights; {self.evaluations:,} model evaluations)", "",
                 "| " + " | ".join(CSV_COLUMNS) + " |", "|" + "---|" * len(CSV_COLUMNS)]
        lines += ["| " + " | ".join(self._cells(r)) + " |" for r in self.rows()]
        lines += ["", *(f"- {line}" for line in self.crossing_lines()), "",
                  "Mean wear depth over the valid samples (Archard depth per hinge, summed over strokes):", "",
                  "| " + " | ".join(self.wear_header()) + " |", "|" + "---|" * len(self.wear_header())]
        lines += ["| " + " | ".join(self.wear_cells(j)) + " |" for j in range(len(self.flights))]
        return "\n".join(lines) + "\n"

    def lines(self) -> list[str]:
        """For the terminal: R(n) with interval, c.o.v. of Pf and failures per limit state, then the crossings."""
        out = []
        for name, ests in self.estimates.items():
            out.append(f"{LIMIT_STATES[name].label}:")
            for n, est in zip(self.flights, ests, strict=True):
                cov = est.coefficient_of_variation
                out.append(f"  n = {int(n):>7,} flights: {est.summary()}, c.o.v. of Pf "
                           + ("n/a (no failure)" if cov is None else f"{100 * cov:.1f} %"))
        out += self.crossing_lines()
        j = len(self.flights) - 1
        out.append(f"mean projected wear at {int(self.flights[j]):,} flights: "
                   f"{1e3 * self.mean_projected_wear[j]:.3f} mm; {self.evaluations:,} model evaluations "
                   "(stroke simulations and limit-state evaluations)")
        return out

    def rows(self) -> list[dict[str, Any]]:
        """The CSV rows: one per flight count and limit state."""
        out = []
        for j, n in enumerate(self.flights):
            for name, ests in self.estimates.items():
                est = ests[j]
                lo, hi = est.reliability_interval
                out.append({"flights": int(n), "limit_state": name, "reliability": est.reliability, "ci_low": lo,
                            "ci_high": hi, "failures": est.failures, "samples": est.samples,
                            "mean_projected_wear_m": float(self.mean_projected_wear[j])})
        return out


CSV_COLUMNS = ("flights", "limit_state", "reliability", "ci_low", "ci_high", "failures", "samples",
               "mean_projected_wear_m")


def merge(spec: LifeSpec, chunks: list[LifeChunk], limits: Limits) -> LifeTable:
    """The table of a finished study from its chunks (in any order); samples that did not simulate at a flight
    count are failures or left out, as limits.unsimulated says (crude.from_counts)."""
    failures = sum(c.failures for c in chunks)
    valid = sum(c.valid for c in chunks)
    if np.any(valid == 0):
        raise RunError(f"no sample simulated at some flight count (valid counts {valid.tolist()}); check the config")
    estimates = {name: [crude.from_counts(int(failures[j, m]), int(valid[j]), spec.samples, limits)
                        for j in range(len(spec.flights))] for m, name in enumerate(spec.limit_states)}
    return LifeTable(np.array(spec.flights), estimates, sum(c.hinge_depth_sum for c in chunks) / valid[:, None],
                     sum(c.track_depth_sum for c in chunks) / valid, sum(c.projected_sum for c in chunks) / valid,
                     sum(c.stroke_runs + c.limit_runs for c in chunks))


# ------------------------------------------------------------------------------------------------ the job
def check_output(spec: LifeSpec, out: Path, resume: bool, force: bool) -> bool:
    """Check the output path before any work (RunError naming the problem); True if an interrupted run of the
    same spec is to be resumed."""
    out = Path(out)
    if out.is_dir():
        raise RunError(f"--out {str(out)!r}: is a directory; give a file name (e.g. {str(out / 'life.h5')!r})")
    if out.exists() and not force:
        raise RunError(f"--out {str(out)!r}: a result already exists; use --force to overwrite it")
    if not store.partial_dir(out).exists() or force:
        return False
    if not resume:
        raise RunError(f"--out {str(out)!r}: an interrupted run exists in {str(store.partial_dir(out))!r}; "
                       "use --resume to finish it or --force to start again")
    meta = store.read_checkpoint_meta(out)
    for key, value in spec.identity().items():
        if meta.get(key) != value:
            raise RunError(f"--resume: {key} = {value!r} differs from the interrupted run's {meta.get(key)!r}; "
                           "repeat its command line or use --force")
    return True


def run_life(spec: LifeSpec, out: str | Path, *, target: float = 0.999, force: bool = False, resume: bool = False,
             progress: Callable[[int], None] | None = None, command: str = "") -> LifeTable:
    """Run the life study into `out` (HDF5) and write PATH.csv and PATH.md beside it; returns the table.
    A killed run keeps its finished chunks in PATH.partial/ and the same call with resume=True finishes it; the
    output's lock (storage.lock) is held throughout, so a second run on the same PATH refuses at once."""
    out = Path(out)
    with output_lock(out):
        return _run_locked(spec, out, target, force, resume, progress, command)


def _run_locked(spec: LifeSpec, out: Path, target: float, force: bool, resume: bool,
                progress: Callable[[int], None] | None, command: str) -> LifeTable:
    t0 = time.perf_counter()
    done: set[int] = set()
    if check_output(spec, out, resume, force):
        done = store.done_chunks(out, spec.n_chunks)
    else:
        store.discard_checkpoint(out)
        store.start_checkpoint(out, spec.identity())
    engine.init_taichi("cpu", spec.threads)
    strokes = StrokeSettings.of(spec.config)
    nominal_takeoff = nominal_run(spec.config).takeoff_deflection_deg
    if progress:
        progress(sum(spec.chunk_range(i)[1] for i in done))
    for index in range(spec.n_chunks):
        if index not in done:
            store.save_chunk(out, index, life_chunk(spec, strokes, nominal_takeoff, index).to_arrays())
            if progress:
                progress(spec.chunk_range(index)[1])
    chunks = [LifeChunk.from_arrays(arrays) for _, arrays in store.iter_chunks(out, spec.n_chunks)]
    table = merge(spec, chunks, spec.config.limits)
    table.attrs = {
        "config_toml": spec.config.toml_text, "config_sha256": config_digest(spec.config), "seed": spec.seed,
        "samples": spec.samples, "chunk": spec.chunk, "model": spec.model, "method": METHODS[0],
        "limit": spec.limit, "block_flights": spec.block_flights, "rate_steps": spec.config.wear_life.rate_steps,
        "steps": spec.config.time.steps, "mu": spec.config.friction.mu, "evaluations": table.evaluations,
        "nominal_takeoff_deflection_deg": nominal_takeoff, "wall_time_s": time.perf_counter() - t0,
        "command": command, "target": target}
    write_table(out, table)
    store.discard_checkpoint(out)
    return table


def write_table(out: Path, table: LifeTable) -> None:
    """The HDF5 file (storage.life_file) and PATH.csv, PATH.md beside it."""
    columns = ("reliability", "ci_low", "ci_high", "failures", "samples", "unsimulated")
    reliability = {name: {c: table.column(name, c) for c in columns} for name in table.estimates}
    wear = {**{f"hinge_{h}": table.mean_hinge_depth[:, j] for j, h in enumerate(HINGES)},
            "track": table.mean_track_depth, "projected": table.mean_projected_wear}
    life_file.write_life(out, table.attrs, table.flights, reliability, wear)
    store.write_text(out.with_suffix(".csv"), table.csv_text())
    store.write_text(out.with_suffix(".md"), table.markdown_text())


def read_table(path: str | Path) -> LifeTable:
    """A life file back as a LifeTable (the estimates rebuilt from the stored counts)."""
    attrs, flights, reliability, wear = life_file.read_life(path)
    limits = config_from_toml(str(attrs["config_toml"])).limits
    estimates = {name: [ReliabilityEstimate(int(k), int(n), confidence=limits.confidence, unsimulated=int(u),
                                            unsimulated_policy=limits.unsimulated)
                        for k, n, u in zip(cols["failures"], cols["samples"], cols["unsimulated"], strict=True)]
                 for name, cols in reliability.items()}
    hinges = np.stack([wear[f"hinge_{h}"] for h in HINGES], axis=1)
    return LifeTable(flights, estimates, hinges, wear["track"], wear["projected"], int(attrs["evaluations"]), attrs)
