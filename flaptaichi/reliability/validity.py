"""When a FORM or SORM number cannot be trusted: the checks behind their warnings.

FORM and SORM are approximations with no sampling error and no estimate of their own error. Their number is
flagged (stderr, and `diagnostics["warnings"]` in the file) when:

- beta > BETA_LIMIT: the failure set lies far outside where the model was checked (at 8 standard deviations
  Pf < 1e-15; the linearisation's error there is unknown and the number is not physically meaningful);
- FORM and SORM differ by more than FORM_SORM_FACTOR: the failure surface is curved enough that the first
  order is wrong, and the second order (asymptotic in beta) is not checked either;
- a search restarted on the other side of the origin (from -alpha, RESTART_DISTANCE out) reaches the
  limit-state surface in another direction nearer than beta: a second design point with a larger contribution
  (the first search found a local solution); one restart per component, so a region it misses stays unseen;
- the search stopped on its iteration limit (then there is no number at all: `form.failed_design`).

Every warning ends with the sampling command that checks the number (`suggestion`).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.stats import norm

from flaptaichi.reliability.form import DesignPoint, design_point

BETA_LIMIT = 8.0
FORM_SORM_FACTOR = 2.0
SAME_DIRECTION = 0.99     # alpha . alpha' above this: the restart found the same design point
RESTART_DISTANCE = 1.0    # the restart's start: -alpha at this distance from the origin (standard deviations)


def beta_warnings(betas: np.ndarray) -> list[str]:
    """A warning per component whose beta exceeds BETA_LIMIT."""
    return [f"component {k + 1}: beta = {b:.1f} > {BETA_LIMIT:g}: the failure set is far outside where the "
            "approximation (and the model) was checked; the number is not meaningful"
            for k, b in enumerate(betas) if b > BETA_LIMIT]


def form_sorm_warning(pf_form: float, pf_sorm: float) -> list[str]:
    """A warning when FORM and SORM differ by more than FORM_SORM_FACTOR (or SORM is not finite)."""
    if not np.isfinite(pf_sorm) or pf_sorm <= 0.0 or pf_form <= 0.0:
        return [f"SORM is not finite here (FORM {pf_form:.4g}): the curvature check failed"]
    ratio = max(pf_form / pf_sorm, pf_sorm / pf_form)
    if ratio > FORM_SORM_FACTOR:
        return [f"FORM ({pf_form:.4g}) and SORM ({pf_sorm:.4g}) differ by a factor {ratio:.2g} > "
                f"{FORM_SORM_FACTOR:g}: the failure surface is strongly curved"]
    return []


def restart(component: Callable[[np.ndarray], np.ndarray], alpha: np.ndarray, index: int) -> DesignPoint:
    """The design-point search restarted from -alpha (RESTART_DISTANCE out, the other side of the origin)."""
    return design_point(component, alpha.size, index, start=-RESTART_DISTANCE * np.asarray(alpha))


def second_point_warning(index: int, beta: float, alpha: np.ndarray, other: DesignPoint) -> list[str]:
    """A warning when `other` (a restart) reached the limit-state surface in another direction nearer the origin
    than beta: that failure region contributes more than the design point used."""
    distance = float(np.linalg.norm(other.u))
    if not other.converged or distance == 0.0 or distance >= beta:
        return []
    if float(np.asarray(alpha) @ other.u) / distance > SAME_DIRECTION:
        return []
    return [f"component {index + 1}: a second design point at distance {distance:.3f} (Phi = "
            f"{float(norm.sf(distance)):.4g}) contributes more than the one used (beta = {beta:.3f}): the failure "
            "set has several regions"]


def suggestion(command: str) -> str:
    """The sampling command that checks an approximation."""
    return f"check it by sampling: {command}"
