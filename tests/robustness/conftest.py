"""Finished smoke runs and a smoke study for the battery to copy and damage."""

import shutil

import pytest

from conevo.cli import main
from tests.robustness.helpers import STUDY, evolve_args


@pytest.fixture(scope="session")
def finished(tmp_path_factory):
    """``finished(method, seed=3)``: the folder of an uninterrupted smoke run (made once)."""
    root = tmp_path_factory.mktemp("finished")

    def get(method, seed=3):
        folder = root / f"{method}-{seed}"
        if not folder.exists():
            assert main(evolve_args(method, seed, folder)) == 0
        return folder

    return get


@pytest.fixture
def copy_of(finished, tmp_path):
    """``copy_of(method, seed=3)``: a fresh copy of a finished run, to damage."""
    def copy(method, seed=3):
        target = tmp_path / f"{method}-{seed}"
        shutil.copytree(finished(method, seed), target)
        return target

    return copy


@pytest.fixture(scope="session")
def study(tmp_path_factory):
    """An uninterrupted serial smoke study (:data:`~tests.robustness.helpers.STUDY`)."""
    folder = tmp_path_factory.mktemp("study") / "study"
    assert main(["study", *STUDY, "--out", str(folder)]) == 0
    return folder
