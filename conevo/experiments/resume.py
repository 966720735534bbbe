"""What ``--resume`` takes from a folder: the configuration stored there, and its checks.

A run keeps its configuration in ``config.json``, a study in ``study.json``, a sweep in
``sweep.json``, each with the version of conevo that wrote it. Resuming continues from that
configuration: an option given again must agree with it, and those that do not are named
(:func:`refuse_changes`); a folder without the file, a file of another version, or a damaged
one stops the resume with one line naming the folder (:func:`read_record`). Each record is
sealed when written (:func:`conevo.storage.sealed`), so an edit of it is found; a record
without a seal is one an older conevo wrote (decisions P10).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from conevo import __version__
from conevo.contract import FORMAT_KEY, load_record, stamped
from conevo.storage import check_seal, save_json, sealed, without_seal
from conevo.validation import InputError

#: How many differing options a refusal names before it counts the rest.
SHOWN = 4


def read_record(folder: Path, name: str, what: str, keys: tuple[str, ...] = (),
                same_version: bool = True) -> dict[str, Any]:
    """The JSON object ``folder/name`` with ``keys`` that describes the ``what`` (run, study,
    sweep) in ``folder``, its seal checked (an edited record is refused, naming it); with
    ``same_version``, written by this version of conevo (a record older than the version
    field counts as this version's)."""
    path = folder / name
    if not path.is_file():
        raise InputError(f"{folder} holds no {what} (no {name})")
    record = load_record(path, keys)
    check_seal(path, record)
    version = record.get("version", __version__)
    if same_version and version != __version__:
        raise InputError(f"{folder} holds a {what} of conevo {version}, this is conevo "
                         f"{__version__}: resume it with that version, or give another --out")
    return record


def recorded(record: dict[str, Any]) -> dict[str, Any]:
    """What a record of :func:`write_or_check` says of its folder: itself less its seal, the
    version of conevo and the format it was written in."""
    return {k: v for k, v in without_seal(record).items() if k not in ("version", FORMAT_KEY)}


def write_or_check(folder: Path, name: str, what: str, resume: bool, record: dict[str, Any],
                   options: dict[str, Any], stored_options: Callable[[], dict[str, Any]]
                   ) -> dict[str, Any]:
    """Write ``record`` (with this version, sealed) as ``folder/name`` for a new ``what``;
    where the folder holds one already, refuse unless resuming, and refuse ``options`` that
    differ from the stored ones (``stored_options()``). Returns the record in the folder."""
    path = folder / name
    if path.exists():
        if not resume:
            raise InputError(f"{folder} already holds a {what}: use --resume, or another --out")
        refuse_changes(folder, what, stored_options(), options)
        return load_record(path)
    stored = sealed(stamped({**record, "version": __version__}), folder)
    save_json(path, stored)
    return stored


def flatten(options: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested tables as ``section.key`` -> value (``{"task": {"walls": "torus"}}`` ->
    ``{"task.walls": "torus"}``)."""
    out: dict[str, Any] = {}
    for key, value in options.items():
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


# Options that only name where the others came from: a profile file is compared by its
# contents, option by option, so the same file at another path (a clone in another folder,
# a copy of the tree) resumes; a profile whose contents differ is named with them.
LABELS = {"--profile"}


def refuse_changes(folder: Path, what: str, stored: Mapping[str, Any],
                   asked: Mapping[str, Any]) -> None:
    """Raise ``ValueError`` naming each option whose value in ``asked`` differs from the one
    ``stored`` (both option name -> value, as :func:`flatten` gives them)."""
    missing = object()
    changed = [k for k in dict.fromkeys([*stored, *asked])
               if stored.get(k, missing) != asked.get(k, missing)]
    if set(changed) <= LABELS:
        return
    shown = ", ".join(f"{k} (stored {_show(stored.get(k, missing), missing)}, "
                      f"given {_show(asked.get(k, missing), missing)})" for k in changed[:SHOWN])
    more = f" and {len(changed) - SHOWN} more" if len(changed) > SHOWN else ""
    raise InputError(f"{folder} holds a {what} of another configuration: {shown}{more}; "
                     "resume without the options that differ, or give another --out")


def _show(value: Any, missing: object) -> str:
    return "unset" if value is missing else json.dumps(value)
