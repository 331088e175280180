"""Probe kernels for bench/engine.py: each repeats one part of the per-step work, to split the step's cost.

They call the same Taichi functions as the simulation kernel (flaptaichi.kernels), so the split measures the
code that runs; the parts are timed per sample-step with the state held fixed.
"""
import taichi as ti

from flaptaichi.kernels.dynamics import accelerations, solve_dynamics
from flaptaichi.kernels.kinematics import (
    assemble,
    kinematic_acceleration,
    motion,
    solve_positions,
    solve_velocities,
)
from flaptaichi.kernels.simulate import channel_values
from flaptaichi.model.layout import N_PARAMS, N_SETTINGS, SET

ND2 = ti.types.ndarray(dtype=ti.f64, ndim=2)
ND1 = ti.types.ndarray(dtype=ti.f64, ndim=1)


@ti.func
def _setup(params: ti.template(), settings: ti.template(), i):
    p = ti.Vector([params[i, j] for j in ti.static(range(N_PARAMS))])
    st = ti.Vector([settings[j] for j in ti.static(range(N_SETTINGS))])
    q, _ok = assemble(p, st)
    th1, w1, a1 = motion(st, 0.4 * st[SET["stroke_time"]])
    q, _ok2 = solve_positions(p, st, th1, q)
    qd = solve_velocities(p, th1, w1, q)
    return p, st, q, qd, th1, w1, a1


@ti.kernel
def probe_accelerations(params: ND2, settings: ND1, n: ti.i32, out: ND1):
    """The kinematic rows: the 4x4 acceleration solve and the centroid accelerations."""
    for i in range(params.shape[0]):
        p, st, q, qd, th1, w1, a1 = _setup(params, settings, i)
        acc = 0.0
        for k in range(n):
            qdd, a, _ok = accelerations(p, th1 + 1e-12 * k, w1, a1, q, qd, st[SET["pivot_tol"]])
            acc += qdd[1] + a[2, 0]
        out[i] = acc


@ti.kernel
def probe_dynamics(params: ND2, settings: ND1, n: ti.i32, out: ND1):
    """The 28 unknowns: accelerations, the 5x5 force core and the substitutions (the FN sign check included)."""
    for i in range(params.shape[0]):
        p, st, q, qd, th1, w1, a1 = _setup(params, settings, i)
        acc = 0.0
        for k in range(n):
            x, _ok = solve_dynamics(p, st, th1 + 1e-12 * k, w1, a1, q, qd)
            acc += x[13]
        out[i] = acc


@ti.kernel
def probe_kinematics(params: ND2, settings: ND1, n: ti.i32, out: ND1):
    """One projection: Newton on the positions from a perturbed guess, then the velocity solve."""
    for i in range(params.shape[0]):
        p, st, q, qd, th1, w1, a1 = _setup(params, settings, i)
        acc = 0.0
        for _k in range(n):
            qq, _ok = solve_positions(p, st, th1, q + 1e-6 * qd)
            vv = solve_velocities(p, th1, w1, qq)
            acc += qq[1] + vv[0]
        out[i] = acc


@ti.kernel
def probe_stage(params: ND2, settings: ND1, n: ti.i32, out: ND1):
    """One RK4 stage: the loop-acceleration solve at a trial state."""
    for i in range(params.shape[0]):
        p, st, q, qd, th1, w1, a1 = _setup(params, settings, i)
        acc = 0.0
        for k in range(n):
            kv = kinematic_acceleration(p, st, 0.4 * st[SET["stroke_time"]] + 1e-12 * k, q, qd)
            acc += kv[1]
        out[i] = acc


@ti.kernel
def probe_channels(params: ND2, settings: ND1, n: ti.i32, out: ND1):
    """Channel values from a solution (norms, directions)."""
    for i in range(params.shape[0]):
        p, st, q, qd, th1, w1, a1 = _setup(params, settings, i)
        x, _ok = solve_dynamics(p, st, th1, w1, a1, q, qd)
        acc = 0.0
        for k in range(n):
            v = channel_values(th1 + 1e-12 * k, q, qd, x, q[1], 0.0)
            acc += v[5] + v[8]
        out[i] = acc


PROBES = {"accelerations (4x4 solve + centroid rows)": probe_accelerations,
          "28 unknowns (accelerations + 5x5 force core)": probe_dynamics,
          "projection (Newton + velocities)": probe_kinematics, "one RK4 stage (4x4 solve)": probe_stage,
          "channel values": probe_channels}
