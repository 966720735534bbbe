"""NEAT's two team readings (decisions H1, P9) and a study that mixes readings."""

import dataclasses
import json
import shutil

import numpy as np
import pytest

from conevo.algorithms.neat import NEAT, NEATConfig
from conevo.experiments.config import apply_overrides, load_profile, resolve
from conevo.experiments.methods import make_method
from conevo.experiments.run import Run
from conevo.networks import GraphNets
from conevo.networks.graph import GraphSpec
from tests.experiments.runfiles import final, metrics


def config(team, generations=4):
    overrides = {"generations": generations, "checkpoint_every": 2, "neat.team": team,
                 "task.model": "cooperative", "task.iterations": 300,
                 "team_trials_per_generation": 16}
    return resolve(apply_overrides(load_profile("smoke"), overrides), "neat", 1, 5)


def test_concatenated_graphs_compute_what_they_computed_alone():
    small = GraphNets.from_specs([GraphSpec(3, 2, ((0, 4, 0.5), (3, 5, -1.0)))])
    big = GraphNets.from_specs([GraphSpec(3, 2, ((0, 6, 1.0), (6, 4, 0.7), (1, 6, -0.3),
                                                 (6, 6, 0.2), (2, 5, 0.9)))])
    both = GraphNets.concat([small, big])
    assert both.size == 2 and both.n_slots == big.n_slots
    x = np.array([0.3, -0.2, 0.8])
    for alone, index in ((small, 0), (big, 1)):
        a, b = alone.network(0), both.network(index)
        for _ in range(3):
            assert np.array_equal(a.activate(x), b.activate(x))
    with pytest.raises(ValueError, match="share inputs"):
        GraphNets.concat([small, GraphNets.from_specs([GraphSpec(2, 2, ())])])


def test_the_champion_reading_puts_one_genome_beside_copies_of_the_best():
    method = make_method(config("champion"))
    strategy = NEAT(dataclasses.replace(NEATConfig.paper(num_inputs=22), pop_size=8), seed=1)
    cands = strategy.ask()
    nets, rows = method.teams(strategy, cands)
    # before any fitness is known the first genome stands in for the champion
    assert nets.size == 9 and rows.shape == (8, 10)
    assert (rows[:, 0] == np.arange(8)).all() and (rows[:, 1:] == 8).all()
    assert np.array_equal(nets.in_w[8, :cands.nets.in_w.shape[1]], cands.nets.in_w[0])
    strategy.tell(np.arange(8.0))
    nets, rows = method.teams(strategy, strategy.ask())
    best = strategy.best().nets
    assert np.array_equal(nets.in_w[8, :best.in_w.shape[1]], best.in_w[0])
    clones_nets, clone_rows = make_method(config("clones")).teams(strategy, strategy.ask())
    assert clones_nets.size == 8 and (clone_rows == np.arange(8)[:, None]).all()


def test_each_reading_credits_what_it_says():
    class Outcome:
        def selection_fitness(self):
            return np.array([[0.1, 0.2, 0.3], [0.4, 0.0, 0.0]])

    assert make_method(config("champion")).credit(Outcome(), None).tolist() == [0.1, 0.4]
    assert make_method(config("clones")).credit(Outcome(), None) == pytest.approx([0.6, 0.4])


def test_a_champion_run_resumes_exactly_and_differs_from_clones(tmp_path):
    whole, part, clones = tmp_path / "whole", tmp_path / "part", tmp_path / "clones"
    Run(config("champion"), whole).execute()
    Run(config("champion"), part).execute()
    Run(config("clones"), clones).execute()
    (part / "final.json").unlink()
    (part / "checkpoints" / "gen_000004.npz").unlink()
    Run(config("champion"), part).execute(resume=True)
    assert metrics(part) == metrics(whole) and final(part) == final(whole)
    assert [r["mean_fitness"] for r in metrics(clones)] != [
        r["mean_fitness"] for r in metrics(whole)]
    assert final(whole)["team_size"] == 10


def test_an_unknown_team_reading_is_one_line(conevo, tmp_path):
    code, _, err = conevo("evolve", "--method", "neat", "--env", "1", "--profile", "smoke",
                          "--set", "neat.team=pairs", "--out", tmp_path / "r")
    assert code == 2 and err.count("\n") == 1 and "clones, champion" in err
    assert not (tmp_path / "r").exists()


def test_a_study_whose_runs_mix_readings_is_refused(conevo, tmp_path):
    """A run copied in from a study of another reading, results.csv mended to match: every
    file is sealed and whole, but the study would compare two readings."""
    plain, torus = tmp_path / "plain", tmp_path / "torus"
    for folder, extra in ((plain, []), (torus, ["--set", "task.walls=torus"])):
        code, _, _ = conevo("study", "--profile", "smoke", "--envs", "1", "--methods", "neat",
                            "--runs", "2", "--out", folder, "--quiet", *extra)
        assert code == 0
    copy_run(torus, plain, "env01-neat-run01", "1")
    code, _, err = conevo("report", plain, "--out", tmp_path / "report")
    assert code == 2 and err.count("\n") == 1
    assert "env01-neat-run00 and env01-neat-run01 differ in task.walls" in err
    assert not (tmp_path / "report").exists()


def copy_run(source, study, name, run):
    """Replace run ``name`` (index ``run``) of ``study`` by ``source``'s, mending
    ``results.csv`` to match."""
    shutil.rmtree(study / "runs" / name)
    shutil.copytree(source / "runs" / name, study / "runs" / name)
    moved = json.loads((study / "runs" / name / "final.json").read_text())
    lines = (study / "results.csv").read_text().splitlines()
    header = lines[0].split(",")
    for i, line in enumerate(lines[1:], start=1):
        cells = dict(zip(header, line.split(",")))
        if cells["run"] == run:
            cells.update({k: str(moved[k]) for k in header if k in moved})
            lines[i] = ",".join(cells[h] for h in header)
    (study / "results.csv").write_text("\n".join(lines) + "\n")


def test_a_preset_and_its_options_spelled_out_are_one_reading(conevo, tmp_path):
    """`paper_minimal` and `plausible` with the options it adds: the same bits, and a report
    takes a run of one into a study of the other (a preset's name is a label)."""
    named, spelled = tmp_path / "named", tmp_path / "spelled"
    options = {named: ["--set", "task.model=paper_minimal"],
               spelled: ["--set", "task.model=plausible", "--set", "task.sigmoid_slope=4.9",
                         "--set", "task.hidden_bias=true", "--set", "task.output_bias=true",
                         "--set", "task.structure_visible=true"]}
    for folder, extra in options.items():
        code, _, _ = conevo("study", "--profile", "smoke", "--envs", "1", "--methods", "neat",
                            "--runs", "2", "--out", folder, "--quiet", *extra)
        assert code == 0
    name = "env01-neat-run01"
    assert final(named / "runs" / name) == final(spelled / "runs" / name)
    copy_run(spelled, named, name, "1")
    code, _, err = conevo("report", named, "--out", tmp_path / "report")
    assert code == 0, err
    assert (tmp_path / "report" / "report.md").exists()
