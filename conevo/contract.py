"""The file contract: what conevo's result files hold, and the format number each carries.

A run folder holds ``config.json`` (its configuration), ``metrics.csv`` (a row per
generation), ``final.json`` (its result) and ``fittest_team.npz``; a study folder ``study.json``,
``results.csv`` (:data:`RESULT_COLUMNS`, a row per finished run) and ``controls/``; a sweep
folder ``sweep.json``. Every JSON record conevo writes carries :data:`FORMAT_KEY`, the format
it is written in (:func:`stamped`); the CSV files and archives of a folder are of the format of
the record beside them. A record without the key is of format 1, every file written before
format numbers: what a reader takes from it is what it always took.

Reading a record goes through :func:`load_record` (:func:`file_format`), the one place that
tells its format: a
format newer than this conevo's is refused (a newer conevo wrote it), an older one is read by
the branches that name it (a ``final.json`` without cooperation, :data:`COOPERATION_KEYS`; a
file without a seal, :mod:`conevo.seals`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from conevo.storage import load_object
from conevo.validation import InputError, is_int

#: The format this conevo writes. 1: every file before format numbers; 2: the key itself.
FORMAT = 2
#: The key of a record that holds its format.
FORMAT_KEY = "format"

#: Columns of a study's ``results.csv``, a row per finished run.
RESULT_COLUMNS = ("env", "method", "run", "seed", "team_fitness", "cooperative_joins",
                  "co_hold_steps", "cooperative_fitness", "team_size", "populations",
                  "evaluations", "robot_steps", "wall_s")
#: Keys of ``final.json`` (and columns of ``results.csv``) that every conevo has written since
#: before it sealed finished runs; a run finished before that may lack them.
COOPERATION_KEYS = ("cooperative_joins", "co_hold_steps", "cooperative_fitness")
#: Keys of a ``config.json``'s task section that label a reading rather than change it (the
#: preset it started from): two runs whose task sections differ only in these are one reading.
TASK_LABEL_KEYS = ("model",)


def stamped(record: dict[str, Any]) -> dict[str, Any]:
    """``record`` with the format this conevo writes."""
    return {**record, FORMAT_KEY: FORMAT}


def file_format(record: dict[str, Any], path: str | Path) -> int:
    """The format of the record read from ``path``: 1 without the key; an
    :class:`InputError` naming the file for one this conevo cannot read."""
    found = record.get(FORMAT_KEY, 1)
    if not is_int(found) or found < 1:
        raise InputError(f"damaged file {path}: {FORMAT_KEY} must be a whole number >= 1, got "
                         f"{found!r}")
    if found > FORMAT:
        raise InputError(f"{path} is of format {found}, this conevo reads formats 1 to "
                         f"{FORMAT}: read it with the conevo that wrote it")
    return int(found)


def load_record(path: str | Path, keys: tuple[str, ...] = ()) -> dict[str, Any]:
    """The JSON record at ``path`` with ``keys``, of a format this conevo reads
    (:func:`file_format`); damaged or missing, an :class:`InputError` naming it."""
    record = load_object(path, keys)
    file_format(record, path)
    return record
