"""Run a conevo command and SIGKILL it at a chosen point of one of its file writes.

    python -m tests.robustness.faults NAME:N:PHASE -- ARGUMENTS...

runs ``conevo ARGUMENTS`` in this process and kills it (``SIGKILL``, as ``kill -9`` or the
out-of-memory killer would) during its N-th atomic write of a file called NAME, at PHASE:

``partial``   half of the file's bytes are in its temporary, which is not renamed yet;
``complete``  the temporary is whole and synced, not renamed yet;
``renamed``   the file is in place, its folder not synced yet.

Every file conevo writes goes through :func:`conevo.storage.atomic_write`, and between two
writes nothing on disk changes, so these three phases of every write are all the states a
kill can leave behind. The command exits 0 if it ends before the point is reached.
"""

from __future__ import annotations

import os
import signal
import sys
import tempfile
from pathlib import Path

PHASES = ("partial", "complete", "renamed")


def arm(name: str, occurrence: int, phase: str) -> None:
    """Make this process kill itself at ``phase`` of its ``occurrence``-th write of ``name``."""
    if phase not in PHASES:
        raise SystemExit(f"unknown phase {phase!r}: choose from {', '.join(PHASES)}")
    seen = {"count": 0, "tmp": None}
    mkstemp, fsync, replace = tempfile.mkstemp, os.fsync, os.replace

    def die() -> None:
        os.kill(os.getpid(), signal.SIGKILL)

    def watched_mkstemp(*args, **kwargs):
        fd, tmp = mkstemp(*args, **kwargs)
        # atomic_write names its temporaries ".NAME.<random>.tmp"
        if Path(tmp).name.startswith(f".{name}.") and tmp.endswith(".tmp"):
            seen["count"] += 1
            if seen["count"] == occurrence:
                seen["tmp"] = tmp
        return fd, tmp

    def watched_fsync(fd: int) -> None:
        if phase == "partial" and seen["tmp"] and os.path.exists(seen["tmp"]) \
                and os.path.samestat(os.fstat(fd), os.stat(seen["tmp"])):
            os.ftruncate(fd, os.fstat(fd).st_size // 2)
            die()
        fsync(fd)

    def watched_replace(src, dst, *args, **kwargs):
        if str(src) == seen["tmp"] and phase == "complete":
            die()
        replace(src, dst, *args, **kwargs)
        if str(src) == seen["tmp"] and phase == "renamed":
            die()

    tempfile.mkstemp, os.fsync, os.replace = watched_mkstemp, watched_fsync, watched_replace


def main(argv: list[str]) -> int:
    point, sep, *arguments = argv
    if sep != "--":
        raise SystemExit(__doc__)
    name, occurrence, phase = point.split(":")
    arm(name, int(occurrence), phase)
    from conevo.cli import main as conevo

    return conevo(arguments)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
