"""Sensitivity analysis: Sobol' indices, score-function reliability sensitivities and the what-if.

Called, `flaptaichi.sensitivity(...)` is flaptaichi.api.sensitivity (flaptaichi.api_alias)."""
from flaptaichi.api_alias import make_callable

make_callable(__name__)
