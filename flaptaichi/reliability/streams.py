"""Random streams of the rare-event estimators and their checkpoint hook.

Every draw comes from a counter-based Philox generator keyed by (seed, stage), with (replica, level, step) in
the counter: no global state, so a draw depends on where it is used, never on what ran before it, on the thread
count or on how the model evaluations were batched.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np

STAGE = {"crude": 1, "importance_sampling": 2, "subset": 3}


def generator(seed: int, stage: str, *key: int) -> np.random.Generator:
    """The generator of (seed, stage, key...) (at most three key integers, each < 2^64).

    The stage goes into the upper half of Philox's 128-bit key, the key integers into the three upper counter
    words; the generator advances the lowest counter word, so no two streams overlap.
    """
    if len(key) > 3:
        raise ValueError(f"at most three key integers, got {len(key)}")
    counter = [0, *(int(k) for k in key), *([0] * (3 - len(key)))]
    return np.random.Generator(np.random.Philox(key=int(seed) + (STAGE[stage] << 64), counter=counter))


class Checkpoint(Protocol):
    """Where an estimator keeps its state (`flaptaichi.storage.reliability_file`).

    After every batch or level the estimator offers its whole state (fresh arrays, never changed afterwards) to
    `save`, which may write it or skip it; `load` returns the latest state written (None: start afresh). Every
    state is complete, so a run resumed from any of them gives the numbers of a run that was never interrupted.
    """

    def load(self) -> dict[str, np.ndarray] | None:
        ...

    def save(self, arrays: dict[str, np.ndarray]) -> None:
        ...


class NoCheckpoint:
    """Keeps nothing: a run that cannot be resumed."""

    def load(self) -> dict[str, np.ndarray] | None:
        return None

    def save(self, arrays: dict[str, np.ndarray]) -> None:
        return None
