"""``conevo benchmark``: JSON keys, the table, and one-line errors with exit code 2."""

import json


def test_benchmark_json(conevo):
    code, out, _ = conevo("benchmark", "xor", "--algo", "neat", "--runs", "2",
                       "--seed", "3", "--json")
    result = json.loads(out)
    assert code == 0
    for key in ("success_rate", "mean_evaluations", "median_evaluations", "std_evaluations",
                "max_evaluations", "mean_generations", "wall_s_per_run", "mean_hidden_nodes",
                "mean_enabled_connections"):
        assert key in result
    assert result["runs"] == 2 and result["task"] == "xor" and result["algo"] == "neat"
    assert result["published"]["mean_evaluations"] == 4755


def test_benchmark_table(conevo):
    code, out, _ = conevo("benchmark", "xor", "--runs", "1")
    assert code == 0 and "mean evaluations" in out and "4,755" in out


def test_benchmark_errors_are_one_line_with_exit_code_2(conevo):
    for argv, culprit in ((("benchmark", "xor", "--runs", "0"), "--runs"),
                          (("benchmark", "xor", "--seed", "-2"), "--seed"),
                          (("benchmark", "xor", "--algo", "sane"), "--algo"),
                          (("benchmark", "tsp"), "tsp"),
                          (("benchmark", "xor", "--runs", "many"), "--runs")):
        code, out, err = conevo(*argv)
        assert code == 2 and out == ""
        assert len(err.strip().splitlines()) == 1 and culprit in err


def test_benchmark_set_changes_the_preset_and_is_recorded(conevo):
    code, out, _ = conevo("benchmark", "xor", "--runs", "1", "--seed", "2", "--json",
                          "--set", "neat.pop_size=50", "--set", "neat.weight_scheme=cpp")
    result = json.loads(out)
    assert code == 0
    assert result["overrides"] == {"pop_size": 50, "weight_scheme": "cpp"}
    assert result["per_run"][0]["evaluations"] % 50 == 0
    code, out, _ = conevo("benchmark", "xor", "--runs", "1", "--set", "neat.pop_size=50")
    assert code == 0 and "neat.pop_size=50" in out
    code, out, _ = conevo("benchmark", "xor", "--runs", "1", "--set", "pop_size=50",
                          "--set", "budget=600")    # bare keys that one section has
    assert code == 0 and "neat.pop_size=50" in out and "task.budget=600" in out


def test_benchmark_set_errors_are_one_line_with_exit_code_2(conevo):
    for sets, algo, culprit in (
            (["neat.pop_size=0"], "neat", "pop_size"),
            (["neat.add_node_prob=-0.1"], "neat", "add_node_prob"),
            (["neat.weight_power=strong"], "neat", "weight_power"),
            (["neat.elitism_by=size"], "neat", "elitism_by"),
            (["neat.sizes=3"], "neat", "sizes"),
            (["esp.subpop_size=0"], "esp", "subpop_size"),
            (["esp.mutation_rate=-1"], "esp", "mutation_rate"),
            (["esp.init_range=wide"], "esp", "init_range"),
            (["esp.pop_size=3"], "esp", "pop_size"),
            (["esp.subpop_size=20"], "neat", "--algo esp"),
            (["task.champion=species"], "neat", "champion"),
            (["weight_clip=0.5"], "neat", "esp.weight_clip"),   # a bare key of two sections
            (["subpop_siz=3"], "esp", "esp.subpop_size"),       # what was meant is named
            (["neat.pop_size"], "neat", "key=value")):
        argv = ["benchmark", "xor", "--algo", algo, "--runs", "1"]
        for item in sets:
            argv += ["--set", item]
        code, out, err = conevo(*argv)
        assert code == 2 and out == "", (sets, err)
        assert len(err.strip().splitlines()) == 1 and culprit in err, (sets, err)
    code, _, err = conevo("benchmark", "dpnv", "--runs", "1", "--set", "task.champion=worst")
    assert code == 2 and "task.champion" in err and len(err.strip().splitlines()) == 1
