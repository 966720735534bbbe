"""Checkpoints: a run's whole state in one checksummed ``.npz``, and finding the newest good one.

A state is a nested dict of JSON values and NumPy arrays (what ``Strategy.state_dict`` gives,
plus the run's own counters). Arrays are stored as archive members named by their path in the
dict; everything else goes into one JSON member. Loading rebuilds the same dict.

A run's checkpoint holds its ``generation`` and the fingerprint of the run's configuration
(``run``, :meth:`RunConfig.fingerprint`); the checksum proves a file whole, these two prove it
belongs here: a checkpoint copied from another run, or renamed to another generation, is named
and skipped like a damaged one.
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from conevo.storage import load_npz, parse_json, save_npz
from conevo.validation import InputError

_JSON = "__state__"
_ARRAY = "__array__"
_NAME = re.compile(r"gen_(\d{6})\.npz$")


def _split(obj: Any, path: str, arrays: dict[str, np.ndarray]) -> Any:
    if isinstance(obj, np.ndarray):
        arrays[path] = obj
        return {_ARRAY: path}
    if isinstance(obj, dict):
        return {str(k): _split(v, f"{path}/{k}", arrays) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_split(v, f"{path}/{i}", arrays) for i, v in enumerate(obj)]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _join(obj: Any, arrays: dict[str, np.ndarray]) -> Any:
    if isinstance(obj, dict):
        if set(obj) == {_ARRAY}:
            return arrays[obj[_ARRAY]]
        return {k: _join(v, arrays) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_join(v, arrays) for v in obj]
    return obj


def save_state(path: str | Path, state: dict[str, Any]) -> Path:
    """Write a nested state dict as one checksummed archive, atomically."""
    arrays: dict[str, np.ndarray] = {}
    skeleton = _split(state, "", arrays)
    members = {f"a{k}": v for k, v in arrays.items()}
    members[_JSON] = np.array(json.dumps(skeleton))
    return save_npz(path, members)


def load_state(path: str | Path) -> dict[str, Any]:
    """Read a state written by :func:`save_state` (``ValueError`` if it is damaged)."""
    members = load_npz(path)
    try:
        state = _join(parse_json(str(members.pop(_JSON)), f"damaged file {path}"),
                      {k[1:]: v for k, v in members.items()})
    except (KeyError, TypeError):
        raise InputError(f"damaged file {path}: no state inside") from None
    if not isinstance(state, dict):
        raise InputError(f"damaged file {path}: no state inside")
    return state


def checkpoint_path(folder: Path, generation: int) -> Path:
    return folder / f"gen_{generation:06d}.npz"


def good_checkpoints(folder: Path, run: str) -> Iterator[tuple[int, dict[str, Any]]]:
    """The checkpoints of run ``run`` (a configuration fingerprint) that load, newest first,
    as ``(generation, state)``; damaged ones, and those of another run or generation, are
    named on stderr and skipped."""
    if not folder.is_dir():
        return
    found = sorted(((int(m.group(1)), p) for p in folder.iterdir()
                    if (m := _NAME.search(p.name))), reverse=True)
    for generation, path in found:
        try:
            state = load_state(path)
        except ValueError as exc:
            sys.stderr.write(f"conevo: skipping {exc}\n")
            continue
        if state.get("run") != run:
            sys.stderr.write(f"conevo: skipping {path}: it belongs to another run (another "
                             "configuration or seed, or an older conevo)\n")
        elif state.get("generation") != generation:
            sys.stderr.write(f"conevo: skipping {path}: it holds generation "
                             f"{state.get('generation')}, not {generation}\n")
        else:
            yield generation, state
