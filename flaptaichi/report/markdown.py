"""`flaptaichi report`: the paper's figures 4-10 and a Markdown report from a Monte Carlo result and its sweeps.

`write_report(mc_file, extra_files, out_dir)` reads the Monte Carlo result (storage.store.read_mc) and any further
result files, each recognised by its `format` attribute (EXTRA_FORMATS: sweeps, Sobol' sensitivity files,
reliability files: a "Rare events" section), runs the
studies (convergence, error curves, force families, wear projection), draws each figure with flaptaichi.report
and writes `report.md` beside the PNGs. Every comparison value below is
quoted from the paper or from docs/model.md's prototype ("reference") for the reader; none enters a computation.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flaptaichi.display import printable
from flaptaichi.model import paper
from flaptaichi.model.config import Limits
from flaptaichi.reliability import crude
from flaptaichi.reliability.intervals import ReliabilityEstimate
from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.report import figures as plots
from flaptaichi.report.figures_rare import convergence_figure, design_point_table, estimates_table
from flaptaichi.report.figures_sensitivity import fig_sobol_indices
from flaptaichi.report.markdown_sensitivity import sobol_table
from flaptaichi.sensitivity.sobol import SobolIndices
from flaptaichi.storage import life_file, reliability_file, sensitivity_file, store
from flaptaichi.studies import convergence, curves, life_table, sweeps, wear

# result files the report takes after the MC one
EXTRA_FORMATS = (store.SWEEP_FORMAT, reliability_file.SWEEP_FORMAT, sensitivity_file.FORMAT, reliability_file.FORMAT,
                 life_file.FORMAT)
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
def _f(value: Any, fmt: str = ".4g") -> str:
    if value is None:
        return "–"
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(v):
        return "–"
    return format(v, fmt)


def _table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(h.replace("|", "\\|") for h in header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(lines)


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


def _sweep_section(table: Any) -> list[str]:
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
        title, param, stat = "Table 2: reliability of deflection accuracy versus wear (μ = 0.05)", "Δ (m)", "err (deg)"
    else:
        title, param, stat = "Table 3: reliability against seizure versus friction", "μ", "T (N·m)"
    return [f"## {title}", "", f"Limit state `{table.limit_state}`; interval: 95 % Clopper–Pearson.", "",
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


def _rare_sections(results: Sequence[ProbabilityResult], emit: Callable[[str, str, Any], None]) -> list[str]:
    """"Rare events": per limit state, P_f versus model evaluations of every reliability file (one figure), the
    estimates and each design-point search's beta, P_f and importance factors."""
    if not results:
        return []
    sections = ["## Rare events", "",
                "Reliability files (`flaptaichi reliability`): each estimate with its interval, c.o.v. and model "
                "evaluations, or why there is none.", ""]
    for limit in dict.fromkeys(r.limit_state for r in results):
        group = [r for r in results if r.limit_state == limit]
        emit(f"rare_{limit}", f"Rare events — {limit}: P_f versus model evaluations", convergence_figure(group))
        sections += [f"### {limit}", "", estimates_table(group), ""]
        for r in group:
            if "beta" in r.diagnostics or "form_beta" in r.diagnostics:
                sections += [f"Design points ({r.method}):", "", design_point_table(r), ""]
    return sections


def _rare_sweep_section(attrs: dict[str, Any], columns: dict[str, np.ndarray]) -> list[str]:
    """A rare-event sweep (`sweep ... --method is|subset`): P_f with its interval and c.o.v. at every point, beside
    the paper's R where the run's conditions are the paper's; "no estimate" where the estimator did not converge."""
    table = "Table 2" if attrs["parameter"] == "wear" else "Table 3"
    rows = []
    for i, value in enumerate(columns["value"]):
        pf = columns["failure_probability"][i]
        estimated = math.isfinite(pf)
        rows.append([_f(value, "g"), _f(pf, ".4g") if estimated else "no estimate",
                     f"[{_f(columns['pf_lower'][i], '.3g')}, {_f(columns['pf_upper'][i], '.3g')}]" if estimated
                     else "–", _f(columns["coefficient_of_variation"][i], ".3f"), _f(columns["evaluations"][i], ".0f"),
                     _f(columns["reliability"][i], ".8f"), _f(columns["paper"][i], "g")])
    return [f"## {table} by {attrs['method']} ({attrs['limit_state']} versus {attrs['parameter']})", "",
            f"Seed {attrs.get('seed', '?')}, target c.o.v. {attrs.get('target_cov', '?')}, at most "
            f"{attrs.get('max_evaluations', '?')} model evaluations per point.", "",
            _table([attrs["parameter"], "P_f", "interval", "c.o.v.", "evaluations", "R", "paper R"], rows), ""]


def _read_extra(path: str | Path) -> tuple[str, Any]:
    """(format, contents) of a further result file of the report: a SweepTable, a SobolIndices, a
    ProbabilityResult or a LifeTable."""
    kind = store.file_format(path)
    if kind == store.SWEEP_FORMAT:
        return kind, sweeps.read_sweep(path)
    if kind == reliability_file.SWEEP_FORMAT:
        return kind, reliability_file.read_sweep(path)
    if kind == sensitivity_file.FORMAT:
        return kind, SobolIndices(**sensitivity_file.read_sobol(path)[0])
    if kind == reliability_file.FORMAT:
        return kind, reliability_file.read_result(path)
    if kind == life_file.FORMAT:
        return kind, life_table.read_table(path)
    raise store.StoreError(f"file {str(path)!r}: a {kind!r} file; the report takes {', '.join(EXTRA_FORMATS)} "
                           "files after the Monte Carlo result")


def write_report(mc_file: str | Path, extra_files: Sequence[str | Path] = (), out_dir: str | Path = "report", *,
                 hinge_wear: float | None = None, track_wear: float | None = None) -> Path:
    """Write the figures (PNG) and `report.md` for one Monte Carlo result and any further result files (sweeps,
    Sobol' sensitivity files, life files; EXTRA_FORMATS); return report.md."""
    result = store.read_mc(mc_file)
    extras = [_read_extra(path) for path in extra_files]  # every input is checked before writing
    tables = [content for kind, content in extras if kind == store.SWEEP_FORMAT]
    sobol = [content for kind, content in extras if kind == sensitivity_file.FORMAT]
    rare = [content for kind, content in extras if kind == reliability_file.FORMAT]
    rare_sweeps = [content for kind, content in extras if kind == reliability_file.SWEEP_FORMAT]
    lives = [content for kind, content in extras if kind == life_file.FORMAT]
    life_paths = [path for path, (kind, _) in zip(extra_files, extras, strict=True) if kind == life_file.FORMAT]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rel = reliabilities(result)
    study = convergence.convergence_study(result)
    errors = curves.error_curves(result)
    families = curves.force_families(result)
    projection = wear_projection(result, hinge_wear, track_wear)
    limits = _limits(result)
    stroke = str(result.attrs.get("stroke", "extension"))

    figures: list[Figure] = []

    def emit(name: str, title: str, fig) -> None:
        figures.append(Figure(name, title, plots.save(fig, out / f"{name}.png")))

    emit("fig4_convergence", "Fig. 4 — convergence of the coefficients of variation and of R",
         plots.fig4_convergence(study, limits))
    emit("fig5_error_curves", "Fig. 5 — mean error and standard deviation", plots.fig5_error_curves(errors))
    emit("fig6_hinge_forces", "Fig. 6 — contact force and direction at hinges B, C, D",
         plots.fig6_hinge_forces(families, stroke))
    emit("fig7_track_force", "Fig. 7 — track support force", plots.fig7_track_force(families, stroke))
    emit("fig8_drive_torque", "Fig. 8 — drive torque",
         plots.fig8_drive_torque(families, limits.seizure_torque, stroke))
    emit("fig9_wear_projection", "Fig. 9 — wear projection", plots.fig9_wear_projection(
        projection, note=WEAR_NOTE if hinge_wear is None or track_wear is None else None))
    sections: list[str] = []
    for i, table in enumerate(tables):
        suffix = f"_{i + 1}" if sum(t.parameter == table.parameter for t in tables) > 1 else ""
        if table.parameter == "wear":
            ref = [paper.REFERENCE_TABLE2.get(round(float(r["value"]), 6)) for r in table.rows]
            emit(f"table2_wear_sweep{suffix}", "Table 2 — reliability of deflection accuracy versus wear",
                 plots.fig_wear_sweep(table, limits.deflection_error_deg,
                                      ref if all(v is not None for v in ref) else None))
        else:
            ref = [paper.REFERENCE_TABLE3.get(round(float(r["value"]), 6)) for r in table.rows]
            emit(f"fig10_friction_sweep{suffix}", "Fig. 10 — failure probability of seizure versus friction",
                 plots.fig10_friction_sweep(table, limits.seizure_torque,
                                            ref if all(v is not None for v in ref) else None))
        sections += _sweep_section(table)
    if sobol:
        sections += ["## Sensitivity", "",
                     "Sobol' indices of per-sample outputs (`flaptaichi sensitivity`): first order S_i (the share of "
                     "the output's variance an input explains alone) and total S_Ti (with all its interactions), "
                     "ranked by S_Ti, with bootstrap intervals.", ""]
    for j, res in enumerate(sobol):
        for k, output in enumerate(res.outputs):
            emit(f"sensitivity_{j + 1}_{output}", f"Sensitivity — Sobol' indices of {output}",
                 fig_sobol_indices(res, k))
            sections += [f"### {output}", "", sobol_table(res, k, top=SENSITIVITY_TOP)]
    for i, table in enumerate(lives):
        name = f"wear_life_{i + 1}" if len(lives) > 1 else "wear_life"
        emit(name, f"Wear life — R versus flights ({table.attrs.get('model', '')} model)", plots.fig_life(table))
        sections += ["## Wear life", "", f"From `{life_paths[i]}` (docs/model.md, \"Wear life\").", "",
                     table.markdown_text()]

    sections += _rare_sections(rare, emit)
    for attrs, columns in rare_sweeps:
        sections += _rare_sweep_section(attrs, columns)

    lines = ["# flaptaichi report", "",
             f"Monte Carlo result `{result.path}`" + (f" and {len(extras)} further file(s): " +
                                                       ", ".join(f"`{p}`" for p in extra_files) if extras else "") +
             ". Paper: *Analysis of Flap Mechanism Reliability*; model conventions: docs/model.md.", ""]
    lines += _summary_section(result, rel)
    lines += _convergence_section(study)
    lines += _error_section(errors)
    lines += _force_section(families, stroke)
    lines += _wear_section(projection)
    lines += sections
    lines += ["## Figures", ""]
    for fig in figures:
        lines += [f"### {fig.title}", "", f"![{fig.title}]({fig.path.name})", ""]
    report = out / "report.md"
    # every line escaped: names and texts from the files (factor names, messages) carry no terminal control
    store.write_text(report, "\n".join(printable(line) for line in "\n".join(lines).split("\n")))  # atomic
    return report
