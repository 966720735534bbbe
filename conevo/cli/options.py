"""What the commands share: their help, ``--set key=value`` parsing, list options, the
progress bar.

``--set`` items become ``{key: value}`` here; which section a key belongs to is the
grammar of :mod:`conevo.overrides`, applied by the library function a command calls.
"""

from __future__ import annotations

import argparse
import json
import textwrap
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from conevo.validation import InputError

#: The ``--profile`` of the experiment commands.
PROFILE_HELP = ("first, quick (default), paper, smoke, or a .toml file (conevo options "
                "--profile P lists its values)")


def add_command(sub: argparse._SubParsersAction, name: str, summary: str, about: str,
                examples: Sequence[str], listed: bool = True) -> argparse.ArgumentParser:
    """A subcommand whose ``--help`` says what it does (``summary``, then ``about``) and shows
    ``examples``; ``listed=False`` keeps it out of ``conevo --help`` (a former name that still
    works)."""
    description = "\n\n".join(textwrap.fill(text, 79) for text in
                                (f"{summary[0].upper()}{summary[1:]}.", about))
    epilog = "examples:\n" + "\n".join(f"  {line}" for line in examples)
    kwargs = {"help": summary} if listed else {}
    return sub.add_parser(name, description=description, epilog=epilog, **kwargs)


def add_json_flag(p: argparse.ArgumentParser, what: str = "JSON") -> None:
    """The ``--json`` flag of a command that prints a result."""
    p.add_argument("--json", action="store_true", help=f"print {what}")


def print_json(args: argparse.Namespace, value: Any) -> bool:
    """Print ``value`` as indented JSON when ``--json`` was given; whether it was."""
    if args.json:
        print(json.dumps(value, indent=2))
    return bool(args.json)


def add_task_options(p: argparse.ArgumentParser, model: str | None, default: str) -> None:
    """``--model`` (a reading, default ``model``, described as ``default``) and ``--set`` of
    the task's keys: the options of a command that runs the task alone."""
    from conevo.task.params import model_names

    p.add_argument("--model", default=model,
                   help=f"model reading: {model_names()} (default {default})")
    add_set_argument(p, "task")


def parse_value(text: str) -> Any:
    """``true``/``false`` -> bool, integers, floats, ``a,b`` -> tuple of numbers, else a string."""
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    if "," in text:
        return tuple(parse_value(part) for part in text.split(","))
    return text.strip()


def as_set_value(value: Any) -> str:
    """A value as ``--set`` takes it (the inverse of :func:`parse_value`): ``true``, ``2,5``,
    ``torus``; ``unset`` for an option left unset."""
    if value is None:
        return "unset"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (list, tuple)):
        return ",".join(map(str, value))
    return str(value)


def parse_assignments(items: list[str] | None) -> dict[str, Any]:
    """``["walls=torus", "task.motor_noise=0.01"]`` ->
    ``{"walls": "torus", "task.motor_noise": 0.01}``."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--set expects key=value, got {item!r}")
        out[key.strip()] = parse_value(value)
    return out


def add_set_argument(p: argparse.ArgumentParser, sections: str) -> None:
    """``--set KEY=VALUE`` (repeatable), for a command whose options are in ``sections``."""
    from conevo.task.params import model_names

    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help=f"change an option: SECTION.KEY ({sections}) or a bare KEY that one "
                        f"section has (repeatable); task.model is one of {model_names()}; "
                        "conevo options lists every key with its value")


def int_list(text: str) -> list[int]:
    try:
        return [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers like 1,2,3, got {text!r}") from None


def name_list(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


@contextmanager
def progress_bar(quiet: bool, label: str, unit: str) -> Iterator[Callable[[int, int], None]]:
    """A ``progress(done, total)`` callback that draws a rich bar of ``unit`` (runs,
    generations) on stderr from its first call, so that a command refused before any work
    prints its one error line alone; nothing when ``quiet``."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    bar = Progress(TextColumn(label), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TextColumn("ETA"), TimeRemainingColumn(), disable=quiet, transient=False)
    tasks = []

    def update(done: int, total: int) -> None:
        if not tasks:
            bar.start()
            tasks.append(bar.add_task(unit, total=total))
        bar.update(tasks[0], completed=done, total=total)

    try:
        yield update
    finally:
        if tasks:
            bar.stop()
