"""A finished run seals its files: a committed run edited by hand is named and refused, never
overwritten; one whose metrics.csv alone changed is redone to the results it holds."""

import json
import shutil

import pytest

from conevo.analysis.loading import load_study
from conevo.experiments.executors import SerialExecutor
from conevo.experiments.study import read_results
from conevo.storage import check_seal, is_sealed
from tests.experiments.test_study import Refuse, study, table

RUN = "env06-neat-run00"


@pytest.fixture()
def finished(tmp_path):
    """A finished smoke study of one run per cell as a clone has it (no checkpoints: a
    committed run folder leaves them out), and its results."""
    first = study(tmp_path, runs=1).execute(SerialExecutor())
    for folder in (tmp_path / "runs").glob("*/checkpoints"):
        shutil.rmtree(folder)
    return tmp_path, first


def edit_final(folder, **changes):
    path = folder / "final.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), **changes}))


def test_a_finished_run_is_sealed_and_resumes_without_work(finished, capsys):
    out, first = finished
    path = out / "runs" / RUN / "final.json"
    final = json.loads(path.read_text())
    assert is_sealed(final) and check_seal(path, final)
    assert table(study(out, runs=1).execute(Refuse(), resume=True)) == table(first)
    assert "checksum" not in capsys.readouterr().err


@pytest.mark.parametrize("edit, culprit", [
    (lambda f: edit_final(f, team_fitness=0.99), "final.json"),
    (lambda f: (f / "config.json").write_text((f / "config.json").read_text() + " "),
     "config.json"),
])
@pytest.mark.slow
def test_an_edited_run_is_named_and_refused(finished, edit, culprit):
    out, first = finished
    edit(out / "runs" / RUN)
    before = {p: p.read_bytes() for p in (out / "runs" / RUN).iterdir()}
    with pytest.raises(ValueError, match=f"{RUN}/{culprit}: checksum mismatch.*never "
                                         "overwritten"):
        study(out, runs=1).execute(SerialExecutor(), resume=True)
    assert {p: p.read_bytes() for p in (out / "runs" / RUN).iterdir()} == before


def test_a_run_whose_metrics_were_edited_is_redone(finished, capsys):
    out, first = finished
    path = out / "runs" / RUN / "metrics.csv"
    path.write_text(path.read_text() + "\n")
    again = study(out, runs=1).execute(SerialExecutor(), resume=True)
    err = capsys.readouterr().err
    assert f"{RUN}/metrics.csv: checksum mismatch" in err and f"redoing {RUN}" in err
    assert table(again) == table(first)
    assert table(read_results(out / "results.csv")) == table(first)


def test_a_run_missing_a_sealed_file_is_named_and_run_again(finished, capsys):
    out, first = finished
    (out / "runs" / RUN / "metrics.csv").unlink()
    again = study(out, runs=1).execute(SerialExecutor(), resume=True)
    assert f"{RUN}/metrics.csv is missing" in capsys.readouterr().err
    assert table(again) == table(first)


def test_the_report_refuses_an_edited_run(finished):
    out, _ = finished
    edit_final(out / "runs" / RUN, team_fitness=0.99)
    with pytest.raises(ValueError, match=f"{RUN}/final.json: checksum mismatch"):
        load_study(out)


def test_a_run_without_a_seal_is_refused(finished):
    out, first = finished
    path = out / "runs" / RUN / "final.json"
    final = json.loads(path.read_text())
    del final["__sha256__"]
    path.write_text(json.dumps(final))
    with pytest.raises(ValueError, match=f"{RUN}/final.json: it carries no seal"):
        study(out, runs=1).execute(Refuse(), resume=True)
    with pytest.raises(ValueError, match=f"{RUN}/final.json: it carries no seal"):
        load_study(out)
