"""The full kernel's 28-unknown solve at given kinematic states, and the limit-state kernel's friction line at
given instants and positions: batched checks of the solves (tests, bench)."""
import taichi as ti

from flaptaichi.model.layout import N_PARAMS, N_SETTINGS, N_UNKNOWNS, S

from .dynamics import force_line, solve_dynamics
from .kinematics import motion, solve_velocities


@ti.kernel
def solve_states(params: ti.types.ndarray(dtype=ti.f64, ndim=2), states: ti.types.ndarray(dtype=ti.f64, ndim=2),
                 settings: ti.types.ndarray(dtype=ti.f64, ndim=1), x: ti.types.ndarray(dtype=ti.f64, ndim=2),
                 ok: ti.types.ndarray(dtype=ti.i32, ndim=1)):
    """x (N, 28) in layout.UNKNOWNS order and ok (N,) for row i's parameters and state (layout.STATE_NAMES)."""
    for i in range(params.shape[0]):
        p = ti.Vector([params[i, j] for j in ti.static(range(N_PARAMS))])
        st = ti.Vector([settings[j] for j in ti.static(range(N_SETTINGS))])
        q = ti.Vector([states[i, S["th2"]], states[i, S["th3"]], states[i, S["th5"]], states[i, S["s"]]])
        qd = ti.Vector([states[i, S["omega2"]], states[i, S["omega3"]], states[i, S["omega5"]], states[i, S["s_dot"]]])
        xi, solved = solve_dynamics(p, st, states[i, S["th1"]], states[i, S["omega1"]], states[i, S["alpha1"]], q, qd)
        for j in ti.static(range(N_UNKNOWNS)):
            x[i, j] = xi[j]
        ok[i] = solved


@ti.kernel
def force_lines(params: ti.types.ndarray(dtype=ti.f64, ndim=2), times: ti.types.ndarray(dtype=ti.f64, ndim=1),
                positions: ti.types.ndarray(dtype=ti.f64, ndim=2), settings: ti.types.ndarray(dtype=ti.f64, ndim=1),
                lines: ti.types.ndarray(dtype=ti.f64, ndim=2), ok: ti.types.ndarray(dtype=ti.i32, ndim=1)):
    """lines (N, 4) = (FN0 N, M0 N m, zFN, zM N m) and ok (N,) of the limit-state kernel's force_line for row i's
    parameters at time times[i] (s) of the stroke and position positions[i] = (th2, th3, th5, s) (rad, m), with
    the crank law and the velocity analysis as that kernel computes them."""
    for i in range(params.shape[0]):
        p = ti.Vector([params[i, j] for j in ti.static(range(N_PARAMS))])
        st = ti.Vector([settings[j] for j in ti.static(range(N_SETTINGS))])
        q = ti.Vector([positions[i, j] for j in ti.static(range(4))])
        th1, w1, a1 = motion(st, times[i])
        line, solved = force_line(p, st, th1, w1, a1, q, solve_velocities(p, th1, w1, q))
        for j in ti.static(range(4)):
            lines[i, j] = line[j]
        ok[i] = solved
