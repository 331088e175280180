"""Random inputs of the Monte Carlo: a pure function of (config, seed, sample range).

Sample i's inputs depend on (seed, i) alone: samples are drawn in fixed blocks of BLOCK rows from a counter-based
Philox generator keyed by the seed, with the block number in the counter. A chunk of any size or offset slices the
blocks it overlaps, so chunking, threads, resume and a cluster never change a number.
"""
from __future__ import annotations

import math

import numpy as np

from .config import Config
from .layout import HINGES, N_PARAMS, P

BLOCK = 1024

#: Sampled inputs, in draw order (physical units: m, deg, N). Clearances are drawn for every hinge.
INPUT_NAMES: tuple[str, ...] = (
    "l1", "l2", "l3", "l4", "l5", "w1", "w2", "w3", "alpha_deg", "aero_load",
    *(f"e{axis}_{h}" for h in HINGES for axis in "xy"),
)
INPUT_UNITS = {**{n: "m" for n in INPUT_NAMES}, "alpha_deg": "deg", "aero_load": "N"}


def _means_sigmas(config: Config) -> tuple[np.ndarray, np.ndarray]:
    mech = config.mechanism
    means, sigmas = [], []
    for name in INPUT_NAMES[:10]:
        dist = getattr(mech, name)
        means.append(dist.nominal - (config.wear.delta if name == "w3" else 0.0))
        sigmas.append(dist.sigma)
    for name in INPUT_NAMES[10:]:
        means.append(0.0)
        sigmas.append(config.clearance.sigma if name[3:] in config.clearance.hinges else 0.0)
    return np.array(means), np.array(sigmas)


def _standard_normals(seed: int, start: int, count: int) -> np.ndarray:
    """(count, n_inputs) standard normals of samples start .. start + count - 1."""
    first, last = start // BLOCK, (start + count - 1) // BLOCK
    blocks = []
    for block in range(first, last + 1):
        gen = np.random.Generator(np.random.Philox(key=seed, counter=[0, 0, 0, block]))
        blocks.append(gen.standard_normal((BLOCK, len(INPUT_NAMES))))
    z = np.concatenate(blocks)
    offset = start - first * BLOCK
    return z[offset:offset + count]


def sample_inputs(config: Config, seed: int, start: int, count: int) -> dict[str, np.ndarray]:
    """Inputs of samples start .. start + count - 1: name -> (count,) array (m, deg, N)."""
    if seed < 0 or start < 0 or count < 1:
        raise ValueError(f"sample range: seed={seed}, start={start}, count={count}: need seed, start >= 0, count >= 1")
    means, sigmas = _means_sigmas(config)
    values = means + sigmas * _standard_normals(seed, start, count)
    return {name: values[:, j].copy() for j, name in enumerate(INPUT_NAMES)}


def nominal_inputs(config: Config) -> dict[str, np.ndarray]:
    """The nominal mechanism (no scatter, wear applied) as a one-sample input set."""
    means, _ = _means_sigmas(config)
    return {name: np.array([means[j]]) for j, name in enumerate(INPUT_NAMES)}


def parameter_table(config: Config, inputs: dict[str, np.ndarray]) -> np.ndarray:
    """Kernel parameter table (count, N_PARAMS) (layout.PARAM_NAMES, SI units, rad) from sampled inputs."""
    count = len(inputs["l1"])
    mech = config.mechanism
    table = np.empty((count, N_PARAMS))
    for name in INPUT_NAMES:
        if name not in ("alpha_deg", "aero_load"):
            table[:, P[name]] = inputs[name]
    table[:, P["alpha"]] = np.radians(inputs["alpha_deg"])
    table[:, P["F"]] = inputs["aero_load"]
    for j, mass in enumerate(mech.masses, start=1):
        table[:, P[f"m{j}"]] = mass
    for j in (1, 2, 5):
        length = inputs[f"l{j}"]
        table[:, P[f"rc{j}"]] = mech.centroid_fraction * length
        table[:, P[f"I{j}"]] = mech.masses[j - 1] * length**2 / 12.0
    table[:, P["rc3"]] = mech.rc3
    table[:, P["I3"]] = mech.flap_inertia
    table[:, P["theta_c"]] = math.radians(mech.theta_c_deg)
    table[:, P["theta_k"]] = math.radians(mech.theta_k_deg)
    table[:, P["g"]] = mech.gravity
    table[:, P["mu"]] = config.friction.mu
    return table
