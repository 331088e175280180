"""The report's rare-event tables and labels: real input names, the conditions of every row, unconverged runs."""
from __future__ import annotations

import numpy as np

from flaptaichi.reliability.result import ProbabilityResult
from flaptaichi.report.figures_rare import design_point_table
from flaptaichi.storage import reliability_file

NAMES = ["l1", "l2", "w3"]


def _is_result() -> ProbabilityResult:
    """An importance-sampling result with one FORM design point, as the estimator returns it (names as a list)."""
    return ProbabilityResult("deflection_accuracy", "importance sampling", 2e-4, 1.5e-4, 2.6e-4, 0.08, 1355,
                             diagnostics={"form_beta": np.array([3.5]), "form_component_pf": np.array([2.3e-4]),
                                          "form_importance_factors": np.array([[0.555, 0.126, 0.319]]),
                                          "form_input_names": NAMES, "form_evaluations": 355})


def test_design_point_table_names_the_inputs_of_a_file_read_back(tmp_path):
    """The stored JSON list of names comes back as names, not as the characters of its text."""
    path = reliability_file.write_result(tmp_path / "is.h5", _is_result(), {"seed": 1})
    table = design_point_table(reliability_file.read_result(path))
    assert "l1 0.555, w3 0.319, l2 0.126" in table, table


def test_reliability_file_opens_in_xarray_with_named_dimensions(tmp_path):
    """No phony_dims warning; the design points' axes are `design_point` and `input`, and `input` holds the
    names (so .sel(input=...) works); reading the file back gives the diagnostics as written."""
    import warnings

    import xarray as xr

    result = _is_result()
    path = reliability_file.write_result(tmp_path / "is.h5", result, {"seed": 1})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tree = xr.open_datatree(path, engine="h5netcdf")
    factors = tree["reliability/deflection_accuracy/diagnostics"]["form_importance_factors"]
    assert factors.dims == ("design_point", "input") and list(factors["input"].values) == NAMES
    assert float(factors.sel(input="w3")[0]) == 0.319
    back = reliability_file.read_result(path).diagnostics
    assert set(back) == set(result.diagnostics)


def test_a_series_system_result_names_both_limit_states_with_their_thresholds():
    """The conditions of a series-system result (reliability or sensitivity --limit both) state what fails:
    either limit state, each at its threshold, as the single limit states' conditions do."""
    from flaptaichi.model.config import load_config
    from flaptaichi.model.limit_states import LIMIT_STATES
    from flaptaichi.report.conditions import conditions

    config = load_config().with_values(mu=0.16)
    attrs = {"config_toml": config.toml_text, "limit": "series", "seed": 3}
    text = conditions(attrs)["limit state"]
    assert text.startswith("series system of ")
    for state in LIMIT_STATES.values():
        assert state.title(config.limits) in text
        assert conditions({**attrs, "limit": state.name})["limit state"] == state.title(config.limits)
