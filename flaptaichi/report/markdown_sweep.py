"""The report's Tables 2 and 3 from crude sweeps: R with its interval versus the swept wear or friction, the
paper's and the reference values beside, and Fig. 10 / the wear sweep figure with rare-event estimates overlaid."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from flaptaichi.model import paper
from flaptaichi.model.config import load_config
from flaptaichi.report.conditions import conditions, one_line, stored_config
from flaptaichi.report.figure_files import Emitter
from flaptaichi.report.figures_sweep import fig10_friction_sweep, fig_wear_sweep
from flaptaichi.report.markdown_rare import conditions_box
from flaptaichi.report.text_format import digits
from flaptaichi.report.text_format import fmt as _f
from flaptaichi.report.text_format import table as _table


def _sweep_section(table: Any, cond: dict[str, str]) -> list[str]:
    """Table 2 or 3 from a crude sweep, under its conditions box."""
    wear = table.parameter == "wear"
    reference = paper.REFERENCE_TABLE2 if wear else paper.REFERENCE_TABLE3
    rows = []
    for r in table.rows:
        n = int(r["samples"])
        d = digits(n)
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


def _sweep_conditions(attrs: dict[str, Any], parameter: str, limit: str, samples: int | None) -> dict[str, str]:
    """A sweep's conditions without the swept quantity."""
    items = conditions(attrs, limit=limit, samples=samples)
    items.pop({"wear": "wear Δ", "friction": "μ"}[parameter], None)
    if samples is not None:
        items["samples"] = f"{samples:,} per point"
    return items


def sweep_sections(tables: Sequence[Any], rare_points: Sequence[Any], emit: Emitter) -> list[str]:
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
                          "versus wear", fig_wear_sweep(table, limits.deflection_error_deg,
                                                             ref if all(v is not None for v in ref) else None,
                                                             overlay), one_line(cond))
        else:
            ref = [paper.REFERENCE_TABLE3.get(round(float(r["value"]), 6)) for r in rows]
            lines += emit(f"fig10_friction_sweep{suffix}", "Fig. 10 — failure probability of seizure versus friction",
                          fig10_friction_sweep(table, limits.seizure_torque,
                                                     ref if all(v is not None for v in ref) else None, overlay),
                          one_line(cond))
    return lines
