"""Random inputs of the Monte Carlo: a pure function of (config, seed, sample range).

Sample i's inputs depend on (seed, i) alone: samples are drawn in fixed blocks of BLOCK rows from a counter-based
Philox generator keyed by the seed, with the block number in the counter. A chunk of any size or offset slices the
blocks it overlaps, so chunking, threads, resume and a cluster never change a number.

A random friction coefficient (`friction.mu_cov` > 0) is one more input, "mu", drawn from a second Philox stream
(key (seed, 1)), so turning it on leaves every other input's draws unchanged.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from flaptaichi.model.config import Config
from flaptaichi.model.layout import HINGES, N_PARAMS, P

BLOCK = 1024
PARALLEL_BLOCKS = min(os.cpu_count() or 1, 8)  # threads drawing sampling blocks (numbers do not depend on it)
_POOL: dict[int, ThreadPoolExecutor] = {}

#: Sampled inputs, in draw order (physical units: m, deg, N). Clearances are drawn for every hinge.
INPUT_NAMES: tuple[str, ...] = (
    "l1", "l2", "l3", "l4", "l5", "w1", "w2", "w3", "alpha_deg", "aero_load",
    *(f"e{axis}_{h}" for h in HINGES for axis in "xy"),
)
INPUT_UNITS = {**{n: "m" for n in INPUT_NAMES}, "alpha_deg": "deg", "aero_load": "N", "mu": "1"}
#: The input added when friction.mu_cov > 0 (drawn from stream 1 of the seed).
MU_INPUT = "mu"
_MU_STREAM = 1 << 64  # Philox key (seed, 1): the second 64-bit word of the key selects the stream


def input_names(config: Config) -> tuple[str, ...]:
    """The sampled inputs of this configuration: INPUT_NAMES, then "mu" when friction.mu_cov > 0."""
    return INPUT_NAMES + ((MU_INPUT,) if config.friction.mu_cov > 0.0 else ())
POSITIVE_INPUTS = ("l1", "l2", "l3", "l4", "l5")  # link lengths: a sample with one <= 0 is not a mechanism
NON_NEGATIVE_INPUTS = (MU_INPUT,)                  # a friction coefficient below 0 is not friction


def physical(inputs: dict[str, np.ndarray]) -> np.ndarray:
    """Per sample: True if every input is finite, every link length positive and μ (when sampled) not negative
    (a huge tolerance can sample a negative length, which the kernel would simulate as if it were a mechanism)."""
    ok = np.ones(len(inputs[INPUT_NAMES[0]]), dtype=bool)
    for name, values in inputs.items():
        values = np.asarray(values, dtype=float)
        ok &= np.isfinite(values)
        if name in POSITIVE_INPUTS:
            ok &= values > 0.0
        elif name in NON_NEGATIVE_INPUTS:
            ok &= values >= 0.0
    return ok


def _means_sigmas(config: Config, sigma_scale: Mapping[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    mech = config.mechanism
    means, sigmas = [], []
    for name in INPUT_NAMES[:10]:
        dist = getattr(mech, name)
        means.append(dist.nominal - (config.wear.delta if name == "w3" else 0.0))
        sigmas.append(dist.sigma)
    for name in INPUT_NAMES[10:]:
        means.append(0.0)
        sigmas.append(config.clearance.sigma if name[3:] in config.clearance.hinges else 0.0)
    if MU_INPUT in input_names(config):
        means.append(config.friction.mu)
        sigmas.append(config.friction.sigma)
    return np.array(means), np.array(sigmas) * _scale_factors(input_names(config), sigma_scale)


def _scale_factors(names: tuple[str, ...], sigma_scale: Mapping[str, float] | None) -> np.ndarray:
    """Per-input factors on sigma (1 where not named): the what-if of a tightened or widened tolerance."""
    factors = np.ones(len(names))
    for name, factor in (sigma_scale or {}).items():
        if name not in names:
            raise ValueError(f"sigma scale of {name!r}: not an input; allowed {', '.join(names)}")
        if not (math.isfinite(factor) and factor > 0.0):
            raise ValueError(f"sigma scale of {name!r} = {factor!r}: must be a finite number > 0")
        factors[names.index(name)] = factor
    return factors


@dataclass(frozen=True)
class InputSpace:
    """The map between standard-normal space u and the physical inputs x = mean + sigma u (all inputs independent
    normals). Only inputs with sigma > 0 are random; the others are constants at their mean.

    `names` are the random inputs (the dimensions of u), in `INPUT_NAMES` order; `means`/`sigmas` are theirs (m,
    deg, N). Used by the rare-event estimators and the sensitivity analysis.
    """

    config: Config
    names: tuple[str, ...]
    means: np.ndarray
    sigmas: np.ndarray
    all_means: np.ndarray

    @property
    def dimension(self) -> int:
        return len(self.names)

    def to_inputs(self, u: np.ndarray) -> dict[str, np.ndarray]:
        """Physical inputs (name -> (n,) array, INPUT_NAMES) of the points u (n, dimension)."""
        u = np.atleast_2d(np.asarray(u, dtype=float))
        if u.shape[1] != self.dimension:
            raise ValueError(f"u: {u.shape[1]} columns, expected {self.dimension} (the random inputs)")
        values = np.repeat(self.all_means[None, :], u.shape[0], axis=0)
        names = input_names(self.config)
        index = [names.index(name) for name in self.names]
        values[:, index] = self.means + self.sigmas * u
        return {name: values[:, j].copy() for j, name in enumerate(names)}

    def to_u(self, inputs: dict[str, np.ndarray]) -> np.ndarray:
        """Standard-normal coordinates (n, dimension) of physical inputs."""
        return np.stack([(np.asarray(inputs[name], dtype=float) - m) / s
                         for name, m, s in zip(self.names, self.means, self.sigmas, strict=True)], axis=1)

    def standard_normals(self, seed: int, start: int, count: int) -> np.ndarray:
        """u of Monte Carlo samples start .. start + count - 1 (the same draws as `sample_inputs`)."""
        names = input_names(self.config)
        index = [names.index(name) for name in self.names]
        return _standard_normals(seed, start, count, len(names) - len(INPUT_NAMES))[:, index]


def input_space(config: Config, sigma_scale: Mapping[str, float] | None = None) -> InputSpace:
    """The u <-> x map of this configuration (wear shifts the mean of w3); `sigma_scale` (input name -> factor
    > 0) multiplies the sigma of the named inputs."""
    means, sigmas = _means_sigmas(config, sigma_scale)
    random = sigmas > 0.0
    names = tuple(name for name, r in zip(input_names(config), random, strict=True) if r)
    return InputSpace(config, names, means[random], sigmas[random], means)


def _fill_block(key: int, block: int, out: np.ndarray) -> None:
    """Standard normals of sampling block `block` of Philox key `key` into out (BLOCK, width), C-contiguous."""
    np.random.Generator(np.random.Philox(key=key, counter=[0, 0, 0, block])).standard_normal(out=out)


def _stream(key: int, width: int, start: int, count: int) -> np.ndarray:
    """(count, width) standard normals of samples start .. start + count - 1 from the Philox key `key`. The blocks
    are independent generators, filled on PARALLEL_BLOCKS threads (NumPy releases the GIL): the same numbers."""
    first, last = start // BLOCK, (start + count - 1) // BLOCK
    z = np.empty(((last - first + 1) * BLOCK, width))
    slabs = [(key, block, z[j * BLOCK:(j + 1) * BLOCK]) for j, block in enumerate(range(first, last + 1))]
    if len(slabs) < 2 * PARALLEL_BLOCKS:
        for slab in slabs:
            _fill_block(*slab)
    else:
        list(_block_pool().map(lambda slab: _fill_block(*slab), slabs))
    offset = start - first * BLOCK
    return z[offset:offset + count]


def _block_pool() -> ThreadPoolExecutor:
    """This process's pool (keyed by pid: a forked child does not inherit its parent's threads)."""
    pid = os.getpid()
    if pid not in _POOL:
        _POOL[pid] = ThreadPoolExecutor(PARALLEL_BLOCKS, thread_name_prefix="flaptaichi-sampling")
    return _POOL[pid]


def _standard_normals(seed: int, start: int, count: int, extra: int = 0) -> np.ndarray:
    """(count, n_inputs + extra) standard normals: INPUT_NAMES' from stream 0, `extra` more from stream 1."""
    z = _stream(seed, len(INPUT_NAMES), start, count)
    return np.concatenate([z, _stream(seed | _MU_STREAM, extra, start, count)], axis=1) if extra else z


def sample_inputs(config: Config, seed: int, start: int, count: int,
                  sigma_scale: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
    """Inputs of samples start .. start + count - 1: name -> (count,) array (m, deg, N; input_names order).
    `sigma_scale` (input name -> factor) scales the named inputs' sigma on the same standard normals (common
    random numbers)."""
    if seed < 0 or start < 0 or count < 1:
        raise ValueError(f"sample range: seed={seed}, start={start}, count={count}: need seed, start >= 0, count >= 1")
    means, sigmas = _means_sigmas(config, sigma_scale)
    names = input_names(config)
    values = means + sigmas * _standard_normals(seed, start, count, len(names) - len(INPUT_NAMES))
    return {name: values[:, j].copy() for j, name in enumerate(names)}


def nominal_inputs(config: Config) -> dict[str, np.ndarray]:
    """The nominal mechanism (no scatter, wear applied) as a one-sample input set."""
    means, _ = _means_sigmas(config)
    return {name: np.array([means[j]]) for j, name in enumerate(input_names(config))}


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
    table[:, P["mu"]] = inputs[MU_INPUT] if MU_INPUT in inputs else config.friction.mu
    return table
