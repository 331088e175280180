"""The options of `flaptaichi sensitivity` (and `flaptaichi.api.sensitivity`): their defaults, their allowed
ranges, and the --scale what-if of the tolerances."""
from __future__ import annotations

import math

from flaptaichi.model.options import OptionError

DEFAULT_SAMPLES = "1024"  # base samples N of the Saltelli design
DEFAULT_SEED = "0"
MAX_BASE_SAMPLES = 2**22
MIN_BASE_SAMPLES = 16  # the convergence check's smallest prefix, N/8, needs 2 rows
SEQUENCES = ("random", "sobol")
DEFAULT_BOOTSTRAP = "500"
BOOTSTRAP_RESAMPLES = (10, 100_000)
SOBOL_CHUNK = "256"  # base rows per kernel launch (all blocks of those rows)
MAX_SOBOL_CHUNK = 10**6
RELIABILITY_CHUNK = "4096"  # samples per kernel launch of a what-if rerun and of FORM
MAX_RELIABILITY_CHUNK = 10**7
SCALE_RANGE = (1e-3, 1e3)  # --scale factors: a what-if of tolerances a thousand times tighter or wider at most


def parse_scale(text: str, names: tuple[str, ...]) -> dict[str, float]:
    """'l3=0.5,w3=0.8' -> {'l3': 0.5, 'w3': 0.8}: each name a random input, each factor a number > 0."""
    allowed = "must be NAME=FACTOR[,NAME=FACTOR...] with FACTOR > 0"
    scale: dict[str, float] = {}
    for part in text.split(","):
        name, sep, value = part.strip().partition("=")
        try:
            factor = float(value)
        except ValueError:
            factor = math.nan
        if not sep or not math.isfinite(factor) or factor <= 0 or name in scale:
            raise OptionError(f"--scale = {text!r}: {allowed}, each name once")
        if not SCALE_RANGE[0] <= factor <= SCALE_RANGE[1]:
            raise OptionError(f"--scale = {text!r}: {name}={value}: allowed factors {SCALE_RANGE[0]:g} to "
                              f"{SCALE_RANGE[1]:g} (the re-weighted samples say nothing beyond)")
        if name not in names:
            raise OptionError(f"--scale = {text!r}: {name!r} is not a random input; allowed {', '.join(names)}")
        scale[name] = factor
    return scale
