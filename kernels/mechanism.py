"""Geometry and loop equations of the flap mechanism (docs/model.md, "Bodies and loops"), as Taichi functions.

`p` is one sample's parameter row (flaptaichi.layout.P), a local ti.Vector; angles in rad, SI units.
Position unknowns q = (th2, th3, th5, s); their rates qd; the crank (th1, w1, a1) is prescribed.
"""
import taichi as ti

from flaptaichi.model.layout import P

from .linalg import solve_dense

CANCELLATION = 1e-8  # relative size of solve_loop_system's 2x2 determinant below which it takes partial pivoting


@ti.func
def e(a: ti.f64):
    """Unit vector at angle a."""
    return ti.Vector([ti.cos(a), ti.sin(a)])


@ti.func
def en(a: ti.f64):
    """d e(a) / da: the unit vector a quarter turn ahead."""
    return ti.Vector([-ti.sin(a), ti.cos(a)])


@ti.func
def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


@ti.func
def offset(p, ix: ti.template()):
    """Clearance offset of one hinge: p[ix], p[ix + 1] (m)."""
    return ti.Vector([p[ix], p[ix + 1]])


@ti.func
def track_dir(p):
    """Unit vector u along the track (direction of increasing s)."""
    return ti.Vector([ti.cos(p[P["alpha"]]), -ti.sin(p[P["alpha"]])])


@ti.func
def loop_residual(p, th1: ti.f64, q):
    """The four loop-closure residuals (m): O-A-B-C and E-D-C, both to the carriage point on the track."""
    th4 = q[1] + p[P["theta_c"]]
    track = ti.Vector([0.0, p[P["w3"]]]) + q[3] * track_dir(p)
    eps_c = offset(p, P["ex_C"])
    r1 = (offset(p, P["ex_O"]) + offset(p, P["ex_A"]) + offset(p, P["ex_B"]) + eps_c
          + p[P["l1"]] * e(th1) + p[P["l2"]] * e(q[0]) + p[P["l3"]] * e(q[1]) - track)
    hinge_e = ti.Vector([p[P["w1"]], -p[P["w2"]]]) + offset(p, P["ex_E"])
    r2 = hinge_e + offset(p, P["ex_D"]) + eps_c + p[P["l5"]] * e(q[2]) + p[P["l4"]] * e(th4) - track
    return ti.Vector([r1[0], r1[1], r2[0], r2[1]])


@ti.func
def loop_jacobian(p, q):
    """d(loop residual)/dq, 4x4, columns (th2, th3, th5, s)."""
    th4 = q[1] + p[P["theta_c"]]
    u = track_dir(p)
    n2 = p[P["l2"]] * en(q[0])
    n3 = p[P["l3"]] * en(q[1])
    n4 = p[P["l4"]] * en(th4)
    n5 = p[P["l5"]] * en(q[2])
    return ti.Matrix([
        [n2[0], n3[0], 0.0, -u[0]],
        [n2[1], n3[1], 0.0, -u[1]],
        [0.0, n4[0], n5[0], -u[0]],
        [0.0, n4[1], n5[1], -u[1]],
    ])


@ti.func
def solve_loop_system(J: ti.template(), x: ti.template(), pivot_tol: ti.f64):
    """Solve J x = b in place for a loop Jacobian (pattern of loop_jacobian); returns ok as linalg.solve_dense.

    Straight-line elimination in a fixed order: th2 leaves loop 1's rows and th5 loop 2's by the perpendicular of
    their columns, a 2x2 system gives (th3, s), then th2 and th5 from each loop's better-conditioned row. Where
    the 2x2 determinant cancels to below CANCELLATION of its terms (or the column is shorter than pivot_tol), the
    order is abandoned for partial pivoting (linalg.solve_dense).
    """
    b0, b1, b2, b3 = x[0], x[1], x[2], x[3]
    m11 = J[1, 0] * J[0, 1] - J[0, 0] * J[1, 1]  # loop 1 without th2: m11 th3 + m12 s = r1
    m12 = J[1, 0] * J[0, 3] - J[0, 0] * J[1, 3]
    r1 = J[1, 0] * b0 - J[0, 0] * b1
    m21 = J[3, 2] * J[2, 1] - J[2, 2] * J[3, 1]  # loop 2 without th5
    m22 = J[3, 2] * J[2, 3] - J[2, 2] * J[3, 3]
    r2 = J[3, 2] * b2 - J[2, 2] * b3
    det = m11 * m22 - m12 * m21
    big1 = ti.max(ti.abs(J[0, 0]), ti.abs(J[1, 0]))
    big2 = ti.max(ti.abs(J[2, 2]), ti.abs(J[3, 2]))
    ok = 1
    if ti.abs(det) > CANCELLATION * (ti.abs(m11 * m22) + ti.abs(m12 * m21)) and ti.min(big1, big2) > pivot_tol:
        th3 = (r1 * m22 - m12 * r2) / det
        s = (m11 * r2 - r1 * m21) / det
        th2 = (b0 - J[0, 1] * th3 - J[0, 3] * s) / J[0, 0]
        if ti.abs(J[1, 0]) > ti.abs(J[0, 0]):
            th2 = (b1 - J[1, 1] * th3 - J[1, 3] * s) / J[1, 0]
        th5 = (b2 - J[2, 1] * th3 - J[2, 3] * s) / J[2, 2]
        if ti.abs(J[3, 2]) > ti.abs(J[2, 2]):
            th5 = (b3 - J[3, 1] * th3 - J[3, 3] * s) / J[3, 2]
        x[0], x[1], x[2], x[3] = th2, th3, th5, s
    else:
        ok = solve_dense(J, x, pivot_tol)
    return ok


@ti.func
def max_abs4(v):
    return ti.max(ti.max(ti.abs(v[0]), ti.abs(v[1])), ti.max(ti.abs(v[2]), ti.abs(v[3])))


@ti.func
def velocity_rhs(p, th1: ti.f64, w1: ti.f64):
    """Right-hand side of J qd = rhs: the crank's contribution to the loop velocities."""
    v1 = -p[P["l1"]] * w1 * en(th1)
    return ti.Vector([v1[0], v1[1], 0.0, 0.0])


@ti.func
def acceleration_rhs(p, th1: ti.f64, w1: ti.f64, a1: ti.f64, q, qd):
    """Right-hand side of J qdd = rhs: crank acceleration and centripetal terms of both loops."""
    th4 = q[1] + p[P["theta_c"]]
    r1 = (-p[P["l1"]] * a1 * en(th1) + p[P["l1"]] * w1 * w1 * e(th1)
          + p[P["l2"]] * qd[0] * qd[0] * e(q[0]) + p[P["l3"]] * qd[1] * qd[1] * e(q[1]))
    r2 = p[P["l5"]] * qd[2] * qd[2] * e(q[2]) + p[P["l4"]] * qd[1] * qd[1] * e(th4)
    return ti.Vector([r1[0], r1[1], r2[0], r2[1]])


@ti.func
def slip_sign(s_dot: ti.f64, deadband: ti.f64):
    """Sign of the carriage velocity s_dot (m/s): the direction kinetic friction opposes; 0 inside the deadband."""
    sigma = 0.0
    if s_dot > deadband:
        sigma = 1.0
    elif s_dot < -deadband:
        sigma = -1.0
    return sigma
