"""`flaptaichi config show`: the effective configuration, one key a line with its unit and range."""
from __future__ import annotations

import typer

from flaptaichi.cli.options import ConfigOption, SetOption, layered_config


def config_show(config: ConfigOption = None, set_: SetOption = None) -> None:
    """Print the effective configuration (the shipped file, --config, then each --set): key = value, unit, allowed."""
    from flaptaichi.model.keys import show_lines

    for line in show_lines(layered_config(config, sets=set_)):
        typer.echo(line)
