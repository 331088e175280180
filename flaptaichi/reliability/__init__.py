"""Probability estimates: intervals, estimate objects and the estimators behind one seam.

Called, `flaptaichi.reliability(...)` is flaptaichi.api.reliability (made so by flaptaichi/__init__.py)."""
