"""The figures of a report saved as `out/NAME.png` beside report.md, each with the Markdown that shows it."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flaptaichi.report.conditions import wrapped
from flaptaichi.report.figure_base import save


@dataclass
class Figure:
    """One saved figure: its file name, title and path."""

    name: str
    title: str
    path: Path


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
        self.figures.append(Figure(name, title, save(fig, self.out / f"{name}.png")))
        return [f"![{title}]({name}.png)", ""]
