"""The paper's figures 4-10 (and the Table 2 wear sweep) from the study dataclasses.

Every function takes a study result (flaptaichi.convergence, .curves, .wear, .sweeps) and returns a
`matplotlib.figure.Figure` built without pyplot, so nothing leaks into a global figure registry; save it with
`save(fig, path)`. The Agg canvas is attached explicitly. Paper values are drawn where the paper states them.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flaptaichi.model import paper
from flaptaichi.model.limit_states import LIMIT_STATES

DPI = 100

KIN = ("deflection", "omega", "alpha")
KIN_LABEL = {"deflection": "deflection δ", "omega": "angular velocity ω", "alpha": "angular acceleration α"}
KIN_SYMBOL = {"deflection": "δ", "omega": "ω", "alpha": "α"}
KIN_UNIT = {"deflection": "deg", "omega": "deg/s", "alpha": "deg/s²"}



HINGE_COLOURS = {"B": "tab:blue", "C": "tab:red", "D": "tab:green", "track": "tab:purple", "torque": "tab:brown"}
FAMILY_GREY = "0.55"


def new_figure(width: float, height: float) -> Figure:
    """A Figure with an Agg canvas, not registered with pyplot."""
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, path: str | Path, dpi: int = DPI) -> Path:
    """Write `fig` as PNG (white background) and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, facecolor="white")
    return path


def _unit(units: Mapping[str, str] | None, key: str, default: str) -> str:
    if units and key in units and units[key]:
        return str(units[key]).replace("^2", "²")
    return default


def _finite(values: Any) -> np.ndarray:
    return np.asarray(values, dtype=float)


def _band(ax, lo: float, hi: float, label: str, colour: str = "gold", alpha: float = 0.25, vertical: bool = True):
    if vertical:
        return ax.axvspan(lo, hi, color=colour, alpha=alpha, label=label, zorder=0)
    return ax.axhspan(lo, hi, color=colour, alpha=alpha, label=label, zorder=0)


# ------------------------------------------------------------------------------------------------ Fig. 4
def fig4_convergence(study: Any, limits: Any) -> Figure:
    """CV of delta, omega, alpha versus n (log x) and R versus n with its Clopper-Pearson band."""
    n = np.asarray(study.samples)
    curves = dict(getattr(study, "reliability", {}) or {})
    n_rel = max(1, len(curves))
    fig = new_figure(4.3 * max(3, n_rel), 7.4)
    grid = fig.add_gridspec(2, 3 * n_rel)
    final = getattr(study, "final_cv", {}) or {}
    stable = getattr(study, "stable_from", {}) or {}
    what = {"deflection": "δ at the stroke end", "omega": "peak ω over the stroke", "alpha": "peak |α| over the stroke"}
    for j, key in enumerate(KIN):
        ax = fig.add_subplot(grid[0, j * n_rel:(j + 1) * n_rel])
        cv = _finite(study.cv[key])
        ax.plot(n, cv, color="tab:blue", lw=1.6, label=f"c.o.v. of {what[key]}")
        if key in final and final[key] is not None and np.isfinite(final[key]):
            ax.axhline(final[key], color="0.3", ls=":", lw=1, label=f"final {final[key]:.4g}")
        s = stable.get(key)
        if s is not None:
            tol = getattr(study, "tolerance", None)
            within = f" (within {100 * tol:g} % of final)" if tol else ""
            ax.axvline(s, color="tab:green", ls="--", lw=1.2, label=f"stable from n = {int(s):,}{within}")
        if n.size and n.max() >= paper.CV_STABLE_FROM:
            ax.axvline(paper.CV_STABLE_FROM, color="tab:red", ls="-.", lw=1.2, label="paper: stable beyond 8×10⁴")
        ax.set_xscale("log")
        ax.set_xlabel("number of simulations n")
        ax.set_ylabel(f"c.o.v. of {KIN_SYMBOL[key]} (–)")
        ax.set_title(f"{KIN_LABEL[key]}: {what[key]}", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    for j, (name, curve) in enumerate(curves.items()):
        ax = fig.add_subplot(grid[1, 3 * j:3 * (j + 1)])
        ns = np.asarray(curve.samples)
        pf, k = 1.0 - np.asarray(curve.reliability), np.asarray(curve.failures)
        ax.fill_between(ns, 1.0 - np.asarray(curve.upper), 1.0 - np.asarray(curve.lower), color="tab:orange",
                        alpha=0.3, step="post", label="95 % Clopper–Pearson band")
        ax.step(ns, np.where(k > 0, pf, np.nan), where="post", color="tab:orange", lw=1.6, label="Pf = k/n")
        ax.step(ns, np.where(k > 0, np.nan, 1.0 - np.asarray(curve.lower)), where="post", color="tab:orange",
                lw=1.0, ls="--", label="no failure yet: upper bound")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("number of simulations n")
        ax.set_ylabel("Pf = 1 − R (log)")
        last = f"R = {curve.reliability[-1]:.5f}, k = {int(curve.failures[-1])} of n = {int(ns[-1]):,}"
        ax.set_title(f"{LIMIT_STATES[name].title(limits)}\n{last}", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    fig.suptitle("Fig. 4 — convergence of the Monte Carlo estimate (end δ; ω and α are stroke peaks, since the "
                 "rest-to-rest law ends with ω = α = 0)", fontsize=11)
    return fig


# ------------------------------------------------------------------------------------------------ Fig. 5
def fig5_error_curves(curves: Any) -> Figure:
    """Mean error and standard deviation of delta, omega, alpha versus the nominal deflection."""
    x = _finite(curves.nominal_deflection_deg)
    units = getattr(curves, "units", {}) or {}
    fig = new_figure(15, 5.2)
    axes = fig.subplots(1, 3)
    peak_std = getattr(curves, "peak_std_at_deg", None)
    peak_mean = getattr(curves, "peak_mean_error_at_deg", None)
    for ax, key in zip(axes, KIN, strict=False):
        unit = _unit(units, key, KIN_UNIT[key])
        mean, std = _finite(curves.mean_error[key]), _finite(curves.std[key])
        if key == "deflection":  # the paper's claim is about δ only
            _band(ax, *paper.PEAK_ERROR_BAND_DEG, "paper: δ error peaks at 14–20°")
        ax.plot(x, mean, color="tab:blue", lw=1.8, label=f"mean error (max |·| {np.nanmax(np.abs(mean)):.2g} {unit})")
        ax.plot(x, std, color="tab:red", lw=1.8, label=f"standard deviation (max {np.nanmax(std):.2g} {unit})")
        ax.axhline(0.0, color="0.4", lw=0.8)
        if key == "deflection":
            for value, colour, what in ((peak_std, "tab:red", "std"), (peak_mean, "tab:blue", "|mean|")):
                v = value.get(key) if isinstance(value, Mapping) else value
                if v is not None and np.isfinite(v):
                    ax.axvline(v, color=colour, ls="--", lw=1.1, label=f"peak {what} at δ = {v:.1f}°")
        else:
            for value, colour, what in ((peak_std, "tab:red", "std"), (peak_mean, "tab:blue", "|mean|")):
                if isinstance(value, Mapping) and value.get(key) is not None and np.isfinite(value[key]):
                    ax.axvline(value[key], color=colour, ls="--", lw=1.1, label=f"peak {what} at δ = {value[key]:.1f}°")
        ax.set_xlabel("nominal deflection δ (deg)")
        ax.set_ylabel(f"error of {KIN_SYMBOL[key]} ({unit})")
        ax.set_title(f"{KIN_LABEL[key]}", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle("Fig. 5 — mean error and standard deviation of the flap kinematics versus nominal deflection "
                 "(sample minus nominal at the same time)", fontsize=11)
    return fig


# ------------------------------------------------------------------------------------------------ families
def _family_x(families: Any, k: int) -> np.ndarray:
    return _finite(families.nominal_deflection_deg)


def _plot_family(ax, x: np.ndarray, family: np.ndarray, mean: np.ndarray | None, nominal: np.ndarray | None,
                 colour: str, label: str) -> None:
    family = np.asarray(family, dtype=float)
    if family.ndim == 2 and family.shape[0]:
        lines = ax.plot(x, family.T, color=FAMILY_GREY, lw=0.5, alpha=0.35)
        lines[0].set_label(f"family ({family.shape[0]} samples)")
    if mean is not None:
        ax.plot(x, mean, color=colour, lw=2.0, label=f"mean {label}")
    if nominal is not None:
        ax.plot(x, nominal, color="black", lw=1.3, ls="--", label=f"nominal {label}")


def _plot_deviation(ax, x: np.ndarray, family: np.ndarray, mean: np.ndarray | None, nominal: np.ndarray | None,
                    colour: str, unit: str, angle: bool = False) -> None:
    """The family's scatter made visible: each curve minus the nominal one (angles wrapped to +-180 deg)."""
    ax.axhline(0.0, color="black", lw=1.0, ls="--")
    if nominal is None:
        return
    def dev(values):
        d = np.asarray(values, dtype=float) - nominal
        return (d + 180.0) % 360.0 - 180.0 if angle else d
    family = np.asarray(family, dtype=float)
    if family.ndim == 2 and family.shape[0]:
        ax.plot(x, dev(family).T, color=FAMILY_GREY, lw=0.5, alpha=0.35)
    if mean is not None:
        ax.plot(x, dev(mean), color=colour, lw=1.6)
    ax.set_ylabel(f"curve − nominal ({unit})", fontsize=9)
    ax.grid(True, alpha=0.3)


def _family_panels(fig: Figure, spec, x: np.ndarray, families: Any, channel: str, colour: str, label: str,
                   unit: str, angle: bool = False):
    """A family panel with, below it, the same curves minus the nominal curve; returns (main, deviation)."""
    sub = spec.subgridspec(2, 1, height_ratios=[3, 1.25], hspace=0.0)
    ax = fig.add_subplot(sub[0])
    dx = fig.add_subplot(sub[1], sharex=ax)
    family, mean, nominal = families.family[channel], _get(families.mean, channel), _get(families.nominal, channel)
    _plot_family(ax, x, family, mean, nominal, colour, label)
    _plot_deviation(dx, x, family, mean, nominal, colour, unit, angle)
    ax.tick_params(labelbottom=False)
    ax.grid(True, alpha=0.3)
    dx.set_xlabel("nominal deflection δ (deg)")
    return ax, dx


def _get(mapping: Any, key: str) -> np.ndarray | None:
    if mapping is None:
        return None
    try:
        value = mapping[key]
    except (KeyError, TypeError, IndexError):
        return None
    return None if value is None else _finite(value)


def fig6_hinge_forces(families: Any, stroke: str = "extension") -> Figure:
    """|F| and direction at hinges B, C, D versus deflection: family, mean, nominal (and minus nominal below)."""
    x = _family_x(families, 0)
    fig = new_figure(15, 10.5)
    grid = fig.add_gridspec(2, 3)
    peaks = getattr(families, "peak_mean_force", {}) or {}
    for j, hinge in enumerate("BCD"):
        force, angle = f"hinge_{hinge}_force", f"hinge_{hinge}_angle_deg"
        ax, _ = _family_panels(fig, grid[0, j], x, families, force, HINGE_COLOURS[hinge], "|F|", "N")
        title = f"hinge {hinge}: contact force"
        if hinge in peaks:
            title += f" (peak of mean {peaks[hinge]:.0f} N)"
        ax.set_title(title, fontsize=10)
        ax.set_ylabel("|F| (N)")
        ax.legend(fontsize=8, loc="best")
        ax, _ = _family_panels(fig, grid[1, j], x, families, angle, HINGE_COLOURS[hinge], "direction", "deg",
                               angle=True)
        if hinge == "C":
            _band(ax, *paper.HINGE_C_ANGLE_DEG, "paper: −91…−97°", colour="tab:red", alpha=0.18, vertical=False)
        title = f"hinge {hinge}: direction of the flap's force"
        rng = getattr(families, "hinge_C_angle_range_deg", None) if hinge == "C" else None
        if rng is not None:
            title += f", simulated {rng[0]:.0f}…{rng[1]:.0f}°"
        ax.set_title(title, fontsize=10)
        ax.set_ylabel("direction (deg from +X)")
        ax.legend(fontsize=8, loc="best")
    ratio = ""
    if getattr(families, "ratio_C_to_B", None) is not None:
        ratio = (f"\npeak of mean: C/B = {families.ratio_C_to_B:.2f}, C/D = {families.ratio_C_to_D:.2f} "
                 "(paper: C about 3× B and D); lower strips: each curve minus the nominal")
    fig.suptitle(f"Fig. 6 — contact force and direction at hinges B, C, D during {stroke}{ratio}", fontsize=11)
    return fig


def fig7_track_force(families: Any, stroke: str = "extension") -> Figure:
    """Track support force FN versus deflection: family, mean, nominal (and minus nominal below)."""
    x = _family_x(families, 0)
    fig = new_figure(9, 6.8)
    ax, _ = _family_panels(fig, fig.add_gridspec(1, 1)[0], x, families, "track_force", HINGE_COLOURS["track"],
                           "FN", "N")
    peaks = getattr(families, "peak_mean_force", {}) or {}
    parts = [f"{label} {peaks[key]:.0f} N" for key, label in (("B", "hinge B"), ("D", "hinge D"), ("track", "track"))
             if key in peaks]
    if "track" in peaks:
        ax.axhline(peaks["track"], color=HINGE_COLOURS["track"], ls=":", lw=1,
                   label=f"peak of mean FN = {peaks['track']:.0f} N")
    ax.set_ylabel("track support force FN (N)")
    if parts:
        ax.set_title("peaks of the mean: " + ", ".join(parts) + "\n(paper: track peak only slightly above B and D)",
                     fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    fig.suptitle(f"Fig. 7 — flap track support force during {stroke} (lower strip: each curve minus the nominal)",
                 fontsize=11)
    return fig


def fig8_drive_torque(families: Any, limit: float | None = 9.0, stroke: str = "extension") -> Figure:
    """Drive torque M versus deflection with the 8-12 deg seizure window shaded."""
    x = _family_x(families, 0)
    fig = new_figure(9, 6.8)
    ax, dx = _family_panels(fig, fig.add_gridspec(1, 1)[0], x, families, "drive_torque", HINGE_COLOURS["torque"],
                            "M", "N·m")
    for axis, label in ((ax, "seizure window 8–12° (paper: max torque here)"), (dx, None)):
        _band(axis, *paper.SEIZURE_WINDOW_DEG, label, colour="tab:orange")
    if limit is not None:
        ax.axhline(limit, color="tab:red", ls="--", lw=1.2, label=f"[T] = {limit:g} N·m (Table 3 limit)")
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, max(hi, limit + 0.08 * (hi - lo)))
    ax.axhline(0.0, color="0.4", lw=0.8)
    rng = getattr(families, "torque_range", None)
    title = "signed drive torque (positive: the actuator drives the extension)"
    if rng is not None:
        title += f"\nmean M from {rng[0]:.1f} to {rng[1]:.1f} N·m"
    ax.set_title(title, fontsize=10)
    ax.set_ylabel("drive torque M (N·m)")
    ax.legend(fontsize=8, loc="lower left")
    fig.suptitle(f"Fig. 8 — drive torque during {stroke} (lower strip: each curve minus the nominal)", fontsize=11)
    return fig


# ------------------------------------------------------------------------------------------------ Fig. 9
def _arrow(ax, start, end, colour, lw=2.2, label=None, ls="-"):
    ax.annotate("", xy=end, xytext=start, arrowprops=dict(arrowstyle="-|>", color=colour, lw=lw, ls=ls,
                                                          shrinkA=0, shrinkB=0, mutation_scale=16))
    if label:
        ax.plot([], [], color=colour, lw=lw, ls=ls, label=label)


def fig9_wear_projection(wear: Any, note: str | None = None) -> Figure:
    """Fig. 9: hinge C wear vector e at gamma from the chord normal, projected on the track wear direction."""
    e = float(wear.hinge_wear)
    d2 = float(wear.track_wear)
    gamma = math.radians(float(wear.gamma_deg))
    alpha = math.radians(float(wear.alpha_deg))
    d1 = float(wear.delta1)
    total = float(wear.delta)
    scale = 1e3  # m -> mm in the drawing
    # Angles from the chord normal (-Y, into the track), positive to -X (docs/model.md, "Wear projection": the force at
    # C points at about -110 deg, i.e. 20 deg from -Y towards -X).
    def direction(angle_from_normal: float) -> np.ndarray:
        return np.array([-math.sin(angle_from_normal), -math.cos(angle_from_normal)])

    u_e, u_t = direction(gamma), direction(alpha)
    e_end = u_e * e * scale
    d1_end = u_t * d1 * scale
    tot_end = u_t * total * scale
    size = max(abs(total), abs(e), 1e-9) * scale
    fig = new_figure(13, 7.5)
    ax, tx = fig.subplots(1, 2, width_ratios=[1.25, 1])
    # chord and its normal, the track surface through the origin (slope -tan(alpha))
    ax.axhline(0.0, color="0.3", lw=1.2)
    ax.text(0.53 * size, 0.02 * size, "wing chord (X)", ha="right", va="bottom", fontsize=9, color="0.3")
    ax.plot([0, 0], [0.15 * size, -1.15 * size], color="0.3", ls=":", lw=1.2)
    ax.text(0.02 * size, 0.12 * size, "chord normal", ha="left", fontsize=9, color="0.3")
    xs = np.array([-0.75, 0.55]) * size
    ax.plot(xs, -math.tan(alpha) * xs, color="tab:purple", lw=1, alpha=0.6)
    ax.text(-0.72 * size, math.tan(alpha) * 0.72 * size + 0.02 * size,
            f"track surface (α = {math.degrees(alpha):.1f}°)",
            fontsize=9, color="tab:purple")
    _arrow(ax, (0, 0), tuple(e_end), "tab:red",
           label=f"e (hinge C wear) = {e * 1e3:.3f} mm at γ = {wear.gamma_deg:.1f}°")
    ray = u_t * 1.12 * size
    ax.plot([0, ray[0]], [0, ray[1]], color="tab:purple", lw=1.2, ls="--",
            label="track wear direction (normal to the track, α from the chord normal)")
    _arrow(ax, (0, 0), tuple(d1_end), "tab:blue", lw=3.0, label=f"Δ1 = |e| cos(γ − α) = {d1 * 1e3:.3f} mm")
    _arrow(ax, tuple(d1_end), tuple(tot_end), "tab:green", lw=3.0, label=f"Δ2 (roller/track) = {d2 * 1e3:.3f} mm")
    ax.plot([e_end[0], d1_end[0]], [e_end[1], d1_end[1]], color="tab:red", ls=":", lw=1)
    ax.annotate(f"Δ = {total * 1e3:.3f} mm", xy=tuple(tot_end), xytext=(-10, -14), textcoords="offset points",
                fontsize=10, color="tab:green", ha="right")
    # angle arcs
    for ang, radius, colour, text in ((gamma, 0.35, "tab:red", "γ"), (alpha, 0.22, "tab:purple", "α")):
        t = np.linspace(0, ang, 30)
        ax.plot(-np.sin(t) * radius * size, -np.cos(t) * radius * size, color=colour, lw=1)
        mid = ang / 2
        ax.text(-math.sin(mid) * (radius + 0.06) * size, -math.cos(mid) * (radius + 0.06) * size, text,
                color=colour, fontsize=11, ha="center", va="center")
    ax.set_aspect("equal")
    ax.set_xlim(-0.75 * size, 0.55 * size)
    ax.set_ylim(-1.22 * size, 0.3 * size)
    ax.set_xlabel("X along the chord (mm)")
    ax.set_ylabel("Y normal to the chord (mm)")
    ax.set_title("error vector normalisation model (angles from the chord normal)", fontsize=10)
    ax.grid(True, alpha=0.25)
    handles, labels = ax.get_legend_handles_labels()
    rows = [("hinge C wear |e|", f"{e * 1e3:.3f} mm"), ("γ (from contact force at C)", f"{wear.gamma_deg:.2f}°"),
            ("α (track angle)", f"{wear.alpha_deg:.2f}°"), ("Δ1 = |e| cos(γ − α)", f"{d1 * 1e3:.3f} mm"),
            ("Δ2 roller/track wear", f"{d2 * 1e3:.3f} mm"), ("Δ = Δ1 + Δ2", f"{total * 1e3:.3f} mm")]
    w3 = getattr(wear, "w3_mean_after", None)
    if w3 is not None:
        rows.append(("w3 mean after wear", f"{float(w3):.4f} m"))
    tx.axis("off")
    tx.legend(handles, labels, loc="upper center", fontsize=9, frameon=False)
    table = tx.table(cellText=[[a, b] for a, b in rows], colLabels=["quantity", "value"], loc="lower center",
                     cellLoc="left", colWidths=[0.68, 0.32])
    table.auto_set_font_size(False)
    table.set_fontsize(10)
    table.scale(1, 1.8)
    table.set_zorder(2)
    if note:
        tx.text(0.5, 0.62, note, transform=tx.transAxes, ha="center", va="center", fontsize=9, wrap=True,
                style="italic", color="0.25")
    fig.suptitle("Fig. 9 — projection of the hinge C wear onto the track wear direction", fontsize=11)
    return fig


# ------------------------------------------------------------------------------------------------ sweeps
def _rows(table: Any) -> list[Mapping[str, Any]]:
    return list(table.rows)


def _column(rows: Sequence[Mapping[str, Any]], key: str) -> np.ndarray:
    return np.array([np.nan if r.get(key) is None else float(r[key]) for r in rows], dtype=float)


def _log_pf_panel(ax, x: np.ndarray, pf: np.ndarray, lo: np.ndarray, hi: np.ndarray, paper_pf: np.ndarray,
                  ref_pf: np.ndarray | None, n: int | None, xlabel: str, what: str) -> None:
    """Pf on a log axis with its Clopper-Pearson interval as error bars; Pf = 0 drawn as its upper bound."""
    floor = 0.3 / n if n else 1e-6
    zero = pf <= 0
    shown = np.where(zero, np.nan, pf)
    yerr = np.array([np.clip(shown - lo, 0, None), np.clip(hi - shown, 0, None)])
    ax.errorbar(x, shown, yerr=yerr, fmt="o-", color="tab:blue", capsize=4, lw=1.6,
                label="this model, with 95 % interval")
    if zero.any():
        ax.plot(x[zero], hi[zero], "v", color="tab:blue", ms=9, mfc="white",
                label="no failure: upper bound of the interval")
    ok = np.isfinite(paper_pf) & (paper_pf > 0)
    if ok.any():
        ax.plot(x[ok], paper_pf[ok], "s--", color="tab:red", lw=1.2, label="paper")
    if ref_pf is not None:
        ref_ok = np.isfinite(ref_pf) & (ref_pf > 0)
        ax.plot(x[ref_ok], ref_pf[ref_ok], "^:", color="0.3", lw=1.2, label="reference (docs/model.md)")
    ax.set_yscale("log")
    top = np.nanmax(np.concatenate([hi, paper_pf[np.isfinite(paper_pf)], [1.0]]))
    ax.set_ylim(floor, max(1.5, 1.5 * top))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"{what} Pf = 1 − R (log)")
    ax.set_title("the same on a log scale (small Pf readable)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")


@dataclass(frozen=True)
class SweepLayout:
    """What differs between the two sweep figures: the x axis, the first panel's quantity, the variable."""

    x_scale: float           # swept value -> plotted x
    x_label: str
    x_short: str
    y_label: str
    title: str
    paper_label: str
    legend_loc: str
    what: str                # for the log panel's y label
    variable_label: str
    limit_label: str
    two_sided: bool
    variable_axis: str
    variable_title: str
    suptitle: str
    default_limit_state: str


FRICTION_LAYOUT = SweepLayout(
    1.0, "track friction coefficient μ (–)", "track friction coefficient μ (–)",
    "seizure failure probability Pf = 1 − R (–)", "failure probability", "paper, Table 3", "best", "seizure",
    "seizure torque T, mean ± std", "[T] = {limit:g} N·m", False, "seizure torque T (N·m)",
    "largest driving torque in the 8–12° window",
    "Fig. 10 — failure probability of seizure versus friction (Table 3)", "seizure")
WEAR_LAYOUT = SweepLayout(
    1e3, "total wear Δ (mm), lowers the mean of w3", "total wear Δ (mm)",
    "deflection-accuracy failure probability Pf = 1 − R (–)", "failure probability", "paper, Table 2", "best",
    "deflection",
    "take-off error, mean ± std", "[Δθ] = ±{limit:g}°", True, "take-off deflection error (deg)",
    "deflection error at take-off",
    "Table 2 — failure probability of flap deflection accuracy versus wear", "deflection_accuracy")


def sweep_figure(table: Any, layout: SweepLayout, limit: float | None,
                 reference: Sequence[float] | None = None, overlay: Sequence[Any] = ()) -> Figure:
    """A sweep as a figure: R or Pf versus the swept value with its Clopper-Pearson band and the paper's values,
    the same Pf on a log scale (with the rare-event estimates `overlay`, markdown_rare.RarePoints), and the
    limit-state variable's mean ± std against its threshold."""
    rows = _rows(table)
    x = _column(rows, "value") * layout.x_scale
    r = _column(rows, "reliability")
    lo, hi = _column(rows, "ci_low"), _column(rows, "ci_high")
    paper_r = _column(rows, "paper")
    ref_r = None if reference is None or len(reference) != len(x) else np.asarray(reference, float)
    fig = new_figure(17, 5.4)
    ax, lx, bx = fig.subplots(1, 3)
    def shown(v):  # both sweeps show Pf = 1 - R, the quantity of Table 2, Table 3 and Fig. 10 alike
        return 1.0 - v

    band = (1.0 - hi, 1.0 - lo)
    ax.fill_between(x, *band, color="tab:blue", alpha=0.25, label="95 % Clopper–Pearson band")
    n = int(rows[0]["samples"]) if rows and rows[0].get("samples") is not None else None
    ax.plot(x, shown(r), "o-", color="tab:blue", lw=1.8, label=f"this model (n = {n:,} per point)" if n else
            "this model")
    if np.isfinite(paper_r).any():
        ax.plot(x, shown(paper_r), "s--", color="tab:red", lw=1.4, label=layout.paper_label)
    if ref_r is not None:
        ax.plot(x, shown(ref_r), "^:", color="0.3", lw=1.2, label="docs/model.md reference")
    ax.set_xlabel(layout.x_label)
    ax.set_ylabel(layout.y_label)
    ax.set_ylim(bottom=0.0)
    ax.set_title(f"{layout.title} (limit state: {getattr(table, 'limit_state', layout.default_limit_state)})",
                 fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc=layout.legend_loc)
    _log_pf_panel(lx, x, 1.0 - r, 1.0 - hi, 1.0 - lo, 1.0 - paper_r, None if ref_r is None else 1.0 - ref_r,
                  n, layout.x_short, layout.what)
    for k, points in enumerate(overlay):
        err = [np.clip(points.pf - points.lower, 0, None), np.clip(points.upper - points.pf, 0, None)]
        lx.errorbar(points.values * layout.x_scale, points.pf, yerr=err, fmt="D", ms=6, capsize=4,
                    color=f"C{k + 4}", mfc="none", label=points.label)
    if len(overlay):
        lowest = min(float(np.nanmin(p.lower[p.lower > 0])) for p in overlay if np.any(p.lower > 0))
        lx.set_ylim(bottom=min(lx.get_ylim()[0], 0.3 * lowest))
        lx.legend(fontsize=8, loc="best")
    mean, std = _column(rows, "mean"), _column(rows, "std")
    if np.isfinite(mean).any():
        bx.errorbar(x, mean, yerr=std, fmt="o-", color="tab:brown", capsize=4, label=layout.variable_label)
    if limit is not None:
        bx.axhline(limit, color="tab:red", ls="--", lw=1.2, label=layout.limit_label.format(limit=limit))
        if layout.two_sided:
            bx.axhline(-limit, color="tab:red", ls="--", lw=1.2)
    bx.set_xlabel(layout.x_short)
    bx.set_ylabel(layout.variable_axis)
    bx.set_title(layout.variable_title, fontsize=10)
    bx.grid(True, alpha=0.3)
    bx.legend(fontsize=8, loc="best")
    fig.suptitle(layout.suptitle, fontsize=11)
    return fig


def fig10_friction_sweep(table: Any, limit: float | None = 9.0, reference: Sequence[float] | None = None,
                         overlay: Sequence[Any] = ()) -> Figure:
    """Fig. 10: seizure failure probability versus mu with its Clopper-Pearson band, and the paper's values."""
    return sweep_figure(table, FRICTION_LAYOUT, limit, reference, overlay)


def fig_wear_sweep(table: Any, limit: float | None = 1.5, reference: Sequence[float] | None = None,
                   overlay: Sequence[Any] = ()) -> Figure:
    """Table 2 as a figure: deflection-accuracy failure probability versus total wear, band and paper values."""
    return sweep_figure(table, WEAR_LAYOUT, limit, reference, overlay)
