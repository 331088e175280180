"""The sections of the configuration as frozen dataclasses (lengths m, angles deg, forces N, masses kg)."""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Distribution:
    """A normal parameter: mean `nominal`, standard deviation `tolerance / 3` (paper, Table 1)."""

    nominal: float
    tolerance: float

    @property
    def sigma(self) -> float:
        return self.tolerance / 3.0


@dataclass(frozen=True)
class Mechanism:
    l1: Distribution
    l2: Distribution
    l3: Distribution
    l4: Distribution
    l5: Distribution
    w1: Distribution
    w2: Distribution
    w3: Distribution
    alpha_deg: Distribution
    aero_load: Distribution
    masses: tuple[float, float, float, float, float]
    theta_c_deg: float
    theta_k_deg: float
    gravity: float
    centroid_fraction: float
    rc3: float
    flap_inertia: float

    RANDOM = ("l1", "l2", "l3", "l4", "l5", "w1", "w2", "w3", "alpha_deg", "aero_load")


@dataclass(frozen=True)
class Clearance:
    hinges: tuple[str, ...]
    tolerance: float

    @property
    def sigma(self) -> float:
        return self.tolerance / 3.0


@dataclass(frozen=True)
class BranchSeed:
    crank_deg: float
    th2_deg: float
    th3_deg: float
    th5_deg: float
    s: float


@dataclass(frozen=True)
class Motion:
    kind: str
    stroke_time: float
    retracted_crank_deg: float
    takeoff_deflection_deg: float
    full_deflection_deg: float
    branch_seed: BranchSeed
    assembly_increment_deg: float
    stroke: str


@dataclass(frozen=True)
class TimeGrid:
    steps: int


@dataclass(frozen=True)
class Numerics:
    newton_tol: float
    newton_max_iter: int
    locate_tol: float
    velocity_deadband: float
    pivot_tol: float
    project: bool
    integrator: str


@dataclass(frozen=True)
class Friction:
    """Track friction: mu is the mean; with mu_cov > 0 each sample draws mu ~ N(mu, (mu_cov mu)^2)."""

    mu: float
    mu_cov: float = 0.0

    @property
    def sigma(self) -> float:
        return self.mu_cov * self.mu


@dataclass(frozen=True)
class Wear:
    delta: float


@dataclass(frozen=True)
class LogNormal:
    """A lognormal wear coefficient: `median` (m^2/N) and coefficient of variation `cov` (std / mean)."""

    median: float
    cov: float

    @property
    def sigma_log(self) -> float:
        """Standard deviation of ln K."""
        return math.sqrt(math.log1p(self.cov * self.cov))

    @property
    def mean(self) -> float:
        """E[K] = median exp(sigma_log^2 / 2) = median sqrt(1 + cov^2)."""
        return self.median * math.sqrt(1.0 + self.cov * self.cov)


@dataclass(frozen=True)
class WearLife:
    """Archard wear of the hinges and the track over flights (docs/model.md, "Wear life")."""

    hinge_coefficient: dict[str, LogNormal]   # K_h per hinge (m^2/N); a hinge with median 0 does not wear
    bushing_length: dict[str, float]          # b_h per hinge, m
    track_coefficient: LogNormal              # K_t, m^2/N
    track_contact_area: float                 # A_t, m^2
    strokes_per_flight: dict[str, int]        # per stroke ("extension", "retraction")
    service_goal_flights: int                 # the flights at which the default K give 12 mm mean projected wear
    block_flights: int                        # flights between updates of the wear rates
    rate_steps: int                           # time steps of the full-stroke passes that give the wear rates
    rate_assembly_increment_deg: float        # crank step of those passes' assembly continuation, deg


@dataclass(frozen=True)
class Limits:
    deflection_error_deg: float
    seizure_torque: float
    seizure_window_deg: tuple[float, float]
    confidence: float
    unsimulated: str = "fail"  # a sample that did not simulate: a failure ("fail") or left out of R ("exclude")
