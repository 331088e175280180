"""Wear projection (paper, Fig. 9): hinge C wear projected on the track/roller wear direction.

Conventions (docs/model.md, "Frame and conventions": X aft, Y up, angles from +X counter-clockwise). The track is
y = w3 - tan(α) x; as the track and roller wear, the carriage sinks along the track's inward normal
-n = -(sin α, cos α), i.e. at the angle α from the downward chord normal (-90°), on the forward (-X) side. The
hinge C wear vector e lies along the force the flap exerts on the carriage, direction φ_C (about -102..-114°
here, also down and forward). γ is the angle between e and the downward chord normal, measured in the same sense
as α (towards -X):

    γ = -90° - φ_C            (|γ| = |φ_C - (-90°)|; γ ≈ +12..+24° for φ_C = -102..-114°)
    Δ1 = |e| cos(γ - α),  Δ = Δ1 + Δ2,  and the mean of w3 is lowered by Δ.

(Measuring γ as φ_C + 90° while keeping α = +15° would compare angles on opposite sides of the normal.)
φ_C is the force-magnitude-weighted mean direction over the stroke: the direction of Σ |F_C| e(φ_C) over the
time steps.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flaptaichi.model.config import Config


@dataclass(frozen=True)
class WearProjection:
    hinge_wear: float          # |e|, m
    track_wear: float          # Δ2, m
    gamma_deg: float           # angle of e from the downward chord normal (same sense as α)
    alpha_deg: float           # track angle to the chord
    delta1: float              # |e| cos(γ - α), m
    delta: float               # Δ1 + Δ2, m
    w3_mean_after: float       # w3 nominal - Δ, m
    w3_nominal: float = math.nan


def contact_direction_deg(channels: dict[str, np.ndarray]) -> float:
    """Force-weighted mean direction (deg from +X) of the flap's force on the carriage at hinge C."""
    try:
        force = np.abs(np.asarray(channels["hinge_C_force"], dtype=float))
        angle = np.radians(np.asarray(channels["hinge_C_angle_deg"], dtype=float))
    except KeyError as exc:
        raise ValueError(f"channels must hold hinge_C_force and hinge_C_angle_deg, missing {exc}") from None
    ok = np.isfinite(force) & np.isfinite(angle)
    if force.shape != angle.shape or not np.any(force[ok] > 0):
        raise ValueError("hinge_C_force and hinge_C_angle_deg must be curves of one shape with some force")
    return math.degrees(math.atan2(float(np.sum(force[ok] * np.sin(angle[ok]))),
                                   float(np.sum(force[ok] * np.cos(angle[ok])))))


def gamma_from_direction(direction_deg: float) -> float:
    """γ = -90° - φ_C, wrapped to (-180°, 180°]."""
    g = (-90.0 - direction_deg) % 360.0
    return g - 360.0 if g > 180.0 else g


def contact_angle_gamma_deg(channels: dict[str, np.ndarray]) -> float:
    """γ (deg) of hinge C's wear vector from the downward chord normal, from curves of hinge_C_force/angle."""
    return gamma_from_direction(contact_direction_deg(channels))


def project_wear(hinge_wear: float, track_wear: float, gamma_deg: float, alpha_deg: float,
                 w3_nominal: float) -> WearProjection:
    """Δ1 = |e| cos(γ - α), Δ = Δ1 + Δ2, w3's mean after wear = w3_nominal - Δ."""
    for name, value in (("hinge_wear", hinge_wear), ("track_wear", track_wear)):
        if not math.isfinite(value) or value < 0:
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    for name, value in (("gamma_deg", gamma_deg), ("alpha_deg", alpha_deg), ("w3_nominal", w3_nominal)):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
    delta1 = abs(hinge_wear) * math.cos(math.radians(gamma_deg - alpha_deg))
    delta = delta1 + track_wear
    return WearProjection(float(hinge_wear), float(track_wear), float(gamma_deg), float(alpha_deg), delta1, delta,
                          w3_nominal - delta, float(w3_nominal))


def projection_for(channels: dict[str, np.ndarray], config: Config, hinge_wear: float,
                   track_wear: float) -> WearProjection:
    """The projection with γ from hinge-C curves (a result's mean curves or a nominal run) and α, w3 of config."""
    return project_wear(hinge_wear, track_wear, contact_angle_gamma_deg(channels),
                        config.mechanism.alpha_deg.nominal, config.mechanism.w3.nominal)
