"""Sensitivity analysis: Sobol' indices, score-function reliability sensitivities and the what-if.

Called, `flaptaichi.sensitivity(...)` is flaptaichi.api.sensitivity (made so by flaptaichi/__init__.py)."""
