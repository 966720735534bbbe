"""Class 1: results that would be quietly wrong are refused, recreated or said to be missing.

Each case of ``CASES`` is a function ``case(tmp_path, copy_of, finished, study, conevo)`` that
builds the situation, runs conevo and asserts the outcome; checkpoints that are not the run's
own and team files with non-finite weights have parametrised tests of their own.
"""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conevo.experiments.folders import FolderLock
from conevo.storage import load_npz, save_npz
from tests.robustness.helpers import (
    ROOT,
    assert_same_run,
    died_after_generation_4,
    evolve_args,
    one_line,
    team_arrays,
)


def resume(conevo, method, folder, seed=3):
    code, _, err = conevo(*evolve_args(method, seed, folder), "--resume")
    assert code == 0, err
    return err


def another_runs_checkpoint(run, finished):
    shutil.copy(finished("neat", seed=5) / "checkpoints" / "gen_000004.npz",
                run / "checkpoints")


def an_older_checkpoint_renamed(run, finished):
    checkpoints = run / "checkpoints"
    (checkpoints / "gen_000002.npz").rename(checkpoints / "gen_000004.npz")


#: (method, spoil(run, finished), what stderr says): a run that died after generation 4 finds
#: a newest checkpoint that is not its own; it must be named and skipped.
FOREIGN_CHECKPOINTS = [
    ("neat", another_runs_checkpoint, "gen_000004.npz: it belongs to another run"),
    ("cone2", an_older_checkpoint_renamed, "gen_000004.npz: it holds generation 2, not 4"),
]


@pytest.mark.parametrize("method, spoil, message", FOREIGN_CHECKPOINTS,
                         ids=[c[1].__name__ for c in FOREIGN_CHECKPOINTS])
def test_a_checkpoint_not_of_this_run_is_skipped(method, spoil, message, copy_of, finished,
                                                 conevo):
    run = copy_of(method)
    died_after_generation_4(run)
    spoil(run, finished)
    assert message in resume(conevo, method, run)
    assert_same_run(run, finished(method))


def report_without_controls(tmp_path, copy_of, finished, study, conevo):
    copy = tmp_path / "study"
    shutil.copytree(study, copy)
    shutil.rmtree(copy / "controls")
    code, out, err = conevo("report", copy, "--out", tmp_path / "report")
    assert code == 0 and "C1 " in out
    assert "controls/floor_envNN.json is missing for environment 1" in err
    assert "controls/ceiling_envNN.json is missing" in err
    text = (tmp_path / "report" / "report.md").read_text()
    assert "undecided: no random floor" in text and "**Missing controls.**" in text
    assert "0.000 | undecided: both at the random floor" not in text


def two_processes_on_one_folder(tmp_path, copy_of, finished, study, conevo):
    folder = tmp_path / "run"
    argv = [sys.executable, "-m", "conevo", *evolve_args("neat", 3, folder),
            "--set", "generations=30", "--set", "task.iterations=150"]
    procs = [subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True) for _ in range(2)]
    outcomes = sorted((p.wait(timeout=300), p.stderr.read()) for p in procs)
    assert [code for code, _ in outcomes] == [0, 2], outcomes
    assert one_line(outcomes[1][1], str(folder))  # in use, or already holding the run


def a_held_folder_is_refused(tmp_path, copy_of, finished, study, conevo):
    folder = tmp_path / "run"
    folder.mkdir()
    with FolderLock(folder):
        code, _, err = conevo(*evolve_args("cone2", 3, folder))
        assert code == 2 and one_line(err, f"in use by another conevo process (pid "
                                           f"{os.getpid()})")
        code, _, err = conevo("study", "--profile", "smoke", "--envs", "1", "--runs", "1",
                              "--out", folder, "--quiet")
        assert code == 2 and one_line(err, "in use by another conevo process")
    assert not (folder / "config.json").exists()


def the_lock_of_a_killed_process_is_taken_over(tmp_path, copy_of, finished, study, conevo):
    folder = tmp_path / "run"
    folder.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time; "
                               "from conevo.experiments.folders import FolderLock; "
                               f"FolderLock({str(folder)!r}).__enter__(); print(flush=True); "
                               "time.sleep(600)"], cwd=ROOT, stdout=subprocess.PIPE)
    assert holder.stdout.readline() == b"\n"  # the lock is taken
    code, _, err = conevo(*evolve_args("neat", 3, folder))
    assert code == 2 and f"pid {holder.pid}" in err
    holder.kill()  # SIGKILL: the lock file stays, with the dead holder's pid
    holder.wait()
    resume(conevo, "neat", folder)
    assert_same_run(folder, finished("neat"))


@pytest.mark.parametrize("method, array, value", [
    ("cone2", "net_w_in", np.nan), ("cone2", "net_b_out", np.inf),
    ("neat", "net_in_w", -np.inf), ("neat", "net_in_w", np.nan)])
def test_non_finite_weights_are_refused(copy_of, conevo, method, array, value):
    team = copy_of(method) / "fittest_team.npz"
    arrays = load_npz(team)
    arrays[array] = arrays[array].copy()
    arrays[array].flat[0] = value
    save_npz(team, arrays)  # a valid checksum: the damage is in the numbers
    code, _, err = conevo("simulate", "--env", "1", "--controller", team)
    assert code == 2 and one_line(err, f"{team}") and "NaN or infinite" in err


def deleted_team_of_a_finished_run(tmp_path, copy_of, finished, study, conevo):
    run = copy_of("cone2")
    (run / "fittest_team.npz").unlink()
    err = resume(conevo, "cone2", run)
    assert "fittest_team.npz is missing" in err and "running cone2-3 again" in err
    assert_same_run(run, finished("cone2"))
    assert json.loads((run / "final.json").read_text()) == \
        json.loads((finished("cone2") / "final.json").read_text())  # the clock too


def deleted_final_of_a_finished_run(tmp_path, copy_of, finished, study, conevo):
    run = copy_of("neat")
    (run / "final.json").unlink()
    assert "final.json is missing" in resume(conevo, "neat", run)
    assert_same_run(run, finished("neat"))


def final_of_another_run(tmp_path, copy_of, finished, study, conevo):
    run = copy_of("neat")
    shutil.copy(finished("neat", seed=5) / "final.json", run)
    assert "belongs to another run (seed 5, not 3)" in resume(conevo, "neat", run)
    assert_same_run(run, finished("neat"))


def deleted_team_in_a_study(tmp_path, copy_of, finished, study, conevo):
    copy = tmp_path / "study"
    shutil.copytree(study, copy)
    run = copy / "runs" / "env01-neat-run00"
    (run / "fittest_team.npz").unlink()
    code, _, err = conevo("study", "--profile", "smoke", "--envs", "1", "--runs", "1",
                          "--seed", "4", "--quiet", "--out", copy, "--resume")
    assert code == 0 and "running env01-neat-run00 again" in err
    assert_same_run(run, study / "runs" / run.name)
    assert (team_arrays(run)["team"] == team_arrays(study / "runs" / run.name)["team"]).all()


CASES = {f.__name__: f for f in (
    report_without_controls, two_processes_on_one_folder,
    a_held_folder_is_refused, the_lock_of_a_killed_process_is_taken_over,
    deleted_team_of_a_finished_run, deleted_final_of_a_finished_run, final_of_another_run,
    deleted_team_in_a_study)}


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_no_result_is_silently_wrong(case, tmp_path, copy_of, finished, study, conevo):
    CASES[case](tmp_path, copy_of, finished, study, conevo)
