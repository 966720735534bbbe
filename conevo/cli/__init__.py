"""The ``conevo`` command: parses, validates, and calls one function per subcommand.

Each module listed in ``COMMAND_MODULES`` adds its subcommands with ``register(subparsers)``;
a subcommand's handler, ``cmd_NAME``, takes the parsed arguments, calls the one library
function that does the work, prints what it returns and returns an exit code. A user's mistake
(bad option, impossible value, unreadable file: an :class:`~conevo.validation.InputError`) is
one line on stderr and exit code 2, and so is an operating-system error (a full disk, a
read-only folder), naming the file. Any other exception is a bug: one line saying so and
where its traceback was written, exit code 1 (``--debug``, given before or after the command,
or ``CONEVO_DEBUG=1`` prints it). A misspelt option, command or choice is answered with the
closest valid spellings (:class:`Parser`); options are never abbreviated.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import os
import re
import sys
import tempfile
import traceback
from typing import Any

from conevo.validation import InputError, did_you_mean

COMMAND_MODULES = (
    "conevo.cli.task_commands",
    "conevo.cli.experiment_commands",
    "conevo.cli.analysis_commands",
    "conevo.cli.speed_commands",
    "conevo.cli.benchmark_commands",
)

#: What ``conevo --help`` says first: for users, not for developers.
DESCRIPTION = """\
conevo evolves controllers of simulated robot teams. It reproduces the study "Behavioral
Heterogeneity, Cooperation, and Collective Construction" (G. Nitschke): CONE-2 against NEAT,
teams of up to 10 robots that gather blocks and connect them in a construction zone, some
connections needing two or three robots at once."""

EPILOG = """\
start here:
  conevo reproduce --profile first --envs 1,6 --out results/first   # a few minutes
  conevo reproduce --profile quick --workers 2 --out results/quick  # about 40 minutes

conevo COMMAND --help describes a command, with examples; conevo options lists every --set
key with its value."""

#: argparse's message for a value outside an option's choices (any Python from 3.10 on).
INVALID_CHOICE = re.compile(r"argument (?P<name>.+?): invalid choice: (?P<value>'.*?'|\S+)")
NEGATIVE_NUMBER = re.compile(r"^-\d+$|^-\d*\.\d+$")
#: Set to anything but ``""`` or ``"0"``, it makes a bug's traceback print (as ``--debug``).
DEBUG_VARIABLE = "CONEVO_DEBUG"


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line naming the culprit and, for a misspelt
    option, command or choice, the closest valid spelling; it takes no abbreviations
    (``--profil`` is not ``--profile``)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs["allow_abbrev"] = False
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)
        self._given: list[str] = []
        # every command takes it, so that it may follow the command as well as precede it
        self.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                          help=f"print the traceback of a bug (as {DEBUG_VARIABLE}=1 does)")

    def parse_known_args(self, args=None, namespace=None):  # type: ignore[override]
        self._given = list(sys.argv[1:] if args is None else args)
        namespace, extras = super().parse_known_args(args, namespace)
        if extras and self._commands() is None:
            # a command's own leftovers: refused here, so that the message names the command
            self.error(f"unrecognized arguments: {' '.join(extras)}")
        return namespace, extras

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {self.explain(message)}\n")
        raise SystemExit(2)

    def explain(self, message: str) -> str:
        """argparse's ``message`` said better: a misspelt option comes first (it is why a
        required option seems missing), then a choice that does not exist."""
        unknown = self._unknown_options()
        if unknown:
            known = [o for o in self._option_string_actions if o.startswith("--")]
            return f"unknown option {unknown[0]}{did_you_mean(unknown[0], known)}"
        match = INVALID_CHOICE.match(message)
        if match:
            return self._invalid_choice(match["name"], match["value"]) or message
        return message

    def _commands(self) -> argparse._SubParsersAction | None:
        return next((a for a in self._actions if isinstance(a, argparse._SubParsersAction)),
                    None)

    def _unknown_options(self) -> list[str]:
        """The options of the command line this parser does not know, in order (for a parser
        of commands, those before the command)."""
        commands = self._commands()
        unknown = []
        for token in self._given:
            if token == "--" or (commands is not None and not token.startswith("-")):
                break  # what follows the command is the command's to judge
            name = token.split("=", 1)[0]
            if token.startswith("-") and not NEGATIVE_NUMBER.match(token) \
                    and name not in self._option_string_actions:
                unknown.append(name)
        return unknown

    def _invalid_choice(self, name: str, quoted: str) -> str | None:
        """``unknown command 'simulat' (did you mean simulate?): choose from ...`` or
        ``--method: no choice 'neet' (did you mean neat?): choose from cone2, neat``."""
        try:
            value = str(ast.literal_eval(quoted))
        except (ValueError, SyntaxError):
            value = quoted
        for action in self._actions:
            label = "/".join(action.option_strings) or action.metavar or action.dest
            if action.choices is None or label != name:
                continue
            if isinstance(action, argparse._SubParsersAction):
                # hidden commands (the former names) still work but are not offered
                visible = [a.dest for a in action._choices_actions]
                return (f"unknown command {value!r}{did_you_mean(value, visible)}: choose "
                        f"from {', '.join(visible)}")
            choices = [str(c) for c in action.choices]
            return (f"{name}: no choice {value!r}{did_you_mean(value, choices)}: choose from "
                    f"{', '.join(choices)}")
        return None


def build_parser() -> Parser:
    from conevo import __version__

    parser = Parser(prog="conevo", description=DESCRIPTION, epilog=EPILOG)
    parser.add_argument("--version", action="version", version=f"conevo {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser,
                                title="commands")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script: 0 done, 2 a user's input refused (one line), 1 a
    bug (its traceback kept in a file, printed with ``--debug``), 130 interrupted."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (InputError, FileNotFoundError, PermissionError, IsADirectoryError) as exc:
        return _refused(args.command, str(exc).splitlines()[0] if str(exc) else
                        type(exc).__name__)
    except KeyboardInterrupt:
        sys.stderr.write("conevo: interrupted\n")
        return 130
    except BrokenPipeError:
        # the reader of stdout went away (``conevo ... | head``): stop quietly, and keep
        # Python from failing again when it flushes stdout at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as exc:
        return _refused(args.command,
                        f"{exc.filename}: {exc.strerror}" if exc.filename else str(exc))
    except Exception as exc:  # noqa: BLE001 - anything else is conevo's fault, not the user's
        return _bug(args.command, exc, getattr(args, "debug", False) or _debug_variable())


def _refused(command: str, message: str) -> int:
    """A user's input refused: one line naming the culprit, exit code 2."""
    sys.stderr.write(f"conevo {command}: error: {message}\n")
    return 2


def _debug_variable() -> bool:
    return os.environ.get(DEBUG_VARIABLE, "") not in ("", "0")


def _bug(command: str, exc: Exception, debug: bool) -> int:
    """An exception no validation raised: a bug of conevo, said as one, its traceback written
    to a file (and printed when ``debug``), exit code 1."""
    trace = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    where = _keep_traceback(command, trace)
    if debug:
        sys.stderr.write(trace)
    sys.stderr.write(f"conevo {command}: bug: {type(exc).__name__}: "
                     f"{str(exc).splitlines()[0] if str(exc) else '(no message)'}; this is an "
                     f"error in conevo, not in your input: please report it with {where}"
                     f"{'' if debug else f' (--debug or {DEBUG_VARIABLE}=1 prints it)'}\n")
    return 1


def _keep_traceback(command: str, trace: str) -> str:
    """Write a bug's traceback to a new file in the temporary folder; its path, or what kept
    it from being written."""
    try:
        fd, path = tempfile.mkstemp(prefix=f"conevo-bug-{command}-", suffix=".txt")
        with os.fdopen(fd, "w") as f:
            f.write(trace)
    except OSError as exc:
        return f"its traceback (not written: {exc.strerror})"
    return f"its traceback, written to {path}"


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
