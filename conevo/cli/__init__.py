"""The ``conevo`` command: parses, validates, and calls one function per subcommand.

Each module listed in ``COMMAND_MODULES`` adds its subcommands with ``register(subparsers)``;
a subcommand's handler, ``cmd_NAME``, takes the parsed arguments, calls the one library
function that does the work, prints what it returns and returns an exit code. A user's mistake
(bad option, impossible value, unreadable file) is one line on stderr and exit code 2, and so
is an operating-system error (a full disk, a read-only folder), naming the file.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

COMMAND_MODULES = (
    "conevo.cli.task_commands",
    "conevo.cli.experiment_commands",
    "conevo.cli.analysis_commands",
    "conevo.cli.speed_commands",
    "conevo.cli.benchmark_commands",
)


class UsageError(ValueError):
    """A mistake in what the user asked for; printed as one line, exit code 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line naming the culprit."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> Parser:
    parser = Parser(prog="conevo", description=__doc__.splitlines()[0])
    from conevo import __version__

    parser.add_argument("--version", action="version", version=f"conevo {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError, PermissionError, IsADirectoryError) as exc:
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        sys.stderr.write(f"conevo {args.command}: error: {message}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("conevo: interrupted\n")
        return 130
    except BrokenPipeError:
        # the reader of stdout went away (``conevo ... | head``): stop quietly, and keep
        # Python from failing again when it flushes stdout at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as exc:
        message = f"{exc.filename}: {exc.strerror}" if exc.filename else str(exc)
        sys.stderr.write(f"conevo {args.command}: error: {message}\n")
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
