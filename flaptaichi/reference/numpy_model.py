"""Independent NumPy reference of the flap-mechanism model of docs/model.md: the test oracle of the kernel.

Written from docs/model.md alone. Everything is vectorised over samples (leading axis N); the time loop is a
Python loop. Units: m, rad, s, kg, N; channels and outputs follow ``layout`` (degrees where named).
"""
from __future__ import annotations

import numpy as np

from flaptaichi.model.layout import N_CHANNELS, N_OUTPUTS, N_STATE, N_UNKNOWNS, SET, STATUS, C, O, P, S, X

Array = np.ndarray


# ---------------------------------------------------------------------------------------------------------
# small vector helpers (last axis = (x, y))
# ---------------------------------------------------------------------------------------------------------
def _e(a: Array) -> Array:
    """Unit vector e(a) = (cos a, sin a), shape a.shape + (2,)."""
    return np.stack([np.cos(a), np.sin(a)], axis=-1)


def _perp(a: Array) -> Array:
    """e(a + pi/2) = (-sin a, cos a), shape a.shape + (2,)."""
    return np.stack([-np.sin(a), np.cos(a)], axis=-1)


def _cross(a: Array, b: Array) -> Array:
    """2D cross product a x b = ax by - ay bx."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _dot(a: Array, b: Array) -> Array:
    """2D dot product over the last axis."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _cols(params: Array, ndim: int = 1) -> dict[str, Array]:
    """Parameter columns by name, each shaped (N,) + (1,) * (ndim - 1) to broadcast over trailing dims."""
    shape = (params.shape[0],) + (1,) * (ndim - 1)
    return {name: params[:, i].reshape(shape) for name, i in P.items()}


def _vec(p: dict[str, Array], x: str, y: str) -> Array:
    """Stack two broadcastable parameter columns into a vector."""
    x_, y_ = np.broadcast_arrays(p[x], p[y])
    return np.stack([x_, y_], axis=-1)


def _eps(p: dict[str, Array], hinge: str) -> Array:
    """Clearance offset of a hinge, m (world frame)."""
    return _vec(p, f"ex_{hinge}", f"ey_{hinge}")


def _track(p: dict[str, Array]) -> tuple[Array, Array, Array]:
    """Track origin P0 = (0, w3), direction u = (cos a, -sin a) and normal n = (sin a, cos a)."""
    a = p["alpha"]
    p0 = np.stack(np.broadcast_arrays(np.zeros_like(p["w3"]), p["w3"]), axis=-1)
    return p0, np.stack([np.cos(a), -np.sin(a)], axis=-1), np.stack([np.sin(a), np.cos(a)], axis=-1)


def _geometry(p: dict[str, Array], th1: Array, th2: Array, th3: Array, th5: Array) -> dict[str, Array]:
    """Hinge points, centroids and flap angles (m, rad) for the given body angles."""
    th4 = th3 + p["theta_c"]
    phi = p["theta_k"] + th4 - np.pi
    g: dict[str, Array] = {"th4": th4, "phi": phi}
    g["O'"] = _eps(p, "O") + 0.0 * th1[..., None]
    g["A"] = g["O'"] + p["l1"][..., None] * _e(th1)
    g["A'"] = g["A"] + _eps(p, "A")
    g["B"] = g["A'"] + p["l2"][..., None] * _e(th2)
    g["B'"] = g["B"] + _eps(p, "B")
    g["C"] = g["B'"] + p["l3"][..., None] * _e(th3)
    g["E'"] = _vec(p, "w1", "w2") * np.array([1.0, -1.0]) + _eps(p, "E") + 0.0 * th5[..., None]
    g["D"] = g["E'"] + p["l5"][..., None] * _e(th5)
    g["D'"] = g["D"] + _eps(p, "D")
    g["K"] = g["C"] + p["rc3"][..., None] * _e(phi)
    g["G1"] = g["O'"] + p["rc1"][..., None] * _e(th1)
    g["G2"] = g["A'"] + p["rc2"][..., None] * _e(th2)
    g["G5"] = g["E'"] + p["rc5"][..., None] * _e(th5)
    return g


def _bcast(value: Array | float, n: int) -> Array:
    """A scalar or (N,) value as a float64 (N,) array."""
    return np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy()


# ---------------------------------------------------------------------------------------------------------
# motion law and kinematics
# ---------------------------------------------------------------------------------------------------------
def motion(settings: Array, t: Array) -> tuple[Array, Array, Array]:
    """Cycloidal crank law: th1 (rad), omega1 (rad/s), alpha1 (rad/s^2) at times t (s)."""
    t = np.asarray(t, dtype=np.float64)
    th0, dth, T = settings[SET["th1_retracted"]], settings[SET["th1_stroke"]], settings[SET["stroke_time"]]
    w = 2.0 * np.pi * t / T
    th1 = th0 + dth * (t / T - np.sin(w) / (2.0 * np.pi))
    omega1 = dth / T * (1.0 - np.cos(w))
    alpha1 = dth / T**2 * 2.0 * np.pi * np.sin(w)
    return th1, omega1, alpha1


def loop_residual(params: Array, th1: Array | float, q: Array) -> Array:
    """Position loop residuals (N, 4), m: loop 1 (x, y) = O-A-B-C minus the carriage point, loop 2 = E-D-C."""
    p = _cols(params)
    th1 = _bcast(th1, params.shape[0])
    g = _geometry(p, th1, q[:, 0], q[:, 1], q[:, 2])
    p0, u, _ = _track(p)
    carriage = p0 + q[:, 3:4] * u
    r1 = g["C"] + _eps(p, "C") - carriage
    r2 = g["D'"] + p["l4"][:, None] * _e(g["th4"]) + _eps(p, "C") - carriage
    return np.concatenate([r1, r2], axis=-1)


def _jacobian(p: dict[str, Array], q: Array) -> Array:
    """d(loop residual)/dq, (N, 4, 4), columns (th2, th3, th5, s)."""
    n = q.shape[0]
    _, u, _ = _track(p)
    J = np.zeros((n, 4, 4))
    J[:, 0:2, 0] = p["l2"][:, None] * _perp(q[:, 0])
    J[:, 0:2, 1] = p["l3"][:, None] * _perp(q[:, 1])
    J[:, 2:4, 1] = p["l4"][:, None] * _perp(q[:, 1] + p["theta_c"])
    J[:, 2:4, 2] = p["l5"][:, None] * _perp(q[:, 2])
    J[:, 0:2, 3] = -u
    J[:, 2:4, 3] = -u
    return J


def _safe_solve(A: Array, b: Array) -> tuple[Array, Array]:
    """Batched solve of A x = b; rows with a non-finite or exactly singular A get NaN. Returns (x, ok)."""
    ok = np.all(np.isfinite(A), axis=(-2, -1)) & np.all(np.isfinite(b), axis=-1)
    ok &= np.abs(np.linalg.det(np.where(ok[:, None, None], A, np.eye(A.shape[-1])))) > 0.0
    A_ = np.where(ok[:, None, None], A, np.eye(A.shape[-1]))
    b_ = np.where(ok[:, None], b, 0.0)
    x = np.linalg.solve(A_, b_[..., None])[..., 0]
    return np.where(ok[:, None], x, np.nan), ok


def solve_positions(params: Array, th1: Array | float, q_guess: Array, settings: Array) -> tuple[Array, Array]:
    """Newton on the 4 loop equations from q_guess (N, 4) = (th2, th3, th5, s) at crank angle th1 (rad).

    Returns q (N, 4) and converged (N,) bool: max |residual| <= newton_tol (m) within newton_max_iter
    iterations. Non-converged samples keep their last iterate.
    """
    tol, max_iter = settings[SET["newton_tol"]], int(settings[SET["newton_max_iter"]])
    p = _cols(params)
    q = np.array(q_guess, dtype=np.float64, copy=True)
    r = loop_residual(params, th1, q)
    converged = np.max(np.abs(r), axis=-1) <= tol
    for _ in range(max_iter):
        active = ~converged & np.all(np.isfinite(q), axis=-1)
        if not active.any():
            break
        dq, _ = _safe_solve(_jacobian(p, q)[active], -r[active])
        q[active] += dq
        r = loop_residual(params, th1, q)
        converged = np.max(np.abs(r), axis=-1) <= tol
    return q, converged


def solve_velocities(params: Array, th1: Array | float, omega1: Array | float, q: Array) -> Array:
    """Rates qdot (N, 4) = (omega2, omega3, omega5 in rad/s, s_dot in m/s) from J qdot = -dr/dth1 omega1."""
    p = _cols(params)
    n = q.shape[0]
    rhs = np.zeros((n, 4))
    rhs[:, 0:2] = -p["l1"][:, None] * _perp(_bcast(th1, n)) * _bcast(omega1, n)[:, None]
    qdot, _ = _safe_solve(_jacobian(p, q), rhs)
    return qdot


# ---------------------------------------------------------------------------------------------------------
# dynamics
# ---------------------------------------------------------------------------------------------------------
def _sigma(s_dot: Array, deadband: float) -> Array:
    """Carriage direction factor: +1 / -1 outside the velocity deadband (m/s), 0 inside."""
    return np.where(s_dot > deadband, 1.0, np.where(s_dot < -deadband, -1.0, 0.0))


def assemble_system(
    params: Array, state: Array, sgn_fn: Array | float, velocity_deadband: float = 0.0
) -> tuple[Array, Array]:
    """The 28 x 28 dynamic system A x = b (docs/model.md "Rows", layout.UNKNOWNS columns) for state (N, N_STATE).

    sgn_fn (scalar or (N,)) is the assumed sign of FN; velocity_deadband (m/s) defines sigma's rest band.
    Rows: crank (0-2), link 2 (3-5), flap (6-8), carriage (9-10), link 5 (11-13), loop 1 (14-15),
    loop 2 (16-17), rigid flap (18), track (19), centroid accelerations a1, a2, a3, a5 (20-27).
    """
    p = _cols(params)
    n = state.shape[0]
    st = {name: state[:, i] for name, i in S.items()}
    th1, w1, al1 = st["th1"], st["omega1"], st["alpha1"]
    th2, th3, th5 = st["th2"], st["th3"], st["th5"]
    w2, w3, w5 = st["omega2"], st["omega3"], st["omega5"]
    g = _geometry(p, th1, th2, th3, th5)
    th4, phi = g["th4"], g["phi"]
    _, u, nrm = _track(p)
    sigma = _sigma(st["s_dot"], velocity_deadband)
    sgn = _bcast(sgn_fn, n)
    m1, m2, m3, m4, m5 = p["m1"], p["m2"], p["m3"], p["m4"], p["m5"]
    grav = p["g"]
    l1, l2, l3, l4, l5 = p["l1"], p["l2"], p["l3"], p["l4"], p["l5"]
    rc1, rc2, rc3, rc5 = p["rc1"], p["rc2"], p["rc3"], p["rc5"]

    A = np.zeros((n, N_UNKNOWNS, N_UNKNOWNS))
    b = np.zeros((n, N_UNKNOWNS))

    def force(row: int, name: str, coef: Array | float) -> None:
        """coef * (name_x, name_y) into rows (row, row + 1)."""
        A[:, row, X[name + "x"]] += coef
        A[:, row + 1, X[name + "y"]] += coef

    def moment(row: int, arm: Array, name: str, coef: float) -> None:
        """coef * (arm x F_name) into row."""
        A[:, row, X[name + "x"]] += -coef * arm[:, 1]
        A[:, row, X[name + "y"]] += coef * arm[:, 0]

    def vector_rhs(row: int, v: Array) -> None:
        """v (N, 2) into b rows (row, row + 1)."""
        b[:, row] = v[:, 0]
        b[:, row + 1] = v[:, 1]

    # crank: F01 - F12 - m1 a1 = (0, m1 g); (O'-G1) x F01 - (A-G1) x F12 + M = I1 alpha1
    force(0, "F01", 1.0)
    force(0, "F12", -1.0)
    force(0, "a1", -m1)
    b[:, 1] = m1 * grav
    moment(2, g["O'"] - g["G1"], "F01", 1.0)
    moment(2, g["A"] - g["G1"], "F12", -1.0)
    A[:, 2, X["M"]] = 1.0
    b[:, 2] = p["I1"] * al1
    # link 2: F12 - F23 - m2 a2 = (0, m2 g); (A'-G2) x F12 - (B-G2) x F23 - I2 alpha2 = 0
    force(3, "F12", 1.0)
    force(3, "F23", -1.0)
    force(3, "a2", -m2)
    b[:, 4] = m2 * grav
    moment(5, g["A'"] - g["G2"], "F12", 1.0)
    moment(5, g["B"] - g["G2"], "F23", -1.0)
    A[:, 5, X["alpha2"]] = -p["I2"]
    # flap: F23 + F34 + F35 - m3 a3 = -F e(phi) + (0, m3 g); moments about K
    force(6, "F23", 1.0)
    force(6, "F34", 1.0)
    force(6, "F35", 1.0)
    force(6, "a3", -m3)
    vector_rhs(6, -p["F"][:, None] * _e(phi) + np.stack([np.zeros(n), m3 * grav], axis=-1))
    moment(8, g["B'"] - g["K"], "F23", 1.0)
    moment(8, g["C"] - g["K"], "F34", 1.0)
    moment(8, g["D'"] - g["K"], "F35", 1.0)
    A[:, 8, X["alpha3"]] = -p["I3"]
    # carriage: -F34 + FN [n - sigma mu sgn(FN) u] - m4 (xc_dd, yc_dd) = (0, m4 g)
    force(9, "F34", -1.0)
    A[:, 9:11, X["FN"]] = nrm - (sigma * p["mu"] * sgn)[:, None] * u
    A[:, 9, X["xc_dd"]] = -m4
    A[:, 10, X["yc_dd"]] = -m4
    b[:, 10] = m4 * grav
    # link 5: F05 - F35 - m5 a5 = (0, m5 g); (E'-G5) x F05 - (D-G5) x F35 - I5 alpha5 = 0
    force(11, "F05", 1.0)
    force(11, "F35", -1.0)
    force(11, "a5", -m5)
    b[:, 12] = m5 * grav
    moment(13, g["E'"] - g["G5"], "F05", 1.0)
    moment(13, g["D"] - g["G5"], "F35", -1.0)
    A[:, 13, X["alpha5"]] = -p["I5"]
    # loop 1: l2 alpha2 e2' + l3 alpha3 e3' - c_dd = -l1 alpha1 e1' + l1 w1^2 e1 + l2 w2^2 e2 + l3 w3^2 e3
    A[:, 14:16, X["alpha2"]] = l2[:, None] * _perp(th2)
    A[:, 14:16, X["alpha3"]] = l3[:, None] * _perp(th3)
    A[:, 14, X["xc_dd"]] = -1.0
    A[:, 15, X["yc_dd"]] = -1.0
    vector_rhs(14, (-l1 * al1)[:, None] * _perp(th1) + (l1 * w1**2)[:, None] * _e(th1)
               + (l2 * w2**2)[:, None] * _e(th2) + (l3 * w3**2)[:, None] * _e(th3))
    # loop 2: l5 alpha5 e5' + l4 alpha4 e4' - c_dd = l5 w5^2 e5 + l4 w3^2 e4   (omega4 = omega3)
    A[:, 16:18, X["alpha5"]] = l5[:, None] * _perp(th5)
    A[:, 16:18, X["alpha4"]] = l4[:, None] * _perp(th4)
    A[:, 16, X["xc_dd"]] = -1.0
    A[:, 17, X["yc_dd"]] = -1.0
    vector_rhs(16, (l5 * w5**2)[:, None] * _e(th5) + (l4 * w3**2)[:, None] * _e(th4))
    # rigid flap and track
    A[:, 18, X["alpha3"]], A[:, 18, X["alpha4"]] = 1.0, -1.0
    A[:, 19, X["xc_dd"]], A[:, 19, X["yc_dd"]] = np.tan(p["alpha"]), 1.0
    # centroid accelerations
    force(20, "a1", 1.0)
    vector_rhs(20, rc1[:, None] * (al1[:, None] * _perp(th1) - (w1**2)[:, None] * _e(th1)))
    force(22, "a2", 1.0)
    A[:, 22:24, X["alpha2"]] = -rc2[:, None] * _perp(th2)
    vector_rhs(22, l1[:, None] * (al1[:, None] * _perp(th1) - (w1**2)[:, None] * _e(th1))
               - (rc2 * w2**2)[:, None] * _e(th2))
    force(24, "a3", 1.0)
    A[:, 24, X["xc_dd"]] = -1.0
    A[:, 25, X["yc_dd"]] = -1.0
    A[:, 24:26, X["alpha3"]] = -rc3[:, None] * _perp(phi)
    vector_rhs(24, -(rc3 * w3**2)[:, None] * _e(phi))
    force(26, "a5", 1.0)
    A[:, 26:28, X["alpha5"]] = -rc5[:, None] * _perp(th5)
    vector_rhs(26, -(rc5 * w5**2)[:, None] * _e(th5))
    return A, b


def _min_pivot(A: Array) -> Array:
    """Smallest |pivot| of Gaussian elimination with partial pivoting, per matrix of A (N, n, n)."""
    U = np.array(A, dtype=np.float64, copy=True)
    n, m = U.shape[0], U.shape[-1]
    rows = np.arange(n)
    min_piv = np.full(n, np.inf)
    for k in range(m):
        r = k + np.argmax(np.abs(U[:, k:, k]), axis=1)
        U[rows, k], U[rows, r] = U[rows, r].copy(), U[rows, k].copy()
        piv = U[:, k, k]
        min_piv = np.minimum(min_piv, np.abs(piv))
        safe = np.where(piv == 0.0, 1.0, piv)
        U[:, k + 1:, k:] -= (U[:, k + 1:, k] / safe[:, None])[:, :, None] * U[:, k, None, k:]
    return min_piv


def _solve_dynamics(params: Array, state: Array, settings: Array) -> tuple[Array, Array]:
    """solve_dynamics plus the (N,) bool mask of samples whose system is singular (|pivot| < pivot_tol)."""
    deadband, pivot_tol = settings[SET["velocity_deadband"]], settings[SET["pivot_tol"]]
    A, b = assemble_system(params, state, 1.0, deadband)
    singular = ~(_min_pivot(np.nan_to_num(A)) >= pivot_tol)
    x, ok = _safe_solve(np.where(singular[:, None, None], np.nan, A), b)
    flip = ok & (x[:, X["FN"]] < 0.0)
    if flip.any():
        A2, b2 = assemble_system(params[flip], state[flip], -np.ones(int(flip.sum())), deadband)
        singular2 = ~(_min_pivot(A2) >= pivot_tol)
        x2, _ = _safe_solve(np.where(singular2[:, None, None], np.nan, A2), b2)
        x[flip] = x2
        singular[np.flatnonzero(flip)[singular2]] = True
    singular &= np.all(np.isfinite(state), axis=-1)  # NaN states are position failures, not singular
    return x, singular


def solve_dynamics(params: Array, state: Array, settings: Array) -> Array:
    """The 28 unknowns x (N, 28) for state (N, N_STATE): solve with sgn(FN) = +1, re-solve with -1 where FN < 0.

    Samples with a singular system (|pivot| < pivot_tol) or a non-finite state get NaN.
    """
    return _solve_dynamics(params, state, settings)[0]


# ---------------------------------------------------------------------------------------------------------
# power balance
# ---------------------------------------------------------------------------------------------------------
def power_residual(params: Array, state: Array, x: Array) -> tuple[Array, Array]:
    """Power balance M w1 - (dKE/dt + dPE/dt + mu|FN||s_dot| - F_aero . v_K), W, and the sum of |terms|, W.

    state (N, ..., N_STATE) and x (N, ..., 28) may come from any implementation; centroid velocities are
    computed here from the state, accelerations are taken from x (crank alpha1 from the state).
    """
    p = _cols(params, state.ndim - 1)
    st = {name: state[..., i] for name, i in S.items()}
    xv = {name: x[..., i] for name, i in X.items()}
    th1, th2, th3, th5 = st["th1"], st["th2"], st["th3"], st["th5"]
    w1, w2, w3, w5, s_dot = st["omega1"], st["omega2"], st["omega3"], st["omega5"], st["s_dot"]
    phi = p["theta_k"] + th3 + p["theta_c"] - np.pi
    _, u, _ = _track(p)
    v_c = s_dot[..., None] * u
    v1 = (p["rc1"] * w1)[..., None] * _perp(th1)
    v2 = (p["l1"] * w1)[..., None] * _perp(th1) + (p["rc2"] * w2)[..., None] * _perp(th2)
    v3 = v_c + (p["rc3"] * w3)[..., None] * _perp(phi)
    v5 = (p["rc5"] * w5)[..., None] * _perp(th5)

    def acc(name: str) -> Array:
        return np.stack([xv[name + "x"], xv[name + "y"]], axis=-1)

    a_c = np.stack([xv["xc_dd"], xv["yc_dd"]], axis=-1)
    translational = [(p["m1"], acc("a1"), v1), (p["m2"], acc("a2"), v2), (p["m3"], acc("a3"), v3),
                     (p["m4"], a_c, v_c), (p["m5"], acc("a5"), v5)]
    rotational = [(p["I1"], st["alpha1"], w1), (p["I2"], xv["alpha2"], w2), (p["I3"], xv["alpha3"], w3),
                  (p["I5"], xv["alpha5"], w5)]
    terms = [xv["M"] * w1]
    terms += [-m * _dot(a, v) for m, a, v in translational]
    terms += [-m * p["g"] * v[..., 1] for m, _, v in translational]
    terms += [-inertia * al * w for inertia, al, w in rotational]
    terms += [-p["mu"] * np.abs(xv["FN"]) * np.abs(s_dot)]
    terms += [p["F"] * _dot(_e(phi), v3)]
    stacked = np.stack(np.broadcast_arrays(*terms), axis=0)
    return stacked.sum(axis=0), np.abs(stacked).sum(axis=0)


# ---------------------------------------------------------------------------------------------------------
# simulation
# ---------------------------------------------------------------------------------------------------------
def _assemble(params: Array, settings: Array) -> tuple[Array, Array]:
    """Branch seed at th1_branch, continued to th1_retracted: q (N, 4) and converged (N,)."""
    n = params.shape[0]
    th_b, th_r = settings[SET["th1_branch"]], settings[SET["th1_retracted"]]
    seed = np.array([settings[SET[k]] for k in ("th2_branch", "th3_branch", "th5_branch", "s_branch")])
    q, ok = solve_positions(params, th_b, np.tile(seed, (n, 1)), settings)
    n_inc = int(np.ceil(abs(th_r - th_b) / settings[SET["assembly_increment"]] - 1e-12))
    for th in np.linspace(th_b, th_r, n_inc + 1)[1:]:
        q, conv = solve_positions(params, th, q, settings)
        ok &= conv
    return q, ok


def _state_at(
    params: Array, t: Array, q_guess: Array, settings: Array
) -> tuple[Array, Array, Array]:
    """Exact position + velocity analysis at times t (N,): state (N, N_STATE), converged, loop residual (N,)."""
    th1, w1, al1 = motion(settings, t)
    q, conv = solve_positions(params, th1, q_guess, settings)
    qdot = solve_velocities(params, th1, w1, q)
    state = np.column_stack([th1, w1, al1, q, qdot])
    res = np.max(np.abs(loop_residual(params, th1, q)), axis=-1)
    state[~conv] = np.nan
    return state, conv, res


def _edge_torque(
    params: Array, settings: Array, t: Array, delta: Array, states: Array, th3_0: Array, edge: float
) -> tuple[Array, Array]:
    """M (N m) at every exact crossing of deflection = edge (rad) between steps: (sample index, M)."""
    d = delta - edge
    idx, k = np.nonzero(d[:, :-1] * d[:, 1:] < 0.0)
    if idx.size == 0:
        return idx, np.zeros(0)
    prm, lo, hi = params[idx], t[k], t[k + 1]
    tc = lo + (hi - lo) * d[idx, k] / (d[idx, k] - d[idx, k + 1])
    q = states[idx, k, S["th2"]:S["s"] + 1]
    for _ in range(8):
        st, _, _ = _state_at(prm, tc, q, settings)
        q = st[:, S["th2"]:S["s"] + 1]
        f = -(st[:, S["th3"]] - th3_0[idx]) - edge
        tc = np.clip(tc + f / st[:, S["omega3"]], lo, hi)
    st, _, _ = _state_at(prm, tc, q, settings)
    return idx, _solve_dynamics(prm, st, settings)[0][:, X["M"]]


def simulate(params: Array, settings: Array, n_steps: int) -> dict[str, Array]:
    """Extension stroke of every sample on t_k = k T / n_steps, k = 0..n_steps.

    Returns 'time' (n+1,) s, 'channels' (N, n+1, N_CHANNELS), 'state' (N, n+1, N_STATE), 'x' (N, n+1, 28),
    'outputs' (N, N_OUTPUTS) and 'status' (N,) int8 (layout.STATUS). Failed samples get NaN outputs.
    """
    params = np.asarray(params, dtype=np.float64)
    settings = np.asarray(settings, dtype=np.float64)
    n = params.shape[0]
    time = np.arange(n_steps + 1) * settings[SET["stroke_time"]] / n_steps
    status = np.zeros(n, dtype=np.int8)
    states = np.full((n, n_steps + 1, N_STATE), np.nan)
    xs = np.full((n, n_steps + 1, N_UNKNOWNS), np.nan)
    residual = np.full((n, n_steps + 1), np.nan)

    q, ok = _assemble(params, settings)
    status[~ok] = STATUS["failed_to_assemble"]
    q[~ok] = np.nan
    for k, tk in enumerate(time):
        st, conv, res = _state_at(params, np.full(n, tk), q, settings)
        status[(status == STATUS["ok"]) & ~conv] = STATUS["failed_to_assemble"]
        x, singular = _solve_dynamics(params, st, settings)
        status[(status == STATUS["ok"]) & singular] = STATUS["singular_system"]
        states[:, k], xs[:, k], residual[:, k] = st, x, res
        q = st[:, S["th2"]:S["s"] + 1]

    th3_0 = states[:, 0, S["th3"]]
    delta = -(states[..., S["th3"]] - th3_0[:, None])
    ch = np.full((n, n_steps + 1, N_CHANNELS), np.nan)
    ch[..., C["crank_angle_deg"]] = np.degrees(states[..., S["th1"]])
    ch[..., C["deflection_deg"]] = np.degrees(delta)
    ch[..., C["flap_omega"]] = -np.degrees(states[..., S["omega3"]])
    ch[..., C["flap_alpha"]] = -np.degrees(xs[..., X["alpha3"]])
    for h, f in (("B", "F23"), ("C", "F34"), ("D", "F35")):
        fx, fy = xs[..., X[f + "x"]], xs[..., X[f + "y"]]
        ch[..., C[f"hinge_{h}_force"]] = np.hypot(fx, fy)
        ch[..., C[f"hinge_{h}_angle_deg"]] = np.degrees(np.arctan2(-fy, -fx))
    ch[..., C["track_force"]] = xs[..., X["FN"]]
    ch[..., C["drive_torque"]] = xs[..., X["M"]]
    ch[..., C["loop_residual"]] = residual

    out = np.full((n, N_OUTPUTS), np.nan)
    # take-off: exact position solve at th1_takeoff from the nearest step
    th1_to = settings[SET["th1_takeoff"]]
    k_to = int(np.argmin(np.abs(motion(settings, time)[0] - th1_to)))
    q_to, conv_to = solve_positions(params, th1_to, states[:, k_to, S["th2"]:S["s"] + 1], settings)
    out[:, O["takeoff_deflection_deg"]] = np.where(conv_to, -np.degrees(q_to[:, 1] - th3_0), np.nan)
    # seizure: max M over steps in the window and at the exact window-edge crossings
    lo, hi = settings[SET["window_lo"]], settings[SET["window_hi"]]
    M = xs[..., X["M"]]
    seize = np.max(np.where((delta >= lo) & (delta <= hi), M, -np.inf), axis=1)
    for edge in (lo, hi):
        idx, m_edge = _edge_torque(params, settings, time, delta, states, th3_0, edge)
        np.maximum.at(seize, idx, m_edge)
    out[:, O["seizure_torque"]] = np.where(np.isinf(seize), np.nan, seize)
    for h in "BCD":
        out[:, O[f"peak_hinge_{h}_force"]] = np.max(ch[..., C[f"hinge_{h}_force"]], axis=1)
    out[:, O["peak_track_force"]] = np.max(np.abs(ch[..., C["track_force"]]), axis=1)
    out[:, O["peak_flap_omega"]] = np.max(np.abs(ch[..., C["flap_omega"]]), axis=1)
    out[:, O["peak_flap_alpha"]] = np.max(np.abs(ch[..., C["flap_alpha"]]), axis=1)
    out[:, O["end_deflection_deg"]] = ch[:, -1, C["deflection_deg"]]
    out[:, O["end_flap_omega"]] = ch[:, -1, C["flap_omega"]]
    out[:, O["end_flap_alpha"]] = ch[:, -1, C["flap_alpha"]]
    out[:, O["max_loop_residual"]] = np.max(residual, axis=1)
    out[:, O["retracted_th3"]] = th3_0

    failed = status != STATUS["ok"]
    status[~failed & ~np.all(np.isfinite(out), axis=1)] = STATUS["non_finite"]
    out[status != STATUS["ok"]] = np.nan
    return {"time": time, "channels": ch, "state": states, "x": xs, "outputs": out, "status": status}
