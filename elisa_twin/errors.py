"""The one error type a user sees: a clear one-line message naming the file, the key and the reason.

The CLI catches `UserError`, prints `error: <message>` on stderr and exits with code 2, no traceback.
"""

from __future__ import annotations

import argparse


class UserError(Exception):
    """Bad input from the user (a file, a key, a value, a command-line option)."""

    def __init__(self, reason: str, *, file: str | None = None, key: str | None = None):
        self.reason = reason
        self.file = file
        self.key = key
        super().__init__(self.one_line())

    def one_line(self) -> str:
        where = []
        if self.file:
            where.append(str(self.file))
        if self.key:
            where.append(f"key '{self.key}'")
        prefix = ": ".join(where)
        text = f"{prefix}: {self.reason}" if prefix else self.reason
        return " ".join(text.split())  # one line, always


class ArgumentParser(argparse.ArgumentParser):
    """argparse that reports a bad command line as a UserError (one line, exit code 2) instead of printing
    its usage and exiting; every `elisa-twin` command's parser is of this class."""

    def error(self, message):
        raise UserError(message, file=self.prog)
