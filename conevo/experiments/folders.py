"""Run and study folders: claiming a folder for one process, and clearing what a killed
process left behind.

A folder is claimed with an exclusive ``flock`` on ``FOLDER/.lock`` for as long as a run or a
study writes into it, so two processes never write one folder at once: the second is refused
with the process id of the first. The kernel releases the lock when its process ends, however
it ends (``kill -9`` included), so the lock of a dead process is free and the next process
simply takes it; the file itself stays, and is no part of the results.

Nothing is followed through a link out of a claimed folder: a lock that is a symbolic link, a
hard link or not a plain file is refused (writing the holder's pid into it would change a file
elsewhere), and so is a sub-folder conevo writes into (a run's ``checkpoints``, a study's
``controls``, ``runs`` and run folders) that is a symbolic link, before anything in it is
written or deleted. The folder a user names (``--out``) may itself be a link.
"""

from __future__ import annotations

import fcntl
import os
import stat
from collections.abc import Iterable
from pathlib import Path

from conevo.storage import is_temporary
from conevo.validation import InputError

#: The lock file of a claimed folder.
LOCK = ".lock"


class FolderLock:
    """``with FolderLock(folder, inside):`` holds the folder for this process; ``inside`` are
    the sub-folders (paths relative to it) that conevo writes into and that must not be links
    (see the module doc)."""

    def __init__(self, folder: Path, inside: Iterable[str | Path] = ()) -> None:
        self.path = Path(folder) / LOCK
        self.inside = list(inside)
        self._fd: int | None = None

    def __enter__(self) -> FolderLock:
        try:  # never through a link; a FIFO put in its place must not block the open
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK,
                         0o666)
        except OSError as exc:
            if os.path.islink(self.path):
                raise _linked(self.path) from None
            raise self._unwritable(exc) from None
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode) or info.st_nlink != 1:
            os.close(fd)
            raise InputError(f"{self.path} is not a plain file of its own (a hard link, or a "
                             "device): remove it") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
            os.close(fd)
            raise InputError(f"{self.path.parent} is in use by another conevo process"
                             f"{f' (pid {holder})' if holder else ''}: wait for it to end, "
                             "or choose another --out") from None
        except OSError as exc:  # a file system without locks (some network mounts)
            os.close(fd)
            raise InputError(f"{self.path.parent}: cannot lock it ({exc.strerror})") from None
        try:
            refuse_links(self.path.parent, self.inside)
        except ValueError:
            os.close(fd)
            raise
        try:  # the holder's pid, for the message above
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        except OSError as exc:
            os.close(fd)
            raise self._unwritable(exc) from None
        self._fd = fd
        return self

    def _unwritable(self, exc: OSError) -> InputError:
        return InputError(f"{self.path.parent}: cannot write into it ({exc.strerror})")

    def __exit__(self, *exc: object) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the only descriptor releases the lock
            self._fd = None


def _linked(path: Path) -> InputError:
    return InputError(f"{path} is a link (to {os.readlink(path)}): conevo writes nothing "
                      f"through a link out of {path.parent}; replace it with a folder or file "
                      "of its own")


def refuse_links(folder: Path, inside: Iterable[str | Path]) -> None:
    """``ValueError`` naming the first of ``inside`` (paths relative to ``folder``, the
    sub-folders conevo writes into) that is a symbolic link."""
    for name in inside:
        if os.path.islink(Path(folder) / name):
            raise _linked(Path(folder) / name)


def clear_leftovers(*folders: Path) -> None:
    """Delete the temporaries of atomic writes that a killed process left in ``folders`` (call
    it holding their lock: no live writer can own them)."""
    for folder in folders:
        if folder.is_dir():
            for path in folder.iterdir():
                if is_temporary(path) and path.is_file():
                    path.unlink(missing_ok=True)


def stray_files(folder: Path) -> list[str]:
    """Names in ``folder`` other than its lock (what makes it not a fresh folder)."""
    return sorted(p.name for p in folder.iterdir() if p.name != LOCK)
