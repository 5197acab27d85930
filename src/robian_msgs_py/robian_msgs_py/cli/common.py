"""Shared pieces of the CLI verbs: errors, argument parsing, a short-lived node."""

from __future__ import annotations

import argparse
import sys


class CliError(Exception):
    """A user error: printed as one line on stderr, exit status 1, no traceback."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse that raises CliError instead of printing usage and exiting 2."""

    def error(self, message: str):  # noqa: D102 - argparse API
        raise CliError(f"{message} (see {self.prog} -h)")


def parser(prog: str, description: str) -> ArgumentParser:
    """An ArgumentParser for a verb."""
    return ArgumentParser(prog=prog, description=description)


def warn(message: str) -> None:
    """A one-line warning on stderr."""
    print(message, file=sys.stderr)
