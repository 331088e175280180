"""The cheapest tolerances meeting every requirement at a confidence level: SLSQP over ln t on CRN IS estimates.

1. Start: FORM at the shipped tolerances; with its design points the limit states are linear in u, so
   beta_k(s) = beta_k / sqrt(sum_i alpha_ki^2 s_v(i)^2) (s = t / t_shipped) and the linearised problem (every
   P_f = sum_k Phi(-beta_k(s)) <= target) is solved first (no model evaluation).
2. Outer iteration k: at the reference t_ref, FORM's design points and one IS sample per requirement
   (design/crn.py). SLSQP then minimises the cost over ln t on these fixed samples, subject to
   ln target - ln(P_f + z SE) >= 0 per requirement (z the one-sided normal quantile of design.confidence: the
   requirement holds at that confidence under the sample's noise), the failures' ESS at least design.ess_fraction
   of its value at t_ref (beyond it the weights have degenerated) and every tolerance within a factor
   design.max_step of t_ref (weights of finite variance). Where it stops becomes the next t_ref (re-centring).
3. Converged when an outer iteration is not held by the trust region (every move below TRUST_FRACTION of it),
   changes the cost by at most COST_TOLERANCE (relative) and every requirement holds at the confidence on the
   sample centred at the previous iterate. Tolerances of inputs that barely move P_f keep a scatter of a few %
   between re-centrings (their constraint gradient is noise-dominated; the cost is flat there): the cost is
   the converged quantity.
4. Infeasible: when an inner solve leaves a requirement above INFEASIBLE_FACTOR x its target, the tightest
   design (every free tolerance at its lower bound) is sampled once; if the requirement fails there at the
   confidence, the optimisation stops with that reason instead of a result.

The design variables can be tied (`tie`): baseline (a) scales them all by one factor, baseline (b) frees one.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize
from scipy.stats import norm

from flaptaichi.design.crn import Estimate, SampleSet, draw_sample
from flaptaichi.design.problem import Problem
from flaptaichi.model.cost_model import Design
from flaptaichi.reliability.form import DesignPoint, form
from flaptaichi.reliability.streams import Checkpoint, NoCheckpoint

STEP_TOLERANCE = 0.01   # an outer iteration moving no ln t more than this has converged
COST_TOLERANCE = 2e-3   # ... as has one changing the cost by at most this (relative), not held by the trust region
INFEASIBLE_FACTOR = 1.1  # a requirement this far above its target after an inner solve: test the tightest design
TRUST_FRACTION = 0.9    # a move of this fraction of ln(max_step) or more is held by the trust region
MAX_OUTER = 20          # outer iterations (re-centrings) at most
FEASIBLE = -1e-6        # a constraint value at least this holds (SLSQP's own tolerance)
SLSQP_OPTIONS = {"maxiter": 300, "ftol": 1e-10}


@dataclass(frozen=True)
class Tie:
    """ln t = base + A y: which design variables move together (A (v, p) of 0/1, one 1 per moving row)."""

    base: np.ndarray
    matrix: np.ndarray

    @staticmethod
    def free(problem: Problem) -> Tie:
        return Tie(np.log(np.clip(problem.start, problem.lower, problem.upper)), np.eye(len(problem.names)))

    def log_t(self, y: np.ndarray) -> np.ndarray:
        return self.base + self.matrix @ y

    def bounds(self, low: np.ndarray, high: np.ndarray) -> list[tuple[float, float]]:
        """Box bounds on y keeping low <= ln t <= high for every variable a column moves."""
        out = []
        for column in self.matrix.T:
            rows = column > 0
            out.append((float(np.max(low[rows] - self.base[rows])), float(np.min(high[rows] - self.base[rows]))))
        return out


@dataclass(frozen=True)
class RequirementState:
    """A requirement at the optimum: estimate, standard error, upper bound at the confidence, failures, ESS."""

    label: str
    target_pf: float
    pf: float
    se: float
    upper: float
    failures: int
    importance: np.ndarray   # alpha^2 summed per design variable (dominant FORM component at the optimum)

    @property
    def met(self) -> bool:
        return self.upper <= self.target_pf * (1.0 + 1e-6)


@dataclass(frozen=True)
class Allocation:
    """The optimiser's answer: tolerances, cost, whether it converged, each requirement at the optimum."""

    names: tuple[str, ...]
    tolerances: np.ndarray
    cost: float
    converged: bool
    message: str
    requirements: tuple[RequirementState, ...]
    evaluations: int
    history: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))  # (iteration, cost, max |d ln t|)


def _importance(points: list[DesignPoint], owners: np.ndarray, variables: int) -> np.ndarray:
    """alpha^2 summed over each variable's inputs, for the component of largest FORM probability."""
    dominant = min(points, key=lambda p: p.beta)
    return np.array([float(dominant.alpha[owners == v].dot(dominant.alpha[owners == v])) for v in range(variables)])


def _linear_start(problem: Problem, tie: Tie, y0: np.ndarray, points: list[list[DesignPoint]],
                  owners: list[np.ndarray]) -> np.ndarray:
    """y of the FORM-linearised problem's optimum (y0 if it has none)."""
    def log_pf(y: np.ndarray, r: int) -> float:
        s = np.exp(tie.log_t(y) - tie.log_t(y0))
        s_i = np.where(owners[r] >= 0, s[np.maximum(owners[r], 0)], 1.0)
        betas = [p.beta / math.sqrt(float((p.alpha**2 * s_i**2).sum())) for p in points[r]]
        return float(np.logaddexp.reduce([norm.logsf(b) for b in betas]))

    cons = [{"type": "ineq", "fun": (lambda y, r=r, p=req.target_pf: math.log(p) - log_pf(y, r))}
            for r, req in enumerate(problem.requirements) if all(p.beta > 0 for p in points[r])]
    result = minimize(lambda y: problem.cost(np.exp(tie.log_t(y))), y0, method="SLSQP", constraints=cons,
                      bounds=tie.bounds(np.log(problem.lower), np.log(problem.upper)), options=SLSQP_OPTIONS)
    return result.x if result.success else y0


def _constraint(sample: SampleSet, tie: Tie, target: float, z: float) -> dict:
    def value(y: np.ndarray) -> float:
        e = sample.estimate(tie.log_t(y))
        return math.log(target) - math.log(max(e.pf + z * e.se, 1e-300))

    def jac(y: np.ndarray) -> np.ndarray:
        e = sample.estimate(tie.log_t(y))
        return -tie.matrix.T @ (e.d_pf + z * e.d_se) / max(e.pf + z * e.se, 1e-300)
    return {"type": "ineq", "fun": value, "jac": jac}


def _ess_constraint(sample: SampleSet, tie: Tie, reference: float, fraction: float) -> dict:
    return {"type": "ineq", "fun": lambda y: sample.estimate(tie.log_t(y)).ess / reference - fraction,
            "jac": lambda y: tie.matrix.T @ sample.estimate(tie.log_t(y)).d_ess / reference}


def _inner(problem: Problem, tie: Tie, y_ref: np.ndarray, samples: list[SampleSet], settings: Design,
           z: float) -> np.ndarray:
    """SLSQP on the fixed samples, within the trust region around y_ref."""
    cost0 = problem.cost(problem.start)
    low, high = np.log(problem.lower), np.log(problem.upper)
    step = math.log(settings.max_step)
    bounds = [(max(lo, y - step), min(hi, y + step)) for (lo, hi), y in zip(tie.bounds(low, high), y_ref,
                                                                             strict=True)]
    cons = []
    for sample, req in zip(samples, problem.requirements, strict=True):
        if sample.failures:
            cons.append(_constraint(sample, tie, req.target_pf, z))
            cons.append(_ess_constraint(sample, tie, sample.estimate(tie.log_t(y_ref)).ess, settings.ess_fraction))
    result = minimize(lambda y: problem.cost(np.exp(tie.log_t(y))) / cost0, y_ref, method="SLSQP",
                      jac=lambda y: tie.matrix.T @ problem.d_cost(np.exp(tie.log_t(y))) / cost0,
                      bounds=bounds, constraints=cons, options=SLSQP_OPTIONS)
    return np.clip(result.x, [b[0] for b in bounds], [b[1] for b in bounds])


def _states(problem: Problem, samples: list[SampleSet], estimates: list[Estimate], importance: list[np.ndarray],
            z: float) -> tuple[RequirementState, ...]:
    return tuple(RequirementState(req.label, req.target_pf, e.pf, e.se, e.pf + z * e.se, s.failures, imp)
                 for req, s, e, imp in zip(problem.requirements, samples, estimates, importance, strict=True))


def _sample_at(problem: Problem, t: np.ndarray, r: int, settings: Design, seed: int,
               stream: tuple[int, int]) -> tuple[SampleSet | None, list[DesignPoint], np.ndarray, int, str]:
    """(the IS sample of requirement r at t, its design points, owners, model evaluations, FORM's message if it
    failed (sample None))."""
    req = problem.requirements[r]
    g = req.limit_function(t)
    result, points = form(g, limit_state=req.label)
    if not result.converged:
        return None, points, np.empty(0, int), g.evaluations, result.message
    owners = req.owners(g)
    sample = draw_sample(g, points, owners, t, seed=seed, stream=stream, samples=settings.samples)
    return sample, points, owners, g.evaluations, ""


def infeasible(problem: Problem, tie: Tie, settings: Design, *, seed: int, stream: int,
               z: float) -> tuple[str, int]:
    """(why the requirements cannot be met even with every free tolerance at its lower bound ("" if they can
    or that is not shown at the confidence), model evaluations spent)."""
    y_low = np.array([lo for lo, _ in tie.bounds(np.log(problem.lower), np.log(problem.upper))])
    t = np.exp(tie.log_t(y_low))
    evaluations = 0
    for r, req in enumerate(problem.requirements):
        sample, _, _, spent, _ = _sample_at(problem, t, r, settings, seed, (stream * 64 + r + 1, MAX_OUTER + 1))
        evaluations += spent
        if sample is not None:
            e = sample.estimate(np.log(t))
            if e.pf - z * e.se > req.target_pf:
                return (f"infeasible: with every free tolerance at its lower bound {req.label} still has pf "
                        f"{e.pf:.3g} ± {e.se:.2g} (1 s.e.) > {req.target_pf:.3g}"), evaluations
    return "", evaluations


def optimise(problem: Problem, settings: Design, *, seed: int, tie: Tie | None = None, stream: int = 0,
             checkpoint: Checkpoint | None = None,
             progress: Callable[[str], None] | None = None) -> Allocation:
    """The cheapest tolerances of `problem` (tied by `tie`) meeting every requirement at settings.confidence.

    `stream` separates the random streams of several optimisations of one seed (baselines, trade-off levels).
    """
    tie = tie or Tie.free(problem)
    checkpoint = checkpoint or NoCheckpoint()
    z = float(norm.ppf(settings.confidence))
    variables = len(problem.names)
    evaluations, history, checked = 0, [], False
    states: tuple[RequirementState, ...] = ()
    saved = checkpoint.load()
    if saved is not None:
        y, first, evaluations = saved["y"], int(saved["iteration"]), int(saved["evaluations"])
        history = [tuple(h) for h in saved["history"].tolist()]
    else:
        y, first = np.zeros(tie.matrix.shape[1]), 0
    for k in range(first, MAX_OUTER):
        t_ref = np.exp(tie.log_t(y))
        samples, points_all, owners_all = [], [], []
        for r, req in enumerate(problem.requirements):
            sample, points, owners, spent, failed = _sample_at(problem, t_ref, r, settings, seed,
                                                               (stream * 64 + r + 1, k + 1))
            evaluations += spent
            if sample is None:
                return Allocation(problem.names, t_ref, problem.cost(t_ref), False,
                                  f"outer iteration {k}: FORM of {req.label}: {failed}", (), evaluations,
                                  np.array(history))
            samples.append(sample)
            points_all.append(points)
            owners_all.append(owners)
        if k == 0 and saved is None:
            y_start = _linear_start(problem, tie, y, points_all, owners_all)
            if np.max(np.abs(tie.matrix @ (y_start - y))) > STEP_TOLERANCE:
                y = y_start
                history.append((k, problem.cost(np.exp(tie.log_t(y))), math.nan))
                checkpoint.save({"y": y, "iteration": np.array(k + 1), "evaluations": np.array(evaluations),
                                 "history": np.array(history)})
                continue
        y_new = _inner(problem, tie, y, samples, settings, z)
        moved = float(np.max(np.abs(tie.matrix @ (y_new - y))))
        estimates = [s.estimate(tie.log_t(y_new)) for s in samples]
        cost = problem.cost(np.exp(tie.log_t(y_new)))
        history.append((k, cost, moved))
        if progress:
            worst = max(math.log((e.pf + z * e.se) / req.target_pf) if e.pf > 0 else -math.inf
                        for e, req in zip(estimates, problem.requirements, strict=True))
            progress(f"design: outer iteration {k}: cost {cost:.4g}, largest tolerance change {100 * moved:.1f} %, "
                     f"worst requirement at {math.exp(worst):.3g} x its target ({evaluations:,} evaluations)")
        importance = [_importance(p, o, variables) for p, o in zip(points_all, owners_all, strict=True)]
        states = _states(problem, samples, estimates, importance, z)
        previous = history[-2][1] if len(history) > 1 else math.inf
        settled = moved <= STEP_TOLERANCE or (abs(cost - previous) <= COST_TOLERANCE * cost
                                              and moved < TRUST_FRACTION * math.log(settings.max_step))
        if settled and all(s.met for s in states):
            return Allocation(problem.names, np.exp(tie.log_t(y_new)), cost, True,
                              f"converged after {k + 1} outer iterations", states, evaluations, np.array(history))
        if not checked and any(s.upper > INFEASIBLE_FACTOR * s.target_pf for s in states):
            checked = True
            why, spent = infeasible(problem, tie, settings, seed=seed, stream=stream, z=z)
            evaluations += spent
            if why:
                return Allocation(problem.names, np.exp(tie.log_t(y_new)), cost, False, why, states, evaluations,
                                  np.array(history))
        if moved <= STEP_TOLERANCE:
            return Allocation(problem.names, np.exp(tie.log_t(y_new)), cost, False,
                              "infeasible: the requirements cannot be met within the tolerance bounds", states,
                              evaluations, np.array(history))
        y = y_new
        checkpoint.save({"y": y, "iteration": np.array(k + 1), "evaluations": np.array(evaluations),
                         "history": np.array(history)})
    return Allocation(problem.names, np.exp(tie.log_t(y)), problem.cost(np.exp(tie.log_t(y))), False,
                      f"not converged in {MAX_OUTER} outer iterations", states, evaluations, np.array(history))
