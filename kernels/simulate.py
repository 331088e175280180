"""The per-sample time loop: assembly, the 28x28 solve per step, integration (Taylor or RK4) with projection.

One kernel thread runs one sample from assembly to its last step; only the loop over samples is parallel.
All physics and run settings arrive as argument arrays (flaptaichi.layout), so nothing recompiles between runs.
"""
import math

import taichi as ti

from flaptaichi.model.layout import N_CHANNELS, N_OUTPUTS, N_PARAMS, N_SETTINGS, N_UNKNOWNS, SET, STATUS, C, X

from .dynamics import solve_dynamics
from .kinematics import TWO_PI, assemble, kinematic_acceleration, locate, motion, solve_positions, solve_velocities
from .mechanism import loop_residual, max_abs4, track_dir

DEG = 180.0 / math.pi  # degrees per radian
FINITE_MAX = 1e300     # |x| above this (or NaN, for which the comparison is false) counts as non-finite
NO_VALUE = -1e308      # start of a running maximum
OK = STATUS["ok"]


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
    """Simulate every row of params over the extension stroke.

    channels (N, n_steps + 1, N_CHANNELS), outputs (N, N_OUTPUTS), status (N,); the first n_trace samples
    also get their kinematic state (layout.STATE_NAMES) and the 28 unknowns per step in trace_state / trace_x.
    Each expensive function has a single call site (inlining them twice multiplies the compile time): every step
    visits up to four evaluation points, the grid point, the two seizure-window edges and the take-off position.
    """
    for i in range(params.shape[0]):
        p = ti.Vector([params[i, j] for j in ti.static(range(N_PARAMS))])
        st = ti.Vector([settings[j] for j in ti.static(range(N_SETTINGS))])
        q, assembled = assemble(p, st)
        code = OK
        if assembled == 0:
            code = STATUS["failed_to_assemble"]
        th3_ret = q[1]
        qd = solve_velocities(p, st[SET["th1_retracted"]], 0.0, q)
        u = track_dir(p)
        h = st[SET["stroke_time"]] / n_steps
        seizure = NO_VALUE
        in_window = 0
        takeoff = ti.math.nan
        peak = ti.Vector.zero(ti.f64, 6)  # |F| at B, C, D, |FN|, |flap omega|, |flap alpha|
        max_res = 0.0
        last = ti.Vector.zero(ti.f64, N_CHANNELS)
        x_grid = ti.Vector.zero(ti.f64, N_UNKNOWNS)
        q_prev = q
        delta_prev = 0.0
        th1_prev = st[SET["th1_retracted"]]
        for k in range(n_steps + 1):
            t = k * h
            th1, w1, a1 = motion(st, t)
            delta = -(q[1] - th3_ret)
            for point in range(4):  # 0: grid point, 1: lower window edge, 2: upper window edge, 3: take-off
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
                    if th1_prev < target and target <= th1:
                        need = 1
                        frac = (target - th1_prev) / (th1 - th1_prev)
                if need == 1 and code == OK:
                    te, qe, qde = t, q, qd
                    if point > 0:
                        found = 0
                        te, qe, qde, found = locate(p, st, 1 if point == 3 else 0, target, th3_ret, q_prev,
                                                    t - h + frac * h)
                        if found == 0:
                            code = STATUS["failed_to_locate"]
                    if point == 3:
                        takeoff = -(qe[1] - th3_ret) * DEG
                    else:
                        th1e, w1e, a1e = motion(st, te)
                        xe, solved = solve_dynamics(p, st, th1e, w1e, a1e, qe, qde)
                        if solved == 0:
                            code = STATUS["singular_system"]
                        if point == 0:
                            x_grid = xe
                        else:
                            seizure = ti.max(seizure, xe[X["M"]])
                            in_window = 1
            residual = 0.0
            v = ti.Vector.zero(ti.f64, N_CHANNELS)
            if code == OK:
                residual = max_abs4(loop_residual(p, th1, q))
                v = channel_values(th1, q, qd, x_grid, th3_ret, residual)
                if all_finite(v) == 0:
                    code = STATUS["non_finite"]
            if code == OK:
                for c in ti.static(range(N_CHANNELS)):
                    channels[i, k, c] = v[c]
                if i < n_trace:
                    state = ti.Vector([th1, w1, a1, q[0], q[1], q[2], q[3], qd[0], qd[1], qd[2], qd[3]])
                    for j in ti.static(range(state.n)):
                        trace_state[i, k, j] = state[j]
                    for j in ti.static(range(N_UNKNOWNS)):
                        trace_x[i, k, j] = x_grid[j]
                for j in ti.static(range(3)):
                    peak[j] = ti.max(peak[j], v[C["hinge_B_force"] + j])
                peak[3] = ti.max(peak[3], ti.abs(v[C["track_force"]]))
                peak[4] = ti.max(peak[4], ti.abs(v[C["flap_omega"]]))
                peak[5] = ti.max(peak[5], ti.abs(v[C["flap_alpha"]]))
                max_res = ti.max(max_res, residual)
                if st[SET["window_lo"]] <= delta and delta <= st[SET["window_hi"]]:
                    seizure = ti.max(seizure, x_grid[X["M"]])
                    in_window = 1
                last = v
                q_prev = q
                delta_prev = delta
                th1_prev = th1
                if k < n_steps:
                    # Stage 1 takes the accelerations of the 28x28 solve; RK4's stages 2..4 the same loop rows
                    # solved alone; Taylor-2 stops at stage 1.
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
                    if st[SET["project"]] > 0.5:
                        th1n, w1n, _a1n = motion(st, t + h)
                        q, projected = solve_positions(p, st, th1n, q)
                        qd = solve_velocities(p, th1n, w1n, q)
                        if projected == 0:
                            code = STATUS["failed_to_assemble"]
        if code == OK and (in_window == 0 or not (ti.abs(takeoff) <= FINITE_MAX)):
            code = STATUS["failed_to_locate"]  # the window or the take-off position was never reached
        out = ti.Vector([takeoff, seizure, peak[0], peak[1], peak[2], peak[3], peak[4], peak[5],
                         last[C["deflection_deg"]],
                         last[C["flap_omega"]], last[C["flap_alpha"]], max_res, th3_ret])
        for j in ti.static(range(N_OUTPUTS)):
            outputs[i, j] = out[j] if code == OK else ti.math.nan
        if code != OK:
            for k in range(n_steps + 1):
                for c in ti.static(range(N_CHANNELS)):
                    channels[i, k, c] = ti.math.nan
        status[i] = code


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
