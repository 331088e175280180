"""`flaptaichi config show` and `--set KEY=VALUE`: the effective configuration with units and ranges, and one-key
layers validated exactly as the TOML file is."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from cli_helpers import assert_user_error, cli
from flaptaichi.model import keys
from flaptaichi.model.config import ConfigError, config_from_toml, load_config

MODEL_MD = Path(__file__).resolve().parents[1] / "docs" / "model.md"


def _shown(stdout: str) -> dict[str, tuple[str, str, str]]:
    """key -> (value, unit, allowed) from config show's lines."""
    rows = {}
    for line in stdout.splitlines():
        key, _, rest = line.partition(" = ")
        value, unit, allowed = re.split(r"\s{2,}", rest.strip(), maxsplit=2) if "  " in rest else (rest, "", "")
        rows[key] = (value, unit, allowed)
    return rows


def test_show_prints_every_key_of_the_effective_config(tmp_path):
    layer = tmp_path / "layer.toml"
    layer.write_text("[friction]\nmu = 0.2\n")
    done = cli("config", "show", "--config", str(layer), "--set", "wear.delta=0.004", "--set", "time.steps=40")
    assert done.returncode == 0, done.stderr
    rows = _shown(done.stdout)
    expected = load_config(layer)
    assert rows.keys() == {key for key, _ in keys.leaves(expected)}
    assert rows["friction.mu"][0] == "0.2" and rows["wear.delta"][0] == "0.004" and rows["time.steps"][0] == "40"
    assert rows["wear.delta"][1:] == ("m", "number [0.0, 0.1]")
    assert rows["friction.mu"][2] == "number [0.0, 1.0)" and rows["time.steps"][2] == "integer [4, 1000000]"
    # the values shown are the configuration: written back as TOML they load to the same Config
    text = "\n".join(f"{key} = {value}" for key, (value, _, _) in rows.items() if "." not in key)
    assert text == ""  # every key is dotted (section.key)
    toml = _as_toml({key: value for key, (value, _, _) in rows.items()})
    assert config_from_toml(toml) == keys.with_sets(expected, ["wear.delta=0.004", "time.steps=40"])


def _as_toml(flat: dict[str, str]) -> str:
    """Dotted keys -> a TOML document (each key under its section's table)."""
    sections: dict[str, list[str]] = {}
    for key, value in flat.items():
        section, _, rest = key.partition(".")
        sections.setdefault(section, []).append(f"{rest} = {value}")
    return "\n".join(f"[{s}]\n" + "\n".join(lines) for s, lines in sections.items()) + "\n"


def test_units_agree_with_the_parameter_tables_of_model_md():
    documented = {}
    for line in MODEL_MD.read_text(encoding="utf-8").splitlines():
        match = re.match(r"\| `([a-z_0-9.]+)` \| [^|]* \| ([^|]*) \|", line)
        if match:
            documented[match.group(1)] = match.group(2).strip()
    checked = 0
    for key, _ in keys.leaves(load_config()):
        if key in documented:
            assert (keys.unit(key) or "–") == documented[key], key
            checked += 1
    assert checked > 50


@pytest.mark.parametrize(("key", "value"), [
    ("friction.mu", "1.5"), ("friction.muu", "0.1"), ("time.steps", "1e2"), ("time.steps", "2"),
    ("motion.stroke", '"upward"'), ("numerics.project", "1"), ("mechanism.l3", "0.5"), ("limits.confidence", "1.0"),
    ("mechanism.masses", "[1.0, 2.0]"), ("wear.delta", "0.7"), ("sections", "1"),
])
def test_set_is_validated_exactly_like_the_toml(tmp_path, key, value):
    """The error of --set KEY=VALUE is the error of a TOML layer setting KEY = VALUE (only its prefix differs)."""
    *path, leaf = key.split(".")
    layer = tmp_path / "layer.toml"
    layer.write_text((f"[{'.'.join(path)}]\n" if path else "") + f"{leaf} = {value}\n")
    with pytest.raises(ConfigError) as from_file:
        load_config(layer)
    with pytest.raises(ConfigError) as from_set:
        keys.with_sets(load_config(), [f"{key}={value}"])
    assert str(from_set.value).removeprefix("--set: ") == str(from_file.value).removeprefix("config: ")
    done = cli("config", "show", "--set", f"{key}={value}")
    assert_user_error(done, "--set", key.split(".")[-1] if key != "sections" else "sections")


def test_set_takes_toml_values_and_bare_words():
    cfg = keys.with_sets(load_config(), ["motion.stroke=retraction", "numerics.integrator=\"rk4\"",
                                         "limits.seizure_window_deg=[7.0, 11.0]", "numerics.project=false",
                                         "mechanism.l3={ nominal = 0.65, tolerance = 0.003 }"])
    assert cfg.motion.stroke == "retraction" and cfg.numerics.integrator == "rk4"
    assert cfg.limits.seizure_window_deg == (7.0, 11.0) and cfg.numerics.project is False
    assert (cfg.mechanism.l3.nominal, cfg.mechanism.l3.tolerance) == (0.65, 0.003)
    assert "tolerance = 0.003" in cfg.toml_text  # the files record the effective configuration


@pytest.mark.parametrize("text", ["friction.mu", "=0.1", "friction..mu=0.1", "friction.mu="])
def test_malformed_set_is_one_line(text):
    assert_user_error(cli("config", "show", "--set", text), "--set", "KEY=VALUE")


def test_set_layers_over_config_and_under_the_options(tmp_path):
    layer = tmp_path / "layer.toml"
    layer.write_text("[friction]\nmu = 0.2\n")
    rows = _shown(cli("config", "show", "--config", str(layer), "--set", "friction.mu=0.3").stdout)
    assert rows["friction.mu"][0] == "0.3"
