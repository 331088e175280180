"""Runs samples through the Taichi kernel: one Taichi initialisation per process, one launch per chunk.

The same `run_chunk` is what a cluster worker calls; it takes and returns plain NumPy arrays.
"""
from __future__ import annotations

import contextlib
import io
import math
import os
from dataclasses import dataclass

import numpy as np

from flaptaichi.model.config import Config
from flaptaichi.model.layout import INTEGRATORS, N_CHANNELS, N_OUTPUTS, N_SETTINGS, N_STATE, N_UNKNOWNS, SET, O
from flaptaichi.model.sampling import nominal_inputs, parameter_table

_TAICHI: dict[str, object] = {}


class EngineError(RuntimeError):
    """Taichi cannot run on the asked device, or the nominal mechanism does not reach its deflections."""


def init_taichi(arch: str = "cpu", threads: int | None = None) -> None:
    """Initialise Taichi once per process (f64; explicit CPU thread count). Re-init only if arch/threads change."""
    want = (arch, threads)
    if _TAICHI.get("key") == want:
        return
    os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
    os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")
    import taichi as ti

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


@dataclass(frozen=True)
class RunSettings:
    """Crank angles of the run (rad), derived once from the nominal mechanism, and the kernel settings array."""

    th1_takeoff: float
    th1_full: float
    array: np.ndarray


def _settings_array(config: Config, th1_takeoff: float, th1_full: float) -> np.ndarray:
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
    }
    for name, value in values.items():
        s[SET[name]] = value
    return s


def run_settings(config: Config) -> RunSettings:
    """Take-off and full-deflection crank angles of the nominal mechanism (unworn), and the settings array."""
    nominal_config = config.with_values(wear=0.0)
    params = parameter_table(nominal_config, nominal_inputs(nominal_config))
    provisional = _settings_array(config, math.nan, math.nan)
    targets = np.radians([config.motion.takeoff_deflection_deg, config.motion.full_deflection_deg])
    crank = np.zeros(2)
    _kernels().crank_angles_at_deflections(params, provisional, targets, crank)
    if not np.all(np.isfinite(crank)):
        raise EngineError(f"the nominal mechanism does not reach deflections {np.degrees(targets)} deg "
                          "from the retracted crank angle: check motion.* and the branch seed")
    return RunSettings(th1_takeoff=float(crank[0]), th1_full=float(crank[1]),
                       array=_settings_array(config, float(crank[0]), float(crank[1])))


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
    """Simulate the rows of params (layout.PARAM_NAMES) over the stroke in `steps` time steps."""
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


def limit_state_chunk(params: np.ndarray, settings: RunSettings, steps: int, limit: str = "both") -> LimitStateChunk:
    """The two limit-state outputs of the rows of params (layout.PARAM_NAMES), the same numbers as `run_chunk`.

    limit: "both", "deflection_accuracy" or "seizure" (the other output is NaN).
    """
    if limit not in LIMIT_SELECTIONS:
        raise ValueError(f"limit {limit!r}: allowed {', '.join(LIMIT_SELECTIONS)}")
    result = run_chunk(params, settings, steps)
    takeoff = result.outputs[:, O["takeoff_deflection_deg"]].copy()
    torque = result.outputs[:, O["seizure_torque"]].copy()
    if limit == "seizure":
        takeoff[:] = np.nan
    elif limit == "deflection_accuracy":
        torque[:] = np.nan
    return LimitStateChunk(takeoff, torque, result.status)


def time_grid(config: Config, steps: int | None = None) -> np.ndarray:
    """Time of each step (s), steps + 1 points over the extension stroke."""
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
