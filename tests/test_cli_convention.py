"""The CLI convention (docs/reference/cli-convention.md), checked over every command the typer app registers."""
from __future__ import annotations

import re
from pathlib import Path

import pytest
import typer

from flaptaichi.cli.app import click_command
from flaptaichi.cli.errors import resumable
from flaptaichi.model.options import SAMPLES_MEANING, count
from flaptaichi.run.cluster import TaskFailed

# Gaps of the convention not closed yet: (command, what is missing). Each must still be a gap (the test below
# fails once one is closed, so the list shrinks and never goes stale).
KNOWN_GAPS: set[tuple[str, str]] = set()  # none now
# A valid value for each required parameter, so that a command reaches its configuration.
REQUIRED = {"--limit": "seizure", "--values": "0.1", "--hinge": "0.001", "--track": "0.001",
            "--target": "paper_table2", "--vary": "friction.mu", "file": "missing.h5",
            "--require": "deflection_accuracy:pf<=1e-6"}
ONE_OF = {"sensitivity": ["--output", "seizure_torque"]}  # one of two options is required


def _commands(command=None, path: tuple[str, ...] = ()):
    command = command or click_command()
    for name, sub in getattr(command, "commands", {}).items():
        if getattr(sub, "commands", None):
            yield from _commands(sub, (*path, name))
        else:
            yield " ".join((*path, name)), sub


COMMANDS = dict(_commands())


def _options(command) -> dict[str, object]:
    return {opt: p for p in command.params for opt in p.opts if opt.startswith("--")}


def _shown_type(param, command) -> str:
    ctx = typer.Context(command)
    return param.display_type_rich(ctx) if param.param_type_name == "argument" else param.metavar


def test_the_app_has_commands():
    assert {"mc", "reliability", "sensitivity", "life", "calibrate", "compare", "config show"} <= COMMANDS.keys()


@pytest.mark.parametrize("name", COMMANDS)
def test_every_parameter_shows_its_type(name):
    """INTEGER/FLOAT for numbers, PATH for paths, nothing for flags; never typer's <str>, {file}, <list[Path]>."""
    command = COMMANDS[name]
    for param in command.params:
        shown = _shown_type(param, command)
        assert shown is not None and not re.search(r"[<>{}]", shown), (name, param.name, shown)
        default = param.default
        if isinstance(default, str) and re.fullmatch(r"[\d_.eE+-]+", default):
            assert shown in ("INTEGER", "FLOAT"), (name, param.name, shown)
        if shown == "INTEGER" and isinstance(default, str):
            count(param.opts[0], default, 0, 2**63)  # the default is a count the option accepts (1e5 too)
        if shown == "FLOAT" and isinstance(default, str):
            float(default)
        annotation = param.type_descriptor.annotation
        if annotation in (Path, list[Path]):
            assert shown.startswith("PATH"), (name, param.name, shown)
        if getattr(param, "is_flag", False):
            assert not shown.strip(), (name, param.name, shown)


@pytest.mark.parametrize("name", COMMANDS)
def test_help_shows_no_python_types(name, capsys):
    with pytest.raises(SystemExit) as exit_:
        click_command().main([*name.split(), "--help"], prog_name="flaptaichi")
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    assert not re.search(r"<(str|bool|int|float|path|list\[\w+\])>|\{[A-Z]+\}", text), text


@pytest.mark.parametrize("name", COMMANDS)
def test_writers_have_out_under_results_and_force(name):
    options = _options(COMMANDS[name])
    if "--out" not in options:  # a reader: nothing to overwrite or resume
        assert not {"--force", "--resume"} & options.keys(), name
        return
    default = options["--out"].default
    if name != "sensitivity":  # (--out optional with --reliability: the score table is printed)
        assert default is not None and Path(default).parts[0] == "results", (name, default)
    assert "--force" in options, name


def _gap(name: str, what: str) -> bool:
    options = _options(COMMANDS[name])
    if what == "--limit both":
        return "--limit" in options and "both" not in (options["--limit"].help or "")
    return what not in options


@pytest.mark.parametrize("name", COMMANDS)
def test_long_commands_take_resume_and_quiet(name):
    """A command that runs the model over samples (it takes --samples) takes --resume and --quiet."""
    options = _options(COMMANDS[name])
    if "--samples" not in options:
        return
    for what in ("--resume", "--quiet"):
        assert (name, what) in KNOWN_GAPS or what in options, (name, what)


@pytest.mark.parametrize("name", COMMANDS)
def test_limit_offers_both(name):
    if "--limit" in _options(COMMANDS[name]) and (name, "--limit both") not in KNOWN_GAPS:
        assert not _gap(name, "--limit both"), name


def test_one_option_name_has_one_metavar_in_every_command():
    """An option name means one thing: the same metavar (type) wherever it appears (life's reliability level is
    --min-reliability, not the --target tables of calibrate and compare)."""
    shown: dict[str, dict[str, list[str]]] = {}
    for name, command in COMMANDS.items():
        for param in command.params:
            for option in (o for o in param.opts if o.startswith("--")):
                shown.setdefault(option, {}).setdefault(_shown_type(param, command), []).append(name)
    assert not {option: kinds for option, kinds in shown.items() if len(kinds) > 1}


def test_known_gaps_are_still_gaps():
    assert not [gap for gap in KNOWN_GAPS if not _gap(*gap)]


@pytest.mark.parametrize("name", COMMANDS)
def test_samples_means_model_samples(name):
    option = _options(COMMANDS[name]).get("--samples")
    if option is not None:
        assert SAMPLES_MEANING in (option.help or ""), name


@pytest.mark.parametrize("name", [n for n, c in COMMANDS.items() if "--config" in _options(c)])
def test_set_on_every_command_with_config(name, capsys, tmp_path, monkeypatch):
    """--set is there and validated before any work: one line naming the key, the value and what is allowed."""
    command = COMMANDS[name]
    assert "--set" in _options(command), name
    monkeypatch.chdir(tmp_path)
    args = [*name.split(), "--set", "friction.mu=1.5", *ONE_OF.get(name, [])]
    for param in command.params:
        if param.required:
            args = [*args, REQUIRED[param.name]] if param.param_type_name == "argument" else \
                [*args, param.opts[0], REQUIRED[param.opts[0]]]
    code = click_command().main(args, prog_name="flaptaichi", standalone_mode=False)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, (name, code, err)
    assert err[0] == "flaptaichi: error: --set: friction.mu = 1.5: must be in [0.0, 1.0)", (name, err)
    assert list(tmp_path.iterdir()) == [], name  # nothing written


@pytest.mark.parametrize("stop, code, words", [
    (KeyboardInterrupt(), 130, "interrupted: the finished chunks are kept in r.h5.partial; run the same command "
                               "with --resume to finish"),
    (TaskFailed("chunk 3 failed 4 times"), 1, "chunk 3 failed 4 times; the finished chunks are kept in "
                                              "r.h5.partial; fix the cause and run the same command with --resume"),
])
def test_an_interrupted_run_says_what_it_kept_and_to_resume(stop, code, words, capsys):
    """cli.errors.resumable, the one message of every long command: Ctrl-C exits 130, a unit that failed for good
    on a cluster 1, each with one line naming what is kept and --resume."""
    with pytest.raises(typer.Exit) as exit_, resumable("the finished chunks are kept in r.h5.partial"):
        raise stop
    err = capsys.readouterr().err.splitlines()
    assert exit_.value.exit_code == code and len(err) == 1 and err[0].startswith("flaptaichi: error: " + words), err
