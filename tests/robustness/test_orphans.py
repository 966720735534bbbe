"""Class 6: the workers of ``study --workers 2`` stop when the study is killed with
``kill -9``, and the study resumes to the results of an uninterrupted one.

A case is a list of ``--set`` options of a smoke study long enough to be killed mid-run.
"""

import os
import signal
import subprocess
import sys
import time

import pytest

from conevo.experiments.folders import LOCK
from conevo.storage import read_csv
from tests.robustness.helpers import ROOT, STUDY, without_clock


def alive(pid):
    """Whether process ``pid`` runs (a zombie waiting for its reaper does not)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def wait_for(condition, seconds):
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def worker_pids(study, parent):
    """The live processes, other than the study's, that hold its run folders."""
    pids = set()
    for lock in (study / "runs").glob(f"*/{LOCK}"):
        text = lock.read_text().strip()
        if text.isdigit() and int(text) != parent and alive(int(text)):
            pids.add(int(text))
    return pids


@pytest.mark.parametrize("settings", [
    ["generations=30", "team_trials_per_generation=40", "task.iterations=500"]])
def test_workers_stop_with_their_killed_study(settings, tmp_path, conevo):
    sets = [arg for s in settings for arg in ("--set", s)]
    argv = ["study", *STUDY, *sets]
    study = tmp_path / "killed"
    parent = subprocess.Popen([sys.executable, "-m", "conevo", *argv, "--workers", "2",
                               "--out", str(study)], cwd=ROOT, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    workers = set()

    def both_running():
        workers.update(worker_pids(study, parent.pid))
        return len(workers) == 2

    assert wait_for(both_running, 120), "the two workers did not start their runs"
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    assert wait_for(lambda: not any(alive(pid) for pid in workers), 10), "orphans live on"
    code, _, err = conevo(*argv, "--out", study, "--resume")
    assert code == 0, err
    code, _, err = conevo(*argv, "--out", tmp_path / "whole")
    assert code == 0, err
    assert without_clock(read_csv(study / "results.csv", ())) == \
        without_clock(read_csv(tmp_path / "whole" / "results.csv", ()))
