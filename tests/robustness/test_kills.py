"""SIGKILL at any point of a run or a study, then ``--resume``: the same results, bit for bit.

A point is a phase of one file write (``faults.py``): between writes nothing on disk changes,
so killing at the phases of each kind of write a run or a study makes reaches every kind of
state a kill can leave. Add a point to ``RUN_POINTS`` or ``STUDY_POINTS`` to extend the
class. Compared after the resume: every ``metrics.csv`` row and ``final.json`` key (the clock,
``wall_s``, aside), the arrays of ``fittest_team.npz``, ``results.csv`` and the controls, and
that no temporary is left behind.
"""

import json
import signal
import subprocess
import sys

import pytest

from conevo.storage import is_temporary, read_csv
from tests.robustness.helpers import (
    ROOT,
    STUDY,
    assert_same_run,
    evolve_args,
    one_line,
    without_clock,
)

#: Where a smoke run is killed, as (file, its n-th write, phase): a run writes config.json, a
#: metrics.csv row per generation, a checkpoint every 2 generations, then fittest_team.npz
#: and final.json.
RUN_POINTS = [
    ("config.json", 1, "partial"),
    ("config.json", 1, "complete"),
    ("config.json", 1, "renamed"),
    ("metrics.csv", 1, "partial"),
    ("metrics.csv", 2, "renamed"),
    ("gen_000002.npz", 1, "partial"),
    ("gen_000002.npz", 1, "complete"),
    ("gen_000002.npz", 1, "renamed"),
    ("metrics.csv", 4, "complete"),
    ("gen_000004.npz", 1, "renamed"),
    ("fittest_team.npz", 1, "partial"),
    ("fittest_team.npz", 1, "renamed"),
    ("final.json", 1, "complete"),
]
#: Where a serial study (one CONE-2 and one NEAT run) is killed: its own files, the runs'
#: files (config.json 1 and 2 are the first and second run's), and the controls.
STUDY_POINTS = [
    ("study.json", 1, "partial"),
    ("study.json", 1, "complete"),
    ("results.csv", 1, "renamed"),
    ("config.json", 1, "complete"),
    ("final.json", 1, "renamed"),
    ("results.csv", 2, "partial"),
    ("config.json", 2, "partial"),
    ("floor_env01.json", 1, "complete"),
    ("ceiling_env01.json", 1, "renamed"),
    ("homogeneous.json", 1, "partial"),
]


def point_id(point):
    return "{}:{}:{}".format(*point)


def kill_at(point, argv):
    """Run ``conevo argv`` in a subprocess that SIGKILLs itself at ``point``."""
    proc = subprocess.run([sys.executable, "-m", "tests.robustness.faults", point_id(point),
                           "--", *map(str, argv)], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == -signal.SIGKILL, (proc.returncode, proc.stderr)


def results(study):
    return without_clock(read_csv(study / "results.csv", ()))


@pytest.mark.slow
@pytest.mark.parametrize("method", ["cone2", "neat"])
@pytest.mark.parametrize("point", RUN_POINTS, ids=point_id)
def test_a_run_killed_anywhere_resumes_exactly(point, method, finished, tmp_path, conevo):
    argv = evolve_args(method, 3, tmp_path / "run")
    kill_at(point, argv)
    code, _, err = conevo(*argv, "--resume")
    assert code == 0, err
    assert_same_run(tmp_path / "run", finished(method))


@pytest.mark.slow
@pytest.mark.parametrize("point", STUDY_POINTS, ids=point_id)
def test_a_study_killed_anywhere_resumes_exactly(point, study, tmp_path, conevo):
    reference, study = study, tmp_path / "study"
    argv = ["study", *STUDY, "--out", study]
    kill_at(point, argv)
    code, _, err = conevo(*argv, "--resume")
    assert code == 0, err
    assert results(study) == results(reference)
    for run in sorted((reference / "runs").iterdir()):
        assert_same_run(study / "runs" / run.name, run)
    controls = sorted(p.relative_to(reference) for p in reference.rglob("*.json")
                      if p.parent.name == "controls" or p.name == "homogeneous.json")
    assert len(controls) == 3
    for name in controls:
        assert json.loads((study / name).read_text()) == json.loads((reference / name).read_text())
    assert not [p for p in study.rglob("*") if is_temporary(p)]


#: Kills after which the folder holds its configuration: a resume with ``--resume --out DIR``
#: alone takes it from there.
STORED_RUN_POINTS = [("metrics.csv", 2, "renamed"), ("gen_000002.npz", 1, "complete"),
                     ("final.json", 1, "complete")]
STORED_STUDY_POINTS = [("results.csv", 1, "renamed"), ("config.json", 2, "partial"),
                       ("homogeneous.json", 1, "partial")]


@pytest.mark.slow
@pytest.mark.parametrize("method", ["cone2", "neat"])
@pytest.mark.parametrize("point", STORED_RUN_POINTS, ids=point_id)
def test_a_killed_run_resumes_from_its_folder_alone(point, method, finished, tmp_path, conevo):
    kill_at(point, evolve_args(method, 3, tmp_path / "run"))
    code, _, err = conevo("evolve", "--resume", "--out", tmp_path / "run", "--quiet")
    assert code == 0, err
    assert_same_run(tmp_path / "run", finished(method))


@pytest.mark.slow
@pytest.mark.parametrize("point", STORED_STUDY_POINTS, ids=point_id)
def test_a_killed_study_resumes_from_its_folder_alone(point, study, tmp_path, conevo):
    kill_at(point, ["study", *STUDY, "--out", tmp_path / "study"])
    code, _, err = conevo("study", "--resume", "--out", tmp_path / "study", "--quiet")
    assert code == 0, err
    assert results(tmp_path / "study") == results(study)
    for run in sorted((study / "runs").iterdir()):
        assert_same_run(tmp_path / "study" / "runs" / run.name, run)


def test_a_run_killed_before_its_configuration_cannot_resume_alone(tmp_path, conevo):
    kill_at(("config.json", 1, "complete"), evolve_args("neat", 3, tmp_path / "run"))
    code, _, err = conevo("evolve", "--resume", "--out", tmp_path / "run")
    assert code == 2 and one_line(err, f"{tmp_path / 'run'} holds no run"), err
