"""The benchmark runner: seeds, evaluation counting, failed runs, aggregate figures."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from conevo.algorithms.neat import NEATConfig
from conevo.benchmarks.base import BenchmarkTask, Evaluation
from conevo.benchmarks.runner import (
    PUBLISHED,
    benchmark,
    graph_size,
    make_task,
    run_once,
    run_seeds,
    summarize,
)
from conevo.benchmarks.xor import XOR
from conevo.networks import GraphNets, GraphSpec

KEYS = {"success_rate", "mean_evaluations", "median_evaluations", "std_evaluations",
        "max_evaluations", "mean_generations", "wall_s_per_run", "mean_hidden_nodes",
        "mean_enabled_connections", "published", "per_run", "runs", "task", "algo", "budget"}


class Impossible(BenchmarkTask):
    """Never solved: every run fails and is charged the whole budget."""

    name = "impossible"
    num_inputs, num_outputs = 2, 1
    max_evaluations = 100

    def evaluate(self, candidates):
        n = len(candidates)
        return Evaluation(np.zeros(n), np.zeros(n, bool), n)

    def neat_config(self, **overrides):
        return replace(NEATConfig.stanley2002(2, 1), pop_size=30, **overrides)


def test_run_seeds_are_derived_and_stable_under_more_runs():
    assert run_seeds(0, 5) == run_seeds(0, 5)
    assert run_seeds(0, 8)[:5] == run_seeds(0, 5)
    assert run_seeds(1, 5) != run_seeds(0, 5) and len(set(run_seeds(0, 50))) == 50


def test_a_failed_run_counts_its_whole_budget():
    result = run_once(Impossible(), "neat", 3)
    assert not result.solved and result.evaluations == 100 and result.generations == 4
    summary = summarize(Impossible(), "neat", 0, [result, result])
    assert summary["success_rate"] == 0.0 and summary["mean_evaluations"] == 100.0
    assert summary["mean_hidden_nodes"] is None


def test_benchmark_aggregates_runs_with_the_published_figures():
    out = benchmark("xor", "neat", 3, seed=5)
    assert KEYS <= set(out)
    evals = [r["evaluations"] for r in out["per_run"]]
    assert out["mean_evaluations"] == pytest.approx(np.mean(evals))
    assert out["median_evaluations"] == pytest.approx(np.median(evals))
    assert out["std_evaluations"] == pytest.approx(np.std(evals, ddof=1))
    assert out["max_evaluations"] == max(evals)
    assert out["published"] == PUBLISHED[("xor", "neat")]
    again = benchmark("xor", "neat", 3, seed=5)
    assert [r["evaluations"] for r in again["per_run"]] == evals


def test_graph_size_reads_hidden_nodes_and_links_of_a_row():
    nets = GraphNets.from_specs([GraphSpec(2, 1, ((0, 3, 1.0),)),
                                 GraphSpec(2, 1, ((0, 5, 1.0), (5, 4, 1.0), (4, 3, 1.0),
                                                  (1, 3, 1.0)))])
    assert graph_size(nets, 0) == (0, 1) and graph_size(nets, 1) == (2, 4)


def test_registry_and_argument_errors():
    assert isinstance(make_task("xor"), XOR)
    with pytest.raises(ValueError, match="unknown benchmark"):
        make_task("tsp")
    with pytest.raises(ValueError, match="runs"):
        benchmark("xor", "neat", 0)
    with pytest.raises(ValueError, match="algorithm"):
        benchmark("xor", "sane", 1)
    with pytest.raises(ValueError, match="seed"):
        benchmark("xor", "neat", 1, seed=-1)


def test_task_options_set_the_budget_and_are_checked():
    assert make_task("xor", {"budget": 300}).max_evaluations == 300
    assert make_task("xor").max_evaluations == 15_000
    assert make_task("dpnv", {"budget": 5000, "champion": "best"}).champion == "best"
    out = benchmark("xor", "neat", 2, seed=1, task_options={"budget": 150},
                    overrides={"pop_size": 75})
    assert out["budget"] == 150 and out["task_options"] == {"budget": 150}
    assert all(r["evaluations"] <= 150 for r in out["per_run"])
    for options, culprit in (({"budget": 0}, "budget"), ({"budget": 2.5}, "budget"),
                             ({"graph_bias": 0.5}, "graph_bias")):
        with pytest.raises(ValueError, match=culprit):
            make_task("xor", options)


def test_evaluations_are_counted_to_the_first_solver_and_in_whole_generations():
    out = benchmark("dpv", "esp", 1, seed=0, task_options={"budget": 4000})
    run = out["per_run"][0]
    size = 200  # ESP's DPV preset: 10 sub-populations of 20, 200 networks a generation
    if run["solved"]:
        assert run["generation_evaluations"] == run["generations"] * size
        assert (run["generations"] - 1) * size < run["evaluations"] <= run["generation_evaluations"]
    else:
        assert run["generation_evaluations"] == run["evaluations"] == 4000
    # the published ESP figure (19 generations x 200) is compared in whole generations
    assert out["compared"] == {"count": "generations", "published": 3800,
                               "measured": out["mean_generation_evaluations"]}


def test_a_failed_run_counts_its_whole_budget_in_both_counts():
    result = run_once(Impossible(), "neat", 3)
    assert result.generation_evaluations == result.evaluations == 100
    assert summarize(Impossible(), "neat", 0, [result])["compared"] is None
