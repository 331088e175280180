"""How much the seizure torque T loses when the window maximum is taken over the time grid only.

flaptaichi evaluates M at the exact window edges; a grid-only maximum (docs/model.md's prototype) lands inside
the window, where M is lower. Prints both means for a few step sizes on the same samples.

    python bench/seizure_window.py [--samples 300] [--mu 0.18] [--wear 0.012]
"""
from __future__ import annotations

import argparse

import numpy as np

from flaptaichi.model import sampling
from flaptaichi.model.config import load_config
from flaptaichi.model.layout import C, O
from flaptaichi.run import engine


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=300)
    ap.add_argument("--mu", type=float, default=0.18)
    ap.add_argument("--wear", type=float, default=0.012)
    ap.add_argument("--steps", default="100,800,8000")
    args = ap.parse_args()
    config = load_config().with_values(mu=args.mu, wear=args.wear)
    lo, hi = config.limits.seizure_window_deg
    inputs = sampling.sample_inputs(config, 0, 0, args.samples)
    engine.init_taichi()
    print(f"mu = {args.mu}, wear = {args.wear} m, {args.samples} samples")
    print(f"{'step (ms)':>10s} {'exact T mean':>13s} {'std':>7s} {'grid-max T mean':>16s} {'std':>7s} {'bias':>8s}")
    for steps in (int(s) for s in args.steps.split(",")):
        run = engine.simulate(config, inputs, steps=steps)
        delta = run.channels[:, :, C["deflection_deg"]]
        torque = run.channels[:, :, C["drive_torque"]]
        grid = np.where((delta >= lo) & (delta <= hi), torque, -np.inf).max(axis=1)
        exact = run.outputs[:, O["seizure_torque"]]
        print(f"{config.motion.stroke_time / steps * 1e3:10.2f} {exact.mean():13.4f} {exact.std():7.4f} "
              f"{grid.mean():16.4f} {grid.std():7.4f} {np.mean(exact - grid):8.4f}")


if __name__ == "__main__":
    main()
