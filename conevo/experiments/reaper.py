"""The processes of a study's local Ray instance end with the study, however it ends.

``conevo study --ray local`` starts a Ray instance from its own process: the GCS, the raylet,
two agents and the workers that run its tasks. Ray ends the GCS and the raylet with the study's
process, and each task's worker ends with its raylet (:mod:`conevo.experiments.executors`),
but Ray's dashboard and runtime-env agents, once their raylet is gone, wait up to a minute for
the dead GCS before they exit. The reaper is a process the study starts before Ray: it records
every descendant of the study as it appears and, when the study's process ends (``kill -9``
included: its end of the pipe to the reaper closes), kills those still alive, then exits::

    python -m conevo.experiments.reaper PID     # PID: the study's process; stdin: its pipe

A line on stdin asks the reaper to record the descendants at once; it answers with a line when
it has (the study asks after starting Ray, so that none is missed however soon it is killed).
"""

from __future__ import annotations

import os
import select
import signal
import sys

#: Seconds between two records of the study's descendants.
WATCH_S = 0.2


def process_table() -> dict[int, tuple[int, int]]:
    """Every process: pid -> (parent pid, start time in clock ticks since boot); none where
    there is no ``/proc`` (not Linux: the reaper then records nothing)."""
    table: dict[int, tuple[int, int]] = {}
    if not os.path.isdir("/proc"):
        return table
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            try:
                with open(f"/proc/{entry.name}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:  # it ended meanwhile
                continue
            table[int(entry.name)] = (int(fields[1]), int(fields[19]))
    return table


def descendants(root: int) -> dict[int, int]:
    """The live descendants of process ``root``: pid -> start time (which tells a process
    from a later one that reuses its pid)."""
    table = process_table()
    children: dict[int, list[int]] = {}
    for pid, (parent, _) in table.items():
        children.setdefault(parent, []).append(pid)
    found: dict[int, int] = {}
    todo = [root]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in found:
                found[child] = table[child][1]
                todo.append(child)
    return found


def reap(study: int) -> None:
    """Record the descendants of ``study`` until stdin closes, then kill those still alive."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C ends the study, and so the reaper
    seen: dict[int, int] = {}
    while True:
        asked, _, _ = select.select([sys.stdin], [], [], WATCH_S)
        seen.update(descendants(study))
        if asked:
            if not sys.stdin.readline():
                break
            sys.stdout.write("\n")
            sys.stdout.flush()
    me, table = os.getpid(), process_table()
    for pid, start in seen.items():
        if pid != me and table.get(pid, (0, None))[1] == start:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


if __name__ == "__main__":
    reap(int(sys.argv[1]))
