"""The full kernel's 28-unknown solve at given kinematic states: a batched check of the solve (tests, bench)."""
import taichi as ti

from flaptaichi.model.layout import N_PARAMS, N_SETTINGS, N_UNKNOWNS, S

from .dynamics import solve_dynamics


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
