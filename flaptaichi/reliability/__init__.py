"""Probability estimates: intervals, estimate objects and the estimators behind one seam.

Called, `flaptaichi.reliability(...)` is flaptaichi.api.reliability (flaptaichi.api_alias)."""
from flaptaichi.api_alias import make_callable

make_callable(__name__)
