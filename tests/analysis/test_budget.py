"""The budget ladder's summary: rungs ordered by budget, the tests against the first rung, the
figures, and one-line errors for a folder that is not a ladder or holds a damaged run."""

import csv
import json
import warnings

import pytest

from conevo.analysis.budget import COLUMNS, load_ladder, write_ladder
from conevo.storage import without_seal
from tests.analysis.test_report import save_json, synthetic_study


def rung(root, cone2, neat, generations, envs=(1, 6)):
    """A hand-made study of ``generations`` x 600 team trials per run."""
    folder = synthetic_study(root, cone2=lambda e: cone2, neat=lambda e: neat,
                             control=lambda e: 0.2, runs=4, envs=envs)
    record = json.loads((folder / "study.json").read_text())
    record["profile"]["run"]["generations"] = generations
    save_json(folder / "study.json", without_seal(record))
    return folder


def unfinished(study, runs="*"):
    """The runs ``runs`` (a pattern of run folder names) of ``study`` as a study in progress
    leaves them: not finished, and not in its results.csv."""
    gone = set()
    for final in study.glob(f"runs/{runs}/final.json"):
        final.unlink()
        gone.add(final.parent.name)
    rows = rows_of(study / "results.csv")
    with open(study / "results.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(r for r in rows if "env{:02d}-{}-run{:02d}".format(
            int(r["env"]), r["method"], int(r["run"])) not in gone)


@pytest.fixture
def ladder(tmp_path):
    """Two rungs named against their order: ``a_big`` has 5 times ``b_small``'s budget, and
    CONE-2 gains 0.4 in fitness there while NEAT stays put."""
    root = tmp_path / "ladder"
    root.mkdir()
    rung(root / "b_small", cone2=0.3, neat=0.5, generations=6)
    rung(root / "a_big", cone2=0.7, neat=0.5, generations=30)
    return root


def rows_of(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_rungs_are_ordered_by_team_trials_per_run(ladder):
    rungs = load_ladder(ladder)
    assert [(r.name, r.team_trials) for r in rungs] == [("b_small", 3600), ("a_big", 18000)]


def test_the_summary_tests_each_rung_against_the_first(ladder, tmp_path):
    written = write_ladder(ladder, tmp_path / "out")
    assert [p.name for p in written] == ["ladder.csv", "ladder.png", "ladder_team_size.png",
                                         "ladder_curves.png"]
    for png in written[1:]:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = rows_of(written[0])
    assert list(rows[0]) == list(COLUMNS)
    cell = {(r["rung"], r["env"], r["method"]): r for r in rows}
    assert len(cell) == 2 * 2 * 2
    small, big = cell["b_small", "6", "cone2"], cell["a_big", "6", "cone2"]
    assert small["p_fitness_vs_first"] == "nan"
    assert float(small["fitness_mean"]) == pytest.approx(0.3, abs=0.03)
    assert float(big["fitness_mean"]) == pytest.approx(0.7, abs=0.03)
    assert float(big["p_fitness_vs_first"]) < 1e-4
    assert float(cell["a_big", "6", "neat"]["p_fitness_vs_first"]) > 0.05
    assert float(big["p_cone2_vs_neat"]) < 1e-4
    assert int(big["runs"]) == int(big["planned"]) == 4
    assert float(big["team_size_mean"]) == 10


def test_a_rung_without_finished_runs_is_left_out_of_the_figures(ladder, tmp_path):
    started = rung(ladder / "c_started", cone2=0.5, neat=0.5, generations=60, envs=(1, 6, 10))
    unfinished(started)
    rows = rows_of(write_ladder(ladder, tmp_path / "out")[0])
    assert {r["rung"] for r in rows} == {"b_small", "a_big"}
    assert {r["env"] for r in rows} == {"1", "6"}


def test_a_cell_only_one_method_has_run_draws_an_empty_panel_without_warnings(ladder, tmp_path):
    third = rung(ladder / "c_third", cone2=0.6, neat=0.5, generations=60, envs=(1, 6, 10))
    unfinished(third, "env10-neat-*")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        written = write_ladder(ladder, tmp_path / "out")
    rows = rows_of(written[0])
    assert {(r["env"], r["method"]) for r in rows if r["rung"] == "c_third"} == {
        ("1", "cone2"), ("1", "neat"), ("6", "cone2"), ("6", "neat"), ("10", "cone2")}


def test_a_ladder_without_any_finished_run_is_one_line(tmp_path, conevo):
    root = tmp_path / "ladder"
    root.mkdir()
    started = rung(root / "x1", cone2=0.5, neat=0.5, generations=6)
    unfinished(started)
    code, _, err = conevo("ladder", root)
    assert code == 2 and "no rung has a finished run yet" in err
    assert not (root / "ladder.csv").exists()


def test_a_damaged_run_stops_the_summary_and_writes_nothing(ladder, tmp_path, conevo):
    (ladder / "a_big" / "runs" / "env06-neat-run02" / "final.json").unlink()
    code, out, err = conevo("ladder", ladder, "--out", tmp_path / "out")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "env06-neat-run02" in err
    assert not (tmp_path / "out").exists()


def test_an_out_that_is_a_file_is_one_line(ladder, tmp_path, conevo):
    (tmp_path / "file").write_text("keep me")
    code, _, err = conevo("ladder", ladder, "--out", tmp_path / "file" / "below")
    assert code == 2 and "a part of the path is a file" in err
    assert len(err.strip().splitlines()) == 1
    assert (tmp_path / "file").read_text() == "keep me"


@pytest.mark.parametrize("make, message", [
    (lambda p: p, "no such ladder folder"),
    (lambda p: (p.mkdir(), p)[1], "holds no study folder"),
])
def test_a_folder_that_is_not_a_ladder_is_one_line(tmp_path, conevo, make, message):
    folder = make(tmp_path / "nothing")
    code, out, err = conevo("ladder", folder)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_the_command_writes_into_the_ladder_folder_by_default(ladder, conevo):
    code, out, err = conevo("ladder", ladder)
    assert code == 0
    assert out.split() == [str(ladder / n) for n in ("ladder.csv", "ladder.png",
                                                     "ladder_team_size.png",
                                                     "ladder_curves.png")]


def test_a_ten_environment_rung_is_seen_through_the_ladders_environments(tmp_path):
    root = tmp_path / "ladder"
    root.mkdir()
    rung(root / "x1", cone2=0.3, neat=0.5, generations=6, envs=range(1, 11))
    rung(root / "x5", cone2=0.7, neat=0.5, generations=30, envs=(1, 6))
    everything = rows_of(write_ladder(root, tmp_path / "all")[0])
    assert {r["env"] for r in everything} == {str(e) for e in range(1, 11)}
    rows = rows_of(write_ladder(root, tmp_path / "some", envs=[1, 6])[0])
    assert {(r["rung"], r["env"]) for r in rows} == {(n, e) for n in ("x1", "x5")
                                                     for e in ("1", "6")}
    assert {r["planned"] for r in rows} == {"4"}
    with pytest.raises(ValueError, match=r"environment 11 is in no rung .*plan 1, 2, 3, "):
        load_ladder(root, [1, 11])
    with pytest.raises(ValueError, match="--envs"):
        load_ladder(root, [6, 6])
