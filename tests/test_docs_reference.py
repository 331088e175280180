"""The generated reference pages (docs/reference/cli.md, config.md) are what scripts/docs_reference.py writes from
the code today, and they cover every command, option and config key."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest
import typer

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def generator():
    spec = importlib.util.spec_from_file_location("docs_reference", ROOT / "scripts" / "docs_reference.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["docs_reference"] = module
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("page", ["cli", "config"])
def test_committed_page_is_not_stale(generator, page):
    path = {"cli": generator.CLI_PAGE, "config": generator.CONFIG_PAGE}[page]
    make = {"cli": generator.cli_page, "config": generator.config_page}[page]
    assert path.read_text(encoding="utf-8") == make(), \
        f"{path.relative_to(ROOT)} is stale: run python scripts/docs_reference.py and commit it"


def test_cli_page_lists_every_command_and_option(generator):
    from flaptaichi.cli.app import app

    text = generator.cli_page()
    root = typer.main.get_command(app)
    pending = [("", root)]
    while pending:
        prefix, group = pending.pop()
        for name, command in group.commands.items():
            path = f"{prefix} {name}".strip()
            assert f"## `flaptaichi {path}`" in text, path
            if hasattr(command, "commands"):
                pending.append((path, command))
                continue
            for p in command.params:
                if p.param_type_name == "option":
                    assert f"| `{', '.join(p.opts + p.secondary_opts)}` |" in text, f"{path} {p.opts}"
    assert "| `--version` |" in text


def test_config_page_lists_every_key_with_its_range(generator):
    from flaptaichi.model.config_schema import SCHEMA

    text = generator.config_page()
    keys = [key for key, _ in generator._schema_leaves(SCHEMA)]
    assert len(keys) > 50
    for key in keys:
        assert f"| `{key}` |" in text, key
    assert "| `time.steps` | – | `100` | an integer, in [4, 1000000] |" in text
    assert "| `limits.unsimulated` | – | `\"fail\"` | one of fail, exclude |" in text


def test_allowed_text_is_the_loaders_own_refusal(generator):
    """The range shown for a key is the one load_config enforces: a value just outside it is refused."""
    from flaptaichi.model.config import ConfigError, config_from_toml
    from flaptaichi.model.config_toml import default_config_path

    shipped = default_config_path().read_text(encoding="utf-8")
    with pytest.raises(ConfigError, match=r"friction.mu_cov = 0.3: must be in \[0.0, 0.2\]"):
        config_from_toml(shipped.replace("mu_cov = 0.0", "mu_cov = 0.3"))
    assert "| `friction.mu_cov` | – | `0.0` | a number, in [0.0, 0.2] |" in generator.config_page()
