"""What the commands share: ``--set key=value`` parsing, list options, the progress bar.

``--set`` items become ``{key: value}`` here; which section a key belongs to is the
grammar of :mod:`conevo.overrides`, applied by the library function a command calls.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any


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


def parse_assignments(items: list[str] | None) -> dict[str, Any]:
    """``["walls=torus", "task.motor_noise=0.01"]`` ->
    ``{"walls": "torus", "task.motor_noise": 0.01}``."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set expects key=value, got {item!r}")
        out[key.strip()] = parse_value(value)
    return out


def add_set_argument(p: argparse.ArgumentParser, sections: str) -> None:
    """``--set KEY=VALUE`` (repeatable), for a command whose options are in ``sections``."""
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help=f"change an option: SECTION.KEY ({sections}) or a bare KEY that one "
                        "section has (repeatable)")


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
