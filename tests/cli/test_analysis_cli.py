"""``conevo reproduce``, ``report`` and ``replay``: outputs, and one-line errors with exit 2."""

import json
import shutil

import pytest

from conevo.cli import main
from conevo.experiments.run import SEALED_FILES
from conevo.storage import sealed, without_seal


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """A smoke study of environment 1 made by ``conevo reproduce``."""
    out = tmp_path_factory.mktemp("reproduce") / "study"
    code = main(["reproduce", "--profile", "smoke", "--envs", "1", "--runs", "2",
                 "--out", str(out), "--quiet"])
    assert code == 0
    return out


def test_reproduce_writes_the_study_and_its_report(study, conevo):
    assert (study / "results.csv").exists() and (study / "report" / "report.md").exists()
    assert (study / "report" / "figure4.png").stat().st_size > 0
    code, out, _ = conevo("reproduce", "--profile", "smoke", "--envs", "1", "--runs", "2",
                       "--out", study, "--quiet", "--resume")
    assert code == 0
    lines = out.splitlines()
    assert lines[0] == ("above the random floor (p < 0.05): CONE-2 in 0 of 1 environments; "
                        "NEAT in 0 of 1 environments")   # nothing learns in a smoke run
    assert [line.split()[0] for line in lines[1:6]] == [f"C{i}" for i in range(1, 6)]


def test_reproduce_refuses_to_overwrite_a_study(study, conevo):
    code, _, err = conevo("reproduce", "--profile", "smoke", "--envs", "1", "--runs", "2",
                       "--out", study, "--quiet")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "--resume" in err


def test_report_of_a_study(study, tmp_path, conevo):
    code, out, _ = conevo("report", study, "--out", tmp_path / "r")
    assert code == 0 and "C5 " in out and (tmp_path / "r" / "stats.csv").exists()
    (tmp_path / "file").write_text("keep me")
    code, _, err = conevo("report", study, "--out", tmp_path / "file")
    assert code == 2 and "is a file" in err and (tmp_path / "file").read_text() == "keep me"


def test_replay_writes_a_gif(study, tmp_path, conevo):
    gif = tmp_path / "team.gif"
    code, out, _ = conevo("replay", study / "runs" / "env01-cone2-run00", "--gif", gif,
                       "--frames", "10", "--json")
    result = json.loads(out)
    assert code == 0 and gif.stat().st_size > 1000
    assert result["matches_final"] is True and result["scene"] == "evaluation lifetime 1"
    assert len(result["labels"]) == result["robots"]
    code, out, _ = conevo("replay", study / "runs" / "env01-neat-run01", "--gif", gif,
                       "--frames", "5", "--seed", "7", "--labels", "lifetime")
    assert code == 0 and "seed 7" in out and "labels (lifetime)" in out


def test_replay_notices_a_final_json_that_disagrees(study, tmp_path, conevo, monkeypatch):
    run_dir = tmp_path / "run"
    shutil.copytree(study / "runs" / "env01-neat-run00", run_dir)
    final = without_seal(json.loads((run_dir / "final.json").read_text()))
    final["team_fitness_per_lifetime"][0] += 0.5  # as another version of the code gives it
    (run_dir / "final.json").write_text(json.dumps(sealed(final, run_dir, SEALED_FILES)))
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    before = sorted(p.name for p in run_dir.rglob("*"))
    code, out, _ = conevo("replay", run_dir, "--frames", "3")
    assert code == 0 and "warning" in out
    # by default in the current folder, never in the run folder (a committed one, perhaps)
    assert [p.name for p in here.iterdir()] == ["replay-run.gif"] and "replay-run.gif" in out
    assert sorted(p.name for p in run_dir.rglob("*")) == before


def damaged_copy(study, tmp_path, damage):
    copy = tmp_path / "study"
    shutil.copytree(study, copy)
    damage(copy)
    return copy


@pytest.mark.parametrize("damage, culprit", [
    (lambda s: (s / "results.csv").write_text("env,method\n1,cone2\n"), "results.csv"),
    (lambda s: (s / "results.csv").write_text("env,method,run,team_fitness\nx,neat,0,1\n"),
     "results.csv"),
    (lambda s: (s / "results.csv").unlink(), "results.csv"),
    (lambda s: (s / "study.json").write_text("{"), "study.json"),
    (lambda s: (s / "runs" / "env01-neat-run01" / "metrics.csv").unlink(), "metrics.csv"),
    (lambda s: (s / "runs" / "env01-cone2-run00" / "homogeneous.json").write_text("[]"),
     "homogeneous.json"),
    (lambda s: (s / "controls" / "floor_env01.json").write_text("nope"), "floor_env01.json"),
])
def test_damaged_studies_are_one_line_and_exit_2(study, tmp_path, conevo, damage, culprit):
    copy = damaged_copy(study, tmp_path, damage)
    code, _, err = conevo("report", copy, "--out", tmp_path / "r")
    assert code == 2 and len(err.strip().splitlines()) == 1 and culprit in err, err
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("argv, culprit", [
    (["report", "/no/such/study", "--out", "/tmp/x"], "/no/such/study"),
    (["replay", "/no/such/run"], "/no/such/run"),
    (["replay", ".", "--labels", "mood"], "--labels"),
    (["reproduce", "--profile", "nonsense", "--out", "/tmp/x"], "nonsense"),
])
def test_bad_input_is_one_line_and_exit_2(conevo, argv, culprit):
    code, _, err = conevo(*argv)
    assert code == 2 and len(err.strip().splitlines()) == 1 and culprit in err, err


def test_replay_of_an_unfinished_run(study, tmp_path, conevo):
    run_dir = tmp_path / "run"
    shutil.copytree(study / "runs" / "env01-cone2-run00", run_dir)
    (run_dir / "final.json").unlink()
    code, _, err = conevo("replay", run_dir)
    assert code == 2 and "not finished" in err
