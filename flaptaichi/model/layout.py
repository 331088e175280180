"""Column layouts shared by the sampler, the kernel, the NumPy reference and the store.

One sample of the mechanism is one row of a float64 parameter table; one kernel output channel is one
slot of the per-step channel array. Angles in the table are in radians, lengths in m, masses in kg,
inertias in kg m^2, forces in N.
"""
from __future__ import annotations

HINGES = ("O", "A", "B", "C", "D", "E")

#: Per-sample parameter table, column order. Derived columns (rc*, I*) are filled by the sampler.
PARAM_NAMES: tuple[str, ...] = (
    "l1", "l2", "l3", "l4", "l5",          # link lengths, m
    "w1", "w2", "w3",                      # fixed hinge E = (w1, -w2); track height at x = 0, m
    "alpha",                               # track angle to the chord, rad
    "F",                                   # aerodynamic load at K along C->K, N
    *(f"e{axis}_{h}" for h in HINGES for axis in "xy"),  # hinge clearance offsets, m
    "m1", "m2", "m3", "m4", "m5",          # masses, kg
    "rc1", "rc2", "rc3", "rc5",            # centroid distances, m
    "I1", "I2", "I3", "I5",                # inertias about the centroid, kg m^2
    "theta_c", "theta_k",                  # flap angles, rad
    "g",                                   # gravity, m/s^2
    "mu",                                  # track friction coefficient
)
P = {name: i for i, name in enumerate(PARAM_NAMES)}
N_PARAMS = len(PARAM_NAMES)

#: The 28 unknowns of the dynamic system, in the order of docs/model.md, "Unknowns".
UNKNOWNS: tuple[str, ...] = (
    "F01x", "F01y", "F12x", "F12y", "F23x", "F23y", "F34x", "F34y", "F35x", "F35y", "F05x", "F05y",
    "FN", "M", "alpha2", "alpha3", "alpha4", "alpha5", "xc_dd", "yc_dd",
    "a1x", "a1y", "a2x", "a2y", "a3x", "a3y", "a5x", "a5y",
)
X = {name: i for i, name in enumerate(UNKNOWNS)}
N_UNKNOWNS = len(UNKNOWNS)
#: Units of the unknowns: joint forces and FN (N), the drive torque (N m), angular (rad/s^2) and linear (m/s^2)
#: accelerations.
UNKNOWN_UNITS = {name: "N" if name.startswith("F") else "N m" if name == "M" else
                 "rad/s^2" if name.startswith("alpha") else "m/s^2" for name in UNKNOWNS}

#: Per-step output channels: (name, unit).
CHANNELS: tuple[tuple[str, str], ...] = (
    ("crank_angle_deg", "deg"),
    ("deflection_deg", "deg"),
    ("flap_omega", "deg/s"),
    ("flap_alpha", "deg/s^2"),
    ("hinge_B_force", "N"),
    ("hinge_C_force", "N"),
    ("hinge_D_force", "N"),
    ("hinge_B_angle_deg", "deg"),
    ("hinge_C_angle_deg", "deg"),
    ("hinge_D_angle_deg", "deg"),
    ("track_force", "N"),
    ("drive_torque", "N m"),
    ("loop_residual", "m"),
)
C = {name: i for i, (name, _) in enumerate(CHANNELS)}
N_CHANNELS = len(CHANNELS)

#: Kinematic state per step (trace output): crank, then q = (th2, th3, th5, s) and rates.
STATE_NAMES: tuple[str, ...] = (
    "th1", "omega1", "alpha1", "th2", "th3", "th5", "s", "omega2", "omega3", "omega5", "s_dot",
)
S = {name: i for i, name in enumerate(STATE_NAMES)}
N_STATE = len(STATE_NAMES)
#: Units of the state: angles (rad), angular rates (rad/s, rad/s^2), the carriage position s (m) and rate (m/s).
STATE_UNITS = {name: "m" if name == "s" else "m/s" if name == "s_dot" else "rad/s^2" if name.startswith("alpha")
               else "rad/s" if name.startswith("omega") else "rad" for name in STATE_NAMES}

#: Per-sample scalar outputs: (name, unit).
SAMPLE_OUTPUTS: tuple[tuple[str, str], ...] = (
    ("takeoff_deflection_deg", "deg"),     # the sample's own delta at the take-off crank angle
    ("seizure_torque", "N m"),             # max signed M while delta is in the seizure window
    ("peak_hinge_B_force", "N"),
    ("peak_hinge_C_force", "N"),
    ("peak_hinge_D_force", "N"),
    ("peak_track_force", "N"),             # max |FN|
    ("peak_flap_omega", "deg/s"),          # max |flap angular velocity| over the stroke
    ("peak_flap_alpha", "deg/s^2"),        # max |flap angular acceleration| over the stroke
    ("end_deflection_deg", "deg"),
    ("end_flap_omega", "deg/s"),
    ("end_flap_alpha", "deg/s^2"),
    ("max_loop_residual", "m"),
    ("retracted_th3", "rad"),
    # Archard wear work over the stroke (trapezoid on the time grid): at each hinge the integral of |F| |omega_rel|,
    # the contact force times the relative rotation rate of the two bodies at the pin (N rad); WEAR_FORCES says
    # which force and WEAR_RATES which rate.
    *((f"wear_work_{h}", "N rad") for h in HINGES),
    # direction of the integral of |omega_rel| F (the force-work-weighted mean direction of the contact force,
    # deg from +X): the pin wears its bushing where it pushes
    *((f"wear_direction_{h}_deg", "deg") for h in HINGES),
    ("track_wear_work", "J"),              # integral of |FN| |s_dot| over the stroke (roller on track)
)
O = {name: i for i, (name, _) in enumerate(SAMPLE_OUTPUTS)}
N_OUTPUTS = len(SAMPLE_OUTPUTS)

#: Per hinge, the force whose direction the hinge's wear offset follows: the force on the body that carries the
#: hinge's offset point (docs/model.md, "Hinge clearance": O' on the crank, A' on link 2, B' on the flap, the track
#: point on the carriage, D' on the flap, E' on link 5), as (unknown x-index, sign). The carriage feels -F34.
WEAR_FORCES: dict[str, tuple[str, float]] = {
    "O": ("F01x", 1.0), "A": ("F12x", 1.0), "B": ("F23x", 1.0), "C": ("F34x", -1.0), "D": ("F35x", 1.0),
    "E": ("F05x", 1.0),
}
#: Per hinge, the relative rotation rate of its two bodies as weights on (omega1, omega2, omega3, omega5): the
#: carriage and the ground do not rotate.
WEAR_RATES: dict[str, tuple[float, float, float, float]] = {
    "O": (1.0, 0.0, 0.0, 0.0), "A": (-1.0, 1.0, 0.0, 0.0), "B": (0.0, -1.0, 1.0, 0.0), "C": (0.0, 0.0, 1.0, 0.0),
    "D": (0.0, 0.0, 1.0, -1.0), "E": (0.0, 0.0, 0.0, 1.0),
}

#: Sample status codes: 1 the position analysis failed (at the retracted angle or at a step); 2 a pivot of the
#: 28x28 solve vanished; 3 a channel came out NaN or infinite; 4 a seizure-window edge or the take-off position
#: could not be located (or was never reached); 5 (set by the Monte Carlo job, never by a kernel) the sample's
#: inputs are outside physical bounds, whatever the kernel computed for them.
STATUS = {"ok": 0, "failed_to_assemble": 1, "singular_system": 2, "non_finite": 3, "failed_to_locate": 4,
          "invalid_input": 5}  # 5: a sampled input outside physical bounds (sampling.physical); not simulated

#: Run settings passed to the kernel as one float64 array (angles in rad, times in s).
SETTING_NAMES: tuple[str, ...] = (
    "th1_retracted",        # crank angle at t = 0 (start of extension), rad
    "th1_stroke",           # crank travel of the extension stroke (end minus start), rad
    "stroke_time",          # duration of the extension stroke, s
    "th1_takeoff",          # crank angle of the take-off position, rad
    "window_lo",            # seizure window, lower deflection edge, rad
    "window_hi",            # seizure window, upper deflection edge, rad
    "th1_branch",           # crank angle of the branch seed, rad
    "th2_branch", "th3_branch", "th5_branch", "s_branch",  # branch seed (rad, rad, rad, m)
    "assembly_increment",   # crank increment of the continuation from the seed to the retracted angle, rad
    "newton_tol",           # position Newton tolerance on the loop residual, m
    "newton_max_iter",      # Newton iteration cap
    "locate_tol",           # tolerance of the window-edge and take-off location (deflection or crank angle), rad
    "velocity_deadband",    # |s_dot| below this is rest: no kinetic friction, m/s
    "pivot_tol",            # |pivot| below this: singular system
    "project",              # 1: project onto the position/velocity constraints after each step; 0: free integration
    "integrator",           # 0: classical RK4; 1: Taylor step from the solved accelerations (global order 1)
    "stroke_direction",     # -1: retraction (full back to retracted); any other value: extension
)
STROKES = ("extension", "retraction")   # stroke_direction +1, -1
INTEGRATORS = ("rk4", "taylor")
SET = {name: i for i, name in enumerate(SETTING_NAMES)}
N_SETTINGS = len(SETTING_NAMES)
