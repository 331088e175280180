"""Tolerance design of issue 25, measured in one run: the two-requirement flap design including its independent
verification, the wall time of each stage, and the optimum's cost against both baselines.

Requirements: deflection_accuracy:pf<=1e-6 and seizure:pf<=1e-7@mu=0.16,wear=0.012, at the configuration's steps
(100 shipped; --steps 40 for the tests' grid). Prints the designed table, the verification intervals and the cost
ratios optimum / (a) common factor and optimum / (b) only the largest total-Sobol' input.

    python bench/design.py [--steps 100] [--seed 0] [--threads 2]
"""
from __future__ import annotations

import argparse
import os
import time

from flaptaichi.design import tables
from flaptaichi.design.baselines import common_factor, largest_sobol
from flaptaichi.design.flap import flap_problem
from flaptaichi.design.optimiser import optimise
from flaptaichi.design.requirements import parse_requirement
from flaptaichi.design.verify import verify
from flaptaichi.model.config import load_config
from flaptaichi.run import engine

REQUIREMENTS = ("deflection_accuracy:pf<=1e-6", "seizure:pf<=1e-7@mu=0.16,wear=0.012")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    engine.init_taichi("cpu", args.threads)
    config = load_config()
    if args.steps:
        config = config.with_values(steps=args.steps)
    settings = config.design
    problem = flap_problem(config, [parse_requirement(r) for r in REQUIREMENTS], args.seed)
    print(f"{os.cpu_count()} cores visible, --threads {args.threads}, {config.time.steps} steps, seed {args.seed}")
    t0 = time.perf_counter()
    optimum = optimise(problem, settings, seed=args.seed, progress=print)
    t1 = time.perf_counter()
    checks = verify(problem, optimum.tolerances, seed=args.seed, target_cov=settings.verify_cov,
                    max_evaluations=settings.verify_max_evaluations, confidence=config.limits.confidence)
    t2 = time.perf_counter()
    print(f"optimum: {optimum.message}, cost {optimum.cost:.4g} (shipped {problem.cost(problem.start):.4g}), "
          f"{optimum.evaluations:,} evaluations, {t1 - t0:.1f} s")
    for v in checks:
        r = v.result
        print(f"verification {v.label}: {v.verdict}; pf {r.failure_probability:.3g} [{r.pf_lower:.3g}, "
              f"{r.pf_upper:.3g}] ({100 * r.confidence:g} %), c.o.v. {100 * r.coefficient_of_variation:.1f} %, "
              f"{r.evaluations:,} evaluations")
    print(f"design including verification: {t2 - t0:.1f} s wall ({t2 - t1:.1f} s verification)")
    print(tables.markdown_table(problem, optimum))
    common = common_factor(problem, settings, seed=args.seed)
    t3 = time.perf_counter()
    name, indices, single = largest_sobol(problem, settings, seed=args.seed)
    t4 = time.perf_counter()
    print(f"baseline (a) common factor {common.tolerances[0] / problem.start[0]:.4f}: cost {common.cost:.4g} "
          f"({common.message}), {t3 - t2:.1f} s; optimum / (a) = {optimum.cost / common.cost:.3f}")
    moved = single.tolerances[problem.names.index(name)]
    print(f"baseline (b) only {name} (total Sobol' {max(indices):.3f}) at {moved:.4g}: cost {single.cost:.4g} "
          f"({single.message}), {t4 - t3:.1f} s; optimum / (b) = "
          f"{optimum.cost / single.cost:.3f}")


if __name__ == "__main__":
    main()
