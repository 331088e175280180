"""The flap mechanism's kinematics and 28-row dynamic system (docs/model.md, "Dynamic system") as Taichi functions.

`p` is one sample's parameter row (flaptaichi.layout.P), a local ti.Vector; angles in rad, SI units.
Position unknowns q = (th2, th3, th5, s); their rates qd; the crank (th1, w1, a1) is prescribed.
"""
import taichi as ti

from flaptaichi.model.layout import N_UNKNOWNS, UNKNOWNS, P, X

NU = N_UNKNOWNS

# Elimination order (a permutation of the rows and unknowns of docs/model.md): the six kinematic rows and accelerations,
# then the eight centroid accelerations, then the fourteen force rows. In this order the system is block lower
# triangular: BLOCKS lists the diagonal blocks; nothing above them is ever written or read.
_COL_ORDER = ("alpha2", "alpha3", "alpha4", "alpha5", "xc_dd", "yc_dd", "a1x", "a1y", "a2x", "a2y", "a3x", "a3y",
              "a5x", "a5y", "F01x", "F01y", "F12x", "F12y", "F23x", "F23y", "F34x", "F34y", "F35x", "F35y",
              "F05x", "F05y", "FN", "M")
_ROW_ORDER = (14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 0, 1, 3, 4, 6, 7, 9, 10, 11, 12, 13, 8, 5, 2)
CP = [_COL_ORDER.index(name) for name in UNKNOWNS]   # docs/model.md unknown index -> elimination column
RP = [_ROW_ORDER.index(r) for r in range(NU)]          # docs/model.md row index -> elimination row
BLOCKS = ((0, 6), (6, 14), (14, NU))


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
def build_system(A: ti.template(), b: ti.template(), p, th1: ti.f64, w1: ti.f64, a1: ti.f64, q, qd,
                 sgn_fn: ti.f64, deadband: ti.f64):
    """Fill A, b (local 28x28 matrix and vector) with the system of docs/model.md ("Rows") at one state.

    Row r and unknown j of docs/model.md are stored at RP[r] and CP[j] (the elimination order, see BLOCKS).

    Unknowns in layout.UNKNOWNS order. sgn_fn is the assumed sign of FN; friction opposes the carriage velocity
    s_dot (zero inside the deadband).
    """
    for r in range(NU):  # zero the block lower triangle (the part the solver reads)
        b[r] = 0.0
        for c in range(6 if r < 6 else (14 if r < 14 else NU)):
            A[r, c] = 0.0
    m1, m2, m3, m4, m5 = p[P["m1"]], p[P["m2"]], p[P["m3"]], p[P["m4"]], p[P["m5"]]
    g = p[P["g"]]
    l1, l2, l3, l4, l5 = p[P["l1"]], p[P["l2"]], p[P["l3"]], p[P["l4"]], p[P["l5"]]
    rc1, rc2, rc3, rc5 = p[P["rc1"]], p[P["rc2"]], p[P["rc3"]], p[P["rc5"]]
    th2, th3, th5 = q[0], q[1], q[2]
    w2, w3, w5 = qd[0], qd[1], qd[2]
    th4 = th3 + p[P["theta_c"]]
    phi = p[P["theta_k"]] + th4 - ti.math.pi
    e1, e2, e3, e4, e5, ek = e(th1), e(th2), e(th3), e(th4), e(th5), e(phi)
    n1, n2, n3, n4, n5, nk = en(th1), en(th2), en(th3), en(th4), en(th5), en(phi)
    alpha = p[P["alpha"]]
    u = track_dir(p)
    nrm = ti.Vector([ti.sin(alpha), ti.cos(alpha)])
    sigma = 0.0
    if qd[3] > deadband:
        sigma = 1.0
    elif qd[3] < -deadband:
        sigma = -1.0
    mu = p[P["mu"]]
    f_aero = p[P["F"]] * ek

    # Crank: F01 - F12 - m1 a1 = (0, m1 g); moments about G1.
    A[RP[0], CP[X["F01x"]]] = 1.0
    A[RP[0], CP[X["F12x"]]] = -1.0
    A[RP[0], CP[X["a1x"]]] = -m1
    A[RP[1], CP[X["F01y"]]] = 1.0
    A[RP[1], CP[X["F12y"]]] = -1.0
    A[RP[1], CP[X["a1y"]]] = -m1
    b[RP[1]] = m1 * g
    r_o = -rc1 * e1
    r_a = (l1 - rc1) * e1
    A[RP[2], CP[X["F01x"]]] = -r_o[1]
    A[RP[2], CP[X["F01y"]]] = r_o[0]
    A[RP[2], CP[X["F12x"]]] = r_a[1]
    A[RP[2], CP[X["F12y"]]] = -r_a[0]
    A[RP[2], CP[X["M"]]] = 1.0
    b[RP[2]] = p[P["I1"]] * a1
    # Link 2: F12 - F23 - m2 a2 = (0, m2 g); moments about G2.
    A[RP[3], CP[X["F12x"]]] = 1.0
    A[RP[3], CP[X["F23x"]]] = -1.0
    A[RP[3], CP[X["a2x"]]] = -m2
    A[RP[4], CP[X["F12y"]]] = 1.0
    A[RP[4], CP[X["F23y"]]] = -1.0
    A[RP[4], CP[X["a2y"]]] = -m2
    b[RP[4]] = m2 * g
    r_a2 = -rc2 * e2
    r_b = (l2 - rc2) * e2
    A[RP[5], CP[X["F12x"]]] = -r_a2[1]
    A[RP[5], CP[X["F12y"]]] = r_a2[0]
    A[RP[5], CP[X["F23x"]]] = r_b[1]
    A[RP[5], CP[X["F23y"]]] = -r_b[0]
    A[RP[5], CP[X["alpha2"]]] = -p[P["I2"]]
    # Flap: F23 + F34 + F35 - m3 a3 = -F_aero + (0, m3 g); moments about K.
    A[RP[6], CP[X["F23x"]]] = 1.0
    A[RP[6], CP[X["F34x"]]] = 1.0
    A[RP[6], CP[X["F35x"]]] = 1.0
    A[RP[6], CP[X["a3x"]]] = -m3
    b[RP[6]] = -f_aero[0]
    A[RP[7], CP[X["F23y"]]] = 1.0
    A[RP[7], CP[X["F34y"]]] = 1.0
    A[RP[7], CP[X["F35y"]]] = 1.0
    A[RP[7], CP[X["a3y"]]] = -m3
    b[RP[7]] = -f_aero[1] + m3 * g
    r_bk = -l3 * e3 - rc3 * ek
    r_ck = -rc3 * ek
    r_dk = -l4 * e4 - rc3 * ek
    A[RP[8], CP[X["F23x"]]] = -r_bk[1]
    A[RP[8], CP[X["F23y"]]] = r_bk[0]
    A[RP[8], CP[X["F34x"]]] = -r_ck[1]
    A[RP[8], CP[X["F34y"]]] = r_ck[0]
    A[RP[8], CP[X["F35x"]]] = -r_dk[1]
    A[RP[8], CP[X["F35y"]]] = r_dk[0]
    A[RP[8], CP[X["alpha3"]]] = -p[P["I3"]]
    # Carriage: -F34 + FN [n - sigma mu sgn(FN) u] - m4 (xc'', yc'') = (0, m4 g).
    dirn = nrm - sigma * mu * sgn_fn * u
    A[RP[9], CP[X["F34x"]]] = -1.0
    A[RP[9], CP[X["FN"]]] = dirn[0]
    A[RP[9], CP[X["xc_dd"]]] = -m4
    A[RP[10], CP[X["F34y"]]] = -1.0
    A[RP[10], CP[X["FN"]]] = dirn[1]
    A[RP[10], CP[X["yc_dd"]]] = -m4
    b[RP[10]] = m4 * g
    # Link 5: F05 - F35 - m5 a5 = (0, m5 g); moments about G5.
    A[RP[11], CP[X["F05x"]]] = 1.0
    A[RP[11], CP[X["F35x"]]] = -1.0
    A[RP[11], CP[X["a5x"]]] = -m5
    A[RP[12], CP[X["F05y"]]] = 1.0
    A[RP[12], CP[X["F35y"]]] = -1.0
    A[RP[12], CP[X["a5y"]]] = -m5
    b[RP[12]] = m5 * g
    r_e = -rc5 * e5
    r_d = (l5 - rc5) * e5
    A[RP[13], CP[X["F05x"]]] = -r_e[1]
    A[RP[13], CP[X["F05y"]]] = r_e[0]
    A[RP[13], CP[X["F35x"]]] = r_d[1]
    A[RP[13], CP[X["F35y"]]] = -r_d[0]
    A[RP[13], CP[X["alpha5"]]] = -p[P["I5"]]
    # Loop 1 and loop 2, second derivatives.
    rhs1 = -l1 * a1 * n1 + l1 * w1 * w1 * e1 + l2 * w2 * w2 * e2 + l3 * w3 * w3 * e3
    rhs2 = l5 * w5 * w5 * e5 + l4 * w3 * w3 * e4
    for k in ti.static(range(2)):
        A[RP[14 + k], CP[X["alpha2"]]] = l2 * n2[k]
        A[RP[14 + k], CP[X["alpha3"]]] = l3 * n3[k]
        A[RP[14 + k], CP[X["xc_dd"] + k]] = -1.0
        b[RP[14 + k]] = rhs1[k]
        A[RP[16 + k], CP[X["alpha5"]]] = l5 * n5[k]
        A[RP[16 + k], CP[X["alpha4"]]] = l4 * n4[k]
        A[RP[16 + k], CP[X["xc_dd"] + k]] = -1.0
        b[RP[16 + k]] = rhs2[k]
    # Rigid flap and straight track.
    A[RP[18], CP[X["alpha3"]]] = 1.0
    A[RP[18], CP[X["alpha4"]]] = -1.0
    A[RP[19], CP[X["xc_dd"]]] = ti.tan(alpha)
    A[RP[19], CP[X["yc_dd"]]] = 1.0
    # Centroid accelerations.
    c1 = rc1 * (a1 * n1 - w1 * w1 * e1)
    c2 = l1 * (a1 * n1 - w1 * w1 * e1) - rc2 * w2 * w2 * e2
    c3 = -rc3 * w3 * w3 * ek
    c5 = -rc5 * w5 * w5 * e5
    for k in ti.static(range(2)):
        A[RP[20 + k], CP[X["a1x"] + k]] = 1.0
        b[RP[20 + k]] = c1[k]
        A[RP[22 + k], CP[X["a2x"] + k]] = 1.0
        A[RP[22 + k], CP[X["alpha2"]]] = -rc2 * n2[k]
        b[RP[22 + k]] = c2[k]
        A[RP[24 + k], CP[X["a3x"] + k]] = 1.0
        A[RP[24 + k], CP[X["xc_dd"] + k]] = -1.0
        A[RP[24 + k], CP[X["alpha3"]]] = -rc3 * nk[k]
        b[RP[24 + k]] = c3[k]
        A[RP[26 + k], CP[X["a5x"] + k]] = 1.0
        A[RP[26 + k], CP[X["alpha5"]]] = -rc5 * n5[k]
        b[RP[26 + k]] = c5[k]
