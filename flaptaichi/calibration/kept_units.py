"""An executor that keeps every finished unit on disk, so a killed job that makes the same calls resumes
(`flaptaichi compare --resume`: its sample blocks).

A unit is named by the number of the `map` call it belongs to and its position in that call: a job whose calls
are a function of its identity alone (the checkpoint's run.json, compared on --resume) asks for the same units in
the same order, and each one already finished is read back instead of computed, bit for bit. A unit's result is a
list of (values, sample indices) pairs of 1-D arrays (predict's blocks: one pair per condition). Files:
`storage.checkpoints`, one chunk per unit in the order they finished, in PATH.partial/ of the output PATH.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from flaptaichi.run.units import Executor
from flaptaichi.storage import checkpoints


class KeptUnits:
    """`executor`, with every unit's result saved under the open checkpoint of `out` and the saved ones reused."""

    def __init__(self, executor: Executor, out: Path) -> None:
        self.executor, self.out, self.calls = executor, Path(out), 0
        self.kept: dict[tuple[int, int], list[tuple[np.ndarray, np.ndarray]]] = {}
        while (arrays := checkpoints.load_chunk(self.out, len(self.kept))) is not None:
            parts = [(arrays[f"values{i}"], arrays[f"ids{i}"]) for i in range(int(arrays["parts"]))]
            self.kept[int(arrays["call"]), int(arrays["position"])] = parts

    @property
    def slots(self) -> int:
        return self.executor.slots

    def map(self, task: Callable[..., Any], units: Sequence[Any], shared: tuple = (),
            what: str = "unit") -> Iterator[tuple[int, Any]]:
        """(position, result) of every unit: the kept ones first, then the others as `executor` finishes them."""
        call = self.calls
        self.calls += 1
        todo = []
        for position in range(len(units)):
            if (call, position) in self.kept:
                yield position, self.kept[call, position]
            else:
                todo.append(position)
        for i, parts in self.executor.map(task, [units[p] for p in todo], shared, what):
            position = todo[i]
            checkpoints.save_chunk(self.out, len(self.kept), {"call": np.array(call), "position": np.array(position),
                                                       "parts": np.array(len(parts)),
                                                       **{f"values{j}": values for j, (values, _) in enumerate(parts)},
                                                       **{f"ids{j}": ids for j, (_, ids) in enumerate(parts)}})
            self.kept[call, position] = list(parts)
            yield position, parts
