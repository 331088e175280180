"""The paper's published numbers and claims, and the prototype reference figures, as data (one place).

Paper: *Analysis of Flap Mechanism Reliability* (Tables 2 and 3, the text of sections 3.2 and 4). Reference:
the project's vectorised NumPy prototype of the same model (docs/model.md, "Prototype reference figures").
"""
from __future__ import annotations

#: Table 2: reliability of flap deflection accuracy (μ = 0.05, [Δθ] = 1.5°, m = 1e5) by wear Δ (m).
TABLE2: dict[float, float] = {0.000: 0.99995, 0.004: 0.99915, 0.008: 0.98090, 0.012: 0.84414,
                              0.016: 0.48511, 0.020: 0.14292}
TABLE2_CONDITIONS = {"mu": 0.05, "deflection_error_deg": 1.5}
#: Table 3: reliability against seizure (Δ = 0.012, [T] = 9 N m, m = 1e5) by friction coefficient μ.
TABLE3: dict[float, float] = {0.14: 1.0, 0.16: 0.99456, 0.18: 0.81690, 0.20: 0.25962, 0.22: 0.01658,
                              0.24: 0.00014, 0.26: 0.0}
TABLE3_CONDITIONS = {"wear": 0.012, "seizure_torque": 9.0}

CV_STABLE_FROM = 8e4                    # Fig. 4: c.o.v. "stable nearly constant" beyond 8e4 simulations
PEAK_ERROR_BAND_DEG = (14.0, 20.0)      # Fig. 5 / 4.1: mean error and std of δ peak at δ = 14..20°
HINGE_C_ANGLE_DEG = (-97.0, -91.0)      # Fig. 6: direction of the contact force at C
SEIZURE_WINDOW_DEG = (8.0, 12.0)        # Fig. 8 / 4.2: maximum drive torque at δ = 8..12°
CLAIMS = {
    "cv": "coefficient of variation stable beyond 8×10⁴ simulations",
    "error_peak": "mean error and std of δ peak together at δ = 14–20°",
    "C_ratio": "peak force at C ≈ 3 × B and D",
    "track": "track peak only slightly above B and D",
    "C_direction": "−91…−97°",
    "torque": "maximum drive torque at δ = 8–12°",
}

# The prototype's figures: nominal extension, μ = 0.05.
REFERENCE_PEAK_FORCE = {"B": 113.0, "C": 202.0, "D": 58.0, "track": 295.0}
REFERENCE_C_DIRECTION_DEG = (-114.0, -102.0)
REFERENCE_TORQUE_RANGE = (-40.9, 6.6)
REFERENCE_STD_PEAK_DEG = 22.0   # relative to the sample's own retracted position (17° in absolute attitude)
REFERENCE_TABLE2 = {0.0: 1.00000, 0.004: 0.99982, 0.008: 0.99229, 0.012: 0.91323, 0.016: 0.61314, 0.020: 0.22335}
REFERENCE_TABLE3 = {0.14: 1.000, 0.16: 1.000, 0.18: 0.944, 0.20: 0.011, 0.22: 0.0, 0.24: 0.0, 0.26: 0.0}


def lookup(table: dict[float, float], value: float) -> float | None:
    """table[value] for a float key within 1e-9 of value, else None."""
    for key, r in table.items():
        if abs(key - value) < 1e-9:
            return r
    return None
