"""The limit-state kernel: per sample, the take-off deflection and the seizure torque T without time stepping.

Every instant is solved directly (the crank motion is prescribed; one degree of freedom): a position analysis
by Newton from the nominal mechanism's position at the same crank angle (plus the sample's offset from the nominal
at the previous instant solved, zero at the retracted position), the velocity analysis, and for T the
28-unknown solve (kernels/dynamics.py). Numbers and status codes are those of the full-stroke kernel
(kernels/simulate.py), which marches the same instants: δ's datum is the retracted position, the take-off
deflection is δ at th1_takeoff, and T is the largest M at the exact window edges (located as the full kernel
does, from the previous grid point) and at the grid instants t_k = k h with δ inside the window.

Branch safety: a direct solve is accepted only if Newton converged, within branch_bound (max norm over
(th2, th3, th5, s), rad and m) of its seed, with the same sign of det(d loop / dq) as at the seed (another
assembly mode lies across a singular configuration, where the determinant changes sign).
Otherwise the sample falls back to the full kernel's continuation from the last accepted position (the branch
seed for the retracted position), and gets failed_to_assemble only if that fails too.

The grid is scanned from the nominal's last grid instant below the window (k_start) down until the sample's δ
is below the window, then up until it is above it; δ is taken to increase along the extension stroke. A failure
the full kernel meets only at instants the limit states do not need (a grid step after the window that does not
assemble, seen in grossly distorted mechanisms) is not seen here: such a sample is ok here, not there.
"""
import math

import taichi as ti

from flaptaichi.model.layout import N_PARAMS, N_SETTINGS, SET, STATUS

from .dynamics import drive_torque, force_line
from .kinematics import assemble, branch_seed, continuation, locate, motion, solve_positions, solve_velocities
from .mechanism import loop_jacobian, max_abs4

DEG = 180.0 / math.pi  # degrees per radian
FINITE_MAX = 1e300     # |x| above this (or NaN) counts as non-finite
NO_VALUE = -1e308      # start of a running maximum
OK = STATUS["ok"]
RETRACTED, TAKEOFF, SCAN_DOWN, SCAN_UP, DONE = 0, 1, 2, 3, 4   # the phases of one sample

ND1 = ti.types.ndarray(dtype=ti.f64, ndim=1)
ND2 = ti.types.ndarray(dtype=ti.f64, ndim=2)


@ti.func
def seed_row(seeds: ti.template(), k: ti.i32):
    return ti.Vector([seeds[k, 0], seeds[k, 1], seeds[k, 2], seeds[k, 3]])


@ti.func
def on_branch(p, st, th1: ti.f64, seed, anchor, anchor_th: ti.f64, bound: ti.f64):
    """Position q at crank angle th1 (rad) on the assembly branch: the direct solve from seed if it passes the
    branch check (module docstring), else continuation from anchor (a position on the branch at anchor_th)."""
    q, ok = solve_positions(p, st, th1, seed)
    if ok == 1:
        same_mode = loop_jacobian(p, q).determinant() * loop_jacobian(p, seed).determinant() > 0.0
        if not (same_mode and max_abs4(q - seed) <= bound):
            ok = 0
    if ok == 0:
        q, ok = continuation(p, st, anchor, anchor_th, th1)
    return q, ok


@ti.func
def window_instant(p, st, mus: ti.template(), i: ti.i32, t: ti.f64, h: ti.f64, q, delta: ti.f64, q_prev,
                   delta_prev: ti.f64, th3_ret: ti.f64, torque: ti.template(), status: ti.template()):
    """Grid instant t (s) of the window scan: M at t if δ (rad) is inside the window, and at each window edge
    crossed since the previous grid point; T(mu) = max M for every mu of row i. Returns (code, evaluated)."""
    code = OK
    evaluated = 0
    lo, hi = st[SET["window_lo"]], st[SET["window_hi"]]
    for point in range(3):  # 0: grid instant, 1: lower window edge, 2: upper window edge
        need = 0
        target = lo if point == 1 else hi
        if point == 0:
            need = 1 if lo <= delta and delta <= hi else 0
        elif (delta_prev - target) * (delta - target) < 0.0:
            need = 1
        if need == 1 and code == OK:
            te, qe = t, q
            qde = ti.Vector.zero(ti.f64, 4)
            if point == 0:
                th1, w1, _a1 = motion(st, t)
                qde = solve_velocities(p, th1, w1, q)
            else:
                frac = (target - delta_prev) / (delta - delta_prev)
                found = 0
                te, qe, qde, found = locate(p, st, 0, target, th3_ret, q_prev, t - h + frac * h)
                if found == 0:
                    code = STATUS["failed_to_locate"]
            th1e, w1e, a1e = motion(st, te)
            line, solved = force_line(p, st, th1e, w1e, a1e, qe, qde)
            if solved == 0:
                code = STATUS["singular_system"]
            evaluated = 1
            for m in range(mus.shape[1]):
                torque_m, ok_m = drive_torque(line, mus[i, m], st[SET["pivot_tol"]])
                torque[i, m] = ti.max(torque[i, m], torque_m)
                if ok_m == 0:
                    status[i, m] = STATUS["singular_system"]
    return code, evaluated


@ti.func
def finish(i: ti.i32, code: ti.i32, need_takeoff: ti.i32, need_seizure: ti.i32, in_window: ti.i32,
           takeoff_rad: ti.f64, takeoff: ti.template(), torque: ti.template(), status: ti.template()):
    """Final status per mu (the full kernel's codes) and the outputs: NaN where not asked for or not ok."""
    if code == OK and need_seizure == 1 and in_window == 0:
        code = STATUS["failed_to_locate"]  # the window was never reached
    if code == OK and need_takeoff == 1 and not (ti.abs(takeoff_rad) <= FINITE_MAX):
        code = STATUS["non_finite"]
    all_ok = 1
    for m in range(torque.shape[1]):
        final = code if code != OK else status[i, m]
        if final == OK and need_seizure == 1 and not (ti.abs(torque[i, m]) <= FINITE_MAX):
            final = STATUS["non_finite"]
        status[i, m] = final
        if final != OK:
            all_ok = 0
        torque[i, m] = torque[i, m] if final == OK and need_seizure == 1 else ti.math.nan
    takeoff[i] = takeoff_rad * DEG if all_ok == 1 and need_takeoff == 1 else ti.math.nan


@ti.kernel
def limit_state_samples(params: ND2, settings: ND1, n_steps: ti.i32, seeds: ND2, k_start: ti.i32,
                        branch_bound: ti.f64, need_takeoff: ti.i32, need_seizure: ti.i32, mus: ND2,
                        takeoff: ND1, torque: ND2, status: ti.types.ndarray(dtype=ti.i32, ndim=2)):
    """Limit-state outputs of every row of params: takeoff (N,) deg, torque (N, n_mu) N m for each friction
    coefficient mus[i, m] (the params column mu is not read), status (N, n_mu).

    seeds (n_steps + 2, 4): the nominal mechanism's q at the grid instants 0..n_steps and at th1_takeoff (last
    row), from branch_positions; k_start: the nominal's last grid index with δ below the window.
    """
    for i in range(params.shape[0]):
        p = ti.Vector([params[i, j] for j in ti.static(range(N_PARAMS))])
        st = ti.Vector([settings[j] for j in ti.static(range(N_SETTINGS))])
        for m in range(mus.shape[1]):
            torque[i, m] = NO_VALUE
            status[i, m] = OK
        h = st[SET["stroke_time"]] / n_steps
        code = OK
        phase = RETRACTED
        anchor, anchor_th = branch_seed(st), st[SET["th1_branch"]]
        offset = ti.Vector.zero(ti.f64, 4)  # sample minus nominal at the last anchor: added to the next seed
        th3_ret = 0.0
        takeoff_rad = ti.math.nan
        in_window = 0
        k = k_start
        q_prev = anchor
        delta_prev = 0.0
        while phase != DONE:
            th1 = st[SET["th1_retracted"]]
            row = 0
            if phase == TAKEOFF:
                th1 = st[SET["th1_takeoff"]]
                row = n_steps + 1
            elif phase != RETRACTED:
                th1, _w1, _a1 = motion(st, k * h)
                row = k
            nominal = seed_row(seeds, row)
            q, ok = on_branch(p, st, th1, nominal + offset, anchor, anchor_th, branch_bound)
            if ok == 0:
                code = STATUS["failed_to_assemble"]
                phase = DONE
            else:
                if phase != TAKEOFF:  # the take-off position is no anchor: T must not depend on the limit asked
                    anchor, anchor_th = q, th1
                    offset = q - nominal
                delta = -(q[1] - th3_ret)
                if phase == RETRACTED:
                    th3_ret = q[1]
                    phase = TAKEOFF if need_takeoff == 1 else (SCAN_DOWN if need_seizure == 1 else DONE)
                elif phase == TAKEOFF:
                    takeoff_rad = delta
                    phase = SCAN_DOWN if need_seizure == 1 else DONE
                elif phase == SCAN_DOWN and delta >= st[SET["window_lo"]] and k > 0:
                    k -= 1
                else:
                    if phase == SCAN_UP:
                        code, evaluated = window_instant(p, st, mus, i, k * h, h, q, delta, q_prev, delta_prev,
                                                         th3_ret, torque, status)
                        in_window = ti.max(in_window, evaluated)
                    phase = SCAN_UP
                    q_prev, delta_prev = q, delta
                    k += 1
                    if code != OK or delta > st[SET["window_hi"]] or k > n_steps:
                        phase = DONE
        finish(i, code, need_takeoff, need_seizure, in_window, takeoff_rad, takeoff, torque, status)


@ti.kernel
def branch_positions(params: ND2, settings: ND1, n_steps: ti.i32, positions: ND2):
    """q of the mechanism in params row 0 at the grid instants 0..n_steps (rows) and at th1_takeoff (last row),
    by the full kernel's continuation from the branch seed; NaN rows where it fails."""
    for _once in range(1):
        p = ti.Vector([params[0, j] for j in ti.static(range(N_PARAMS))])
        st = ti.Vector([settings[j] for j in ti.static(range(N_SETTINGS))])
        h = st[SET["stroke_time"]] / n_steps
        q_ret, ok = assemble(p, st)
        q, th = q_ret, st[SET["th1_retracted"]]
        for k in range(n_steps + 2):
            th1, _w1, _a1 = motion(st, k * h)
            start, th_start = q, th
            if k == n_steps + 1:
                th1 = st[SET["th1_takeoff"]]
                start, th_start = q_ret, st[SET["th1_retracted"]]
            if ok == 1:
                q, ok = continuation(p, st, start, th_start, th1)
                th = th1
            for j in ti.static(range(4)):
                positions[k, j] = q[j] if ok == 1 else ti.math.nan
