"""What `--help` shows for every parameter: one metavar per option name (docs/reference/cli-convention.md)."""
from __future__ import annotations

# What --help shows for the options that typer reads as text (docs/reference/cli-convention.md): one name, one
# meaning, one type in every command. INTEGER options accept 1e5, 100000 and 100_000 (model.options.count).
INTEGER = "INTEGER"
FLOAT = "FLOAT"
RANGE = "RANGE"  # START:STOP:STEP or A,B,C
METAVARS = {
    **dict.fromkeys(("--samples", "--seed", "--chunk", "--threads", "--steps", "--family", "--points",
                     "--max-evaluations", "--samples-per-level", "--bootstrap", "--block", "--max-steps"), INTEGER),
    **dict.fromkeys(("--wear", "--mu", "--hinge", "--track", "--target-cov", "--worker-timeout", "--min-reliability"),
                    FLOAT),
    "--values": RANGE, "--flights": RANGE, "--set": "KEY=VALUE", "--scale": "NAME=FACTOR", "--vary": "KEY=RANGE",
    "--target": "CSV|NAME", "--scheduler": "ADDRESS",
}


def _metavar(param) -> str | None:
    """The metavar of one parameter (None: leave typer's)."""
    from pathlib import Path

    annotation = param.type_descriptor.annotation
    option = param.opts[0] if param.opts[0].startswith("--") else None
    if getattr(param, "is_flag", False):
        return " "  # (a flag takes no value)
    if option in METAVARS:
        return METAVARS[option]
    if annotation in (Path, list[Path]):
        return "PATH"
    return "TEXT" if annotation in (str, list[str]) else None


def apply_metavars(command) -> None:
    """Give every parameter of the click `command` (and of its subcommands) its metavar: METAVARS for the text
    options, PATH for paths, TEXT for other text, none for flags. An argument keeps its name in the usage line
    (FILE) and shows its type beside it (typer 0.29 reads the type of an argument from its annotation)."""
    import types

    for sub in getattr(command, "commands", {}).values():
        apply_metavars(sub)
    help_option = command.get_help_option

    def get_help_option(self, ctx):
        option = help_option(ctx)
        if option is not None:
            option.metavar = " "
        return option
    command.get_help_option = types.MethodType(get_help_option, command)
    for param in command.params:
        metavar = _metavar(param)
        if metavar is None or param.metavar is not None:
            continue
        if param.param_type_name == "argument":
            many = param.nargs != 1
            param.display_type_rich = lambda ctx, m=metavar + ("..." if many else ""): m
            param._usage_display_name = (lambda n=param.name.upper(), required=param.required, many=many:
                                         (n if required else f"[{n}]") + ("..." if many else ""))
        else:
            param.metavar = metavar
