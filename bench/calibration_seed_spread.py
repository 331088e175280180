"""The flap's calibration: the spread of the fitted keys over model seeds (targets fixed) against the model's part
of the claimed standard error.

tests/test_calibration.py's synthetic fit (8 targets of 8000 trials at 4 wears and 4 mus, 4000 model samples,
40 steps) refitted with model seeds 100, 101, ...; the targets stay those of seed 7. The fit's standard error
has a model part (`FitResult.model_standard_errors`: the sandwich's term from the model's sampling covariance
across targets, which common random numbers make correlated); its root mean square over the fits is compared
with the spread of the fitted values. This is the flap's check of the model part alone (R fits, about 5 s each
on one core):

    nice python bench/calibration_seed_spread.py --fits 24
"""
from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fits", type=int, default=24, help="fits with model seeds 100 .. 100 + FITS - 1")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(ROOT / "tests"))
    import test_calibration as setup

    from flaptaichi.calibration.fit import calibrate
    from flaptaichi.calibration.parameters import apply, parse_vary
    from flaptaichi.calibration.predict import predict
    from flaptaichi.calibration.targets import read_targets
    from flaptaichi.model.config import load_config
    from flaptaichi.run import engine

    engine.init_taichi("cpu", 1)
    t0 = time.perf_counter()
    small = load_config().with_values(steps=40)
    truth, m, n = apply(small, setup.TRUTH), setup.TARGET_SAMPLES, setup.FIT_SAMPLES
    path = Path(tempfile.mkdtemp()) / "synthetic.csv"
    rows = [(ls, w, mu, t, "reliability", 0.5, m) for ls, w, mu, t in setup.CONDITIONS]
    model = predict(truth, read_targets(setup._write(path, rows)), m, setup.TARGET_SEED, truth.time.steps,
                    bandwidth=0.0)
    points = read_targets(setup._write(path, [(*row[:5], repr(v.crude.reliability), m)
                                              for row, v in zip(rows, model.points, strict=True)]))
    start = apply(small, setup.START)
    params = [parse_vary(f"{key}={setup.BOUNDS[key]}", start) for key in setup.TRUTH]
    fits = [calibrate(start, points, params, n, 100 + s, start.time.steps) for s in range(args.fits)]
    values = np.array([f.values for f in fits])
    claimed = np.sqrt(np.mean(np.array([f.standard_errors for f in fits]) ** 2, axis=0))
    model_part = np.sqrt(np.mean(np.array([f.model_standard_errors for f in fits]) ** 2, axis=0))
    spread = values.std(axis=0, ddof=1)
    shutil.rmtree(path.parent)
    for j, p in enumerate(params):
        print(f"{p.key}: spread over {args.fits} model seeds {spread[j]:.4g}, claimed model part {model_part[j]:.4g}"
              f" (rms s.e. {claimed[j]:.4g}), ratio {model_part[j] / spread[j]:.2f} ± "
              f"{model_part[j] / spread[j] / math.sqrt(2 * (args.fits - 1)):.2f}")
    print(f"(nice python bench/calibration_seed_spread.py --fits {args.fits}: {time.perf_counter() - t0:.0f} s wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
