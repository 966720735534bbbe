"""Class 12 (issue 35): a study on a real Ray cluster of two nodes, one of them lost mid-study.

Two ``ray start`` processes on this machine are the cluster: a head and a second node of one
CPU each, their own process groups, ports and temporary folder (so that no other Ray instance
of the machine is touched or found). ``conevo study --ray ADDRESS`` runs across both, the study
folder a path both reach; when the second node is running a run past its first checkpoint, the
node is killed (every process of it, ``SIGKILL``), and the study must still finish (Ray retries
the run on the head, which resumes it from its newest checkpoint) or, where the retries run
out, resume; either way its files must be those of the study run by one process, bit for bit
(the clock aside). Skipped only where Ray is not installed.
"""

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from conevo.cli import main
from conevo.storage import read_csv
from tests.robustness.helpers import ROOT, assert_same_run, without_clock

pytest.importorskip("ray")
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("ray")]

#: The study: one CONE-2 and one NEAT run, long enough (about 4 and 9 s on one core) for the
#: second node to be killed in the middle of its run.
STUDY = ["--envs", "1", "--methods", "cone2,neat", "--runs", "1", "--profile", "smoke",
         "--seed", "3", "--set", "generations=60", "--set", "task.model=plausible",
         "--set", "task.iterations=1000", "--set", "team_trials_per_generation=48", "--quiet"]
#: The ports ``ray start`` opens besides the head's own, one of each per node.
NODE_PORTS = ("--node-manager-port", "--object-manager-port", "--dashboard-agent-listen-port",
              "--dashboard-agent-grpc-port", "--metrics-export-port", "--runtime-env-agent-port")


def free_ports(count):
    """``count`` ports no process listens on now."""
    sockets = [socket.socket() for _ in range(count)]
    for s in sockets:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return ports


def ray_start(*options):
    """One node: ``ray start`` in a session of its own (its pid is the session's id, which
    every process of the node keeps; Ray's workers each make a process group of their own),
    returned once the node is up."""
    ports = free_ports(len(NODE_PORTS))
    argv = [sys.executable, "-m", "ray.scripts.scripts", "start", "--num-cpus=1",
            "--node-ip-address=127.0.0.1", "--object-store-memory=100000000",
            "--disable-usage-stats", *options,
            *(f"{name}={port}" for name, port in zip(NODE_PORTS, ports))]
    node = subprocess.Popen(argv, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "RAY_USAGE_STATS_ENABLED": "0"})
    out, _ = node.communicate(timeout=120)
    assert node.returncode == 0, out
    return node.pid


def session_of(pid):
    try:
        return os.getsid(pid)
    except ProcessLookupError:
        return None


def kill_session(session):
    """SIGKILL every process of ``session``: a node lost with its machine."""
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
                if int(fields[3]) == session:
                    os.kill(int(entry.name), signal.SIGKILL)
            except (OSError, IndexError):
                continue


def running_runs(study):
    """Run folder -> session of the live process that holds it (its worker's node)."""
    found = {}
    for lock in (study / "runs").glob("*/.lock"):
        text = lock.read_text().strip()
        if text.isdigit() and (session := session_of(int(text))) is not None:
            found[lock.parent.name] = session
    return found


def rows(path):
    return len(path.read_text().splitlines()) - 1 if path.exists() else 0


@pytest.fixture
def cluster():
    """A head and a second node; yields (address, head's session, second node's session)."""
    temp = Path(tempfile.mkdtemp(prefix="cr", dir="/tmp"))  # Ray's socket paths must be short
    sessions = []
    try:
        gcs, = free_ports(1)
        sessions.append(ray_start("--head", f"--port={gcs}", "--include-dashboard=false",
                                  f"--temp-dir={temp}"))
        address = f"127.0.0.1:{gcs}"
        sessions.append(ray_start(f"--address={address}"))
        yield address, *sessions
    finally:
        for session in sessions:
            kill_session(session)
        shutil.rmtree(temp, ignore_errors=True)


def test_a_study_on_two_nodes_losing_one_gives_the_results_of_one_process(cluster, tmp_path):
    address, head, second = cluster
    reference = tmp_path / "serial"
    assert main(["study", *STUDY, "--out", str(reference)]) == 0
    study = tmp_path / "cluster"
    argv = [sys.executable, "-m", "conevo", "study", *STUDY, "--ray", address,
            "--out", str(study)]
    start, seen = time.monotonic(), {}
    with open(tmp_path / "driver.log", "w") as log:
        driver = subprocess.Popen(argv, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)
        while driver.poll() is None and time.monotonic() - start < 180:
            held = running_runs(study) if (study / "runs").exists() else {}
            seen.update({run: node for run, node in held.items() if node in (head, second)})
            if head in held.values() and any(
                    node == second and rows(study / "runs" / run / "metrics.csv") >= 3
                    for run, node in held.items()):
                break
            time.sleep(0.1)
        assert set(seen.values()) == {head, second}, f"the runs did not use both nodes: {seen}"
        cut = [run for run, node in seen.items() if node == second]
        assert not any((study / "runs" / run / "final.json").exists() for run in cut)
        lost = time.monotonic() - start
        kill_session(second)
        driver.wait(timeout=300)
    finished = time.monotonic() - start
    if driver.returncode != 0:  # the retries ran out: a resume must finish the study
        resumed = subprocess.run([*argv, "--resume"], cwd=ROOT, capture_output=True, text=True,
                                 timeout=300)
        assert resumed.returncode == 0, resumed.stderr
    print(f"cluster study: second node lost at {lost:.1f} s, finished at {finished:.1f} s "
          f"(rc {driver.returncode}{', then resumed' if driver.returncode else ''}); runs on "
          f"the head: {sorted(r for r, n in seen.items() if n == head)}, on the second node: "
          f"{sorted(r for r, n in seen.items() if n == second)}")
    assert without_clock(read_csv(study / "results.csv", ())) == \
        without_clock(read_csv(reference / "results.csv", ()))
    for run in sorted((reference / "runs").iterdir()):
        assert_same_run(study / "runs" / run.name, run)
