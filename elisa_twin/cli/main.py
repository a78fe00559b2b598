"""`elisa-twin`: the command line, its parser generated from the commands' registry (`registry.py`).

`elisa-twin --help` lists the commands, `elisa-twin COMMAND --help` and `elisa-twin analyze NAME --help`
their options and defaults. Bad input is reported as one line `error: <file>: key '<key>': <reason>` with
exit code 2. Interrupted (Ctrl-C), a command says so in one line, exit code 130; a sweep stopped with
SIGTERM likewise, exit code 143.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from elisa_twin.cli.registry import COMMANDS, Command, Terminated, argument_keywords
from elisa_twin.errors import ArgumentParser, UserError


class CommandParser(ArgumentParser):
    """The parser of one command of COMMANDS. Its options are added when it first parses or prints its help,
    so that building the whole tree imports none of the modules whose API functions give their defaults. A
    command of a group (`analyze NAME`) refuses an argument it does not know under its own name."""

    def __init__(self, *args, command: Command | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self.command = command
        self.refuses_unknown = command is not None and len(command.path) > 1 and command.subcommands is None

    def add_options(self) -> None:
        command, self.command = self.command, None
        for option in command.options if command is not None else ():
            self.add_argument(option.name, **argument_keywords(command, option))

    def parse_known_args(self, args=None, namespace=None):
        self.add_options()
        namespace, extras = super().parse_known_args(args, namespace)
        if extras and self.refuses_unknown:
            self.error(f"unrecognized arguments: {' '.join(extras)}")
        return namespace, extras

    def format_help(self) -> str:
        self.add_options()
        return super().format_help()

    def format_usage(self) -> str:
        self.add_options()
        return super().format_usage()


def _names_its_commands(parser: argparse.ArgumentParser, group: Command, choices):
    """The handler of a group given none of its commands: one line naming them, exit code 2."""
    def handler(args) -> int:
        raise UserError(f"{parser.prog}: give the {group.subcommands}: {', '.join(choices)} "
                        f"(`{parser.prog} --help` says what each does)")
    return handler


def build_parser() -> argparse.ArgumentParser:
    """The `elisa-twin` parser: a subcommand per entry of COMMANDS, a group's commands nested in it."""
    from elisa_twin import __version__
    root = ArgumentParser(prog="elisa-twin", description="Digital twin of the E-LISA landing-gear iron bird")
    root.add_argument("--version", action="version", version=f"elisa-twin {__version__}")
    groups = {(): root.add_subparsers(dest="command", required=True, parser_class=CommandParser)}
    for command in COMMANDS:
        parser = groups[command.path[:-1]].add_parser(command.path[-1], help=command.help, command=command,
                                                      description=command.description or command.help)
        if command.subcommands is not None:
            groups[command.path] = parser.add_subparsers(dest=command.subcommands)
            parser.set_defaults(func=_names_its_commands(parser, command, groups[command.path].choices))
        else:
            parser.set_defaults(func=command.handler)
    return root


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        with warnings.catch_warnings(record=True) as caught:    # a refused input's symptoms: not shown
            code = args.func(args)
        for w in caught:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno, w.file, w.line)
        return code
    except UserError as exc:
        print(f"error: {exc.one_line()}", file=sys.stderr)
        return 2
    except OSError as exc:              # a file or folder the system refused: the path and its reason, one line
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted; nothing was written", file=sys.stderr)
        return 130
    except Terminated:
        print("error: terminated; nothing was written", file=sys.stderr)
        return 143


if __name__ == "__main__":
    sys.exit(main())
