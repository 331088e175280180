"""The wear-life figure: P_f = 1 − R versus flights on a log axis (where R near 1 is readable), with each limit
state's pointwise Clopper-Pearson band, the target 1 − R = 1 − 0.999 and its crossing (with its band) marked and
written on the figure; beside it the mean wear depth per hinge, of the track and the projected Δ."""
from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.report.figure_base import HINGE_COLOURS, new_figure

LIFE_COLOURS = {"deflection_accuracy": "tab:blue", "seizure": "tab:red"}
LIFE_HINGE_COLOURS = {**HINGE_COLOURS, "O": "tab:gray", "A": "tab:orange", "E": "tab:olive"}


def _crossing_text(crossing: Any) -> str:
    if crossing.before_first:
        return "below the target already at the first flight count"
    if crossing.flights is None:
        return "no crossing within the flights computed"
    band = [("–" if v is None else f"{v:,.0f}") for v in (crossing.low, crossing.high)]
    return f"R = target at {crossing.flights:,.0f} flights (band {band[0]} … {band[1]})"


def fig_life(table: Any) -> Figure:
    """Wear life (studies.life_table.LifeTable): 1 − R versus flights (log) per limit state with its band, the
    target and its crossing; the mean wear depths versus flights."""
    n = table.flights / 1e3
    fig = new_figure(14, 5.4)
    ax, wx = fig.subplots(1, 2)
    floor = []
    for name in table.estimates:
        colour = LIFE_COLOURS.get(name, "0.3")
        pf = 1.0 - table.primary(name, "reliability")
        lower, upper = 1.0 - table.primary(name, "ci_high"), 1.0 - table.primary(name, "ci_low")
        floor.append(np.nanmin(np.where(upper > 0, upper, np.nan)) if np.any(upper > 0) else np.nan)
        ax.fill_between(n, np.maximum(lower, 1e-12), upper, color=colour, alpha=0.25)
        ax.plot(n, np.where(pf > 0, pf, np.nan), "o-", color=colour, lw=1.8,
                label=f"{LIMIT_STATES[name].label} (95 % band)")
        if name in table.rare:
            crude = 1.0 - table.column(name, "reliability")
            ax.plot(n, np.where(crude > 0, crude, np.nan), ":", color=colour, lw=1.0,
                    label=f"{LIMIT_STATES[name].label}, crude Monte Carlo")
        crossing = table.crossing(name, table.target)
        if crossing.flights is not None:
            lo, hi = (v / 1e3 if v is not None else None for v in (crossing.low, crossing.high))
            ax.axvspan(lo if lo is not None else n[0], hi if hi is not None else n[-1], color=colour, alpha=0.08)
            ax.axvline(crossing.flights / 1e3, color=colour, ls="-.", lw=1.2)
        ax.plot([], [], " ", label=f"{LIMIT_STATES[name].label}: {_crossing_text(crossing)}")
    ax.axhline(1.0 - table.target, color="0.3", ls="--", lw=1.0, label=f"target R = {table.target:g}")
    ax.set_yscale("log")
    finite = [f for f in floor if np.isfinite(f)]
    ax.set_ylim(0.3 * min([1.0 - table.target, *finite]), 1.5)
    ax.set_xlabel("flights (thousands)")
    ax.set_ylabel("Pf = 1 − R (log)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(f"1 − R(n), {table.attrs.get('model', '')} model, {table.attrs.get('method', 'crude')}, "
                 f"{int(table.attrs.get('samples', 0)):,} samples, common random numbers", fontsize=10)
    for j, h in enumerate("OABCDE"):
        wx.plot(n, 1e3 * table.mean_hinge_depth[:, j], "-", lw=1.5, label=f"hinge {h}",
                color=LIFE_HINGE_COLOURS[h])
    wx.plot(n, 1e3 * table.mean_track_depth, "--", lw=1.8, color=HINGE_COLOURS["track"], label="track")
    wx.plot(n, 1e3 * table.mean_projected_wear, "k-", lw=2.2, label="projected Δ = Δ1 + Δ2")
    wx.set_xlabel("flights (thousands)")
    wx.set_ylabel("mean wear depth (mm)")
    wx.grid(True, alpha=0.3)
    wx.legend(fontsize=8, loc="upper left")
    wx.set_title("mean Archard wear per hinge (summed over strokes), track, projected", fontsize=10)
    fig.suptitle("Wear life: failure probability versus flight cycles", fontsize=11)
    return fig
