"""A chunk source that stops part-way, standing for Ctrl-C in the middle of a Monte Carlo run."""
from __future__ import annotations

from flaptaichi.run import montecarlo


class Interrupt(Exception):
    """Stands for Ctrl-C in the middle of a run."""


def stop_after(n: int):
    """A chunk source that computes n chunks, then stops like an interrupted run."""
    def source(spec, nominal, indices):
        for done, index in enumerate(indices):
            if done == n:
                raise Interrupt
            yield montecarlo.compute_chunk(spec, nominal, index)
    return source


def stop_across_runs(n: int):
    """A chunk source for several runs (a sweep's points) that computes n chunks in all, then stops like an
    interrupted sweep."""
    done = 0

    def source(spec, nominal, indices):
        nonlocal done
        for index in indices:
            if done == n:
                raise Interrupt
            done += 1
            yield montecarlo.compute_chunk(spec, nominal, index)
    return source
