"""Class 8: ``--resume`` takes the configuration stored in the folder.

``conevo evolve|study|sweep|reproduce --resume --out DIR`` with no other option continues
what DIR holds (the SIGKILL cases are in ``test_kills.py``). A refused case is
``(name, setup, culprit)``: ``setup(tmp_path, copy_of, study)`` spoils or makes a folder and
returns the arguments of a resume that must exit 2 with one line naming ``culprit`` (the
folder, and what is wrong), leaving the folder as it was.
"""

import json
import shutil

import pytest

from conevo import __version__
from conevo.storage import sealed, without_seal
from tests.robustness.helpers import STUDY, assert_same_run, evolve_args, one_line, write


def edit_json(path, change):
    """``change`` the record at ``path`` as a conevo that wrote it so would have: sealed."""
    data = without_seal(json.loads(path.read_text()))
    change(data)
    write(path, json.dumps(sealed(data, path.parent)))


class ByHand:
    """An edit of a file's text as a hand makes it: its seal is left as it was."""

    def __init__(self, old, new):
        self.old, self.new = old, new

    def __call__(self, path):
        text = path.read_text()
        assert self.old in text
        write(path, text.replace(self.old, self.new))


def spoil(path, data):
    """``path`` holds ``data``: text, a change of its record (:func:`edit_json`) or an edit
    :class:`ByHand`."""
    if isinstance(data, ByHand):
        data(path)
    elif callable(data):
        edit_json(path, data)
    else:
        write(path, data)


def run_with(name, data):
    """A finished NEAT run whose file ``name`` is spoilt with ``data`` (:func:`spoil`)."""
    def setup(tmp, copy_of, study):
        folder = copy_of("neat")
        spoil(folder / name, data)
        return ["evolve", "--resume", "--out", folder]

    return setup


def study_with(name, data):
    """A copy of the smoke study whose file ``name`` is spoilt with ``data``."""
    def setup(tmp, copy_of, study):
        folder = tmp / "study"
        shutil.copytree(study, folder)
        spoil(folder / name, data)
        return ["study", "--resume", "--out", folder]

    return setup


def empty(command):
    def setup(tmp, copy_of, study):
        (tmp / "empty").mkdir()
        return [command, "--resume", "--out", tmp / "empty"]

    return setup


def given(*options):
    """A resume of the finished NEAT run (seed 3) with ``options`` that differ from it."""
    return lambda tmp, copy_of, study: ["evolve", "--resume", "--out", copy_of("neat"),
                                        *options]


def given_study(*options):
    def setup(tmp, copy_of, study):
        shutil.copytree(study, tmp / "study")
        return ["study", "--resume", "--out", tmp / "study", *options]

    return setup


def old_version(data):
    data["version"] = "0.0.1"


def set_walls(data):
    data["config"]["task"]["walls"] = "round"


def reseed_a_run(data):
    data["runs"][0]["seed"] += 1


REFUSED = [
    ("evolve: an empty folder", empty("evolve"), "holds no run (no config.json)"),
    ("study: an empty folder", empty("study"), "holds no study (no study.json)"),
    ("reproduce: an empty folder", empty("reproduce"), "holds no study (no study.json)"),
    ("sweep: an empty folder", empty("sweep"), "holds no sweep (no sweep.json)"),
    ("evolve: a folder that does not exist",
     lambda tmp, copy_of, study: ["evolve", "--resume", "--out", tmp / "nothing"], "no run"),
    ("evolve: a run of another version", run_with("config.json", old_version),
     "a run of conevo 0.0.1"),
    ("evolve: config.json not JSON", run_with("config.json", "{"), "damaged file"),
    ("evolve: config.json without its configuration", run_with("config.json", "{}"),
     "damaged file"),
    ("evolve: config.json with an impossible value", run_with("config.json", set_walls),
     "task.walls"),
    ("evolve: config.json edited by hand",
     run_with("config.json", ByHand('"generations": 4', '"generations": 6')),
     "config.json: checksum mismatch"),
    ("study: a study of another version", study_with("study.json", old_version),
     "a study of conevo 0.0.1"),
    ("study: study.json a list", study_with("study.json", "[]"), "damaged file"),
    ("study: study.json whose runs are not its grid", study_with("study.json", reseed_a_run),
     "damaged file"),
    ("study: study.json edited by hand",
     study_with("study.json", ByHand('"seed": 4', '"seed": 5')),
     "study.json: checksum mismatch"),
    ("evolve: another seed", given("--seed", "4"), "--seed (stored 3, given 4)"),
    ("evolve: another method", given("--method", "cone2"), '--method (stored "neat"'),
    ("evolve: another task option", given("--set", "motor_noise=0.01"),
     "task.motor_noise (stored 0.0, given 0.01)"),
    ("evolve: another profile", given("--profile", "quick"), "--profile"),
    ("study: other environments", given_study("--envs", "1,2"), "--envs (stored [1]"),
    ("study: another CONE-2 option", given_study("--set", "cone2.credit=team"),
     'cone2.credit (stored "individual", given "team")'),
]


@pytest.mark.parametrize("name, setup, culprit", REFUSED, ids=[c[0] for c in REFUSED])
def test_a_resume_that_cannot_take_the_folder_is_one_line(name, setup, culprit, tmp_path,
                                                          copy_of, study, conevo, capsys):
    argv = setup(tmp_path, copy_of, study)
    capsys.readouterr()     # what making the finished runs printed
    folder = argv[argv.index("--out") + 1]
    before = sorted(p.name for p in folder.rglob("*")) if folder.exists() else None
    code, out, err = conevo(*argv, "--quiet")
    assert code == 2 and out == "", err
    assert one_line(err, culprit) and str(folder) in err, err
    assert (sorted(p.name for p in folder.rglob("*")) if folder.exists() else None) == before


def test_options_that_agree_with_the_folder_are_accepted(copy_of, finished, conevo):
    folder = copy_of("neat")
    (folder / "final.json").unlink()        # a run that died after its last checkpoint
    code, _, err = conevo(*evolve_args("neat", 3, folder), "--resume", "--set",
                          "task.iterations=60", "--set", "generations=4")
    assert code == 0, err
    assert_same_run(folder, finished("neat"))


def test_a_study_resumed_alone_keeps_its_version_and_options(study, tmp_path, conevo):
    shutil.copytree(study, tmp_path / "study")
    assert json.loads((study / "study.json").read_text())["version"] == __version__
    code, out, err = conevo("study", "--resume", "--out", tmp_path / "study", "--quiet")
    assert code == 0 and "2 runs finished" in out, err
    code, _, err = conevo("study", *STUDY, "--resume", "--out", tmp_path / "study")
    assert code == 0, err


def test_a_sweep_resumed_alone_takes_its_readings(tmp_path, conevo):
    argv = ["sweep", "--readings", "literal", "--envs", "1", "--methods", "neat", "--runs",
            "1", "--profile", "smoke", "--set", "generations=1", "--quiet"]
    code, _, err = conevo(*argv, "--out", tmp_path / "sweep")
    assert code == 0, err
    summary = (tmp_path / "sweep" / "readings.csv").read_text()
    (tmp_path / "sweep" / "readings.csv").unlink()
    code, _, err = conevo("sweep", "--resume", "--out", tmp_path / "sweep", "--quiet")
    assert code == 0, err
    assert (tmp_path / "sweep" / "readings.csv").read_text() == summary
    code, _, err = conevo("sweep", "--resume", "--out", tmp_path / "sweep", "--readings",
                          "plausible")
    assert code == 2 and one_line(err, '--readings (stored ["literal"], given ["plausible"])')
