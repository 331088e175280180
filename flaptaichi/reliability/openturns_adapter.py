"""OpenTURNS view of a limit function: an `ot.Function` of u whose sample evaluation is ONE batched model call.

`event(g)` gives the `ot.ThresholdEvent` g(U) < 0 with U standard normal, so any OpenTURNS algorithm (FORM, SORM,
SubsetSampling, ProbabilitySimulationAlgorithm, ...) runs on the flap model. Needs the `openturns` extra.
"""
from __future__ import annotations

import numpy as np

from flaptaichi.model.config import Config
from flaptaichi.reliability.model import FlapLimitFunction, LimitFunction


def as_function(g: LimitFunction, component: int | None = None):
    """g (or one component of it) as an ot.Function of u (dimension g.dimension -> 1)."""
    import openturns as ot

    def evaluate(u: np.ndarray) -> np.ndarray:
        values = g.components(np.asarray(u, dtype=float))
        return (values.min(axis=1) if component is None else values[:, component])[:, None]

    function = ot.PythonFunction(g.dimension, 1, func=lambda x: evaluate(np.array([x]))[0],
                                 func_sample=lambda xs: evaluate(np.array(xs)))
    function.setInputDescription(list(g.names))
    function.setOutputDescription(["g"])
    return function


def event(g: LimitFunction, component: int | None = None):
    """The ot.ThresholdEvent {g(U) < 0}, U ~ N(0, I) of dimension g.dimension."""
    import openturns as ot

    distribution = ot.Normal(g.dimension)
    distribution.setDescription(list(g.names))
    output = ot.CompositeRandomVector(as_function(g, component), ot.RandomVector(distribution))
    return ot.ThresholdEvent(output, ot.Less(), 0.0)


def flap_event(config: Config, limit: str, component: int | None = None):
    """The failure event of the flap limit state `limit` of `config` for OpenTURNS."""
    return event(FlapLimitFunction(config, limit), component)
