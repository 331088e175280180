"""Tests for flaptaichi.config: TOML -> validated, frozen dataclasses.

Every validation error must raise `ConfigError` whose message is a single line naming the key, the bad value and
what is allowed. User files are layers over the shipped `configs/flap_mechanism.toml`.
"""
from __future__ import annotations

import copy
import dataclasses
import math
import re

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

from flaptaichi.model.config import Config, ConfigError, load_config, parse_config
from flaptaichi.model.config_toml import default_config_path
from flaptaichi.model.layout import HINGES


# --------------------------------------------------------------------------------------------- helpers
@pytest.fixture(scope="module")
def shipped_raw() -> dict:
    """The shipped TOML as a plain mapping (callers deep-copy before editing)."""
    return tomllib.loads(default_config_path().read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def default() -> Config:
    return load_config()


def assert_message(exc: pytest.ExceptionInfo, *parts: str) -> str:
    """The message is one non-empty line that contains every part (literally)."""
    message = str(exc.value)
    assert message, "ConfigError with an empty message"
    assert "\n" not in message and "\r" not in message, f"message is not one line: {message!r}"
    for part in parts:
        assert part in message, f"{part!r} not in {message!r}"
    return message


def load_layer(tmp_path, text: str) -> Config:
    path = tmp_path / "user.toml"
    path.write_text(text, encoding="utf-8")
    return load_config(path)


def check_layer_error(tmp_path, text: str, key: str, value: str, allowed: str) -> str:
    with pytest.raises(ConfigError) as exc:
        load_layer(tmp_path, text)
    message = assert_message(exc, key, value, allowed)
    # the key is named as a key (followed by " = value"), not only as part of some other word
    assert re.search(rf"(^|\s){re.escape(key)} = ", message), message
    return message


def check_raw_error(raw: dict, key: str, value: str, allowed: str) -> str:
    with pytest.raises(ConfigError) as exc:
        parse_config(raw)
    message = assert_message(exc, key, value, allowed)
    assert re.search(rf"(^|\s){re.escape(key)} = ", message), message
    return message


# ------------------------------------------------------------------------------------- positive cases
def test_defaults_are_the_papers_values(default):
    m = default.mechanism
    assert m.l1.nominal == pytest.approx(0.447)
    assert m.l1.tolerance == pytest.approx(0.004)
    assert m.l1.sigma == pytest.approx(0.004 / 3.0)
    for name in m.RANDOM:
        d = getattr(m, name)
        assert d.sigma == pytest.approx(d.tolerance / 3.0)
    assert m.l2.nominal == pytest.approx(1.070)
    assert m.w3.nominal == pytest.approx(0.648)
    assert m.alpha_deg.nominal == pytest.approx(15.0)
    assert m.masses == (2.0, 4.0, 10.0, 10.0, 4.0)
    assert isinstance(m.masses, tuple)
    assert default.limits.seizure_window_deg == (8.0, 12.0)
    assert default.limits.seizure_torque == pytest.approx(9.0)
    assert default.limits.deflection_error_deg == pytest.approx(1.5)
    assert default.limits.confidence == pytest.approx(0.95)
    assert default.friction.mu == pytest.approx(0.05)
    assert default.wear.delta == 0.0
    assert default.time.steps == 100 and isinstance(default.time.steps, int)
    assert default.numerics.project is True
    assert default.motion.kind == "cycloidal"
    assert default.clearance.hinges == HINGES
    assert default.clearance.sigma == pytest.approx(0.001 / 3.0)
    assert default.toml_text == default_config_path().read_text(encoding="utf-8")


def test_user_layer_of_two_lines_changes_only_those_values(tmp_path, default):
    user_text = "[friction]\nmu = 0.2\n[wear]\ndelta = 0.012\n"
    cfg = load_layer(tmp_path, user_text)
    assert cfg.friction.mu == pytest.approx(0.2)
    assert cfg.wear.delta == pytest.approx(0.012)
    # everything else is the shipped value
    assert dataclasses.replace(cfg, friction=default.friction, wear=default.wear) == default
    for field in dataclasses.fields(Config):
        if field.name not in ("friction", "wear", "toml_text"):
            assert getattr(cfg, field.name) == getattr(default, field.name), field.name
    # the recorded TOML is the effective configuration, and loads back to it
    assert parse_config(tomllib.loads(cfg.toml_text)) == cfg
    assert "mu = 0.2" in cfg.toml_text


def test_with_values_records_the_effective_configuration(default):
    cfg = default.with_values(mu=0.3, wear=0.004)
    assert parse_config(tomllib.loads(cfg.toml_text)) == cfg
    assert "mu = 0.3" in cfg.toml_text and "delta = 0.004" in cfg.toml_text


def test_user_layer_merges_inside_an_inline_table(tmp_path, default):
    cfg = load_layer(tmp_path, "[mechanism.l1]\ntolerance = 0.006\n")
    assert cfg.mechanism.l1.tolerance == pytest.approx(0.006)
    assert cfg.mechanism.l1.nominal == default.mechanism.l1.nominal
    assert cfg.mechanism.l2 == default.mechanism.l2


def test_integer_accepted_where_number_expected(tmp_path):
    cfg = load_layer(tmp_path, "[motion]\nstroke_time = 3\n")
    assert cfg.motion.stroke_time == 3.0 and isinstance(cfg.motion.stroke_time, float)


def test_with_values_replaces_and_validates(default):
    cfg = default.with_values(mu=0.3, wear=0.01, steps=50)
    assert cfg.friction.mu == pytest.approx(0.3)
    assert cfg.wear.delta == pytest.approx(0.01)
    assert cfg.time.steps == 50
    assert cfg.mechanism == default.mechanism and cfg.limits == default.limits
    assert default.friction.mu == pytest.approx(0.05)  # original untouched
    assert default.with_values() == default
    only_mu = default.with_values(mu=0.1)
    assert only_mu.wear == default.wear and only_mu.time == default.time


@pytest.mark.parametrize(
    "kwargs, key, value, allowed",
    [
        ({"mu": 2.0}, "friction.mu", "2.0", "[0.0, 1.0)"),
        ({"mu": -0.1}, "friction.mu", "-0.1", "[0.0, 1.0)"),
        ({"mu": math.nan}, "friction.mu", "nan", "finite"),
        ({"wear": -0.001}, "wear.delta", "-0.001", "[0.0, 0.1]"),
        ({"wear": math.inf}, "wear.delta", "inf", "finite"),
        ({"steps": 0}, "time.steps", "0", "[4, 1000000]"),
        ({"steps": 200.0}, "time.steps", "200.0", "integer"),
        ({"steps": True}, "time.steps", "True", "integer"),
    ],
)
def test_with_values_rejects_like_the_file(default, kwargs, key, value, allowed):
    with pytest.raises(ConfigError) as exc:
        default.with_values(**kwargs)
    assert_message(exc, key, value, allowed)


def test_config_is_frozen(default):
    with pytest.raises(dataclasses.FrozenInstanceError):
        default.friction = None  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        default.friction.mu = 0.3  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        default.mechanism.l1.nominal = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        default.time.steps = 10  # type: ignore[misc]


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)


# ---------------------------------------------------------------------------------------- unknown keys
def test_unknown_key_in_a_section(tmp_path):
    msg = check_layer_error(tmp_path, "[friction]\nmux = 0.2\n", "friction.mux", "0.2", "unknown key")
    assert "allowed: mu" in msg


def test_unknown_key_in_a_nested_table(tmp_path):
    check_layer_error(tmp_path, "[mechanism.l1]\nmean = 0.5\n", "mechanism.l1.mean", "0.5", "unknown key")


def test_unknown_top_level_section_in_user_file(tmp_path):
    msg = check_layer_error(tmp_path, "[frixion]\nmu = 0.2\n", "frixion", "{'mu': 0.2}", "unknown section")
    for section in ("mechanism", "friction", "wear", "limits"):
        assert section in msg


def test_unknown_top_level_key_in_mapping(shipped_raw):
    raw = copy.deepcopy(shipped_raw)
    raw["extra"] = 1
    check_raw_error(raw, "extra", "1", "unknown key")


# ---------------------------------------------------------------------------------------- missing keys
@pytest.mark.parametrize(
    "path, key",
    [
        (("mechanism", "l1", "tolerance"), "mechanism.l1.tolerance"),
        (("mechanism", "masses"), "mechanism.masses"),
        (("motion", "branch_seed", "s"), "motion.branch_seed.s"),
        (("friction", "mu"), "friction.mu"),
        (("wear",), "wear"),
    ],
)
def test_missing_key(shipped_raw, path, key):
    raw = copy.deepcopy(shipped_raw)
    table = raw
    for part in path[:-1]:
        table = table[part]
    del table[path[-1]]
    with pytest.raises(ConfigError) as exc:
        parse_config(raw)
    assert_message(exc, key, "missing", "required")


def test_shipped_mapping_parses(shipped_raw, default):
    assert parse_config(copy.deepcopy(shipped_raw)) == default


# ------------------------------------------------------------------------------------------ wrong type
@pytest.mark.parametrize(
    "text, key, value, allowed",
    [
        ('[mechanism.l1]\nnominal = "0.447"\n', "mechanism.l1.nominal", "'0.447'", "must be a number"),
        ('[friction]\nmu = "low"\n', "friction.mu", "'low'", "must be a number"),
        ("[friction]\nmu = true\n", "friction.mu", "True", "must be a number"),
        ("[time]\nsteps = 200.0\n", "time.steps", "200.0", "must be an integer"),
        ('[time]\nsteps = "200"\n', "time.steps", "'200'", "must be an integer"),
        ("[numerics]\nproject = 1\n", "numerics.project", "1", "true or false"),
        ('[numerics]\nproject = "yes"\n', "numerics.project", "'yes'", "true or false"),
        ("[motion]\nkind = 1\n", "motion.kind", "1", "must be a string"),
        ("[mechanism]\nmasses = 2.0\n", "mechanism.masses", "2.0", "must be a list"),
        ('[mechanism]\nmasses = [2.0, 4.0, "x", 10.0, 4.0]\n', "mechanism.masses[2]", "'x'", "must be a number"),
        ("[mechanism]\nl1 = 0.447\n", "mechanism.l1", "0.447", "must be a table"),
    ],
)
def test_wrong_type(tmp_path, text, key, value, allowed):
    check_layer_error(tmp_path, text, key, value, allowed)


def test_multiline_string_value_still_gives_one_line(tmp_path):
    text = '[motion]\nkind = """cyclo\nidal"""\n'
    check_layer_error(tmp_path, text, "motion.kind", "'cyclo\\nidal'", "'cycloidal'")


# ---------------------------------------------------------------------------------------- non-finite
@pytest.mark.parametrize(
    "text, key, value",
    [
        ("[mechanism.l1]\nnominal = nan\n", "mechanism.l1.nominal", "nan"),
        ("[mechanism.l1]\ntolerance = inf\n", "mechanism.l1.tolerance", "inf"),
        ("[mechanism.aero_load]\nnominal = -inf\n", "mechanism.aero_load.nominal", "-inf"),
        ("[limits]\nseizure_torque = nan\n", "limits.seizure_torque", "nan"),
        ("[motion.branch_seed]\ns = inf\n", "motion.branch_seed.s", "inf"),
        ("[mechanism]\nmasses = [2.0, 4.0, 10.0, 10.0, nan]\n", "mechanism.masses[4]", "nan"),
        ("[friction]\nmu = nan\n", "friction.mu", "nan"),
    ],
)
def test_non_finite_number(tmp_path, text, key, value):
    check_layer_error(tmp_path, text, key, value, "finite")


def test_nan_for_integer_key(tmp_path):
    check_layer_error(tmp_path, "[time]\nsteps = nan\n", "time.steps", "nan", "integer")


# ------------------------------------------------------------------------------------- non-positive
@pytest.mark.parametrize(
    "text, key, value, allowed",
    [
        ("[mechanism.l1]\nnominal = 0.0\n", "mechanism.l1.nominal", "0.0", "> 0"),
        ("[mechanism.l4]\nnominal = -1.0\n", "mechanism.l4.nominal", "-1.0", "> 0"),
        ("[mechanism.w2]\nnominal = 0\n", "mechanism.w2.nominal", "0.0", "> 0"),
        ("[mechanism]\nmasses = [2.0, 4.0, 0.0, 10.0, 4.0]\n", "mechanism.masses[2]", "0.0", "> 0"),
        ("[mechanism]\nmasses = [-2.0, 4.0, 10.0, 10.0, 4.0]\n", "mechanism.masses[0]", "-2.0", "> 0"),
        ("[mechanism]\nflap_inertia = 0.0\n", "mechanism.flap_inertia", "0.0", "> 0"),
        ("[motion]\nstroke_time = 0.0\n", "motion.stroke_time", "0.0", "> 0"),
        ("[motion]\nstroke_time = -2.0\n", "motion.stroke_time", "-2.0", "> 0"),
        ("[time]\nsteps = 0\n", "time.steps", "0", "[4, 1000000]"),
        ("[time]\nsteps = -10\n", "time.steps", "-10", "[4, 1000000]"),
    ],
)
def test_non_positive(tmp_path, text, key, value, allowed):
    check_layer_error(tmp_path, text, key, value, allowed)


# ------------------------------------------------------------------------------ negative tolerance
@pytest.mark.parametrize(
    "text, key, value",
    [
        ("[mechanism.l1]\ntolerance = -0.004\n", "mechanism.l1.tolerance", "-0.004"),
        ("[mechanism.alpha_deg]\ntolerance = -0.1\n", "mechanism.alpha_deg.tolerance", "-0.1"),
        ("[mechanism.aero_load]\ntolerance = -1.0\n", "mechanism.aero_load.tolerance", "-1.0"),
        ("[clearance]\ntolerance = -0.001\n", "clearance.tolerance", "-0.001"),
    ],
)
def test_negative_tolerance(tmp_path, text, key, value):
    check_layer_error(tmp_path, text, key, value, ">= 0")


def test_zero_tolerance_is_fixed(tmp_path):
    cfg = load_layer(tmp_path, "[mechanism.l1]\ntolerance = 0.0\n")
    assert cfg.mechanism.l1.sigma == 0.0


# ---------------------------------------------------------------------------------- thresholds, ranges
@pytest.mark.parametrize(
    "text, key, value, allowed",
    [
        ("[limits]\ndeflection_error_deg = 0.0\n", "limits.deflection_error_deg", "0.0", "> 0"),
        ("[limits]\ndeflection_error_deg = -1.5\n", "limits.deflection_error_deg", "-1.5", "> 0"),
        ("[limits]\nseizure_torque = 0.0\n", "limits.seizure_torque", "0.0", "> 0"),
        ("[limits]\nseizure_torque = -9.0\n", "limits.seizure_torque", "-9.0", "> 0"),
        ("[limits]\nconfidence = 0.0\n", "limits.confidence", "0.0", "(0.0, 1.0)"),
        ("[limits]\nconfidence = 1.0\n", "limits.confidence", "1.0", "(0.0, 1.0)"),
        ("[limits]\nconfidence = 1.5\n", "limits.confidence", "1.5", "(0.0, 1.0)"),
        ("[limits]\nconfidence = -0.5\n", "limits.confidence", "-0.5", "(0.0, 1.0)"),
        ("[friction]\nmu = -0.01\n", "friction.mu", "-0.01", "[0.0, 1.0)"),
        ("[friction]\nmu = 1.0\n", "friction.mu", "1.0", "[0.0, 1.0)"),
        ("[wear]\ndelta = -0.001\n", "wear.delta", "-0.001", "[0.0, 0.1]"),
        ("[wear]\ndelta = 0.5\n", "wear.delta", "0.5", "[0.0, 0.1]"),
        ("[mechanism.alpha_deg]\nnominal = 90.0\n", "mechanism.alpha_deg.nominal", "90.0", "[-89.0, 89.0]"),
        ("[mechanism]\ncentroid_fraction = 1.5\n", "mechanism.centroid_fraction", "1.5", "[0.0, 1.0]"),
        ("[numerics]\nnewton_tol = 0.0\n", "numerics.newton_tol", "0.0", "(0.0, 1e-06]"),
        ("[numerics]\nnewton_max_iter = 0\n", "numerics.newton_max_iter", "0", "[1, 1000]"),
        ("[motion]\nassembly_increment_deg = 0.0\n", "motion.assembly_increment_deg", "0.0", "(0.0, 10.0]"),
    ],
)
def test_threshold_out_of_range(tmp_path, text, key, value, allowed):
    check_layer_error(tmp_path, text, key, value, allowed)


@pytest.mark.parametrize("window", ["[12.0, 8.0]", "[10.0, 10.0]"])
def test_seizure_window_low_not_below_high(tmp_path, window):
    check_layer_error(tmp_path, f"[limits]\nseizure_window_deg = {window}\n", "limits.seizure_window_deg",
                      window, "low < high")


def test_seizure_window_above_full_deflection(tmp_path):
    check_layer_error(tmp_path, "[limits]\nseizure_window_deg = [8.0, 40.0]\n", "limits.seizure_window_deg",
                      "[8.0, 40.0]", "below motion.full_deflection_deg")
    # the same window is fine once full deflection is raised
    cfg = load_layer(tmp_path, "[limits]\nseizure_window_deg = [8.0, 40.0]\n[motion]\nfull_deflection_deg = 45.0\n")
    assert cfg.limits.seizure_window_deg == (8.0, 40.0)


def test_seizure_window_negative(tmp_path):
    check_layer_error(tmp_path, "[limits]\nseizure_window_deg = [-1.0, 12.0]\n", "limits.seizure_window_deg[0]",
                      "-1.0", ">= 0")


def test_takeoff_not_below_full_deflection(tmp_path):
    check_layer_error(tmp_path, "[motion]\ntakeoff_deflection_deg = 38.0\n", "motion.takeoff_deflection_deg",
                      "38.0", "below motion.full_deflection_deg")


def test_wear_not_below_w3(tmp_path):
    text = "[wear]\ndelta = 0.05\n[mechanism.w3]\nnominal = 0.04\n"
    check_layer_error(tmp_path, text, "wear.delta", "0.05", "below mechanism.w3.nominal")


# ------------------------------------------------------------------------------------------- hinges
@pytest.mark.parametrize(
    "hinges",
    ['["O", "A", "Z"]', '["O", "O"]', '["o"]', "[1]"],
)
def test_bad_hinge_names(tmp_path, hinges):
    value = repr(tomllib.loads(f"h = {hinges}")["h"])
    msg = check_layer_error(tmp_path, f"[clearance]\nhinges = {hinges}\n", "clearance.hinges", value, "distinct")
    assert ", ".join(HINGES) in msg


def test_subset_of_hinges_is_allowed(tmp_path):
    cfg = load_layer(tmp_path, '[clearance]\nhinges = ["B", "C"]\n')
    assert cfg.clearance.hinges == ("B", "C")


# --------------------------------------------------------------------------------------- list lengths
@pytest.mark.parametrize(
    "text, key, value, allowed",
    [
        ("[mechanism]\nmasses = [2.0, 4.0, 10.0, 10.0]\n", "mechanism.masses", "[2.0, 4.0, 10.0, 10.0]",
         "5 numbers"),
        ("[mechanism]\nmasses = [2.0, 4.0, 10.0, 10.0, 4.0, 1.0]\n", "mechanism.masses",
         "[2.0, 4.0, 10.0, 10.0, 4.0, 1.0]", "5 numbers"),
        ("[limits]\nseizure_window_deg = [8.0]\n", "limits.seizure_window_deg", "[8.0]", "2 numbers"),
        ("[limits]\nseizure_window_deg = [8.0, 10.0, 12.0]\n", "limits.seizure_window_deg", "[8.0, 10.0, 12.0]",
         "2 numbers"),
    ],
)
def test_wrong_list_length(tmp_path, text, key, value, allowed):
    check_layer_error(tmp_path, text, key, value, allowed)


# ------------------------------------------------------------------------------------------ motion.kind
@pytest.mark.parametrize("kind", ["linear", "Cycloidal", ""])
def test_motion_kind_not_cycloidal(tmp_path, kind):
    check_layer_error(tmp_path, f'[motion]\nkind = "{kind}"\n', "motion.kind", repr(kind), "'cycloidal'")


# -------------------------------------------------------------------------------------------- files
def test_file_does_not_exist(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    assert_message(exc, str(path), "does not exist")


def test_file_is_not_valid_toml(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[friction]\nmu = = 0.2\n", encoding="utf-8")
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    assert_message(exc, str(path), "not valid TOML")


def test_file_is_a_directory(tmp_path):
    with pytest.raises(ConfigError) as exc:
        load_config(tmp_path)
    assert_message(exc, str(tmp_path), "cannot be read")


def test_file_path_as_string(tmp_path):
    path = tmp_path / "user.toml"
    path.write_text("[friction]\nmu = 0.2\n", encoding="utf-8")
    assert load_config(str(path)).friction.mu == pytest.approx(0.2)
