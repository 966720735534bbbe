"""Class 11 (issue 35): a run whose ``metrics.csv`` was edited or lost is redone, and says so.

A resume goes on from the newest checkpoint whose rows ``metrics.csv`` still holds, or from
the start, and ends with the files of the uninterrupted run; it never stops on such a file
(which would leave the run stuck, every resume stopping the same way). A case is ``(name,
method, damage, said)``: ``damage(folder)`` spoils a copy of a finished smoke run (4
generations, checkpoints at 2 and 4), and ``said`` is what stderr must say.
"""

import json
import shutil

import pytest

from conevo.storage import file_digest, sealed, without_seal
from tests.robustness.helpers import (
    assert_same_run,
    died_after_generation_4,
    evolve_args,
    one_line,
    write,
)


def rows_edited(row):
    """Damage: the best fitness of the ``row``-th generation changed."""
    def damage(folder):
        lines = (folder / "metrics.csv").read_text().splitlines()
        fields = lines[row].split(",")
        fields[1] = "0.5"
        lines[row] = ",".join(fields)
        write(folder / "metrics.csv", "\n".join(lines) + "\n")

    return damage


def a_word_in_row_3(folder):
    lines = (folder / "metrics.csv").read_text().splitlines()
    fields = lines[3].split(",")
    fields[1] = "zero"
    write(folder / "metrics.csv", "\n".join([*lines[:3], ",".join(fields), *lines[4:]]) + "\n")


def unfinished(damage):
    """The same damage to the run as a kill after generation 4 leaves it."""
    def spoil(folder):
        died_after_generation_4(folder)
        damage(folder)

    return spoil


def without_results(damage):
    """The same damage to the run as a kill after its last checkpoint leaves it."""
    def spoil(folder):
        for name in ("final.json", "fittest_team.npz"):
            (folder / name).unlink()
        damage(folder)

    return spoil


def deleted(folder):
    (folder / "metrics.csv").unlink()


def another_runs(finished):
    return lambda folder: shutil.copy(finished("cone2") / "metrics.csv", folder)


FROM_2 = "resuming {} from generation 2, whose rows it holds"
FROM_0 = "running {} again from generation 0"
CASES = [
    ("a finished run, a row after generation 2 edited", "neat", rows_edited(3),
     "metrics.csv: checksum mismatch", FROM_2),
    ("a finished run, the first row edited", "cone2", rows_edited(1),
     "metrics.csv: checksum mismatch", FROM_0),
    ("a finished run, metrics.csv deleted", "neat", deleted, "metrics.csv is missing", FROM_0),
    ("a killed run, a row after generation 2 edited", "cone2",
     without_results(rows_edited(3)),
     "does not hold the rows of the checkpoint of generation 4", FROM_2),
    ("a killed run, the first row edited", "neat", unfinished(rows_edited(1)),
     "does not hold the rows of any checkpoint", FROM_0),
    ("a killed run, metrics.csv deleted", "neat", unfinished(deleted),
     "does not hold the rows of any checkpoint", FROM_0),
    ("a killed run, a row too short", "neat",
     unfinished(lambda f: write(f / "metrics.csv", "generation\n1\n")),
     "no column 'best_fitness': none of its rows is used", FROM_0),
    ("a killed run, a binary metrics.csv", "cone2",
     unfinished(lambda f: write(f / "metrics.csv", b"\x00\xff\x10")),
     "not UTF-8 text", FROM_0),
    ("a killed run, a word in metrics.csv", "neat", unfinished(a_word_in_row_3),
     "metrics.csv, line 4: best_fitness is not a number", FROM_0),
]


@pytest.mark.parametrize("name, method, damage, named, said", CASES,
                         ids=[c[0] for c in CASES])
def test_a_run_whose_metrics_changed_is_redone(name, method, damage, named, said, copy_of,
                                               finished, conevo):
    folder = copy_of(method)
    damage(folder)
    code, _, err = conevo(*evolve_args(method, 3, folder), "--resume")
    assert code == 0, err
    assert named in err and said.format(folder.name) in err, err
    assert_same_run(folder, finished(method))
    code, _, err = conevo(*evolve_args(method, 3, folder), "--resume")  # no longer stuck
    assert code == 0 and err == "", err


def test_the_metrics_of_another_run_are_replaced(copy_of, finished, conevo):
    folder = copy_of("neat")
    unfinished(another_runs(finished))(folder)
    code, _, err = conevo(*evolve_args("neat", 3, folder), "--resume")
    assert code == 0 and FROM_0.format(folder.name) in err, err
    assert_same_run(folder, finished("neat"))


def test_a_redo_that_would_change_the_results_keeps_them(copy_of, conevo):
    """A finished run whose final.json holds other results than its seed gives (resealed, as
    another software stack would have written it) and whose metrics.csv changed: the redo
    refuses to replace final.json and the team."""
    folder = copy_of("neat")
    rows_edited(3)(folder)
    final = without_seal(json.loads((folder / "final.json").read_text()))
    final["team_fitness"] = 0.99
    stored = sealed(final, folder, ("config.json", "metrics.csv", "fittest_team.npz"))
    stored["__sha256__"]["metrics.csv"] = "0" * 64  # the seal of the metrics before the edit
    write(folder / "final.json", json.dumps(stored))
    team = file_digest(folder / "fittest_team.npz")
    code, _, err = conevo(*evolve_args("neat", 3, folder), "--resume")
    assert code == 2 and one_line(err.splitlines()[-1] + "\n", "final.json: redoing the run "
                                                               "gave another team_fitness")
    assert json.loads((folder / "final.json").read_text()) == stored
    assert file_digest(folder / "fittest_team.npz") == team
