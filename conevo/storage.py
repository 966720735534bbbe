"""Safe files for every layer: atomic writes, checksummed NumPy archives, JSON, CSV; no pickles.

Every write goes to a temporary file in the same folder, is flushed and fsynced, then renamed
over the target (and the folder fsynced), so a crash leaves the old file or the new one, never
half of one; a temporary that a killed process left behind is recognised by
:func:`is_temporary`. ``.npz`` archives carry a SHA-256 of their arrays. A file that is not
UTF-8 text, fails to parse, is nested deeper than :data:`MAX_DEPTH`, has the wrong shape or
fails its checksum raises ``ValueError`` naming it, and is never silently used; an
operating-system error while writing (a full disk, a read-only folder) is an ``OSError`` naming
the file that could not be written.

Seals. A JSON record may carry a seal (:func:`sealed`): the SHA-256 of its own content and of
files beside it, so that an edit of any of them is found (:func:`check_seal`, a
:class:`SealError` naming the file that changed). Which files carry one, and what a file without one
may be taken for, is :mod:`conevo.seals`.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import sys
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from conevo.validation import InputError

_CHECKSUM = "__sha256__"
_TMP_PREFIX, _TMP_SUFFIX = ".", ".tmp"
# mkstemp creates files readable by their owner only; written files get the usual mode instead
_UMASK = os.umask(0)
os.umask(_UMASK)
_MODE = 0o666 & ~_UMASK
#: Deepest nesting of lists and tables a JSON or TOML file may have (what conevo writes has 4
#: levels at most): deeper input would exhaust Python's recursion in the code that reads it.
MAX_DEPTH = 32

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def is_temporary(path: str | Path) -> bool:
    """Whether ``path`` is the temporary of an atomic write (left behind only by a kill)."""
    name = Path(path).name
    return name.startswith(_TMP_PREFIX) and name.endswith(_TMP_SUFFIX)


def _named(exc: OSError, path: Path) -> OSError:
    """The same error (same errno, same subclass) naming the file being written."""
    return OSError(exc.errno, exc.strerror, str(path))


def atomic_write(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (write, fsync, rename, fsync the folder)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f"{_TMP_PREFIX}{path.name}.",
                                   suffix=_TMP_SUFFIX)
    except OSError as exc:
        raise _named(exc, path) from None
    try:
        os.fchmod(fd, _MODE)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _named(exc, path) from None
        raise
    try:
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError as exc:
        raise _named(exc, path) from None
    return path


def output_path(path: str | Path, option: str = "--out") -> Path:
    """``path`` as a folder to write into; a ``ValueError`` naming it when it is empty (which
    would mean the current folder) or names a file."""
    if not str(path).strip():
        raise InputError(f"{option} is empty: name a folder")
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{option} {folder} is a file, not a folder")
    return folder


def output_folder(path: str | Path, option: str = "--out") -> Path:
    """:func:`output_path`, created if needed; a ``ValueError`` naming it when it lies below
    a file or cannot be created (a read-only file system, no permission)."""
    folder = output_path(path, option)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise InputError(f"{option} {folder}: a part of the path is a file") from None
    except OSError as exc:
        raise InputError(f"{option} {folder}: cannot create it ({exc.strerror})") from None
    return folder


def read_text(path: str | Path) -> str:
    """The text of a UTF-8 file; a missing one raises ``FileNotFoundError`` naming it, any
    other content (a binary file) a ``ValueError`` naming it."""
    path = Path(path)
    try:
        return path.read_bytes().decode()
    except FileNotFoundError:
        raise FileNotFoundError(f"no such file: {path}") from None
    except IsADirectoryError:
        raise InputError(f"{path}: a folder, not a file") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start})") from None


def _check_depth(obj: Any, source: str) -> None:
    """``ValueError`` naming ``source`` when ``obj`` nests lists and tables deeper than
    :data:`MAX_DEPTH` (walked without recursion)."""
    todo = [(obj, 1)]
    while todo:
        item, depth = todo.pop()
        if isinstance(item, (dict, list)):
            if depth > MAX_DEPTH:
                raise InputError(f"{source}: nested deeper than {MAX_DEPTH} levels")
            todo.extend((v, depth + 1) for v in (item.values() if isinstance(item, dict)
                                                  else item))


def _parsed(loads: Callable[[str], Any], errors: type[Exception], text: str, source: str,
            says: Callable[[Any], str]) -> Any:
    """``loads(text)``, its ``errors`` and a recursion that runs out (input nested too deep)
    raised as a ``ValueError`` naming ``source`` (``says(error)`` words the first)."""
    try:
        obj = loads(text)
    except errors as exc:
        raise InputError(says(exc)) from None
    except RecursionError:
        raise InputError(f"{source}: nested deeper than {MAX_DEPTH} levels") from None
    _check_depth(obj, source)
    return obj


def parse_json(text: str, source: str) -> Any:
    """The JSON value of ``text``; ``ValueError`` naming ``source`` (a file, an array of a
    file) when it is not JSON or is nested too deep."""
    return _parsed(json.loads, json.JSONDecodeError, text, source,
                   lambda exc: f"{source}: not valid JSON ({exc.msg})")


def parse_toml(text: str, source: str) -> dict[str, Any]:
    """The tables of the TOML ``text``; ``ValueError`` naming ``source`` (``profile X``,
    ``readings file X``) when it is not TOML or is nested too deep."""
    return _parsed(tomllib.loads, tomllib.TOMLDecodeError, text, source,
                   lambda exc: f"{source} is not valid TOML: {exc}")


def save_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON, atomically."""
    return atomic_write(path, (json.dumps(obj, indent=2, sort_keys=True) + "\n").encode())


def load_json(path: str | Path) -> Any:
    """Read a JSON file; a missing or damaged one raises an error naming it."""
    path = Path(path)
    try:
        text = read_text(path)
    except ValueError as exc:
        raise InputError(f"damaged file {exc}") from None
    return parse_json(text, f"damaged file {path}")


def load_object(path: str | Path, keys: tuple[str, ...] = ()) -> dict[str, Any]:
    """A JSON file that must hold an object with ``keys``; anything else is named damaged."""
    obj = load_json(path)
    if not isinstance(obj, dict):
        raise InputError(f"damaged file {path}: not a JSON object")
    lacking = [k for k in keys if k not in obj]
    if lacking:
        raise InputError(f"damaged file {path}: no {lacking[0]!r}")
    return obj


def file_digest(path: str | Path) -> str:
    """SHA-256 of a file's bytes; a missing file raises ``ValueError`` naming it."""
    path = Path(path)
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except FileNotFoundError:
        raise InputError(f"{path} is missing") from None


def _object_digest(obj: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(without_seal(obj), sort_keys=True).encode()).hexdigest()


class SealError(InputError):
    """A sealed file that changed, or lost its seal, after it was written; ``path`` is that
    file."""

    def __init__(self, path: Path, message: str) -> None:
        super().__init__(message)
        self.path = path


def sealed(obj: dict[str, Any], folder: str | Path, files: tuple[str, ...] = ()
           ) -> dict[str, Any]:
    """``obj`` with a seal: the SHA-256 of its own content and of each of ``files`` (paths
    relative to ``folder``, the folder ``obj`` is written into), so that an edit of any of them
    after the seal is found by :func:`check_seal`."""
    seal = {name: file_digest(_beside(Path(folder), name)) for name in files}
    return {**obj, _CHECKSUM: {**seal, "": _object_digest(obj)}}


def _beside(folder: Path, name: str) -> Path:
    """The file ``name`` (a path relative to ``folder``, ``../study.json`` for one) without
    ``..`` in it, so that it is found whether or not ``folder`` exists yet."""
    return Path(os.path.normpath(folder / name))


def is_sealed(obj: dict[str, Any]) -> bool:
    """Whether a JSON object carries the seal of :func:`sealed`."""
    return _CHECKSUM in obj


def check_seal(path: str | Path, obj: dict[str, Any], required: str | None = None) -> bool:
    """Verify the seal of the JSON object ``obj`` read from ``path`` (its files are named
    relative to its folder): ``True`` if it and every sealed file are as they were, ``False``
    if it has none and none is ``required`` (``required`` says why one is: the message of
    the :class:`SealError` raised without one); a :class:`SealError` naming the file that
    changed or is missing otherwise."""
    path = Path(path)
    seal = obj.get(_CHECKSUM)
    if seal is None:
        if required is not None:
            raise SealError(path, f"damaged file {path}: it carries no seal, although "
                                  f"{required} (removed by an edit?)")
        return False
    if not isinstance(seal, dict) or not all(isinstance(v, str) for v in seal.values()):
        raise SealError(path, f"damaged file {path}: its checksum is not a table of digests")
    if seal.get("") != _object_digest(obj):
        raise SealError(path, f"damaged file {path}: checksum mismatch (edited after it was "
                              "written)")
    for name, digest in seal.items():
        if not name:
            continue
        other = _beside(path.parent, name)
        try:
            changed = file_digest(other) != digest
        except ValueError as exc:
            raise SealError(other, str(exc)) from None
        if changed:
            raise SealError(other, f"damaged file {other}: checksum mismatch (edited after "
                                   f"{path.name} was written)")
    return True


def without_seal(obj: dict[str, Any]) -> dict[str, Any]:
    """``obj`` less its seal: what it records."""
    return {k: v for k, v in obj.items() if k != _CHECKSUM}


def read_csv(path: str | Path, columns: tuple[str, ...]) -> list[dict[str, str]]:
    """The rows of a CSV file with a header that holds ``columns`` (it may hold more); a
    missing column, a row of the wrong length or a binary file is named damaged."""
    path = Path(path)
    try:
        text = read_text(path)
    except ValueError as exc:
        raise InputError(f"damaged file {exc}") from None
    reader = csv.DictReader(io.StringIO(text, newline=""))
    missing = [c for c in columns if c not in (reader.fieldnames or ())]
    if missing:
        raise InputError(f"damaged file {path}: no column {missing[0]!r}")
    rows = []
    try:
        for row in reader:
            if None in row or None in row.values():
                raise InputError(f"damaged file {path}, line {reader.line_num}: "
                                 f"{len(reader.fieldnames)} values expected")
            rows.append(row)
    except csv.Error as exc:
        raise InputError(f"damaged file {path}, line {reader.line_num}: {exc}") from None
    return rows


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def save_npz(path: str | Path, arrays: dict[str, np.ndarray]) -> Path:
    """Write named arrays as a compressed ``.npz`` with a checksum, atomically."""
    arrays = {k: np.asarray(v) for k, v in arrays.items()}
    if any(a.dtype == object for a in arrays.values()):
        raise InputError("object arrays cannot be stored (they would need pickling)")
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays, **{_CHECKSUM: np.array(_digest(arrays))})
    return atomic_write(path, buf.getvalue())


def npz_bytes(path: Path) -> int:
    """Bytes the arrays of the archive ``path`` take once read, from their headers alone (a
    small file may decompress to a huge array); ``ValueError`` naming a damaged one."""
    total = 0
    try:
        with zipfile.ZipFile(path) as archive:
            for member in archive.namelist():
                with archive.open(member) as f:
                    version = np.lib.format.read_magic(f)
                    read = np.lib.format.read_array_header_1_0 if version == (1, 0) \
                        else np.lib.format.read_array_header_2_0
                    shape, _, dtype = read(f)
                total += int(np.prod(shape, dtype=object)) * dtype.itemsize
    except Exception as exc:  # zip or header damage: name the file, never use it
        raise InputError(f"damaged file {path}: {type(exc).__name__}") from None
    return total


def _size(nbytes: int) -> str:
    """``nbytes`` in MiB or, from 1 GiB on, in GiB, for messages."""
    return f"{nbytes / 2**20:,.1f} MiB" if nbytes < 2**30 else f"{nbytes / 2**30:,.1f} GiB"


def load_npz(path: str | Path, max_bytes: int | None = None) -> dict[str, np.ndarray]:
    """Read an archive written by :func:`save_npz` and verify its checksum; with ``max_bytes``,
    an archive whose arrays would take more is refused before any is read."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such file: {path}")
    if max_bytes is not None and (size := npz_bytes(path)) > max_bytes:
        raise InputError(f"{path}: its arrays would need {_size(size)} of memory, more than "
                         f"the {_size(max_bytes)} it may have")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except Exception as exc:  # zip or header damage: name the file, never use it
        raise InputError(f"damaged file {path}: {type(exc).__name__}") from None
    stored = arrays.pop(_CHECKSUM, None)
    if stored is None or str(stored) != _digest(arrays):
        raise InputError(f"damaged file {path}: checksum mismatch")
    return arrays
