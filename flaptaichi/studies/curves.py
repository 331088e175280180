"""Curves along the extension stroke of a Monte Carlo result, against the nominal deflection.

- `error_curves` (paper, Fig. 5): mean error (the samples' mean minus the nominal design's value, step by step)
  and standard deviation of the flap's deflection δ, angular velocity ω and angular acceleration α.
- `force_families` (paper, Figs. 6-8): the stored sample curves ("error families"), their mean and the nominal
  curve of the hinge B, C, D forces and directions, the track support force and the drive torque, with the
  peak ratios and ranges the paper quotes.

The x axis is the nominal design's δ at the same time step (`result.nominal['deflection_deg']`), i.e. δ relative
to the flap's own retracted attitude. The nominal design is the unworn one, so with wear the mean error includes
the wear's shift.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flaptaichi.storage.schema import STAT_UNITS
from flaptaichi.storage.store import MCResult
from flaptaichi.studies.convergence import StudyError

#: Study variable -> channel.
ERROR_CHANNELS = {"deflection": "deflection_deg", "omega": "flap_omega", "alpha": "flap_alpha"}
FAMILY_CHANNELS = ("hinge_B_force", "hinge_C_force", "hinge_D_force", "hinge_B_angle_deg", "hinge_C_angle_deg",
                   "hinge_D_angle_deg", "track_force", "drive_torque")
PEAK_FORCES = {"B": "hinge_B_force", "C": "hinge_C_force", "D": "hinge_D_force", "track": "track_force"}


def _curve(result: MCResult, where: str, channel: str, key: str | None = None) -> np.ndarray:
    try:
        group = getattr(result, where)[channel]
        return np.asarray(group[key] if key else group, dtype=float)
    except KeyError:
        name = f"/{where}/{channel}" + (f"/{key}" if key else "")
        raise StudyError(f"file {str(result.path)!r}: has no {name}") from None


@dataclass
class ErrorCurves:
    """Mean error and std of δ, ω, α along the stroke versus the nominal δ (Fig. 5)."""

    nominal_deflection_deg: np.ndarray     # (steps+1,)
    mean_error: dict[str, np.ndarray]      # 'deflection', 'omega', 'alpha': stats mean - nominal
    std: dict[str, np.ndarray]             # same keys: stats std
    units: dict[str, str]
    peak_std_at_deg: float                 # nominal δ where the std of δ is largest
    peak_mean_error_at_deg: float          # nominal δ where |mean error of δ| is largest
    peak_std: float = float("nan")         # that largest std of δ, deg
    peak_mean_error: float = float("nan")  # that mean error of δ (signed), deg


def error_curves(result: MCResult) -> ErrorCurves:
    """Fig. 5 of a result: per step, mean(sample) - nominal and std(sample) of δ, ω, α."""
    x = _curve(result, "nominal", "deflection_deg")
    mean_error = {key: _curve(result, "stats", ch, "mean") - _curve(result, "nominal", ch)
                  for key, ch in ERROR_CHANNELS.items()}
    std = {key: _curve(result, "stats", ch, "std") for key, ch in ERROR_CHANNELS.items()}
    i_std = int(np.nanargmax(std["deflection"]))
    i_mean = int(np.nanargmax(np.abs(mean_error["deflection"])))
    return ErrorCurves(x, mean_error, std, {key: STAT_UNITS[ch] for key, ch in ERROR_CHANNELS.items()},
                       float(x[i_std]), float(x[i_mean]), float(std["deflection"][i_std]),
                       float(mean_error["deflection"][i_mean]))


@dataclass
class ForceFamilies:
    """Sample curves, mean and nominal of the hinge forces/directions, track force and torque (Figs. 6-8)."""

    nominal_deflection_deg: np.ndarray
    family: dict[str, np.ndarray]          # channel -> (K, steps+1), the first K samples (K may be 0)
    mean: dict[str, np.ndarray]            # channel -> (steps+1,), over all ok samples
    nominal: dict[str, np.ndarray]         # channel -> (steps+1,), the nominal design
    peak_mean_force: dict[str, float]      # 'B', 'C', 'D', 'track' -> max over the stroke of |mean force|
    ratio_C_to_B: float
    ratio_C_to_D: float
    hinge_C_angle_range_deg: tuple[float, float]  # (min, max) of the mean direction at C over the stroke
    torque_range: tuple[float, float]             # (min, max) of the mean drive torque, N m
    units: dict[str, str] | None = None


def force_families(result: MCResult) -> ForceFamilies:
    """Figs. 6-8 of a result, with peak mean hinge C force over B and over D, and the direction range at C."""
    x = _curve(result, "nominal", "deflection_deg")
    mean = {ch: _curve(result, "stats", ch, "mean") for ch in FAMILY_CHANNELS}
    nominal = {ch: _curve(result, "nominal", ch) for ch in FAMILY_CHANNELS}
    family = {ch: (np.asarray(result.family[ch], dtype=float) if ch in result.family else np.empty((0, len(x))))
              for ch in FAMILY_CHANNELS}
    peak = {key: float(np.nanmax(np.abs(mean[ch]))) for key, ch in PEAK_FORCES.items()}
    angle_c, torque = mean["hinge_C_angle_deg"], mean["drive_torque"]
    return ForceFamilies(
        x, family, mean, nominal, peak, peak["C"] / peak["B"], peak["C"] / peak["D"],
        (float(np.nanmin(angle_c)), float(np.nanmax(angle_c))), (float(np.nanmin(torque)), float(np.nanmax(torque))),
        {ch: STAT_UNITS[ch] for ch in FAMILY_CHANNELS})
