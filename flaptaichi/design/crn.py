"""P_f(t) and dP_f/d ln t for any tolerances t from one importance sample (common random numbers).

At the reference tolerances t_ref the points u (n, d) of standard-normal space are drawn from the IS mixture q
around the FORM design points (reliability/importance_sampling.py) and the model is run once on them: the
failure flags I and the weights w0 = phi(u) / q(u) are kept. The physical points x = mean + sigma_ref u do not
move when the tolerances change; only their density does. With s = t / t_ref per design variable and input i of
variable v(i) (sigma_i proportional to t_v):

    ln LR(t) = sum_i [-ln s_v(i) - u_i^2 (1 / s_v(i)^2 - 1) / 2]       (f_t(x) / f_ref(x))
    a = I w0 LR,  P_f(t) = mean(a),  SE^2 = (mean(a^2) - P_f^2) / (n - 1)
    d ln LR / d ln t_v = sum_{i of v} (u_i^2 / s_v^2 - 1)            (the score of sigma: sensitivity/score.py)

so P_f, its standard error and their gradients are smooth in ln t with no further model run. The weights
degenerate as t leaves t_ref: the effective sample size of the failures, ESS = (sum a)^2 / sum a^2, measures it,
and the optimiser re-centres (a new sample at the new t) when it falls below a fraction of its value at t_ref.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flaptaichi.reliability.form import DesignPoint
from flaptaichi.reliability.importance_sampling import log_weights, mixture
from flaptaichi.reliability.model import LimitFunction
from flaptaichi.reliability.streams import generator

BATCH = 1000  # points per model call


@dataclass(frozen=True)
class Estimate:
    """P_f, its standard error, the failures' ESS and their gradients with respect to ln t (per variable)."""

    pf: float
    se: float
    ess: float
    d_pf: np.ndarray
    d_se: np.ndarray
    d_ess: np.ndarray


@dataclass(frozen=True)
class SampleSet:
    """The failed points of one IS sample at t_ref: u (m, d), ln w0 (m,), their owners (d,) and the sample size n.

    `owners[i]` is the design variable whose tolerance scales input i's sigma (-1: not a design variable).
    Only failed points are kept: the others add zero to every sum.
    """

    t_ref: np.ndarray
    owners: np.ndarray
    u: np.ndarray
    log_w0: np.ndarray
    n: int
    evaluations: int

    @property
    def failures(self) -> int:
        return len(self.log_w0)

    def _terms(self, log_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(a (m,), D (m, v): d ln a / d ln t_v) at ln t."""
        s = np.exp(log_t - np.log(self.t_ref))
        designed = self.owners >= 0
        owner = self.owners[designed]
        u2 = self.u[:, designed] ** 2
        s_i = s[owner]
        log_lr = (-np.log(s_i) - 0.5 * u2 * (1.0 / s_i**2 - 1.0)).sum(axis=1)
        scores = u2 / s_i**2 - 1.0
        d = np.zeros((len(self.log_w0), len(self.t_ref)))
        for v in range(len(self.t_ref)):
            d[:, v] = scores[:, owner == v].sum(axis=1)
        return np.exp(self.log_w0 + log_lr), d

    def estimate(self, log_t: np.ndarray) -> Estimate:
        """P_f, SE and ESS of the failures and their gradients at the tolerances exp(log_t)."""
        v = len(self.t_ref)
        if self.failures == 0:
            return Estimate(0.0, 0.0, 0.0, np.zeros(v), np.zeros(v), np.zeros(v))
        a, d = self._terms(np.asarray(log_t, dtype=float))
        n = self.n
        pf, m2 = a.sum() / n, (a * a).sum() / n
        d_pf, d_m2 = (a @ d) / n, 2.0 * ((a * a) @ d) / n
        var = max(m2 - pf * pf, 0.0) / (n - 1)
        se = float(np.sqrt(var))
        d_se = (d_m2 - 2.0 * pf * d_pf) / (2.0 * (n - 1) * se) if se > 0 else np.zeros(v)
        s1, s2 = a.sum(), (a * a).sum()
        ess = s1 * s1 / s2
        d_ess = ess * (2.0 * (a @ d) / s1 - 2.0 * ((a * a) @ d) / s2)
        return Estimate(float(pf), se, float(ess), d_pf, d_se, d_ess)


def draw_sample(g: LimitFunction, points: list[DesignPoint], owners: np.ndarray, t_ref: np.ndarray, *, seed: int,
                stream: tuple[int, int], samples: int) -> SampleSet:
    """The IS sample of `samples` points around the design points of g (g's u-space is that of t_ref), drawn
    from the Philox stream (seed, batch, *stream), evaluated BATCH points per model call."""
    centres, weights = mixture(points)
    kept_u, kept_w = [], []
    start = g.evaluations
    for batch, first in enumerate(range(0, samples, BATCH)):
        size = min(BATCH, samples - first)
        gen = generator(seed, "importance_sampling", batch, *stream)
        which = np.searchsorted(np.cumsum(weights), gen.random(BATCH) * weights.sum(), side="right")
        u = (centres[np.minimum(which, len(weights) - 1)] + gen.standard_normal((BATCH, g.dimension)))[:size]
        failed = g(u) < 0.0
        kept_u.append(u[failed])
        with np.errstate(divide="ignore"):  # a mixture weight that underflowed to 0 contributes exp(-inf) = 0
            kept_w.append(log_weights(u[failed], centres, weights))
    return SampleSet(np.asarray(t_ref, dtype=float), np.asarray(owners), np.concatenate(kept_u),
                     np.concatenate(kept_w), samples, g.evaluations - start)
