"""The commands' registry (elisa_twin/cli/registry.py) and the parser generated from it: every command is
reachable; an option that fronts an API parameter takes its default from the API function's signature (a
changed signature changes it), and carries no default of its own."""

from __future__ import annotations

import importlib
import inspect

import pytest

from elisa_twin.cli.main import build_parser, main
from elisa_twin.cli.registry import COMMANDS, Option

LEAVES = [c for c in COMMANDS if c.subcommands is None]
GROUPS = [c for c in COMMANDS if c.subcommands is not None]
FRONTED = [(c, o) for c in COMMANDS for o in c.options if o.api is not None]
FRONTING = [c for c in LEAVES if any(o.api is not None for o in c.options)]


def _name(command) -> str:
    return " ".join(command.path)


def minimal_argv(command) -> list[str]:
    """The command's words, then a stand-in value ("x") for each positional and required option: enough to parse."""
    argv = list(command.path)
    for option in command.options:
        if not option.name.startswith("-") and option.nargs in (None, "+"):
            argv.append("x")
        elif option.required:
            argv += [option.name, "x"]
    return argv


def signature_default(command, parameter: str):
    """Read here from the signatures, not through the registry: the first API function's default for it."""
    for ref in command.api:
        module, name = ref.split(":")
        param = inspect.signature(getattr(importlib.import_module(module), name)).parameters.get(parameter)
        if param is not None and param.default is not param.empty:
            return param.default
    raise AssertionError(f"{_name(command)}: no function of {command.api} has a default for {parameter!r}")


def expected_default(command, option):
    value = signature_default(command, option.api)
    return option.as_text(value) if option.as_text is not None else value


@pytest.mark.parametrize("command", LEAVES, ids=_name)
def test_every_command_is_reachable(command):
    args = build_parser().parse_args(minimal_argv(command))
    assert args.func is command.handler


@pytest.mark.parametrize("group", GROUPS, ids=_name)
def test_a_group_alone_names_its_commands_in_one_line_with_exit_code_2(group, capsys):
    assert main(list(group.path)) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    members = [c.path[-1] for c in COMMANDS if c.path[:-1] == group.path]
    assert len(err) == 1 and err[0].startswith("error: ") and not captured.out, captured
    assert members and all(name in err[0] for name in members), err


@pytest.mark.parametrize("command,option", FRONTED, ids=[f"{_name(c)} {o.name}" for c, o in FRONTED])
def test_a_fronted_option_takes_the_api_default(command, option):
    args = build_parser().parse_args(minimal_argv(command))
    assert getattr(args, option.dest) == expected_default(command, option)


def test_no_fronted_option_carries_its_own_default():
    assert FRONTED and all(option.default is None for _, option in FRONTED)
    with pytest.raises(ValueError, match="not its own"):
        Option("--workers", api="workers", default=3)


def _changed(value):
    """Another default of the same kind (None: a number)."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, (int, float)):
        return value * 2 + 1
    if isinstance(value, str):
        return value + "-changed"
    if isinstance(value, tuple):
        return tuple(x * 2 for x in value)
    return 0.5 if value is None else value


def _with_changed_defaults(function):
    """A stand-in for `function` whose signature has every default changed."""
    signature = inspect.signature(function)

    def stand_in(*args, **kwargs):
        raise AssertionError("a stand-in: only its signature is read")
    stand_in.__signature__ = signature.replace(parameters=[
        p if p.default is p.empty else p.replace(default=_changed(p.default)) for p in signature.parameters.values()])
    return stand_in


@pytest.mark.parametrize("command", FRONTING, ids=_name)
def test_a_changed_api_default_changes_the_parser_default(command, monkeypatch):
    fronted = [o for o in command.options if o.api is not None]
    before = {o.dest: expected_default(command, o) for o in fronted}
    for ref in command.api:
        module, name = ref.split(":")
        module = importlib.import_module(module)
        monkeypatch.setattr(module, name, _with_changed_defaults(getattr(module, name)))
    args = build_parser().parse_args(minimal_argv(command))
    for option in fronted:
        assert getattr(args, option.dest) == expected_default(command, option) != before[option.dest], option.name


def test_the_margins_defaults_and_their_help_follow_api_margins(monkeypatch, capsys):
    import elisa_twin.api as api

    def margins(rig="six-disks", *, set=None, force=None, fixture="locked", amplitude=None,  # noqa: A002
                check=True, out="elsewhere", workers=5):
        raise AssertionError("not called")
    monkeypatch.setattr(api, "margins", margins)
    args = build_parser().parse_args(["analyze", "margins"])
    assert (args.rig, args.fixture, args.out, args.workers) == ("six-disks", "locked", "elsewhere", 5)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["analyze", "margins", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "(default elsewhere)" in help_text and "(default 5)" in help_text and "(default six-disks)" in help_text
