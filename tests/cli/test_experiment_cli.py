"""``conevo evolve`` and ``conevo study``: a bad NEAT or CONE-2 (ESP operator) option is one
line naming it, exit code 2, before any run starts."""

import pytest


@pytest.mark.parametrize("item, culprit", [
    ("neat.add_node_prob=-0.5", "add_node_prob"),
    ("neat.toggle_enable_prob=often", "toggle_enable_prob"),
    ("neat.weight_scheme=severe", "weight_scheme"),
    ("neat.pop_size=0", "pop_size"),
    ("cone2.mutation_rate=-0.1", "mutation_rate"),
    ("cone2.subpop_size=0", "subpop_size"),
])
def test_bad_algorithm_options_are_one_line_with_exit_code_2(conevo, tmp_path, item, culprit):
    method = item.split(".")[0]
    for argv in (["evolve", "--method", method, "--env", "1", "--out", tmp_path / "run"],
                 ["study", "--methods", method, "--envs", "1", "--runs", "1",
                  "--out", tmp_path / "study"]):
        code, out, err = conevo(*argv, "--profile", "smoke", "--set", item)
        assert code == 2, err
        assert len(err.strip().splitlines()) == 1 and culprit in err
    assert not (tmp_path / "run").exists() or not any((tmp_path / "run").iterdir())


@pytest.mark.parametrize("items, culprit", [
    (["task.sigmoid_slope=steep"], "sigmoid_slope"),
    (["task.sigmoid_slope=0"], "sigmoid_slope"),
    (["neat.slope=1.0"], "neat.slope"),
    (["reeval_lifetimes=-1"], "reeval_lifetimes"),
    (["reeval_lifetimes=2.5"], "reeval_lifetimes"),
    (["cone2.keep_elites=often"], "keep_elites"),
    (["cone2.keep_elites=true", "cone2.replacement=bottom"], "keep_elites"),
    (["cone2.keep_elites=1"], "keep_elites"),
    (["cone2.delta_on_stagnation_at_max=2"], "delta_on_stagnation_at_max"),
])
def test_bad_fairness_options_are_one_line_with_exit_code_2(conevo, tmp_path, items, culprit):
    """The options of a fair comparison (decisions P4-P7), refused for both methods' runs."""
    sets = [arg for item in items for arg in ("--set", item)]
    for method in ("cone2", "neat"):
        code, out, err = conevo("evolve", "--method", method, "--env", "1", "--out",
                                tmp_path / method, "--profile", "smoke", *sets)
        assert code == 2, err
        assert len(err.strip().splitlines()) == 1 and culprit in err
        assert not (tmp_path / method).exists()


def test_a_new_run_needs_its_method_and_environment(conevo, tmp_path):
    for argv in (["--env", "1"], ["--method", "neat"]):
        code, out, err = conevo("evolve", *argv, "--out", tmp_path / "run")
        assert code == 2 and out == "" and err.count("\n") == 1, err
        assert "give --method and --env" in err
    assert not (tmp_path / "run").exists()


def test_controls_only_starts_no_run(conevo, tmp_path):
    code, out, err = conevo("study", "--methods", "neat", "--envs", "1", "--runs", "1",
                            "--profile", "smoke", "--quiet", "--controls-only",
                            "--out", tmp_path / "study")
    assert code == 0, err
    assert "0 runs finished, 1 not finished" in out
    assert (tmp_path / "study" / "controls" / "ceiling_env01.json").exists()
    assert not list((tmp_path / "study").glob("runs/*/final.json"))
