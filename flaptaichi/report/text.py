"""Text views of result files (`flaptaichi info`)."""
from __future__ import annotations

from pathlib import Path

import h5py

from flaptaichi.display import printable
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.reliability.intervals import ReliabilityEstimate
from flaptaichi.storage import store


def info_lines(path: Path) -> list[str]:
    """What a result holds: samples, seed, config digest, status counts, run time, reliabilities."""
    with store.open_h5(path) as f:
        try:
            return [printable(line) for line in _info(path, f)]
        except KeyError as exc:
            raise store.StoreError(f"file {str(path)!r}: incomplete flaptaichi result (no {exc})") from None


def _info(path: Path, f: h5py.File) -> list[str]:
    a = f.attrs
    lines = [
        f"file: {path}",
        f"samples: {a['samples']}  seed: {a['seed']}  chunk: {a['chunk']}  steps: {a['steps']}",
        f"mu: {a['mu']}  wear: {a['wear']} m  config sha256: {a['config_sha256'][:16]}",
        f"status: {a['status_counts']}",
        f"run: {a['wall_time_s']:.1f} s on {a['arch']} ({a['threads'] or 'all'} threads), created {a['created']}",
    ]
    for name, est in _stored(f).items():
        lines.append(f"{name}: {est.summary()}")
    return lines


def _stored(f: h5py.File) -> dict[str, ReliabilityEstimate]:
    out = {}
    for name in (n for n in LIMIT_STATES if n in f["reliability"]):
        r = f["reliability"][name].attrs
        out[name] = ReliabilityEstimate(int(r["failures"]), int(r["samples"]), confidence=float(r["confidence"]),
                                        unsimulated=int(r.get("unsimulated", 0)),
                                        unsimulated_policy=str(r.get("unsimulated_policy", "exclude")))
    return out


def stored_reliabilities(path: Path) -> dict[str, ReliabilityEstimate]:
    """The crude estimate of each limit state an mc file evaluated, as the run recorded it (/reliability)."""
    with store.open_h5(path) as f:
        try:
            return _stored(f)
        except KeyError as exc:
            raise store.StoreError(f"file {str(path)!r}: incomplete flaptaichi result (no {exc})") from None
