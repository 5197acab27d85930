"""Shared pieces of the CLI verbs: errors, argument parsing, a short-lived node."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping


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


def dispatch(
    argv: list[str],
    prog: str,
    commands: Mapping[str, Callable[[list[str], str], int]],
    what: str = "command",
) -> int:
    """Run the sub-verb argv[0] of `prog` (`robian gse replay ...`): commands[name](rest,
    "prog name"). No argument prints the usage and returns 1, -h/--help prints it and
    returns 0; an unknown name is a CliError that names the choices."""
    if not argv or argv[0] in ("-h", "--help"):
        print(f"usage: {prog} {{{','.join(commands)}}} BAG [options]")
        return 0 if argv else 1
    if argv[0] not in commands:
        raise CliError(f"unknown {what} {argv[0]!r}; choose from {', '.join(commands)}")
    return commands[argv[0]](argv[1:], f"{prog} {argv[0]}")
