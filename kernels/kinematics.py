"""Position, velocity and acceleration analysis of the one-degree-of-freedom mechanism, as Taichi functions.

The crank follows the prescribed cycloidal law; everything else follows from the four loop equations.
`p` is a sample's parameter row (layout.P), `st` the run settings (layout.SET); angles in rad, times in s.
"""
import math

import taichi as ti

from flaptaichi.model.layout import SET

from .mechanism import acceleration_rhs, loop_jacobian, loop_residual, max_abs4, solve_loop_system, velocity_rhs

TWO_PI = 2.0 * math.pi


@ti.func
def motion(st, t: ti.f64):
    """Cycloidal crank law: angle (rad), rate (rad/s), acceleration (rad/s^2) at time t (s)."""
    period = st[SET["stroke_time"]]
    stroke = st[SET["th1_stroke"]]
    tau = t / period
    th1 = st[SET["th1_retracted"]] + stroke * (tau - ti.sin(TWO_PI * tau) / TWO_PI)
    w1 = stroke / period * (1.0 - ti.cos(TWO_PI * tau))
    a1 = stroke / (period * period) * TWO_PI * ti.sin(TWO_PI * tau)
    return th1, w1, a1


@ti.func
def solve_positions(p, st, th1: ti.f64, q0):
    """Newton on the four loop equations from q0; returns (q, converged)."""
    q = q0
    ok = 0
    max_iter = ti.cast(st[SET["newton_max_iter"]], ti.i32)
    for it in range(max_iter + 1):
        r = loop_residual(p, th1, q)
        if max_abs4(r) <= st[SET["newton_tol"]]:
            ok = 1
            break
        if it < max_iter:
            J = loop_jacobian(p, q)
            dq = -r
            solve_loop_system(J, dq, 0.0)
            q = q + dq
    return q, ok


@ti.func
def solve_velocities(p, th1: ti.f64, w1: ti.f64, q):
    """Exact velocity analysis: J qd = -(d loop / d th1) w1."""
    J = loop_jacobian(p, q)
    qd = velocity_rhs(p, th1, w1)
    solve_loop_system(J, qd, 0.0)
    return qd


@ti.func
def kinematic_acceleration(p, st, t: ti.f64, q, qd):
    """qdd from the loop acceleration rows alone (the same rows as in the 28x28 system)."""
    th1, w1, a1 = motion(st, t)
    J = loop_jacobian(p, q)
    qdd = acceleration_rhs(p, th1, w1, a1, q, qd)
    solve_loop_system(J, qdd, 0.0)
    return qdd


@ti.func
def continuation(p, st, q_from, th_from: ti.f64, th_to: ti.f64):
    """Newton at th_from from q_from, then crank steps of at most the assembly increment to th_to; (q, ok)."""
    q = q_from
    n_inc = ti.max(1, ti.cast(ti.ceil(ti.abs(th_to - th_from) / st[SET["assembly_increment"]]), ti.i32))
    ok = 1
    for j in range(n_inc + 1):  # j = 0 solves at th_from itself
        if ok == 1:
            q, ok = solve_positions(p, st, th_from + (th_to - th_from) * j / n_inc, q)
    return q, ok


@ti.func
def branch_seed(st):
    """The configured assembly-branch seed q = (th2, th3, th5, s) at the crank angle SET["th1_branch"]."""
    return ti.Vector([st[SET["th2_branch"]], st[SET["th3_branch"]], st[SET["th5_branch"]], st[SET["s_branch"]]])


@ti.func
def assemble(p, st):
    """Newton at the branch seed, then continuation to the retracted crank angle; returns (q, ok)."""
    return continuation(p, st, branch_seed(st), st[SET["th1_branch"]], st[SET["th1_retracted"]])


@ti.func
def locate(p, st, on_crank: ti.i32, target: ti.f64, th3_ret: ti.f64, q0, guess: ti.f64):
    """Time where the deflection (on_crank = 0) or the crank angle (on_crank = 1) equals target (rad): Newton
    on t from guess, kept within the stroke, with d(delta)/dt = -w3 or d(th1)/dt = w1. Returns (t, q, qd, ok)."""
    t = guess
    q = q0
    qd = ti.Vector.zero(ti.f64, 4)
    ok = 0
    for _it in range(ti.cast(st[SET["newton_max_iter"]], ti.i32)):
        th1, w1, _a1 = motion(st, t)
        q, solved = solve_positions(p, st, th1, q)
        qd = solve_velocities(p, th1, w1, q)
        miss = th1 - target
        slope = w1
        if on_crank == 0:
            miss = -(q[1] - th3_ret) - target
            slope = -qd[1]
        if solved == 0:
            break
        if ti.abs(miss) <= st[SET["locate_tol"]]:
            ok = 1
            break
        t = ti.min(ti.max(t - miss / slope, 0.0), st[SET["stroke_time"]])
    return t, q, qd, ok
