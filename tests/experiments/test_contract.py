"""The file contract: every record conevo writes carries its format, a record without one is of
format 1 (every committed result) and reads as before, and one of a newer format is refused in
one line naming it."""

import json
from pathlib import Path

import pytest

from conevo.analysis.loading import load_study
from conevo.cli import main
from conevo.contract import FORMAT, FORMAT_KEY, file_format, load_record
from conevo.storage import sealed, without_seal
from tests.robustness.helpers import STUDY

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("contract") / "study"
    assert main(["study", *STUDY, "--out", str(folder)]) == 0
    return folder


def test_every_record_a_study_writes_carries_the_format(study):
    records = [study / "study.json", *study.glob("runs/*/config.json"),
               *study.glob("runs/*/final.json"), *study.glob("runs/*/homogeneous.json"),
               *study.glob("controls/*.json")]
    assert len(records) >= 7
    for path in records:
        assert json.loads(path.read_text())[FORMAT_KEY] == FORMAT, path


def test_a_committed_record_is_of_format_1_and_loads_unchanged():
    path = sorted(RESULTS.rglob("study.json"))[0]
    record = load_record(path)
    assert FORMAT_KEY not in record and file_format(record, path) == 1
    assert load_study(path.parent).runs


@pytest.mark.parametrize("value, says", [(FORMAT + 1, f"is of format {FORMAT + 1}"),
                                         ("2", "must be a whole number"),
                                         (0, "must be a whole number")])
def test_a_record_of_an_unknown_format_is_one_line(study, tmp_path, capsys, value, says):
    import shutil

    copy = tmp_path / "study"
    shutil.copytree(study, copy)
    path = copy / "study.json"
    record = without_seal(json.loads(path.read_text()))
    path.write_text(json.dumps(sealed({**record, FORMAT_KEY: value}, copy)))
    assert main(["report", str(copy), "--out", str(tmp_path / "report")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and says in err, err
