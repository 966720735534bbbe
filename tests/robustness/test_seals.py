"""Class 9 (issue 35): every file a verdict reads is sealed, and every reader checks it.

A hand-edited file is refused with one line naming it by the reader that meets it (``report``,
``ladder``, ``replay``, ``--resume``), and nothing already written changes; ``--resume``
evaluates an edited control again (conevo wrote it and can write it again, seeded) but never
overwrites a finished run. A file without a seal is taken only where its record carries none
either (an older conevo wrote the folder), and then named on stderr; every committed result
is such a folder, or sealed (decisions P10).

A refused case is ``(name, damage, command, culprit)``: ``damage(folder)`` spoils a copy of the
smoke study, ``command(folder)`` must then exit 2 with one line naming ``culprit`` (a path in
the study), and the study's files must be as they were.
"""

import json
import shutil
from pathlib import Path

import pytest

from conevo.analysis.loading import load_study
from conevo.storage import is_sealed, sealed, without_seal
from tests.robustness.helpers import ROOT, STUDY, one_line, write

NEAT = "runs/env01-neat-run00"
CONE2 = "runs/env01-cone2-run00"
RESULTS = ROOT / "docs" / "results"


def edit(name, **changes):
    """Damage: the JSON file ``name`` with ``changes``, its seal left as it was (or removed,
    with ``seal=None``)."""
    def damage(folder):
        data = json.loads((folder / name).read_text())
        if changes.pop("seal", True) is None:
            data = without_seal(data)
        write(folder / name, json.dumps({**data, **changes}))

    return damage


def fitness_everywhere(folder):
    """Issue 35, case 1: final.json's seal removed, its team fitness and results.csv's 0.99."""
    edit(f"{NEAT}/final.json", seal=None, team_fitness=0.99)(folder)
    path = folder / "results.csv"
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    at = header.index("team_fitness")
    for i, line in enumerate(lines[1:], start=1):
        cells = line.split(",")
        if cells[1] == "neat":
            cells[at] = "0.99"
            lines[i] = ",".join(cells)
    write(path, "\n".join(lines) + "\n")


def results_cell(column, value):
    """Damage: one cell of results.csv's NEAT row."""
    def damage(folder):
        path = folder / "results.csv"
        lines = path.read_text().splitlines()
        header = lines[0].split(",")
        cells = lines[2].split(",")
        cells[header.index(column)] = value
        lines[2] = ",".join(cells)
        write(path, "\n".join(lines) + "\n")

    return damage


def results_row_dropped(folder):
    path = folder / "results.csv"
    write(path, "".join(path.read_text().splitlines(keepends=True)[:2]))


def team_of_another_run(folder):
    shutil.copy(folder / CONE2 / "fittest_team.npz", folder / NEAT / "fittest_team.npz")


def report(folder):
    return ["report", folder, "--out", folder.parent / "report"]


def ladder(folder):
    return ["ladder", folder.parent, "--out", folder.parent / "ladder"]


def resume(folder):
    return ["study", *STUDY, "--out", folder, "--resume"]


def evolve_resume(run):
    return lambda folder: ["evolve", "--resume", "--out", folder / run, "--quiet"]


def replay(run):
    return lambda folder: ["replay", folder / run, "--gif", folder.parent / "r.gif"]


REFUSED = [
    ("final.json unsealed, fitness edited there and in results.csv: report", fitness_everywhere,
     report, f"{NEAT}/final.json: it carries no seal"),
    ("the same: ladder", fitness_everywhere, ladder, f"{NEAT}/final.json: it carries no seal"),
    ("the same: evolve --resume", fitness_everywhere, evolve_resume(NEAT),
     f"{NEAT}/final.json: it carries no seal"),
    ("the same: study --resume", fitness_everywhere, resume,
     f"{NEAT}/final.json: it carries no seal"),
    ("final.json edited: report", edit(f"{NEAT}/final.json", team_fitness=0.99), report,
     f"{NEAT}/final.json: checksum mismatch"),
    ("final.json edited: replay", edit(f"{NEAT}/final.json", team_fitness=0.99),
     replay(NEAT), f"{NEAT}/final.json: checksum mismatch"),
    ("homogeneous.json edited: report", edit(f"{CONE2}/homogeneous.json", team_fitness=0.99),
     report, f"{CONE2}/homogeneous.json: checksum mismatch"),
    ("homogeneous.json unsealed: report",
     edit(f"{CONE2}/homogeneous.json", seal=None, team_fitness=0.99), report,
     f"{CONE2}/homogeneous.json: it carries no seal, although config.json carries one"),
    ("floor edited: report", edit("controls/floor_env01.json", team_fitness=0.99), report,
     "controls/floor_env01.json: checksum mismatch"),
    ("floor unsealed: report", edit("controls/floor_env01.json", seal=None, team_fitness=0.0),
     report, "controls/floor_env01.json: it carries no seal, although study.json carries one"),
    ("ceiling edited: ladder", edit("controls/ceiling_env01.json", solo_ceiling=0.5), ladder,
     "controls/ceiling_env01.json: checksum mismatch"),
    ("study.json edited: report", edit("study.json", seed=5), report,
     "study.json: checksum mismatch"),
    ("a team copied from another run: replay", team_of_another_run, replay(NEAT),
     f"{NEAT}/fittest_team.npz: checksum mismatch"),
    ("a team copied from another run: report", team_of_another_run, report,
     f"{NEAT}/fittest_team.npz: checksum mismatch"),
    ("a team copied from another run: evolve --resume", team_of_another_run,
     evolve_resume(NEAT), f"{NEAT}/fittest_team.npz: checksum mismatch"),
    ("config.json edited: evolve --resume", edit(f"{NEAT}/config.json", git_commit="x"),
     evolve_resume(NEAT), f"{NEAT}/config.json: checksum mismatch"),
    ("config.json edited, its seal removed: evolve --resume",
     edit(f"{NEAT}/config.json", seal=None, git_commit="x"), evolve_resume(NEAT),
     f"{NEAT}/config.json: checksum mismatch (edited after final.json was written)"),
    ("config.json edited, its seal removed: study --resume",
     edit(f"{NEAT}/config.json", seal=None, git_commit="x"), resume,
     f"{NEAT}/config.json: checksum mismatch (edited after final.json was written)"),
    ("a value of results.csv edited: report", results_cell("cooperative_joins", "3.0"), report,
     "results.csv and "),
    ("a seed of results.csv edited: report", results_cell("seed", "7"), report,
     "results.csv and "),
    ("a finished run left out of results.csv: report", results_row_dropped, report,
     "results.csv does not list env01-neat-run00, which has finished"),
]


def contents(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


@pytest.mark.parametrize("name, damage, command, culprit", REFUSED,
                         ids=[c[0] for c in REFUSED])
def test_an_edited_file_is_refused_by_every_reader(name, damage, command, culprit, study,
                                                   tmp_path, conevo):
    folder = tmp_path / "ladder" / "study"
    shutil.copytree(study, folder)
    damage(folder)
    before = contents(folder)
    code, out, err = conevo(*command(folder))
    assert code == 2 and one_line(err, str(folder / culprit)), err
    assert contents(folder) == before
    for written in ("report", "ladder", "r.gif"):
        assert not (tmp_path / "ladder" / written).exists()


@pytest.mark.slow
@pytest.mark.parametrize("control", ["controls/floor_env01.json", f"{CONE2}/homogeneous.json"])
@pytest.mark.parametrize("how", ["edited", "unsealed"])
def test_resume_evaluates_an_edited_control_again(control, how, study, tmp_path, conevo):
    folder = tmp_path / "study"
    shutil.copytree(study, folder)
    edit(control, team_fitness=0.99, **({"seal": None} if how == "unsealed" else {}))(folder)
    code, _, err = conevo(*resume(folder))
    assert code == 0 and control in err and "evaluating it again" in err, err
    assert json.loads((folder / control).read_text()) == json.loads((study / control).read_text())
    code, _, err = conevo(*report(folder))
    assert code == 0 and err == "", err


def older(folder):
    """Make ``folder`` (a copy of the smoke study) what a conevo older than seals leaves: no
    seal but final.json's (which every kept result carries)."""
    for path in [folder / "study.json", *folder.glob("controls/*.json"),
                 *folder.glob("runs/*/config.json"), *folder.glob("runs/*/homogeneous.json")]:
        write(path, json.dumps(without_seal(json.loads(path.read_text())), indent=2))
    for run in folder.glob("runs/*"):  # final.json's seal vouches for config.json's bytes
        final = without_seal(json.loads((run / "final.json").read_text()))
        write(run / "final.json", json.dumps(sealed(final, run, ("config.json", "metrics.csv",
                                                                 "fittest_team.npz"))))


def test_a_folder_of_an_older_conevo_is_read_and_its_unsealed_files_named(study, tmp_path,
                                                                          conevo):
    folder = tmp_path / "study"
    shutil.copytree(study, folder)
    older(folder)
    code, _, err = conevo(*report(folder))
    assert code == 0 and err.count("\n") == 1, err
    assert "4 files without a seal" in err and "their records show a conevo older" in err
    for name in ("study.json", f"{CONE2}/homogeneous.json", "controls/floor_env01.json",
                 "controls/ceiling_env01.json"):
        assert name in err
    code, _, err = conevo(*resume(folder))  # a resume takes the older controls as they are
    assert code == 0 and err.count("\n") == 1 and "4 files without a seal" in err, err


def committed_studies():
    """The committed study folders that hold their runs (the others keep summaries only)."""
    return sorted(p.parent for p in RESULTS.rglob("study.json")
                  if any(p.parent.glob("runs/*/final.json")))


@pytest.mark.parametrize("folder", committed_studies(),
                         ids=lambda p: str(Path(p).relative_to(RESULTS)))
def test_every_committed_result_loads_as_an_older_or_sealed_folder(folder, capsys):
    study = load_study(folder)
    err = capsys.readouterr().err
    assert study.runs and all(is_sealed(r.final) for r in study.runs)
    record = json.loads((folder / "study.json").read_text())
    if is_sealed(record):
        assert err == ""
    else:  # named on stderr, each file only because its record carries no seal either
        named = err.split("used as they are: ")[1].strip().split(", ")
        assert "study.json" in named
        for name in named:
            assert not is_sealed(json.loads((folder / name).read_text()))
            if name.endswith("homogeneous.json"):
                config = json.loads((folder / name).parent.joinpath("config.json").read_text())
                assert not is_sealed(config)


def test_the_committed_studies_hold_their_runs():
    """The studies the README and the ladders quote are among those checked above."""
    found = {str(p.relative_to(RESULTS)) for p in committed_studies()}
    quoted = {f"budget/{rung}" for rung in ("x1", "x5", "x25", "paper")} | {"paper-robot/x1"}
    assert quoted <= found and len(found) >= 13


def test_an_edited_sweep_record_or_run_is_refused(tmp_path, conevo):
    argv = ["sweep", "--readings", "literal", "--envs", "1", "--methods", "neat", "--runs", "1",
            "--profile", "smoke", "--set", "generations=1", "--quiet", "--out", tmp_path / "s"]
    code, _, err = conevo(*argv)
    assert code == 0, err
    reading = tmp_path / "s" / "readings" / "literal"
    for damage, culprit in ((edit("sweep.json", seed=9), tmp_path / "s" / "sweep.json"),
                            (edit("readings/literal/runs/env01-neat-run00/final.json",
                                  team_fitness=0.99),
                             reading / "runs" / "env01-neat-run00" / "final.json")):
        saved = culprit.read_bytes()
        damage(tmp_path / "s")
        before = contents(tmp_path / "s")
        code, _, err = conevo(*argv, "--resume")
        assert code == 2 and one_line(err, f"{culprit}: checksum mismatch"), err
        assert contents(tmp_path / "s") == before
        write(culprit, saved)
    code, _, err = conevo(*argv, "--resume")
    assert code == 0 and err == "", err
