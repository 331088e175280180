"""Geometry and loop equations of the flap mechanism (MODEL.md), as Taichi functions.

`p` is one sample's parameter row (flaptaichi.layout.P), a local ti.Vector; angles in rad, SI units.
Position unknowns q = (th2, th3, th5, s); their rates qd; the crank (th1, w1, a1) is prescribed.
"""
import taichi as ti

from flaptaichi.model.layout import P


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
