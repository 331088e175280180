"""Command-line value parsing: ranges, lists and their one-line errors."""
from __future__ import annotations

import pytest

from flaptaichi.model.constraints import Range
from flaptaichi.model.options import OptionError, value_range


@pytest.mark.parametrize("text, values", [
    ("0:0.020:0.004", [0.0, 0.004, 0.008, 0.012, 0.016, 0.02]),
    ("0.14:0.26:0.02", [0.14, 0.16, 0.18, 0.2, 0.22, 0.24, 0.26]),
    ("0.1,0.2", [0.1, 0.2]),
    ("0.3", [0.3]),
])
def test_value_ranges_accepted(text, values):
    assert value_range("--values", text, Range(0.0, 1.0)) == pytest.approx(values)


@pytest.mark.parametrize("text, needle", [
    ("0:0.02", "START:STOP:STEP"), ("1:0:0.1", "START:STOP:STEP"), ("0:1:0", "START:STOP:STEP"),
    ("a,b", "START:STOP:STEP"), ("", "START:STOP:STEP"), ("0,2", "in [0.0, 1.0]"), ("0.1,0.1", "once"),
    ("0:1:0.0001", "START:STOP:STEP"),
])
def test_value_ranges_rejected(text, needle):
    with pytest.raises(OptionError, match="--values") as error:
        value_range("--values", text, Range(0.0, 1.0))
    assert needle in str(error.value) and "\n" not in str(error.value)
