"""The per-sample time loop: assembly, the 28 unknowns per step (kernels/dynamics.py), integration (Taylor or RK4)
with projection.

One kernel thread runs one sample from assembly to its last step; only the loop over samples is parallel.
All physics and run settings arrive as argument arrays (flaptaichi.layout), so nothing recompiles between runs.
"""
import math

import taichi as ti

from flaptaichi.model.layout import (
    HINGES,
    N_CHANNELS,
    N_OUTPUTS,
    N_PARAMS,
    N_SETTINGS,
    N_UNKNOWNS,
    SET,
    STATUS,
    WEAR_FORCES,
    WEAR_RATES,
    C,
    O,
    X,
)

from .dynamics import solve_dynamics
from .kinematics import (
    TWO_PI,
    assemble,
    branch_seed,
    continuation,
    drive_sign,
    kinematic_acceleration,
    locate,
    motion,
    solve_positions,
    solve_velocities,
    stroke_start,
)
from .mechanism import loop_residual, max_abs4, track_dir

DEG = 180.0 / math.pi  # degrees per radian
FINITE_MAX = 1e300     # |x| above this (or NaN, for which the comparison is false) counts as non-finite
NO_VALUE = -1e308      # start of a running maximum
OK = STATUS["ok"]
N_HINGES = len(HINGES)
WEAR_FORCE_INDEX = tuple(X[WEAR_FORCES[h][0]] for h in HINGES)  # x-index of each hinge's wear force
WEAR_FORCE_SIGN = tuple(WEAR_FORCES[h][1] for h in HINGES)
WEAR_RATE_WEIGHTS = tuple(WEAR_RATES[h] for h in HINGES)
WORK_OUT = O[f"wear_work_{HINGES[0]}"]            # first wear-work output; then the directions; then the track
DIRECTION_OUT = O[f"wear_direction_{HINGES[0]}_deg"]


@ti.func
def channel_values(th1: ti.f64, q, qd, x, th3_ret: ti.f64, residual: ti.f64):
    """The per-step channels (layout.CHANNELS) from the state and the solution of the 28x28 system."""
    v = ti.Vector.zero(ti.f64, N_CHANNELS)
    v[C["crank_angle_deg"]] = th1 * DEG
    v[C["deflection_deg"]] = -(q[1] - th3_ret) * DEG
    v[C["flap_omega"]] = -qd[1] * DEG
    v[C["flap_alpha"]] = -x[X["alpha3"]] * DEG
    for h in ti.static(range(3)):  # hinges B, C, D: the force the flap exerts on its neighbour
        fx = -x[X["F23x"] + 2 * h]
        fy = -x[X["F23x"] + 2 * h + 1]
        v[C["hinge_B_force"] + h] = ti.sqrt(fx * fx + fy * fy)
        v[C["hinge_B_angle_deg"] + h] = ti.atan2(fy, fx) * DEG
    v[C["track_force"]] = x[X["FN"]]
    v[C["drive_torque"]] = x[X["M"]]
    v[C["loop_residual"]] = residual
    return v


@ti.func
def all_finite(v):
    good = 1
    for j in ti.static(range(v.n)):
        if not (ti.abs(v[j]) <= FINITE_MAX):
            good = 0
    return good


@ti.dataclass
class Running:
    """One sample's running values along the stroke."""
    seizure: ti.f64    # largest M so far at the window's grid instants and edges, N m
    in_window: ti.i32  # 1 once any instant of the window was evaluated
    takeoff: ti.f64    # deflection at the take-off crank angle, deg
    peak_B: ti.f64     # largest |F| at hinge B, N
    peak_C: ti.f64
    peak_D: ti.f64
    peak_FN: ti.f64    # largest |FN|, N
    peak_omega: ti.f64  # largest |flap omega|, deg/s
    peak_alpha: ti.f64  # largest |flap alpha|, deg/s^2
    max_res: ti.f64    # largest loop residual, m
    work: ti.types.vector(N_HINGES + 1, ti.f64)   # Archard wear work: per hinge (N rad), then the track (J)
    push: ti.types.matrix(N_HINGES, 2, ti.f64)    # per hinge the integral of |omega_rel| F (N rad), a vector


@ti.func
def start(p, st):
    """Assembly at the retracted crank angle (its th3 is the deflection datum) and at the stroke's start (the same
    angle for extension; for retraction the full angle, by continuation from the branch seed, which lies
    between the two), and the (zero) initial rates: (q, qd, th3_ret, code)."""
    q, assembled = assemble(p, st)
    th3_ret = q[1]
    th0, _stroke = stroke_start(st)
    q_from, th_from = q, st[SET["th1_retracted"]]
    if st[SET["stroke_direction"]] < 0.0:
        q_from, th_from = branch_seed(st), st[SET["th1_branch"]]
    q, moved = continuation(p, st, q_from, th_from, th0)
    code = OK
    if assembled * moved == 0:
        code = STATUS["failed_to_assemble"]
    qd = solve_velocities(p, th0, 0.0, q)
    return q, qd, th3_ret, code


@ti.func
def evaluation_points(p, st, k: ti.i32, t: ti.f64, h: ti.f64, th1: ti.f64, q, qd, delta: ti.f64, q_prev,
                      delta_prev: ti.f64, th1_prev: ti.f64, th3_ret: ti.f64, code: ti.i32, run: ti.template()):
    """Step k's evaluation points, each solved at its own instant: 0 the grid point (its 28 unknowns are
    returned), 1 and 2 the seizure-window edges crossed since the previous step (M into run.seizure), 3 the
    take-off crank angle once reached (δ into run.takeoff). Returns (x_grid, code)."""
    x_grid = ti.Vector.zero(ti.f64, N_UNKNOWNS)
    for point in range(4):
        need = 0
        target = 0.0
        frac = 0.0
        if point == 0:
            need = 1
        elif k > 0 and point < 3:
            target = st[SET["window_lo"]] if point == 1 else st[SET["window_hi"]]
            if (delta_prev - target) * (delta - target) < 0.0:
                need = 1
                frac = (target - delta_prev) / (delta - delta_prev)
        elif k > 0:
            target = st[SET["th1_takeoff"]]
            if (th1_prev < target and target <= th1) or (th1_prev > target and target >= th1):
                need = 1
                frac = (target - th1_prev) / (th1 - th1_prev)
        if need == 1 and code == OK:
            te, qe, qde = t, q, qd
            if point > 0:
                found = 0
                te, qe, qde, found = locate(p, st, 1 if point == 3 else 0, target, th3_ret, q_prev, t - h + frac * h)
                if found == 0:
                    code = STATUS["failed_to_locate"]
            if point == 3:
                run.takeoff = -(qe[1] - th3_ret) * DEG
            else:
                th1e, w1e, a1e = motion(st, te)
                xe, solved = solve_dynamics(p, st, th1e, w1e, a1e, qe, qde)
                if solved == 0:
                    code = STATUS["singular_system"]
                if point == 0:
                    x_grid = xe
                else:
                    run.seizure = ti.max(run.seizure, drive_sign(st) * xe[X["M"]])
                    run.in_window = 1
    return x_grid, code


@ti.func
def step_channels(p, th1: ti.f64, q, qd, x_grid, th3_ret: ti.f64, code: ti.i32):
    """The step's channel values (zero unless ok) and the code, non_finite if any channel is."""
    v = ti.Vector.zero(ti.f64, N_CHANNELS)
    if code == OK:
        v = channel_values(th1, q, qd, x_grid, th3_ret, max_abs4(loop_residual(p, th1, q)))
        if all_finite(v) == 0:
            code = STATUS["non_finite"]
    return v, code


@ti.func
def record(i: ti.i32, k: ti.i32, v, state, x_grid, n_trace: ti.i32, channels: ti.template(),
           trace_state: ti.template(), trace_x: ti.template()):
    """Write step k's channels, and for the first n_trace samples its state and 28 unknowns."""
    for c in ti.static(range(N_CHANNELS)):
        channels[i, k, c] = v[c]
    if i < n_trace:
        for j in ti.static(range(state.n)):
            trace_state[i, k, j] = state[j]
        for j in ti.static(range(N_UNKNOWNS)):
            trace_x[i, k, j] = x_grid[j]


@ti.func
def accumulate(st, v, x_grid, w1: ti.f64, qd, weight: ti.f64, delta: ti.f64, run: ti.template()):
    """Peaks of the step's channels, M at a grid instant inside the seizure window, and the step's share
    weight (s, the trapezoid rule's) of the wear-work integrals into run."""
    run.peak_B = ti.max(run.peak_B, v[C["hinge_B_force"]])
    run.peak_C = ti.max(run.peak_C, v[C["hinge_C_force"]])
    run.peak_D = ti.max(run.peak_D, v[C["hinge_D_force"]])
    run.peak_FN = ti.max(run.peak_FN, ti.abs(v[C["track_force"]]))
    run.peak_omega = ti.max(run.peak_omega, ti.abs(v[C["flap_omega"]]))
    run.peak_alpha = ti.max(run.peak_alpha, ti.abs(v[C["flap_alpha"]]))
    run.max_res = ti.max(run.max_res, v[C["loop_residual"]])
    if st[SET["window_lo"]] <= delta and delta <= st[SET["window_hi"]]:
        run.seizure = ti.max(run.seizure, drive_sign(st) * x_grid[X["M"]])
        run.in_window = 1
    rates = ti.Vector([w1, qd[0], qd[1], qd[2]])
    for h in ti.static(range(N_HINGES)):
        force = WEAR_FORCE_SIGN[h] * ti.Vector([x_grid[WEAR_FORCE_INDEX[h]], x_grid[WEAR_FORCE_INDEX[h] + 1]])
        rel = ti.abs(rates.dot(ti.Vector(WEAR_RATE_WEIGHTS[h])))
        run.work[h] += weight * force.norm() * rel
        run.push[h, 0] += weight * rel * force[0]
        run.push[h, 1] += weight * rel * force[1]
    run.work[N_HINGES] += weight * ti.abs(x_grid[X["FN"]] * qd[3])


@ti.func
def advance(p, st, t: ti.f64, h: ti.f64, q, qd, x_grid):
    """One step from t to t + h (s): stage 1 takes the accelerations of the 28x28 solve; RK4's stages 2..4 the
    same loop rows solved alone; Taylor-2 stops at stage 1. Then the projection onto the position and velocity
    constraints (if set). Returns (q, qd, ok)."""
    u = track_dir(p)
    k1v = ti.Vector([x_grid[X["alpha2"]], x_grid[X["alpha3"]], x_grid[X["alpha5"]],
                     x_grid[X["xc_dd"]] * u[0] + x_grid[X["yc_dd"]] * u[1]])
    if st[SET["integrator"]] < 0.5:
        dq_sum = qd
        dv_sum = k1v
        kq = qd
        kv = k1v
        for stage in range(3):
            frac = 0.5 if stage < 2 else 1.0
            weight = 2.0 if stage < 2 else 1.0
            vs = qd + frac * h * kv
            kv = kinematic_acceleration(p, st, t + frac * h, q + frac * h * kq, vs)
            kq = vs
            dq_sum = dq_sum + weight * kq
            dv_sum = dv_sum + weight * kv
        q = q + h / 6.0 * dq_sum
        qd = qd + h / 6.0 * dv_sum
    else:
        q = q + h * qd + 0.5 * h * h * k1v
        qd = qd + h * k1v
    ok = 1
    if st[SET["project"]] > 0.5:
        th1n, w1n, _a1n = motion(st, t + h)
        q, ok = solve_positions(p, st, th1n, q)
        qd = solve_velocities(p, th1n, w1n, q)
    return q, qd, ok


@ti.func
def finish(i: ti.i32, n_steps: ti.i32, code: ti.i32, run: ti.template(), last, th3_ret: ti.f64,
           outputs: ti.template(), channels: ti.template(), status: ti.template()):
    """The sample's outputs (layout.SAMPLE_OUTPUTS) and status; NaN outputs and channels unless ok."""
    if code == OK and (run.in_window == 0 or not (ti.abs(run.takeoff) <= FINITE_MAX)):
        code = STATUS["failed_to_locate"]  # the window or the take-off position was never reached
    out = ti.Vector.zero(ti.f64, N_OUTPUTS)
    first = ti.Vector([run.takeoff, run.seizure, run.peak_B, run.peak_C, run.peak_D, run.peak_FN, run.peak_omega,
                       run.peak_alpha, last[C["deflection_deg"]], last[C["flap_omega"]], last[C["flap_alpha"]],
                       run.max_res, th3_ret])
    for j in ti.static(range(first.n)):
        out[j] = first[j]
    for h in ti.static(range(N_HINGES)):
        out[WORK_OUT + h] = run.work[h]
        out[DIRECTION_OUT + h] = ti.atan2(run.push[h, 1], run.push[h, 0]) * DEG
    out[O["track_wear_work"]] = run.work[N_HINGES]
    for j in ti.static(range(N_OUTPUTS)):
        outputs[i, j] = out[j] if code == OK else ti.math.nan
    if code != OK:
        for k in range(n_steps + 1):
            for c in ti.static(range(N_CHANNELS)):
                channels[i, k, c] = ti.math.nan
    status[i] = code


@ti.kernel
def simulate_samples(params: ti.types.ndarray(dtype=ti.f64, ndim=2),
                     settings: ti.types.ndarray(dtype=ti.f64, ndim=1),
                     n_steps: ti.i32,
                     channels: ti.types.ndarray(dtype=ti.f64, ndim=3),
                     outputs: ti.types.ndarray(dtype=ti.f64, ndim=2),
                     status: ti.types.ndarray(dtype=ti.i32, ndim=1),
                     trace_state: ti.types.ndarray(dtype=ti.f64, ndim=3),
                     trace_x: ti.types.ndarray(dtype=ti.f64, ndim=3),
                     n_trace: ti.i32):
    """Simulate every row of params over the stroke of settings (extension or retraction).

    channels (N, n_steps + 1, N_CHANNELS), outputs (N, N_OUTPUTS), status (N,); the first n_trace samples
    also get their kinematic state (layout.STATE_NAMES) and the 28 unknowns per step in trace_state / trace_x.
    Each phase has a single call site (inlining a function twice multiplies the compile time).
    """
    for i in range(params.shape[0]):
        p = ti.Vector([params[i, j] for j in ti.static(range(N_PARAMS))])
        st = ti.Vector([settings[j] for j in ti.static(range(N_SETTINGS))])
        q, qd, th3_ret, code = start(p, st)
        h = st[SET["stroke_time"]] / n_steps
        run = Running(seizure=NO_VALUE, takeoff=ti.math.nan)
        last = ti.Vector.zero(ti.f64, N_CHANNELS)
        q_prev, delta_prev, th1_prev = q, 0.0, st[SET["th1_retracted"]]
        for k in range(n_steps + 1):
            t = k * h
            th1, w1, a1 = motion(st, t)
            delta = -(q[1] - th3_ret)
            x_grid, code = evaluation_points(p, st, k, t, h, th1, q, qd, delta, q_prev, delta_prev, th1_prev,
                                             th3_ret, code, run)
            v, code = step_channels(p, th1, q, qd, x_grid, th3_ret, code)
            if code == OK:
                state = ti.Vector([th1, w1, a1, q[0], q[1], q[2], q[3], qd[0], qd[1], qd[2], qd[3]])
                record(i, k, v, state, x_grid, n_trace, channels, trace_state, trace_x)
                accumulate(st, v, x_grid, w1, qd, h * (0.5 if k == 0 or k == n_steps else 1.0), delta, run)
                last = v
                q_prev, delta_prev, th1_prev = q, delta, th1
                if k < n_steps:
                    projected = 1
                    q, qd, projected = advance(p, st, t, h, q, qd, x_grid)
                    if projected == 0:
                        code = STATUS["failed_to_assemble"]
        finish(i, n_steps, code, run, last, th3_ret, outputs, channels, status)


@ti.kernel
def crank_angles_at_deflections(params: ti.types.ndarray(dtype=ti.f64, ndim=2),
                                settings: ti.types.ndarray(dtype=ti.f64, ndim=1),
                                targets: ti.types.ndarray(dtype=ti.f64, ndim=1),
                                crank: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    """Crank angle (rad) at which the mechanism of params row 0 reaches each target deflection (rad).

    Marches the crank from the retracted angle in assembly increments, then Newton on th1 with
    d(delta)/d(th1) = -d(th3)/d(th1). NaN where the target is not reached within one crank turn.
    """
    for m in range(targets.shape[0]):
        p = ti.Vector([params[0, j] for j in ti.static(range(N_PARAMS))])
        st = ti.Vector([settings[j] for j in ti.static(range(N_SETTINGS))])
        q, ok = assemble(p, st)
        th3_ret = q[1]
        target = targets[m]
        inc = st[SET["assembly_increment"]]
        th1 = st[SET["th1_retracted"]]
        result = ti.math.nan
        found = 0
        for _j in range(ti.cast(TWO_PI / inc, ti.i32)):
            if ok == 1 and found == 0:
                q_next, ok = solve_positions(p, st, th1 + inc, q)
                if -(q_next[1] - th3_ret) >= target:
                    th = th1
                    qq = q
                    for _it in range(ti.cast(st[SET["newton_max_iter"]], ti.i32)):
                        qq, ok = solve_positions(p, st, th, qq)
                        miss = -(qq[1] - th3_ret) - target
                        if ti.abs(miss) <= st[SET["locate_tol"]]:
                            result = th
                            found = 1
                            break
                        th = th + miss / solve_velocities(p, th, 1.0, qq)[1]
                q = q_next
                th1 = th1 + inc
        crank[m] = result
