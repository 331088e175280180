"""`flaptaichi report`: report.md, report.html and the figures from any combination of result files.

`write_report(first, more, out_dir)` reads every input (report.inputs: each recognised by its `format` attribute)
before writing anything, and gives each kind its sections: the first mc file its summary, Figs. 4-9 and the
exceedance curves; sweeps Table 2/3 (rare-event estimates overlaid); Sobol', life, reliability and rare-event sweep
files theirs; then the provenance of every input. Each section names its conditions (report.conditions). Every
comparison value below is quoted from the paper or from docs/model.md's prototype ("reference") for the reader;
none enters a computation.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flaptaichi.display import printable
from flaptaichi.model import paper
from flaptaichi.model.config import Limits, load_config
from flaptaichi.reliability import crude
from flaptaichi.reliability.intervals import ReliabilityEstimate
from flaptaichi.report import figures as plots
from flaptaichi.report import output_dir
from flaptaichi.report.conditions import conditions, one_line, stored_config, wrapped
from flaptaichi.report.figures_exceedance import exceedance_sections
from flaptaichi.report.figures_life import fig_life
from flaptaichi.report.figures_sensitivity import fig_sobol_indices
from flaptaichi.report.html import to_html
from flaptaichi.report.inputs import Input, provenance_rows, read_input
from flaptaichi.report.markdown_design import design_section
from flaptaichi.report.markdown_rare import (
    conditions_box,
    rare_sections,
    rare_sweep_section,
    result_points,
    sweep_points,
)
from flaptaichi.report.markdown_sensitivity import sobol_table
from flaptaichi.report.text_format import fmt as _f
from flaptaichi.report.text_format import table as _table
from flaptaichi.storage import design_file, life_file, reliability_file, sensitivity_file, store, thresholds_file
from flaptaichi.studies import convergence, curves, wear

SENSITIVITY_TOP = 10  # inputs listed per output in the report's Sensitivity tables


@dataclass
class Figure:
    name: str
    title: str
    path: Path


def _limits(result: store.MCResult) -> Limits:
    """[dtheta], [T] and the interval level the run was computed with."""
    return convergence.result_config(result).limits


def reliabilities(result: store.MCResult) -> dict[str, ReliabilityEstimate]:
    """Both limit states over the samples that simulated (status 0)."""
    return crude.reliabilities(result.outputs, result.status, convergence.result_config(result))


# ------------------------------------------------------------------------------------------------ formatting
def _attr(attrs: dict[str, Any], key: str, default: Any = "–") -> Any:
    value = attrs.get(key, default)
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, np.ndarray):
        value = ".".join(str(v) for v in value.tolist())
    return printable(str(value)).replace("`", "'")  # text from the file: no control characters, no code spans


def _digits(n: int) -> int:
    return max(3, math.ceil(math.log10(max(n, 10))))


# ------------------------------------------------------------------------------------------------ sections
def _summary_section(result: store.MCResult, rel: dict[str, ReliabilityEstimate]) -> list[str]:
    a = result.attrs
    n_ok = int(np.count_nonzero(result.status == 0))
    rows = [
        ("file", f"`{result.path}`"),
        ("samples (ok)", f"{len(result.status):,} ({n_ok:,})"),
        ("status counts", _attr(a, "status_counts")),
        ("seed", _attr(a, "seed")),
        ("time steps over the stroke", _attr(a, "steps")),
        ("friction μ", _attr(a, "mu")),
        ("wear Δ (m)", _attr(a, "wear")),
        ("stroke", _attr(a, "stroke", "extension")),
        ("take-off crank angle (deg)", _f(a.get("th1_takeoff_deg"), ".3f")),
        ("family curves stored", _attr(a, "family")),
        ("config sha256", f"`{str(_attr(a, 'config_sha256'))[:16]}…`"),
        ("arch / threads", f"{_attr(a, 'arch')} / {_attr(a, 'threads')}"),
        ("wall time (s)", _f(a.get("wall_time_s"), ".1f")),
        ("created", _attr(a, "created")),
        ("flaptaichi / Taichi", f"{_attr(a, 'flaptaichi_version')} / {_attr(a, 'taichi_version')}"),
        ("command", f"`{_attr(a, 'command')}`"),
    ]
    out = ["## Run summary", "", _table(("quantity", "value"), rows), ""]
    limits = _limits(result)
    what = {"deflection_accuracy": f"|take-off error| ≤ {limits.deflection_error_deg:g}°",
            "seizure": f"T ≤ {limits.seizure_torque:g} N·m"}
    rows = []
    for name, est in rel.items():
        d = _digits(est.samples)
        lo, hi = est.reliability_interval
        cov = est.coefficient_of_variation
        rows.append((name, what[name], est.failures, f"{est.samples:,}",
                     f"{est.unsimulated:,} ({est.unsimulated_policy})", f"{est.reliability:.{d}f}",
                     f"[{lo:.{d}f}, {hi:.{d}f}]", f"{est.pf_upper_bound:.3g}", _f(cov, ".3g")))
    out += [f"## Reliability ({100 * limits.confidence:g} % Clopper–Pearson intervals)", "",
            _table(("limit state", "safe when", "failures", "samples", "did not simulate", "R", "interval for R",
                    "Pf upper bound", "c.o.v. of Pf"), rows), ""]
    ok = result.status == 0
    rows = []
    for name, label, unit in (("takeoff_deflection_error_deg", "take-off deflection error", "deg"),
                              ("seizure_torque", "seizure torque T (largest M in the 8–12° window)", "N·m")):
        v = np.asarray(result.outputs[name], dtype=float)[ok]
        rows.append((label, unit, _f(v.mean(), ".4f"), _f(v.std(ddof=1) if v.size > 1 else math.nan, ".4f"),
                     _f(v.min(), ".4f"), _f(v.max(), ".4f")))
    out += ["Per-sample outputs of the limit states:", "",
            _table(("output", "unit", "mean", "std", "min", "max"), rows), ""]
    return out


def _convergence_section(study: Any) -> list[str]:
    rows = []
    for key in plots.KIN:
        stable = study.stable_from.get(key)
        rows.append((plots.KIN_LABEL[key], _f(study.final_cv.get(key), ".4g"),
                     "not within this run" if stable is None else f"{int(stable):,}"))
    n = int(np.max(study.samples)) if len(study.samples) else 0
    return ["## Convergence (Fig. 4)", "",
            f"Coefficient of variation of δ at the stroke end and of the stroke peaks of ω and α (the rest-to-rest "
            f"law ends with ω = α = 0, so their end values carry no information), over the first n of {n:,} "
            f"samples. Paper: {paper.CLAIMS['cv']}.", "",
            _table(("quantity", "final c.o.v.", "stable from n"), rows), ""]


def _error_section(curves: Any) -> list[str]:
    def peak(value: Any, key: str) -> Any:
        return value.get(key) if isinstance(value, dict) else (value if key == "deflection" else None)

    rows = []
    for key in plots.KIN:
        mean, std = np.asarray(curves.mean_error[key]), np.asarray(curves.std[key])
        unit = plots._unit(getattr(curves, "units", {}), key, plots.KIN_UNIT[key])
        rows.append((plots.KIN_LABEL[key], f"{_f(np.nanmax(np.abs(mean)), '.3g')} {unit}",
                     _f(peak(curves.peak_mean_error_at_deg, key), ".1f"), f"{_f(np.nanmax(std), '.3g')} {unit}",
                     _f(peak(curves.peak_std_at_deg, key), ".1f")))
    return ["## Error curves (Fig. 5)", "",
            f"Sample minus nominal at the same time step, against the nominal deflection. Paper: "
            f"{paper.CLAIMS['error_peak']}; docs/model.md reference: std of δ peaks at "
            f"δ ≈ {paper.REFERENCE_STD_PEAK_DEG:g}° "
            "relative to the sample's own retracted position, as here (≈ 17° in absolute attitude).", "",
            _table(("quantity", "max |mean error|", "at δ (deg)", "max std", "at δ (deg)"), rows), ""]


def _force_section(fam: Any, stroke: str) -> list[str]:
    peaks = fam.peak_mean_force
    rows = [(f"peak {'|F| at hinge ' + k if k != 'track' else 'track support force FN'} (N)", _f(peaks.get(k), ".1f"),
             _f(paper.REFERENCE_PEAK_FORCE[k], ".0f"), "–") for k in ("B", "C", "D", "track")]
    lo, hi = fam.hinge_C_angle_range_deg
    tlo, thi = fam.torque_range
    rows += [
        ("peak C / peak B", _f(fam.ratio_C_to_B, ".2f"),
         _f(paper.REFERENCE_PEAK_FORCE["C"] / paper.REFERENCE_PEAK_FORCE["B"], ".2f"), "≈ 3"),
        ("peak C / peak D", _f(fam.ratio_C_to_D, ".2f"),
         _f(paper.REFERENCE_PEAK_FORCE["C"] / paper.REFERENCE_PEAK_FORCE["D"], ".2f"), "≈ 3"),
        ("track peak / max(B, D)", _f(peaks["track"] / max(peaks["B"], peaks["D"]), ".2f"),
         _f(paper.REFERENCE_PEAK_FORCE["track"] / paper.REFERENCE_PEAK_FORCE["B"], ".2f"), "slightly above 1"),
        ("direction of the flap's force at C (deg)", f"{lo:.1f} … {hi:.1f}",
         f"{paper.REFERENCE_C_DIRECTION_DEG[0]:g} … {paper.REFERENCE_C_DIRECTION_DEG[1]:g}",
         paper.CLAIMS["C_direction"]),
        ("drive torque M (N·m)", f"{tlo:.1f} … {thi:.1f}",
         f"{paper.REFERENCE_TORQUE_RANGE[0]:g} … {paper.REFERENCE_TORQUE_RANGE[1]:g}", "max at δ = 8–12°"),
    ]
    return ["## Forces and torque (Figs. 6–8)", "",
            f"Peaks of the mean curves over the {stroke} stroke (μ and wear of this run; the reference is the nominal "
            "mechanism at μ = 0.05, no wear). Per docs/model.md (*Known gaps*), the paper's force claims contradict "
            "each other under its own masses.", "",
            _table(("quantity", "this run", "reference (docs/model.md)", "paper"), rows), ""]


def _wear_section(wear: Any) -> list[str]:
    rows = [("hinge C wear |e| (mm)", _f(wear.hinge_wear * 1e3, ".3f")),
            ("γ, from the contact-force direction at C (deg)", _f(wear.gamma_deg, ".2f")),
            ("α, track angle (deg)", _f(wear.alpha_deg, ".2f")),
            ("Δ1 = |e| cos(γ − α) (mm)", _f(wear.delta1 * 1e3, ".3f")),
            ("Δ2, roller/track wear (mm)", _f(wear.track_wear * 1e3, ".3f")),
            ("Δ = Δ1 + Δ2 (mm)", _f(wear.delta * 1e3, ".3f")),
            ("mean of w3 after wear (m)", _f(wear.w3_mean_after, ".4f"))]
    return ["## Wear projection (Fig. 9)", "",
            "γ is the angle of hinge C's wear vector e (along the force-weighted mean direction of the mean "
            "curve of the contact force at C) from the downward chord normal, in the sense of α. "
            "The paper gives no wear "
            "amounts: unless chosen, |e| and Δ2 are equal and add up (after projection) to the run's Δ, or to "
            f"Table 3's Δ = {ILLUSTRATIVE_WEAR:g} m for an unworn run.", "",
            _table(("quantity", "value"), rows), ""]


def _sweep_section(table: Any, cond: dict[str, str]) -> list[str]:
    """Table 2 or 3 from a crude sweep, under its conditions box."""
    wear = table.parameter == "wear"
    reference = paper.REFERENCE_TABLE2 if wear else paper.REFERENCE_TABLE3
    rows = []
    for r in table.rows:
        n = int(r["samples"])
        d = _digits(n)
        value = float(r["value"])
        rows.append((f"{value:g}", f"{float(r['reliability']):.{d}f}",
                     f"[{float(r['ci_low']):.{d}f}, {float(r['ci_high']):.{d}f}]", f"{int(r['failures'])} / {n:,}",
                     _f(r.get("mean"), ".3f"), _f(r.get("std"), ".3f"), _f(r.get("paper"), ".5f"),
                     _f(paper.lookup(reference, value), ".5f")))
    if wear:
        title, param, stat = "Table 2: reliability of deflection accuracy versus wear", "Δ (m)", "err (deg)"
    else:
        title, param, stat = "Table 3: reliability against seizure versus friction", "μ", "T (N·m)"
    return [f"## {title}", "", conditions_box(cond), "",
            f"Limit state `{table.limit_state}`; interval: 95 % Clopper–Pearson.", "",
            _table((param, "R", "interval", "failures", f"mean {stat}", f"std {stat}", "paper R",
                    "reference R (docs/model.md)"), rows), ""]


# ------------------------------------------------------------------------------------------------ the report
ILLUSTRATIVE_WEAR = 0.012   # m: Table 3's total wear, used for Fig. 9 when the run itself has none
WEAR_NOTE = ("The paper gives no wear amounts: |e| and Δ2 are illustrative,\nchosen equal so that Δ is the run's wear "
             f"(or {ILLUSTRATIVE_WEAR * 1e3:g} mm, Table 3's,\nfor an unworn run). "
             "γ comes from the simulated force at C.")


def wear_projection(result: store.MCResult, hinge_wear: float | None = None, track_wear: float | None = None):
    """Fig. 9 for this result: γ from the mean contact-force direction at C, α and w3 from its configuration.

    The paper gives no wear amounts. Unless given, |e| and Δ2 are chosen equal and such that Δ is the run's wear
    (or, for an unworn run, Table 3's Δ = 0.012 m): an illustration of the projection, not a wear model.
    """
    config = convergence.result_config(result)
    channels = {name: result.stats[name]["mean"] for name in ("hinge_C_force", "hinge_C_angle_deg")}
    if hinge_wear is None or track_wear is None:
        gamma = wear.contact_angle_gamma_deg(channels)
        target = config.wear.delta if config.wear.delta > 0 else ILLUSTRATIVE_WEAR
        share = target / (1.0 + math.cos(math.radians(gamma - config.mechanism.alpha_deg.nominal)))
        hinge_wear = share if hinge_wear is None else hinge_wear
        track_wear = share if track_wear is None else track_wear
    return wear.projection_for(channels, config, hinge_wear, track_wear)


class Emitter:
    """Saves each figure as `out/NAME.png`, its conditions appended to its title, and returns its Markdown."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.figures: list[Figure] = []

    def __call__(self, name: str, title: str, fig: Any, conditions_line: str = "") -> list[str]:
        if conditions_line:
            head = fig.get_suptitle()
            line = wrapped(conditions_line, fig.get_figwidth())
            fig.suptitle(f"{head}\n{line}" if head else line, fontsize=10)
        self.figures.append(Figure(name, title, plots.save(fig, self.out / f"{name}.png")))
        return [f"![{title}]({name}.png)", ""]


def _mc_sections(result: store.MCResult, emit: Emitter, hinge_wear: float | None,
                 track_wear: float | None) -> list[str]:
    """The Monte Carlo result's sections: summary, reliability, Figs. 4-9 with their tables."""
    rel = reliabilities(result)
    study = convergence.convergence_study(result)
    errors = curves.error_curves(result)
    families = curves.force_families(result)
    projection = wear_projection(result, hinge_wear, track_wear)
    limits = _limits(result)
    stroke = str(result.attrs.get("stroke", "extension"))
    cond = conditions(result.attrs, samples=len(result.status))
    line = one_line(cond)
    summary = _summary_section(result, rel)
    lines = [*summary[:2], conditions_box(cond), "", *summary[2:]]
    lines += _convergence_section(study)
    lines += emit("fig4_convergence", "Fig. 4 — convergence of the coefficients of variation and of R",
                  plots.fig4_convergence(study, limits), line)
    lines += _error_section(errors)
    lines += emit("fig5_error_curves", "Fig. 5 — mean error and standard deviation",
                  plots.fig5_error_curves(errors), line)
    lines += _force_section(families, stroke)
    lines += emit("fig6_hinge_forces", "Fig. 6 — contact force and direction at hinges B, C, D",
                  plots.fig6_hinge_forces(families, stroke), line)
    lines += emit("fig7_track_force", "Fig. 7 — track support force", plots.fig7_track_force(families, stroke), line)
    lines += emit("fig8_drive_torque", "Fig. 8 — drive torque",
                  plots.fig8_drive_torque(families, limits.seizure_torque, stroke), line)
    lines += _wear_section(projection)
    lines += emit("fig9_wear_projection", "Fig. 9 — wear projection", plots.fig9_wear_projection(
        projection, note=WEAR_NOTE if hinge_wear is None or track_wear is None else None), line)
    return lines


def _sweep_conditions(attrs: dict[str, Any], parameter: str, limit: str, samples: int | None) -> dict[str, str]:
    """A sweep's conditions without the swept quantity."""
    items = conditions(attrs, limit=limit, samples=samples)
    items.pop({"wear": "wear Δ", "friction": "μ"}[parameter], None)
    if samples is not None:
        items["samples"] = f"{samples:,} per point"
    return items


def _sweep_sections(tables: Sequence[Any], rare_points: Sequence[Any], emit: Emitter) -> list[str]:
    """Table 2 / Table 3 (crude sweeps): P_f versus the swept value, with rare-event estimates overlaid."""
    lines: list[str] = []
    for i, table in enumerate(tables):
        suffix = f"_{i + 1}" if sum(t.parameter == table.parameter for t in tables) > 1 else ""
        rows = table.rows
        cond = _sweep_conditions(table.attrs, table.parameter, table.limit_state,
                                 int(rows[0]["samples"]) if rows else None)
        limits = (stored_config(table.attrs) or load_config()).limits
        overlay = [p for p in rare_points if p.fits(table)]
        lines += _sweep_section(table, cond)
        if table.parameter == "wear":
            ref = [paper.REFERENCE_TABLE2.get(round(float(r["value"]), 6)) for r in rows]
            lines += emit(f"table2_wear_sweep{suffix}", "Table 2 — failure probability of deflection accuracy "
                          "versus wear", plots.fig_wear_sweep(table, limits.deflection_error_deg,
                                                             ref if all(v is not None for v in ref) else None,
                                                             overlay), one_line(cond))
        else:
            ref = [paper.REFERENCE_TABLE3.get(round(float(r["value"]), 6)) for r in rows]
            lines += emit(f"fig10_friction_sweep{suffix}", "Fig. 10 — failure probability of seizure versus friction",
                          plots.fig10_friction_sweep(table, limits.seizure_torque,
                                                     ref if all(v is not None for v in ref) else None, overlay),
                          one_line(cond))
    return lines


def _sobol_sections(inputs: Sequence[Input], emit: Emitter) -> list[str]:
    if not inputs:
        return []
    lines = ["## Sensitivity", "",
             "Sobol' indices of per-sample outputs (`flaptaichi sensitivity`): first order S_i (the share of "
             "the output's variance an input explains alone) and total S_Ti (with all its interactions), "
             "ranked by S_Ti, with bootstrap intervals. Groups are drawn apart from single inputs.", ""]
    for j, item in enumerate(inputs):
        res = item.content
        cond = conditions(item.attrs, evaluations=res.evaluations)
        for k, output in enumerate(res.outputs):
            lines += [f"### {output}", "", conditions_box(cond), "", sobol_table(res, k, top=SENSITIVITY_TOP), ""]
            lines += emit(f"sensitivity_{j + 1}_{output}", f"Sensitivity — Sobol' indices of {output}",
                          fig_sobol_indices(res, k), one_line(cond))
    return lines


def _life_sections(inputs: Sequence[Input], emit: Emitter) -> list[str]:
    lines: list[str] = []
    for i, item in enumerate(inputs):
        table = item.content
        name = f"wear_life_{i + 1}" if len(inputs) > 1 else "wear_life"
        cond = conditions(item.attrs, samples=int(item.attrs.get("samples", 0)) or None)
        cond.pop("wear Δ", None)  # the wear grows with the flights
        lines += ["## Wear life", "", conditions_box(cond), "",
                  f"From `{item.path}` (docs/model.md, \"Wear life\").", "", table.markdown_text(), ""]
        lines += emit(name, f"Wear life — R versus flights ({table.attrs.get('model', '')} model)",
                      fig_life(table), one_line(cond))
    return lines


def _provenance_section(inputs: Sequence[Input]) -> list[str]:
    return ["## Provenance of the input files", "",
            _table(("file", "format", "command", "flaptaichi", "source commit", "created"), provenance_rows(inputs)),
            ""]


def write_report(first: str | Path, extra_files: Sequence[str | Path] = (), out_dir: str | Path = "report", *,
                 force: bool = False, hinge_wear: float | None = None, track_wear: float | None = None) -> Path:
    """Write the figures (PNG), `report.md` and the self-contained `report.html` for any combination of result
    files (every format `flaptaichi` writes; inputs.FORMATS), a section for each; return report.md.

    `out_dir` must be empty or absent unless `force`; with `force` the files of the report it holds (its
    manifest) are replaced and no earlier figure survives."""
    paths = [Path(first), *(Path(p) for p in extra_files)]
    inputs = [read_input(path) for path in paths]  # every input is checked before writing
    out = Path(out_dir)
    previous = output_dir.prepare(out, force)
    out.mkdir(parents=True, exist_ok=True)
    emit = Emitter(out)

    def of(kind: str) -> list[Input]:
        return [item for item in inputs if item.kind == kind]

    mcs, rare = of(store.FORMAT), of(reliability_file.FORMAT)
    rare_sweeps = of(reliability_file.SWEEP_FORMAT)
    lines = ["# flaptaichi report", "",
             f"{len(inputs)} input file(s): " + ", ".join(f"`{item.path}` ({item.kind})" for item in inputs) +
             ". Paper: *Analysis of Flap Mechanism Reliability*; model conventions: docs/model.md. Every section "
             "names the conditions its numbers were obtained under.", ""]
    if mcs:
        lines += _mc_sections(mcs[0].content, emit, hinge_wear, track_wear)
        lines += exceedance_sections(mcs, rare, emit, of(thresholds_file.FORMAT))
    overlay = [p for item in rare_sweeps for p in sweep_points(item)]
    overlay += [p for item in rare for p in result_points(item)]
    lines += _sweep_sections([item.content for item in of(store.SWEEP_FORMAT)], overlay, emit)
    lines += _sobol_sections(of(sensitivity_file.FORMAT), emit)
    lines += _life_sections(of(life_file.FORMAT), emit)
    lines += rare_sections(rare, emit)
    for item in rare_sweeps:
        lines += rare_sweep_section(*item.content)
    for i, item in enumerate(of(design_file.FORMAT)):
        lines += design_section(item.content, str(item.path), emit, i)
    lines += _provenance_section(inputs)
    text = "\n".join(lines)
    report = out / "report.md"
    # every line escaped: names and texts from the files (factor names, messages) carry no terminal control
    text = "\n".join(printable(line) for line in text.split("\n"))
    store.write_text(report, text)  # atomic; DiskFull if the disk is full
    store.write_text(out / "report.html", to_html(text, out))
    output_dir.finish(out, [f.path.name for f in emit.figures] + ["report.md", "report.html"], previous)
    return report
