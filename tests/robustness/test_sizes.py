"""Class 3: sizes that cannot fit in memory, cannot be placed, or exceed a documented limit
are refused with one line before anything is allocated or written (team files too: bounded
as profiles are, their arrays' memory checked before they are read).

A case is ``(argv, culprit)``: ``conevo argv`` (a ``--out`` folder is added to evolve and
study) must exit 2 with one line naming ``culprit`` and write nothing. Each runs in a process
of its own with a timeout, so a size that made conevo hang or exhaust memory fails the case
instead of the test session.
"""

import json

import numpy as np
import pytest

from conevo.experiments.config import apply_overrides, load_profile, resolve
from conevo.experiments.footprint import run_needs
from conevo.experiments.methods import make_method
from conevo.experiments.run import SEALED_FILES
from conevo.storage import save_npz, sealed, without_seal
from conevo.task.environments import get_environment
from conevo.task.params import TaskParams
from conevo.task.scenario import check_placeable
from tests.robustness.helpers import conevo_process, one_line, write

EVOLVE = ["evolve", "--method", "cone2", "--env", "1", "--profile", "smoke"]
CASES = [
    ([*EVOLVE, "--set", "lifetimes=1000000000"], "lifetimes"),
    ([*EVOLVE, "--set", f"task.iterations={2**64}"], "iterations"),
    ([*EVOLVE, "--set", "task.hidden_neurons=1000000000"], "hidden_neurons"),
    ([*EVOLVE, "--set", "eval_lifetimes=1000000000000"], "eval_lifetimes"),
    ([*EVOLVE, "--set", "team_trials_per_generation=1000000000000"],
     "team_trials_per_generation"),
    ([*EVOLVE, "--set", "cone2.subpop_size=1000000000000"], "cone2.subpop_size"),
    ([*EVOLVE, "--set", "max_robots=1000", "--set", "task.robot_diameter=0.1"],
     "1000 robots"),
    (["study", "--profile", "smoke", "--envs", "1", "--set", "max_robots=5000"], "max_robots"),
    (["simulate", "--env", "1", "--controller", "scripted", "--robots", "3000"], "3000 robots"),
    (["simulate", "--env", "1", "--controller", "random", "--lifetimes", "1000000000000"],
     "--lifetimes"),
    (["bench", "--trials", "1000000000000"], "team trials"),
    (["bench", "--iterations", "1000000000"], "iterations"),
]


@pytest.mark.slow
@pytest.mark.parametrize("argv, culprit", CASES, ids=[c[1] for c in CASES])
def test_what_cannot_fit_is_refused_before_it_starts(argv, culprit, tmp_path):
    out = tmp_path / "out"
    command = [*argv, "--out", out] if argv[0] in ("evolve", "study") else argv
    proc = conevo_process(*command, timeout=120)
    assert proc.returncode == 2 and one_line(proc.stderr, culprit), proc.stderr
    assert not out.exists()


def test_the_memory_check_names_the_step_that_cannot_fit(monkeypatch, conevo, tmp_path):
    monkeypatch.setattr("conevo.task.sizes.memory_limit", lambda: 2**30)  # a 1 GiB machine
    code, _, err = conevo(*EVOLVE, "--set", "team_trials_per_generation=100000",
                          "--set", "lifetimes=10", "--out", tmp_path / "out")
    assert code == 2 and one_line(err, "most of it for a generation: team_trials_per_generation")
    assert "this run would need about" in err and "more than the 1.0 GiB of this machine" in err
    code, _, err = conevo(*EVOLVE, "--set", "eval_lifetimes=10000", "--set", "max_robots=100",
                          "--out", tmp_path / "out")
    assert code == 2 and one_line(err, "most of it for the random-floor control")
    assert not (tmp_path / "out").exists()


def test_the_memory_check_counts_the_reevaluation(monkeypatch, conevo, tmp_path):
    """``run.reeval_lifetimes`` runs a team beside the generation's batch (decisions P7)."""
    monkeypatch.setattr("conevo.task.sizes.memory_limit", lambda: 2**26)  # 64 MiB
    argv = ["evolve", "--method", "neat", "--env", "1", "--profile", "smoke",
            "--set", "max_robots=100", "--out", tmp_path / "out"]
    code, _, err = conevo(*argv, "--set", "reeval_lifetimes=10000")
    assert code == 2 and one_line(err, "most of it for the re-evaluation: reeval_lifetimes")
    assert not (tmp_path / "out").exists()
    code, _, err = conevo(*argv, "--set", "reeval_lifetimes=10", "--set", "generations=1")
    assert code == 0, err


@pytest.mark.parametrize("method", ["cone2", "neat"])
def test_the_paper_protocol_needs_little_memory(method):
    cfg = resolve(load_profile("paper"), method, 3, 0)
    steps = run_needs(cfg, make_method(cfg).config())
    assert max(sum(step.values()) for step in steps) < 2**28  # 256 MiB


def test_placement_is_refused_only_beyond_the_documented_cover():
    params, env = TaskParams(), get_environment(3)
    check_placeable(params, env, 1000)  # 31 % of the arena: placed
    with pytest.raises(ValueError, match="1200 robots and 10 blocks would cover 38%"):
        check_placeable(params, env, 1200)
    resolve(apply_overrides(load_profile("smoke"), {"max_robots": 1000}), "neat", 3, 0)


def test_a_team_file_is_refused_before_its_arrays_are_read(monkeypatch, conevo, tmp_path):
    """A small archive may decompress to huge arrays: the headers are read first."""
    monkeypatch.setattr("conevo.experiments.teamfile.memory_limit", lambda: 2**21)  # 2 MiB
    path = save_npz(tmp_path / "team.npz", {"net_kind": np.array("dense"),
                                            "net_w_in": np.zeros((1, 22, 10_000))})
    assert path.stat().st_size < 2**16
    code, _, err = conevo("simulate", "--env", "1", "--controller", path)
    assert code == 2 and one_line(err, f"{path}: its arrays would need 1.7 MiB"), err


def test_a_run_with_an_oversized_team_is_not_replayed(copy_of, tmp_path):
    """The team of issue 35 (200,000 hidden neurons) in a run whose final.json vouches for it,
    as if the run had written it: refused before the replay starts."""
    from tests.robustness.test_damaged_files import hidden, team_replaced

    run = copy_of("neat")
    team_replaced(hidden(200_000))(run)
    final = without_seal(json.loads((run / "final.json").read_text()))
    write(run / "final.json", json.dumps(sealed(final, run, SEALED_FILES)))
    proc = conevo_process("replay", run, "--gif", tmp_path / "r.gif", timeout=120)
    assert proc.returncode == 2 and one_line(proc.stderr, "200,000 hidden neurons"), proc.stderr
    assert not (tmp_path / "r.gif").exists()
