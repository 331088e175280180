"""The 28 unknowns (forces, drive torque M, accelerations) at one kinematic state, as Taichi functions.

The 28 rows of docs/model.md ("Dynamic system") are block lower triangular: the six kinematic rows give the
accelerations (the 4x4 loop Jacobian system J qdd = rhs with alpha4 = alpha3 and (xc'', yc'') = s'' u,
mechanism.solve_loop_system), the eight centroid rows give the centroid accelerations explicitly, and the fourteen
force rows are then solved by substitution with unit pivots (link 2's and link 5's force rows give F12 and F05, the
carriage's F34, the crank's F01 and M) around a 5x5 core in (F23, F35, FN): link 2's and link 5's moment rows and
the flap's three rows (partial pivoting). A pivot below pivot_tol flags the state singular. Equal to
numpy.linalg.solve of the 28x28 system to round-off (measured 2.6e-10 relative at worst over 1e5 random states,
bench/limit_states.py; tests/test_dynamics_solve.py asserts 1e-9).

The friction enters only as FN times (-sigma mu sgn(FN) u) in the carriage rows, a rank-one term of the core:
force_line solves it once without friction and once for that column, after which any mu costs a few flops
(Sherman-Morrison): FN = FN0 / (1 + mu sgn(FN) zFN), M = M0 - mu sgn(FN) FN zM. That is how one kinematic
state serves a whole friction sweep.
"""
import taichi as ti

from flaptaichi.model.layout import N_UNKNOWNS, SET, P, X

from .linalg import solve_dense
from .mechanism import acceleration_rhs, cross, e, en, loop_jacobian, slip_sign, solve_loop_system, track_dir

CORE = ("F23x", "F23y", "F35x", "F35y", "FN")  # unknowns of the 5x5 force core, in its column order
FN_CORE = CORE.index("FN")


@ti.func
def accelerations(p, th1: ti.f64, w1: ti.f64, a1: ti.f64, q, qd, pivot_tol: ti.f64):
    """Kinematic rows: qdd = (alpha2, alpha3, alpha5, s''), then the centroid accelerations a1, a2, a3 (of K),
    a5 and the carriage's (xc'', yc'') (m/s^2). Returns (qdd, acc, ok), acc = 5 stacked 2-vectors as a 5x2
    matrix in the order a1, a2, a3, a5, carriage."""
    J = loop_jacobian(p, q)
    qdd = acceleration_rhs(p, th1, w1, a1, q, qd)
    ok = solve_loop_system(J, qdd, pivot_tol)
    th4 = q[1] + p[P["theta_c"]]
    phi = p[P["theta_k"]] + th4 - ti.math.pi
    crank = a1 * en(th1) - w1 * w1 * e(th1)
    carriage = qdd[3] * track_dir(p)
    a_crank = p[P["rc1"]] * crank
    a_link2 = p[P["l1"]] * crank + p[P["rc2"]] * (qdd[0] * en(q[0]) - qd[0] * qd[0] * e(q[0]))
    a_flap = carriage + p[P["rc3"]] * (qdd[1] * en(phi) - qd[1] * qd[1] * e(phi))
    a_link5 = p[P["rc5"]] * (qdd[2] * en(q[2]) - qd[2] * qd[2] * e(q[2]))
    acc = ti.Matrix([[a_crank[0], a_crank[1]], [a_link2[0], a_link2[1]], [a_flap[0], a_flap[1]],
                     [a_link5[0], a_link5[1]], [carriage[0], carriage[1]]])
    return qdd, acc, ok


@ti.func
def force_core(p, th1: ti.f64, q, qdd, acc, dirn):
    """The 5x5 core in (F23, F35, FN) (CORE) with the carriage's FN direction dirn: link 2's and link 5's moment
    rows after F12 = F23 + m2 (a2 + g), F05 = F35 + m5 (a5 + g); the flap's force and moment rows after
    F34 = FN dirn - m4 ((xc'', yc'') + g). Returns (A, b)."""
    gv = ti.Vector([0.0, p[P["g"]]])
    th4 = q[1] + p[P["theta_c"]]
    phi = p[P["theta_k"]] + th4 - ti.math.pi
    ek = e(phi)
    l2e, l5e = p[P["l2"]] * e(q[0]), p[P["l5"]] * e(q[2])
    r_bk = -p[P["l3"]] * e(q[1]) - p[P["rc3"]] * ek  # B, C, D relative to K
    r_ck = -p[P["rc3"]] * ek
    r_dk = -p[P["l4"]] * e(th4) - p[P["rc3"]] * ek
    load_c = p[P["m4"]] * (ti.Vector([acc[4, 0], acc[4, 1]]) + gv)  # what the carriage's inertia and weight take
    a3 = ti.Vector([acc[2, 0], acc[2, 1]])
    flap_force = p[P["m3"]] * (a3 + gv) - p[P["F"]] * ek + load_c
    A = ti.Matrix([
        [l2e[1], -l2e[0], 0.0, 0.0, 0.0],
        [0.0, 0.0, l5e[1], -l5e[0], 0.0],
        [1.0, 0.0, 1.0, 0.0, dirn[0]],
        [0.0, 1.0, 0.0, 1.0, dirn[1]],
        [-r_bk[1], r_bk[0], -r_dk[1], r_dk[0], cross(r_ck, dirn)],
    ])
    b = ti.Vector([
        p[P["I2"]] * qdd[0] - p[P["m2"]] * cross(-p[P["rc2"]] * e(q[0]), ti.Vector([acc[1, 0], acc[1, 1]]) + gv),
        p[P["I5"]] * qdd[2] - p[P["m5"]] * cross(-p[P["rc5"]] * e(q[2]), ti.Vector([acc[3, 0], acc[3, 1]]) + gv),
        flap_force[0],
        flap_force[1],
        p[P["I3"]] * qdd[1] + cross(r_ck, load_c),
    ])
    return A, b


@ti.func
def carriage_direction(p, qd, sgn_fn: ti.f64, mu: ti.f64, deadband: ti.f64):
    """FN's direction in the carriage rows: n - sigma mu sgn(FN) u (friction opposes the carriage velocity)."""
    alpha = p[P["alpha"]]
    return ti.Vector([ti.sin(alpha), ti.cos(alpha)]) - slip_sign(qd[3], deadband) * mu * sgn_fn * track_dir(p)


@ti.func
def unknowns(p, th1: ti.f64, a1: ti.f64, qdd, acc, core, dirn):
    """All 28 unknowns (layout.UNKNOWNS order) from the accelerations and the core solution, by the remaining
    rows: F12, F05, F34 from the link and carriage force rows, F01 and M from the crank's rows."""
    gv = ti.Vector([0.0, p[P["g"]]])
    f23 = ti.Vector([core[0], core[1]])
    f35 = ti.Vector([core[2], core[3]])
    f12 = f23 + p[P["m2"]] * (ti.Vector([acc[1, 0], acc[1, 1]]) + gv)
    f05 = f35 + p[P["m5"]] * (ti.Vector([acc[3, 0], acc[3, 1]]) + gv)
    f34 = core[FN_CORE] * dirn - p[P["m4"]] * (ti.Vector([acc[4, 0], acc[4, 1]]) + gv)
    f01 = f12 + p[P["m1"]] * (ti.Vector([acc[0, 0], acc[0, 1]]) + gv)
    e1 = e(th1)
    torque = (p[P["I1"]] * a1 - cross(-p[P["rc1"]] * e1, f01)
              + cross((p[P["l1"]] - p[P["rc1"]]) * e1, f12))
    x = ti.Vector.zero(ti.f64, N_UNKNOWNS)
    for k in ti.static(range(2)):
        x[X["F01x"] + k] = f01[k]
        x[X["F12x"] + k] = f12[k]
        x[X["F23x"] + k] = f23[k]
        x[X["F34x"] + k] = f34[k]
        x[X["F35x"] + k] = f35[k]
        x[X["F05x"] + k] = f05[k]
        for b in ti.static(range(5)):  # a1, a2, a3, a5, then the carriage's (xc'', yc'')
            x[(X["a1x"], X["a2x"], X["a3x"], X["a5x"], X["xc_dd"])[b] + k] = acc[b, k]
    x[X["FN"]] = core[FN_CORE]
    x[X["M"]] = torque
    x[X["alpha2"]] = qdd[0]
    x[X["alpha3"]] = qdd[1]
    x[X["alpha4"]] = qdd[1]
    x[X["alpha5"]] = qdd[2]
    return x


@ti.func
def solve_dynamics(p, st, th1: ti.f64, w1: ti.f64, a1: ti.f64, q, qd):
    """The 28 unknowns at one state; FN > 0 assumed first, re-solved with sgn(FN) = -1 if FN < 0."""
    pivot_tol = st[SET["pivot_tol"]]
    qdd, acc, kinematic_ok = accelerations(p, th1, w1, a1, q, qd, pivot_tol)
    core = ti.Vector.zero(ti.f64, 5)
    dirn = ti.Vector.zero(ti.f64, 2)
    ok = 1
    sgn = 1.0
    for _attempt in range(2):
        dirn = carriage_direction(p, qd, sgn, p[P["mu"]], st[SET["velocity_deadband"]])
        A, core = force_core(p, th1, q, qdd, acc, dirn)
        ok = kinematic_ok * solve_dense(A, core, pivot_tol)
        if core[FN_CORE] >= 0.0 or sgn < 0.0:
            break
        sgn = -1.0
    return unknowns(p, th1, a1, qdd, acc, core, dirn), ok


@ti.func
def force_line(p, st, th1: ti.f64, w1: ti.f64, a1: ti.f64, q, qd):
    """(FN0, M0, zFN, zM) and ok: FN and M without friction, and their change per unit of mu sgn(FN) before the
    FN scaling, for drive_torque below (no further solve per mu value)."""
    pivot_tol = st[SET["pivot_tol"]]
    qdd, acc, ok = accelerations(p, th1, w1, a1, q, qd, pivot_tol)
    dirn = carriage_direction(p, qd, 1.0, 0.0, st[SET["velocity_deadband"]])
    A, x0 = force_core(p, th1, q, qdd, acc, dirn)
    slope = carriage_direction(p, qd, 1.0, 1.0, st[SET["velocity_deadband"]]) - dirn  # -sigma u per unit mu
    th4 = q[1] + p[P["theta_c"]]
    r_ck = -p[P["rc3"]] * e(p[P["theta_k"]] + th4 - ti.math.pi)
    z = ti.Vector([0.0, 0.0, slope[0], slope[1], cross(r_ck, slope)])  # the FN column's change per unit mu
    A2 = A
    ok = ok * solve_dense(A, x0, pivot_tol) * solve_dense(A2, z, pivot_tol)
    e1 = p[P["l1"]] * e(th1)  # M depends on the core through F12 - F01's moment: l1 e1 x F23
    torque0 = unknowns(p, th1, a1, qdd, acc, x0, dirn)[X["M"]]
    line = ti.Vector([x0[FN_CORE], torque0, z[FN_CORE], cross(e1, ti.Vector([z[0], z[1]]))])
    return line, ok


@ti.func
def drive_torque(line, mu: ti.f64, pivot_tol: ti.f64):
    """M (N m) at friction mu from force_line's (FN0, M0, zFN, zM): FN > 0 assumed, re-solved with sgn(FN) = -1
    if FN < 0 (as solve_dynamics). Returns (M, ok); ok = 0 where the system of the final attempt is singular (as
    solve_dynamics, a singular first attempt whose FN comes out negative is re-solved, not kept)."""
    ok = 1
    torque = 0.0
    sgn = 1.0
    for _attempt in range(2):
        ok = 1
        scale = 1.0 + mu * sgn * line[2]
        if ti.abs(scale) <= pivot_tol:
            ok = 0
        fn = line[0] / scale
        torque = line[1] - mu * sgn * line[3] * fn
        if fn >= 0.0 or sgn < 0.0:
            break
        sgn = -1.0
    return torque, ok
