"""The 28 unknowns (forces, drive torque M, accelerations) at one kinematic state, as Taichi functions.

solve_dynamics is the full-stroke kernel's solve. The friction enters the system only as FN times
(-sigma mu sgn(FN) u) in the two carriage rows, a rank-one term: force_line solves the system once without
friction (x0) and once for that column (z), after which x(mu) = x0 - mu sgn(FN) FN z for any mu, with
FN = x0_FN / (1 + mu sgn(FN) z_FN) (Sherman-Morrison). That is how one kinematic state serves a friction sweep.
"""
import taichi as ti

from flaptaichi.model.layout import N_UNKNOWNS, SET, P, X

from .linalg import solve_block_lower, solve_dense
from .mechanism import BLOCKS, CP, RP, build_system, slip_sign, track_dir

FORCE_START = BLOCKS[-1][0]          # first elimination row/column of the force block
N_FORCE = N_UNKNOWNS - FORCE_START   # its size (14)


@ti.func
def solve_dynamics(p, st, th1: ti.f64, w1: ti.f64, a1: ti.f64, q, qd):
    """The 28 unknowns at one state; FN > 0 assumed first, re-solved with sgn(FN) = -1 if FN < 0."""
    A = ti.Matrix.zero(ti.f64, N_UNKNOWNS, N_UNKNOWNS)
    x = ti.Vector.zero(ti.f64, N_UNKNOWNS)
    y = ti.Vector.zero(ti.f64, N_UNKNOWNS)
    ok = 1
    sgn = 1.0
    for _attempt in range(2):
        build_system(A, y, p, th1, w1, a1, q, qd, sgn, st[SET["velocity_deadband"]])
        ok = solve_block_lower(A, y, BLOCKS, st[SET["pivot_tol"]])
        for j in ti.static(range(N_UNKNOWNS)):
            x[j] = y[CP[j]]
        if x[X["FN"]] >= 0.0 or sgn < 0.0:
            break
        sgn = -1.0
    return x, ok


@ti.func
def force_line(p, st, th1: ti.f64, w1: ti.f64, a1: ti.f64, q, qd):
    """(FN, M) without friction, their change per unit of mu sgn(FN) before the FN scaling (z_FN, z_M), ok.

    The drive torque at friction mu is then drive_torque(...) below: no further elimination per mu value.
    """
    frictionless = p
    frictionless[P["mu"]] = 0.0
    A = ti.Matrix.zero(ti.f64, N_UNKNOWNS, N_UNKNOWNS)
    y = ti.Vector.zero(ti.f64, N_UNKNOWNS)
    build_system(A, y, frictionless, th1, w1, a1, q, qd, 1.0, st[SET["velocity_deadband"]])
    F = ti.Matrix.zero(ti.f64, N_FORCE, N_FORCE)
    for r in range(N_FORCE):
        for c in range(N_FORCE):
            F[r, c] = A[FORCE_START + r, FORCE_START + c]
    z = ti.Vector.zero(ti.f64, N_FORCE)
    slip = slip_sign(qd[3], st[SET["velocity_deadband"]]) * track_dir(p)
    z[RP[9] - FORCE_START] = -slip[0]   # carriage rows: the friction direction -sigma u per unit mu sgn(FN) FN
    z[RP[10] - FORCE_START] = -slip[1]
    ok = solve_block_lower(A, y, BLOCKS, st[SET["pivot_tol"]]) * solve_dense(F, z, st[SET["pivot_tol"]])
    line = ti.Vector([y[CP[X["FN"]]], y[CP[X["M"]]], z[CP[X["FN"]] - FORCE_START], z[CP[X["M"]] - FORCE_START]])
    return line, ok


@ti.func
def drive_torque(line, mu: ti.f64, pivot_tol: ti.f64):
    """M (N m) at friction mu from force_line's (FN0, M0, zFN, zM): FN > 0 assumed, re-solved with sgn(FN) = -1
    if FN < 0 (as solve_dynamics). Returns (M, ok); ok = 0 where the system at this mu is singular."""
    ok = 1
    torque = 0.0
    sgn = 1.0
    for _attempt in range(2):
        scale = 1.0 + mu * sgn * line[2]
        if ti.abs(scale) <= pivot_tol:
            ok = 0
        fn = line[0] / scale
        torque = line[1] - mu * sgn * line[3] * fn
        if fn >= 0.0 or sgn < 0.0:
            break
        sgn = -1.0
    return torque, ok
