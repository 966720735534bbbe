"""The task commands: output shapes, and one-line errors with exit code 2."""

import json
import subprocess
import sys

import pytest


def test_envs_json(conevo):
    code, out, _ = conevo("envs", "--json")
    rows = json.loads(out)
    assert code == 0 and len(rows) == 10
    assert rows[8] == {"id": 9, "schema": "CBCBBBBBBB", "blocks": {"A": 0, "B": 8, "C": 2},
                       "r_max": 60.0, "solo_ceiling": 10 / 60}
    assert rows[5]["solo_ceiling"] == 10 / 75 and rows[0]["solo_ceiling"] == 1.0


@pytest.mark.slow
def test_simulate_json_reports_cooperation(conevo):
    code, out, _ = conevo("simulate", "--env", "6", "--controller", "scripted", "--lifetimes",
                          "1", "--json")
    result = json.loads(out)
    assert code == 0 and result["team_fitness"] == 1.0
    # the seed needs one robot, the nine B-C joins two each
    assert result["joins_by_robots_required"] == [[1, 9, 0]]
    assert result["cooperative_joins"] == [9] and result["co_hold_steps"][0] > 0
    assert sum(result["robot_cooperative_joins"]) >= 18
    # --epochs, the paper's word and the option's former name, is the same option
    code, out, _ = conevo("simulate", "--env", "6", "--controller", "scripted-solo",
                          "--epochs", "1", "--json")
    result = json.loads(out)
    assert result["team_fitness"] == 10 / 75 and result["cooperative_joins"] == [0]


@pytest.mark.slow
def test_a_reader_that_goes_away_is_no_error():
    # the pipe is closed before the command writes, as with `conevo envs --json | head -0`
    proc = subprocess.Popen(
        [sys.executable, "-c", "from conevo.cli import main; raise SystemExit(main("
         "['envs', '--json']))"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait() == 141 and "Traceback" not in err, err


@pytest.mark.slow
def test_simulate_scripted_json_and_gif(conevo, tmp_path):
    gif = tmp_path / "team.gif"
    code, out, _ = conevo("simulate", "--env", "1", "--controller", "scripted",
                       "--robots", "10", "--lifetimes", "1", "--seed", "0", "--json",
                       "--gif", str(gif))
    result = json.loads(out)
    assert code == 0 and result["team_fitness"] >= 0.99
    assert len(result["robot_fitness"]) == 10 and set(result["grips"]) == {"A", "B", "C"}
    assert sum(result["grips"]["A"]) >= 5 and result["connections"] == [10]
    assert gif.stat().st_size > 1000


def test_simulate_random_is_reproducible(conevo):
    args = ("simulate", "--env", "3", "--controller", "random", "--robots", "3", "--lifetimes",
            "2", "--seed", "4", "--set", "iterations=200", "--json")
    _, first, _ = conevo(*args)
    _, second, _ = conevo(*args)
    assert first == second and json.loads(first)["steps"] == [200, 200]


@pytest.mark.parametrize("argv, culprit", [
    (["simulate", "--env", "0", "--controller", "scripted"], "environment"),
    (["simulate", "--env", "1", "--controller", "scripted", "--robots", "0"], "--robots"),
    (["simulate", "--env", "1", "--controller", "scripted", "--set", "walls=round"], "walls"),
    (["simulate", "--env", "1", "--controller", "scripted", "--set", "nonsense=1"], "nonsense"),
    (["simulate", "--env", "1", "--controller", "scripted", "--set", "oops"], "key=value"),
    (["simulate", "--env", "1", "--controller", "missing.npz"], "missing.npz"),
    (["simulate", "--env", "x", "--controller", "scripted"], "--env"),
    (["bench", "--trials", "0"], "--trials"),
])
def test_bad_input_is_one_line_and_exit_code_2(conevo, argv, culprit):
    code, _, err = conevo(*argv)
    assert code == 2
    assert err.count("\n") == 1 and culprit in err


def test_a_damaged_team_file_is_named(conevo, tmp_path):
    bad = tmp_path / "team.npz"
    bad.write_bytes(b"not a zip")
    code, _, err = conevo("simulate", "--env", "1", "--controller", str(bad))
    assert code == 2 and "damaged" in err and str(bad) in err


def test_bench_reports_both_engines(conevo):
    code, out, _ = conevo("bench", "--trials", "4", "--robots", "3", "--iterations", "60",
                       "--json")
    result = json.loads(out)
    assert code == 0
    for key in ("robot_steps_per_s", "reference_robot_steps_per_s", "threads", "compile_s"):
        assert result[key] > 0
