"""Which files must carry a seal, and what a file without one may be taken for.

Every file a verdict reads carries a seal (:func:`conevo.storage.sealed`) or is checked against
one that does: a run's ``config.json`` (its own content), its ``final.json`` (its own, and
``config.json``, ``metrics.csv``, ``fittest_team.npz``), its ``homogeneous.json`` (and the
team), a study's ``study.json``, its floors and ceilings (and ``study.json``), a sweep's
``sweep.json``; ``results.csv`` must copy the sealed ``final.json`` of its runs. A seal is a
checksum, not a signature: it finds edits, not forgeries.

A file without a seal is taken only where its own record proves a conevo older than seals
wrote it (decisions P10), and is then named on stderr (:func:`older_note`):

* a ``config.json``, ``study.json`` or ``sweep.json`` without a seal is a record of a conevo
  older than seals; the files beside it (a run's ``homogeneous.json``; a study's controls)
  may then lack seals too, and must carry one where their record does (:func:`requirement`);
* a ``final.json`` has carried a seal since before any result conevo keeps, and cooperation
  (:data:`COOPERATION_KEYS`) was recorded before that: a ``final.json`` without a seal is taken
  only where it records no cooperation and its ``config.json`` carries no seal
  (:func:`final_requirement`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from conevo.contract import COOPERATION_KEYS, load_record
from conevo.storage import check_seal, is_sealed
from conevo.validation import InputError


def requirement(record: dict[str, Any], name: str) -> str | None:
    """Why a file beside the record ``name`` (``config.json``, ``study.json``) holding
    ``record`` must carry a seal, worded for :func:`conevo.storage.check_seal`: the record
    carries one, so the conevo that wrote the folder sealed every file; None where it
    carries none."""
    return f"{name} carries one (the conevo that wrote it seals every file)" \
        if is_sealed(record) else None


def final_requirement(final: dict[str, Any], config: dict[str, Any]) -> str | None:
    """Why a run's ``final.json`` (``final``) must carry a seal, its ``config.json`` holding
    ``config`` (module docstring); None for one of a conevo older than seals."""
    if any(key in final for key in COOPERATION_KEYS):
        return "every final.json that records cooperation has carried one since finished " \
               "runs were sealed"
    return requirement(config, "config.json")


def check_final_seal(folder: str | Path, final: dict[str, Any],
                     config_keys: tuple[str, ...] = ()) -> dict[str, Any]:
    """Check the seal of the run's ``final.json`` (read as ``final``) by the rule of
    :func:`final_requirement`, the one place that tells a ``final.json`` of an older conevo,
    and return the record of the ``config.json`` beside it (holding ``config_keys``): an
    :class:`InputError` where that file is missing or damaged, a
    :class:`~conevo.storage.SealError` naming what changed since the run finished."""
    path = Path(folder) / "config.json"
    if not path.exists():
        raise InputError(f"{path} is missing")
    config = load_record(path, config_keys)
    check_seal(path.parent / "final.json", final, final_requirement(final, config))
    return config


def older_note(folder: str | Path, names: list[str]) -> str:
    """The line (for stderr) that names the files of ``folder`` taken without a seal, because
    their records show that a conevo older than seals wrote them."""
    return (f"conevo: {folder}: {len(names)} file{'' if len(names) == 1 else 's'} without a "
            "seal, which their records show a conevo older than seals wrote, used as they are: "
            + ", ".join(names) + "\n")
