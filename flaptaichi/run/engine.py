"""Runs samples through the Taichi kernel: one Taichi initialisation per process, one launch per chunk.

The same `run_chunk` is what a cluster worker calls; it takes and returns plain NumPy arrays.
"""
from __future__ import annotations

import contextlib
import io
import math
import os
import signal
import sys
import threading
from dataclasses import dataclass

import numpy as np

from flaptaichi.model.config import Config
from flaptaichi.model.layout import (
    INTEGRATORS,
    N_CHANNELS,
    N_OUTPUTS,
    N_SETTINGS,
    N_STATE,
    N_UNKNOWNS,
    SET,
    STROKES,
    P,
)
from flaptaichi.model.sampling import nominal_inputs, parameter_table
from flaptaichi.run import kernel_cache

_TAICHI: dict[str, object] = {}


class EngineError(RuntimeError):
    """Taichi cannot run on the asked device, or the nominal mechanism does not reach its deflections."""


def quiet_taichi() -> None:
    """Before Taichi is first imported: no version check, no banner, and no "Graphical python shell detected" log
    line (Taichi logs it when imported while sys.stdout is wrapped, as under a progress bar; no kernel prints)."""
    os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
    os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")
    os.environ.setdefault("TI_ENABLE_PYBUF", "0")


def use_threads_by_default(threads: int) -> None:
    """The CPU thread count of init_taichi(threads=None) in this process (a Dask worker: 1, not all cores)."""
    _TAICHI["default_threads"] = threads


def _import_taichi():
    """`import taichi`, quietly (quiet_taichi), with Ctrl-C held until the import is done: an interrupt inside the
    extension's initialisation would fail it ("ImportError: initialization failed", a traceback); held, it is a
    KeyboardInterrupt after the import, which the commands turn into their one line (main thread only: signal
    handlers can be set nowhere else)."""
    quiet_taichi()
    if "taichi" in sys.modules or threading.current_thread() is not threading.main_thread():
        import taichi

        return taichi
    held: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: held.append(signum))
    try:
        import taichi
    finally:
        signal.signal(signal.SIGINT, previous)
    if held:
        raise KeyboardInterrupt
    return taichi


def init_taichi(arch: str = "cpu", threads: int | None = None) -> None:
    """Initialise Taichi once per process (f64; explicit CPU thread count). Re-init only if arch/threads change."""
    threads = threads or _TAICHI.get("default_threads")
    want = (arch, threads)
    if _TAICHI.get("key") == want:
        return
    ti = _import_taichi()
    kwargs = dict(arch=getattr(ti, arch), default_fp=ti.f64, offline_cache=True, log_level=ti.ERROR,
                  cache_loop_invariant_global_vars=False, fast_math=False,
                  advanced_optimization=os.environ.get("FLAPTAICHI_ADVANCED_OPT", "0") == "1")
    if arch == "cpu":
        kwargs["cpu_max_num_threads"] = threads or os.cpu_count() or 1
    with contextlib.redirect_stdout(io.StringIO()):  # ti.init prints its arch on stdout
        ti.init(**kwargs)
    if arch != "cpu" and ti.lang.impl.current_cfg().arch != getattr(ti, arch):
        raise EngineError(f"--arch {arch}: no {arch} device is available to Taichi on this machine")
    _TAICHI["key"] = want


def _kernels():
    if "key" not in _TAICHI:
        init_taichi()
    from flaptaichi.kernels import simulate

    return simulate


def _limit_kernels():
    if "key" not in _TAICHI:
        init_taichi()
    from flaptaichi.kernels import limit_states

    return limit_states


@dataclass(frozen=True)
class RunSettings:
    """Crank angles of the run (rad), derived once from the nominal mechanism, and the kernel settings array."""

    th1_takeoff: float
    th1_full: float
    array: np.ndarray
    seed_params: np.ndarray | None = None  # the config's nominal mechanism (1, N_PARAMS): limit-state kernel seeds


def _settings_array(config: Config, th1_takeoff: float, th1_full: float, stroke: str) -> np.ndarray:
    mo, nu, seed = config.motion, config.numerics, config.motion.branch_seed
    th0 = math.radians(mo.retracted_crank_deg)
    s = np.zeros(N_SETTINGS)
    values = {
        "th1_retracted": th0, "th1_stroke": th1_full - th0, "stroke_time": mo.stroke_time,
        "th1_takeoff": th1_takeoff,
        "window_lo": math.radians(config.limits.seizure_window_deg[0]),
        "window_hi": math.radians(config.limits.seizure_window_deg[1]),
        "th1_branch": math.radians(seed.crank_deg), "th2_branch": math.radians(seed.th2_deg),
        "th3_branch": math.radians(seed.th3_deg), "th5_branch": math.radians(seed.th5_deg), "s_branch": seed.s,
        "assembly_increment": math.radians(mo.assembly_increment_deg),
        "newton_tol": nu.newton_tol, "newton_max_iter": nu.newton_max_iter, "locate_tol": nu.locate_tol,
        "velocity_deadband": nu.velocity_deadband, "pivot_tol": nu.pivot_tol, "project": float(nu.project),
        "integrator": float(INTEGRATORS.index(nu.integrator)),
        "stroke_direction": 1.0 if stroke == STROKES[0] else -1.0,
    }
    for name, value in values.items():
        s[SET[name]] = value
    return s


def run_settings(config: Config) -> RunSettings:
    """Take-off and full-deflection crank angles of the nominal mechanism (unworn), and the settings array of
    the configured stroke (motion.stroke). The crank angles are kept on disk per configuration
    (run.kernel_cache): a warm start traces no kernel here."""
    nominal_config = config.with_values(wear=0.0)
    params = parameter_table(nominal_config, nominal_inputs(nominal_config))
    provisional = _settings_array(config, math.nan, math.nan, STROKES[0])
    targets = np.radians([config.motion.takeoff_deflection_deg, config.motion.full_deflection_deg])

    def compute() -> np.ndarray:
        crank = np.zeros(2)
        _kernels().crank_angles_at_deflections(params, provisional, targets, crank)
        return crank

    crank = kernel_cache.cached("crank_angles", (params, provisional, targets), compute)
    if not np.all(np.isfinite(crank)):
        raise EngineError(f"the nominal mechanism does not reach deflections {np.degrees(targets)} deg "
                          "from the retracted crank angle: check motion.* and the branch seed")
    return RunSettings(th1_takeoff=float(crank[0]), th1_full=float(crank[1]),
                       array=_settings_array(config, float(crank[0]), float(crank[1]), config.motion.stroke),
                       seed_params=parameter_table(config, nominal_inputs(config)))


@dataclass
class ChunkResult:
    """Kernel output of one chunk: channels (n, steps+1, N_CHANNELS), outputs (n, N_OUTPUTS), status (n,) int8;
    trace_state (n_trace, steps+1, N_STATE) and trace_x (n_trace, steps+1, 28) for the first n_trace samples."""

    channels: np.ndarray
    outputs: np.ndarray
    status: np.ndarray
    trace_state: np.ndarray
    trace_x: np.ndarray


def run_chunk(params: np.ndarray, settings: RunSettings, steps: int, n_trace: int = 0) -> ChunkResult:
    """Simulate the rows of params (layout.PARAM_NAMES) over the settings' stroke in `steps` time steps."""
    n = params.shape[0]
    channels = np.empty((n, steps + 1, N_CHANNELS))
    outputs = np.empty((n, N_OUTPUTS))
    status = np.empty(n, dtype=np.int32)
    tr = max(n_trace, 1)
    trace_state = np.zeros((tr, steps + 1, N_STATE))
    trace_x = np.zeros((tr, steps + 1, N_UNKNOWNS))
    _kernels().simulate_samples(np.ascontiguousarray(params, dtype=np.float64), settings.array, steps, channels,
                                outputs, status, trace_state, trace_x, n_trace)
    return ChunkResult(channels, outputs, status.astype(np.int8), trace_state[:n_trace], trace_x[:n_trace])


@dataclass
class LimitStateChunk:
    """Limit-state outputs of one chunk: take-off deflection (deg; the error is this minus the nominal's),
    seizure torque T (N m), status (n,) int8. A limit state not asked for holds NaN."""

    takeoff_deflection_deg: np.ndarray
    seizure_torque: np.ndarray
    status: np.ndarray


LIMIT_SELECTIONS = ("both", "deflection_accuracy", "seizure")


#: Largest distance (max norm over th2, th3, th5 in rad and s in m) between a sample's position and the nominal's
#: at the same crank angle that the limit-state kernel's direct solve accepts; beyond it (or across a sign change
#: of the loop Jacobian's determinant) the sample takes the continuation. Manufacturing scatter and wear move the
#: position by ~0.01-0.05; another assembly mode lies radians away.
BRANCH_BOUND = 0.2

_SEEDS: dict[tuple[bytes, bytes, int], tuple[np.ndarray, int]] = {}


def branch_positions(settings: RunSettings, steps: int) -> np.ndarray:
    """The nominal mechanism's q = (th2, th3, th5, s) at the grid instants 0..steps and at take-off (last row),
    (steps + 2, 4), by continuation from the branch seed: the limit-state kernel's seeds."""
    return _nominal_seeds(settings, steps)[0].copy()


def _nominal_seeds(settings: RunSettings, steps: int) -> tuple[np.ndarray, int]:
    """The nominal mechanism's q at the grid instants and at take-off, (steps + 2, 4), and the last grid index
    where its deflection is below the seizure window (cached per settings and steps)."""
    if settings.seed_params is None:
        raise EngineError("RunSettings without seed_params: build them with run_settings(config)")
    if settings.array[SET["stroke_direction"]] < 0.0:
        raise EngineError("the limit states are evaluated on the extension stroke: motion.stroke = 'retraction' "
                          "runs only the full stroke (not --only limit-states)")
    key = (settings.array.tobytes(), settings.seed_params.tobytes(), steps)
    if key not in _SEEDS:
        def compute() -> np.ndarray:
            positions = np.empty((steps + 2, 4))
            _limit_kernels().branch_positions(settings.seed_params, settings.array, steps, positions)
            return positions

        positions = kernel_cache.cached("branch_positions", (settings.seed_params, settings.array,
                                                             np.array([steps])), compute)
        if not np.all(np.isfinite(positions)):
            raise EngineError("the nominal mechanism does not assemble along the stroke: check the branch seed")
        delta = -(positions[:steps + 1, 1] - positions[0, 1])
        below = np.flatnonzero(delta < settings.array[SET["window_lo"]])
        _SEEDS[key] = (positions, int(below[-1]))
    return _SEEDS[key]


def _limit_states(params: np.ndarray, settings: RunSettings, steps: int, mus: np.ndarray, takeoff: bool,
                  seizure: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One launch of the limit-state kernel: take-off deflection (n,) deg, T (n, m) N m, status (n, m) int8."""
    seeds, k_start = _nominal_seeds(settings, steps)
    n = params.shape[0]
    deflection = np.empty(n)
    torque = np.empty(mus.shape)
    status = np.empty(mus.shape, dtype=np.int32)
    _limit_kernels().limit_state_samples(np.ascontiguousarray(params, dtype=np.float64), settings.array, steps,
                                         seeds, k_start, BRANCH_BOUND, int(takeoff), int(seizure),
                                         np.ascontiguousarray(mus, dtype=np.float64), deflection, torque, status)
    return deflection, torque, status.astype(np.int8)


def limit_state_chunk(params: np.ndarray, settings: RunSettings, steps: int, limit: str = "both") -> LimitStateChunk:
    """The two limit-state outputs of the rows of params (layout.PARAM_NAMES), the numbers of `run_chunk` (to
    1e-9 deg, 1e-8 N m) from the limit-state kernel: positions, velocities and accelerations at the instants
    the limit states need, no time stepping. `steps` sets the grid t_k = k stroke_time / steps of T.

    limit: "both", "deflection_accuracy" (no dynamics at all) or "seizure" (the other output is NaN).
    """
    if limit not in LIMIT_SELECTIONS:
        raise ValueError(f"limit {limit!r}: allowed {', '.join(LIMIT_SELECTIONS)}")
    mus = params[:, P["mu"]].reshape(-1, 1)
    deflection, torque, status = _limit_states(params, settings, steps, mus, limit != "seizure",
                                               limit != "deflection_accuracy")
    return LimitStateChunk(deflection, torque[:, 0], status[:, 0])


def seizure_torque_multi_mu(params: np.ndarray, settings: RunSettings, steps: int,
                            mus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Seizure torque T (N m) of every row of params at each friction coefficient of mus: (n, m) torques and
    (n, m) int8 status. mus is (m,), the same for every row, or (n, m), a row's own coefficients (a random mu).
    The kinematics are solved once per instant and shared by all mus; bit for bit the `limit_state_chunk`
    results with params[:, P["mu"]] = mu."""
    mus = np.asarray(mus, dtype=np.float64)
    if mus.ndim == 2 and mus.shape[0] != params.shape[0]:
        raise ValueError(f"mus: {mus.shape[0]} rows for {params.shape[0]} samples")
    table = np.broadcast_to(mus.reshape(-1), (params.shape[0], mus.size)) if mus.ndim < 2 else mus
    _deflection, torque, status = _limit_states(params, settings, steps, table, False, True)
    return torque, status


def dynamics_at(params: np.ndarray, states: np.ndarray, settings: RunSettings) -> tuple[np.ndarray, np.ndarray]:
    """The full kernel's 28 unknowns (n, 28; layout.UNKNOWNS) at arbitrary kinematic states (n, layout.N_STATE),
    and ok (n,) bool (False: singular system). For checks of the solve against numpy."""
    if "key" not in _TAICHI:
        init_taichi()
    from flaptaichi.kernels import states as state_kernels

    x = np.empty((params.shape[0], N_UNKNOWNS))
    ok = np.empty(params.shape[0], dtype=np.int32)
    state_kernels.solve_states(np.ascontiguousarray(params, dtype=np.float64),
                               np.ascontiguousarray(states, dtype=np.float64), settings.array, x, ok)
    return x, ok.astype(bool)


def force_line_at(params: np.ndarray, times: np.ndarray, positions: np.ndarray,
                  settings: RunSettings) -> tuple[np.ndarray, np.ndarray]:
    """The limit-state kernel's friction line (FN0 N, M0 N m, zFN, zM N m) of each row of params (n, 4) at time
    times (n,) s of the stroke and position positions (n, 4) = (th2, th3, th5, s) rad and m, and ok (n,) bool
    (False: singular at mu = 0). FN = FN0 / (1 + mu sgn(FN) zFN): the system is singular at mu sgn(FN) = -1 / zFN."""
    if "key" not in _TAICHI:
        init_taichi()
    from flaptaichi.kernels import states as state_kernels

    lines = np.empty((params.shape[0], 4))
    ok = np.empty(params.shape[0], dtype=np.int32)
    state_kernels.force_lines(np.ascontiguousarray(params, dtype=np.float64),
                              np.ascontiguousarray(times, dtype=np.float64),
                              np.ascontiguousarray(positions, dtype=np.float64), settings.array, lines, ok)
    return lines, ok.astype(bool)


def time_grid(config: Config, steps: int | None = None) -> np.ndarray:
    """Time of each step (s), steps + 1 points over the stroke (from its start)."""
    steps = steps or config.time.steps
    return np.linspace(0.0, config.motion.stroke_time, steps + 1)


def simulate(config: Config, inputs: dict[str, np.ndarray], steps: int | None = None,
             n_trace: int = 0) -> ChunkResult:
    """Public API: simulate sampled inputs (sampling.INPUT_NAMES -> arrays) with this config."""
    steps = steps or config.time.steps
    return run_chunk(parameter_table(config, inputs), run_settings(config), steps, n_trace)


def nominal(config: Config, steps: int | None = None) -> ChunkResult:
    """The nominal mechanism (no scatter), with its full trace."""
    return simulate(config, nominal_inputs(config), steps, n_trace=1)
