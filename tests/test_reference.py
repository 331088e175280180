"""Checks of the NumPy reference (flaptaichi.reference) against docs/model.md's nominal figures and physics."""
from __future__ import annotations

import numpy as np
import pytest

from flaptaichi.model.layout import HINGES, N_PARAMS, N_SETTINGS, SET, STATUS, C, O, P, S, X
from flaptaichi.reference import numpy_model as ref

N_STEPS = 400


def nominal_params(mu: float = 0.05) -> np.ndarray:
    """One nominal parameter row (docs/model.md, "Parameters"), zero clearances."""
    row = np.zeros(N_PARAMS)
    values = {
        "l1": 0.447, "l2": 1.070, "l3": 0.653, "l4": 1.007, "l5": 0.700,
        "w1": 2.010, "w2": 0.243, "w3": 0.648, "alpha": np.radians(15.0), "F": 15.0,
        "m1": 2.0, "m2": 4.0, "m3": 10.0, "m4": 10.0, "m5": 4.0,
        "rc3": 0.61, "I3": 1.5, "theta_c": np.radians(165.32), "theta_k": np.radians(105.0),
        "g": 9.81, "mu": mu,
    }
    for name, value in values.items():
        row[P[name]] = value
    for i, m in ((1, 2.0), (2, 4.0), (5, 4.0)):
        length = values[f"l{i}"]
        row[P[f"rc{i}"]] = length / 2.0
        row[P[f"I{i}"]] = m * length**2 / 12.0
    return row[None, :]


def nominal_settings() -> np.ndarray:
    """Nominal run settings (docs/model.md, "Motion law"): extension from -160 deg to -37.95 deg in 2 s."""
    s = np.zeros(N_SETTINGS)
    values = {
        "th1_retracted": np.radians(-160.0), "th1_stroke": np.radians(-37.95 + 160.0), "stroke_time": 2.0,
        "th1_takeoff": np.radians(-67.87), "window_lo": np.radians(8.0), "window_hi": np.radians(12.0),
        "th1_branch": np.radians(-120.0), "th2_branch": np.radians(33.0), "th3_branch": np.radians(19.0),
        "th5_branch": np.radians(20.0), "s_branch": 1.41, "assembly_increment": np.radians(1.0),
        "newton_tol": 1e-12, "newton_max_iter": 30, "velocity_deadband": 1e-9, "pivot_tol": 1e-12,
        "project": 1.0,
    }
    for name, value in values.items():
        s[SET[name]] = value
    return s


def random_params(n: int, mu: float, seed: int = 1) -> np.ndarray:
    """Nominal row followed by n samples: tolerances / 3 normal, clearances N(0, (0.001/3)^2)."""
    rng = np.random.default_rng(seed)
    base = nominal_params(mu)
    rows = np.repeat(base, n + 1, axis=0)
    tol = {"l1": 0.004, "l2": 0.010, "l3": 0.006, "l4": 0.010, "l5": 0.007,
           "w1": 0.010, "w2": 0.002, "w3": 0.002, "alpha": np.radians(0.1), "F": 1.0}
    for name, t in tol.items():
        rows[1:, P[name]] += rng.normal(0.0, t / 3.0, n)
    for h in HINGES:
        for axis in "xy":
            rows[1:, P[f"e{axis}_{h}"]] = rng.normal(0.0, 0.001 / 3.0, n)
    for i, m in ((1, 2.0), (2, 4.0), (5, 4.0)):
        rows[:, P[f"rc{i}"]] = rows[:, P[f"l{i}"]] / 2.0
        rows[:, P[f"I{i}"]] = m * rows[:, P[f"l{i}"]] ** 2 / 12.0
    return rows


@pytest.fixture(scope="module")
def nominal() -> dict[str, np.ndarray]:
    return ref.simulate(nominal_params(), nominal_settings(), N_STEPS)


@pytest.fixture(scope="module", params=[0.05, 0.19])
def random_run(request) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    params = random_params(20, request.param)
    return params, ref.simulate(params, nominal_settings(), N_STEPS)


def _assembled(th1_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Nominal params and the nominal q (1, 4) at crank angle th1_deg, by continuation from retracted."""
    params, settings = nominal_params(), nominal_settings()
    out = ref.simulate(params, settings, 40)
    q = out["state"][:, -1, S["th2"]:S["s"] + 1]
    q, conv = ref.solve_positions(params, np.radians(th1_deg), q, settings)
    assert conv.all()
    return params, q


def _deflection_deg(th1_deg: float, th3_0: float) -> float:
    _, q = _assembled(th1_deg)
    return float(-np.degrees(q[0, 1] - th3_0))


def test_nominal_status_and_residual(nominal):
    assert nominal["status"][0] == STATUS["ok"]
    assert np.all(np.isfinite(nominal["outputs"]))
    assert nominal["outputs"][0, O["max_loop_residual"]] <= 1e-9
    assert np.max(nominal["channels"][..., C["loop_residual"]]) <= 1e-9


def test_nominal_deflection(nominal):
    th3_0 = nominal["outputs"][0, O["retracted_th3"]]
    assert nominal["outputs"][0, O["takeoff_deflection_deg"]] == pytest.approx(20.0, abs=0.05)
    assert nominal["outputs"][0, O["end_deflection_deg"]] == pytest.approx(38.0, abs=0.05)
    assert _deflection_deg(-67.87, th3_0) == pytest.approx(20.0, abs=0.05)
    assert _deflection_deg(-37.95, th3_0) == pytest.approx(38.0, abs=0.05)


def test_nominal_peaks_and_torque(nominal):
    out, ch = nominal["outputs"][0], nominal["channels"][0]
    assert out[O["peak_hinge_B_force"]] == pytest.approx(113.0, rel=0.02)
    assert out[O["peak_hinge_C_force"]] == pytest.approx(202.0, rel=0.02)
    assert out[O["peak_hinge_D_force"]] == pytest.approx(58.0, rel=0.02)
    assert out[O["peak_track_force"]] == pytest.approx(295.0, rel=0.02)
    m = ch[:, C["drive_torque"]]
    assert m.min() == pytest.approx(-40.9, rel=0.02)
    assert m.max() == pytest.approx(6.6, rel=0.02)


def test_seizure_torque_includes_window_edges(nominal):
    """T >= every in-window step value and is M at the exact lower edge (M falls with delta there)."""
    ch = nominal["channels"][0]
    d, m = ch[:, C["deflection_deg"]], ch[:, C["drive_torque"]]
    inside = (d >= 8.0) & (d <= 12.0)
    t = nominal["outputs"][0, O["seizure_torque"]]
    assert t >= m[inside].max()
    k = np.flatnonzero(d < 8.0)[-1]
    m_edge = m[k] + (m[k + 1] - m[k]) * (8.0 - d[k]) / (d[k + 1] - d[k])
    assert t == pytest.approx(m_edge, abs=1e-3)


def test_power_balance_nominal(nominal):
    res, scale = ref.power_residual(nominal_params(), nominal["state"], nominal["x"])
    assert np.all(np.abs(res[:, 1:-1]) <= 1e-9 * scale[:, 1:-1])


def test_power_balance_random(random_run):
    params, out = random_run
    assert np.all(out["status"] == STATUS["ok"])
    res, scale = ref.power_residual(params, out["state"], out["x"])
    assert np.all(np.abs(res[:, 1:-1]) <= 1e-9 * scale[:, 1:-1])
    assert np.all(out["outputs"][:, O["max_loop_residual"]] <= 1e-9)


def test_fn_sign_and_friction(random_run):
    """FN re-solve: the carriage friction row uses mu|FN|, so solving with the other sign is inconsistent."""
    params, out = random_run
    x = out["x"][:, 1:-1].reshape(-1, len(X))
    state = out["state"][:, 1:-1].reshape(-1, len(S))
    prm = np.repeat(params, out["x"].shape[1] - 2, axis=0)
    sgn = np.sign(x[:, X["FN"]])
    A, b = ref.assemble_system(prm, state, sgn, nominal_settings()[SET["velocity_deadband"]])
    assert np.max(np.abs(np.einsum("nij,nj->ni", A, x) - b)) <= 1e-9 * np.max(np.abs(b))


def test_velocities_match_finite_differences():
    params, settings = random_params(5, 0.05, seed=7), nominal_settings()
    out = ref.simulate(params, settings, 20)
    h = 1e-6
    for k in (5, 10, 15):
        st = out["state"][:, k]
        th1, w1 = st[:, S["th1"]], st[:, S["omega1"]]
        q = st[:, S["th2"]:S["s"] + 1]
        qp, cp = ref.solve_positions(params, th1 + h, q, settings)
        qm, cm = ref.solve_positions(params, th1 - h, q, settings)
        assert cp.all() and cm.all()
        fd = (qp - qm) / (2.0 * h) * w1[:, None]
        qdot = ref.solve_velocities(params, th1, w1, q)
        np.testing.assert_allclose(qdot, fd, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(st[:, S["omega2"]:S["s_dot"] + 1], qdot, rtol=1e-12, atol=1e-14)


def test_motion_law_derivatives():
    settings = nominal_settings()
    t = np.linspace(0.1, 1.9, 7)
    h = 1e-5
    th, w, a = ref.motion(settings, t)
    thp, wp, _ = ref.motion(settings, t + h)
    thm, wm, _ = ref.motion(settings, t - h)
    np.testing.assert_allclose(w, (thp - thm) / (2 * h), rtol=1e-8)
    np.testing.assert_allclose(a, (wp - wm) / (2 * h), rtol=1e-6, atol=1e-8)
    th_end = ref.motion(settings, np.array([0.0, 2.0]))[0]
    np.testing.assert_allclose(np.degrees(th_end), [-160.0, -37.95])


def test_assembly_failure_is_flagged():
    params = np.repeat(nominal_params(), 2, axis=0)
    params[1, P["l5"]] = 5.0  # cannot close loop 2
    out = ref.simulate(params, nominal_settings(), 10)
    assert out["status"][0] == STATUS["ok"]
    assert out["status"][1] == STATUS["failed_to_assemble"]
    assert np.all(np.isnan(out["outputs"][1]))


def test_negative_normal_force_resolve():
    """Where FN < 0 the re-solve with sgn(FN) = -1 keeps friction at mu|FN| against the motion (power balance)."""
    params = nominal_params(0.19)
    params[0, P["g"]] = -40.0  # gravity pulling the carriage off its track
    out = ref.simulate(params, nominal_settings(), 40)
    fn = out["x"][0, 1:-1, X["FN"]]
    assert np.any(fn < 0.0)
    res, scale = ref.power_residual(params, out["state"], out["x"])
    assert np.all(np.abs(res[:, 1:-1]) <= 1e-9 * scale[:, 1:-1])


def test_singular_configuration_gives_nan():
    """th2 = th3 and th5 = th4 make the loop Jacobian, hence the 28 x 28 system, singular."""
    params, settings = nominal_params(), nominal_settings()
    state = np.zeros((1, len(S)))
    state[0, [S["th1"], S["th2"], S["th3"], S["th5"], S["s"]]] = [-2.0, 0.3, 0.3, 0.3 + params[0, P["theta_c"]], 1.3]
    state[0, [S["omega1"], S["omega2"], S["s_dot"]]] = [0.5, 0.1, 0.2]
    assert np.all(np.isnan(ref.solve_dynamics(params, state, settings)))
