"""Class 6: the workers of ``study --workers 2``, and the processes of ``study --ray local``,
stop when the study is killed with ``kill -9``, and the study resumes to the results of an
uninterrupted one.

A case is a list of ``--set`` options of a smoke study long enough to be killed mid-run.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conevo.experiments.folders import LOCK
from conevo.storage import read_csv
from tests.robustness.helpers import ROOT, STUDY, without_clock


def stat_fields(path):
    """The fields of a ``/proc/.../stat`` file after the command name (state first), or
    ``None`` when the process or thread has gone."""
    try:
        return path.read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None


def alive(pid):
    """Whether any thread of process ``pid`` runs. A zombie waiting for its reaper does not,
    but a killed process's main thread turns zombie before its other threads (Numba's) have
    ended, and the process keeps its files, and so its folder locks, until the last one has."""
    states = (stat_fields(task) for task in Path(f"/proc/{pid}/task").glob("*/stat"))
    return any(fields is not None and fields[0] not in ("Z", "X") for fields in states)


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


def assert_resumes_to_the_uninterrupted_results(conevo, argv, study, whole):
    """``conevo argv --resume`` finishes the killed ``study`` with the ``results.csv`` of the
    same study run whole in ``whole``."""
    code, _, err = conevo(*argv, "--out", study, "--resume")
    assert code == 0, err
    code, _, err = conevo(*argv, "--out", whole)
    assert code == 0, err
    assert without_clock(read_csv(study / "results.csv", ())) == \
        without_clock(read_csv(whole / "results.csv", ()))


@pytest.mark.slow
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
    assert_resumes_to_the_uninterrupted_results(conevo, argv, study, tmp_path / "whole")


def session_members(session):
    """The live processes (not zombies) of ``session``: a process that starts Ray puts every
    Ray process in its session (Ray's workers each make a process group of their own)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            fields = stat_fields(entry / "stat")
            if fields is not None and int(fields[3]) == session and fields[0] != "Z":
                found.append(int(entry.name))
    return found


@pytest.mark.slow
@pytest.mark.xdist_group("ray")
def test_a_killed_ray_study_leaves_no_process_and_no_late_write(tmp_path, conevo):
    """``kill -9`` of ``study --ray local`` mid-run: its running tasks end with it and Ray's
    other processes within seconds (issue 35: agents lived on 30 s and a task wrote for 2.5 s),
    and the study resumes to the results of an uninterrupted one."""
    pytest.importorskip("ray")
    argv = ["study", "--envs", "1", "--methods", "neat", "--runs", "2", "--profile", "smoke",
            "--seed", "3", "--set", "generations=30", "--set", "task.iterations=1000",
            "--set", "team_trials_per_generation=48", "--set", "task.model=plausible",
            "--quiet"]
    study = tmp_path / "killed"
    driver = subprocess.Popen([sys.executable, "-m", "conevo", *argv, "--ray", "local",
                               "--out", str(study)], cwd=ROOT, start_new_session=True,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    metrics = [study / "runs" / f"env01-neat-run0{i}" / "metrics.csv" for i in (0, 1)]
    assert wait_for(lambda: all(m.exists() for m in metrics), 120), "the runs did not start"
    os.kill(driver.pid, signal.SIGKILL)
    driver.wait()
    killed = time.time()
    assert wait_for(lambda: not session_members(driver.pid), 10), \
        f"Ray processes live on: {session_members(driver.pid)}"
    files = {p: p.stat().st_mtime for p in study.rglob("*") if p.is_file()}
    late = {p: t - killed for p, t in files.items() if t > killed}
    assert not late, f"written after the study was killed: {late}"
    assert not (study / "runs" / "env01-neat-run00" / "final.json").exists()
    assert_resumes_to_the_uninterrupted_results(conevo, argv, study, tmp_path / "whole")
