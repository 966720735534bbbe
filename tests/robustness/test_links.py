"""Class 10 (issue 35): nothing is followed through a link out of the folder the user named.

A case is ``(name, setup, culprit)``: ``setup(tmp, copy_of, study)`` puts a link into a run or
study folder, pointing at ``tmp/outside`` (a folder holding a file and a temporary of
another program), and returns the arguments of a command that must exit 2 with one line
naming ``culprit``, leaving ``tmp/outside`` exactly as it was and creating nothing there.
"""

import os
import shutil

import pytest

from tests.robustness.helpers import STUDY, evolve_args, one_line, write


def outside(tmp):
    folder = tmp / "outside"
    folder.mkdir(exist_ok=True)
    write(folder / "precious.txt", "keep me")
    write(folder / ".precious.txt.abc123.tmp", "another program's temporary")
    return folder


def lock_to_a_file(tmp, copy_of, study):
    run = copy_of("neat")
    (run / ".lock").unlink()
    (run / ".lock").symlink_to(outside(tmp) / "precious.txt")
    return [*evolve_args("neat", 3, run), "--resume"], run / ".lock"


def lock_dangling(tmp, copy_of, study):
    run = tmp / "run"
    run.mkdir()
    (run / ".lock").symlink_to(outside(tmp) / "created.txt")
    return evolve_args("neat", 3, run), run / ".lock"


def lock_hard_linked(tmp, copy_of, study):
    run = copy_of("neat")
    (run / ".lock").unlink()
    os.link(outside(tmp) / "precious.txt", run / ".lock")
    return [*evolve_args("neat", 3, run), "--resume"], run / ".lock"


def checkpoints_linked(tmp, copy_of, study):
    run = copy_of("neat")
    (run / "final.json").unlink()
    shutil.rmtree(run / "checkpoints")
    (run / "checkpoints").symlink_to(outside(tmp))
    return [*evolve_args("neat", 3, run), "--resume"], run / "checkpoints"


def study_folder_linked(name):
    """A copy of the smoke study whose sub-folder ``name`` is a link to ``tmp/outside``."""
    def setup(tmp, copy_of, study):
        folder = tmp / "study"
        shutil.copytree(study, folder)
        shutil.rmtree(folder / name)
        (folder / name).symlink_to(outside(tmp))
        return ["study", *STUDY, "--out", folder, "--resume"], folder / name

    return setup


def readings_linked(tmp, copy_of, study):
    folder = tmp / "sweep"
    folder.mkdir()
    (folder / "readings").symlink_to(outside(tmp))
    return ["sweep", "--readings", "literal", *STUDY, "--out", folder], folder / "readings"


CASES = [
    ("a lock linked to a file outside", lock_to_a_file),
    ("a dangling lock link", lock_dangling),
    ("a lock hard-linked to a file outside", lock_hard_linked),
    ("checkpoints linked to a folder outside", checkpoints_linked),
    ("a study's controls linked", study_folder_linked("controls")),
    ("a study's runs linked", study_folder_linked("runs")),
    ("a study's run folder linked", study_folder_linked("runs/env01-neat-run00")),
    ("a sweep's readings linked", readings_linked),
]


def snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir()}


@pytest.mark.parametrize("name, setup", CASES, ids=[c[0] for c in CASES])
def test_nothing_is_written_through_a_link(name, setup, tmp_path, copy_of, study, conevo):
    argv, culprit = setup(tmp_path, copy_of, study)
    before = snapshot(tmp_path / "outside")
    code, _, err = conevo(*argv)
    assert code == 2 and one_line(err, str(culprit)), err
    assert snapshot(tmp_path / "outside") == before
