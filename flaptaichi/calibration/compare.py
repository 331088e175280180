"""Targets beside the model under several configurations: Markdown tables of crude Monte Carlo
reliabilities with their intervals (no smoothing), c.o.v. of the failure probability and sample counts. One table
per target file, limit state and statistic."""
from __future__ import annotations

import hashlib
from typing import Any

from flaptaichi.calibration.predict import BLOCK, VARIABLES, PointValue, Progress, predict
from flaptaichi.calibration.targets import TargetPoint
from flaptaichi.model.config import Config, config_digest
from flaptaichi.run.units import IN_PROCESS, Executor

FORMAT = "flaptaichi-compare"


def identity(points: list[TargetPoint], models: dict[str, Config], samples: int, seed: int,
             steps: int) -> dict[str, Any]:
    """What a resumed comparison must share with the interrupted one (its checkpoint's run.json): then it asks
    for the same sample blocks in the same order (kept_units)."""
    return {"format": FORMAT, "models": {label: config_digest(cfg) for label, cfg in models.items()},
            "targets_sha256": hashlib.sha256(repr(points).encode()).hexdigest(), "samples": samples, "seed": seed,
            "steps": steps, "block": BLOCK}


def _condition(point: TargetPoint, varying: list[str]) -> str:
    return ", ".join(f"{getattr(point, name):g}" for name in varying)


def _value(value: PointValue) -> tuple[str, str, str]:
    """The model's value, its interval and the c.o.v. of Pf, as table cells."""
    if value.crude is None:
        return f"{value.value:.4g}", "–", "–"
    lo, hi = value.crude.reliability_interval
    cov = value.crude.coefficient_of_variation
    return (f"{value.crude.reliability:.5f}", f"[{lo:.5f}, {hi:.5f}]",
            "no failure" if cov is None else f"{cov:.3g}")


def comparison_lines(points: list[TargetPoint], models: dict[str, Config], samples: int, seed: int,
                     steps: int, executor: Executor = IN_PROCESS, progress: Progress | None = None) -> list[str]:
    """Markdown: per target file, limit state and statistic, a row of targets and per model its value, interval
    and c.o.v. at `samples` samples per condition (seed `seed`); then the model evaluations it took. The sample
    blocks run on `executor`, each reported to `progress` with its model evaluations."""
    predictions = {label: predict(config, points, samples, seed, steps, bandwidth=0.0, executor=executor,
                                  progress=progress)
                   for label, config in models.items()}
    lines: list[str] = []
    for group in dict.fromkeys((p.source, p.limit_state, p.statistic) for p in points):
        mine = [i for i, p in enumerate(points) if (p.source, p.limit_state, p.statistic) == group]
        source = group[0]
        varying = [name for name in ("wear", "mu", "threshold") if len({getattr(points[i], name) for i in mine}) > 1]
        first = points[mine[0]]
        fixed = ", ".join(f"{name} = {getattr(first, name):g}" for name in ("wear", "mu", "threshold")
                          if name not in varying)
        head = " / ".join(varying) or "target"
        lines += [f"{source}: {first.limit_state} {first.statistic} ({fixed}; "
                  f"{VARIABLES[first.limit_state]})", "",
                  f"| {head} | " + " | ".join(_condition(points[i], varying) for i in mine) + " |",
                  "|---" * (len(mine) + 1) + "|",
                  "| target | " + " | ".join(f"{points[i].value:.6g}" for i in mine) + " |"]
        for label, prediction in predictions.items():
            cells = [_value(prediction.points[i]) for i in mine]
            lines.append(f"| {label} | " + " | ".join(c[0] for c in cells) + " |")
            if any(c[1] != "–" for c in cells):
                level = next(v.crude.confidence for v in prediction.points if v.crude is not None)
                lines.append(f"| {100 * level:g} % Clopper–Pearson | " + " | ".join(c[1] for c in cells) + " |")
                lines.append("| c.o.v. of Pf | " + " | ".join(c[2] for c in cells) + " |")
        lines.append("")
    total = sum(p.evaluations for p in predictions.values())
    lines.append(f"{samples} samples per condition, seed {seed}, {steps} steps; {total} model evaluations")
    return lines
