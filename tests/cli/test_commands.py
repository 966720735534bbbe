"""The command line does no real work: each handler parses, validates, calls one library
function and prints, in at most 30 lines; the former names of the speed commands still
work."""

import argparse
import ast
import json
from pathlib import Path

import pytest

from conevo.cli import build_parser

CLI = Path(__file__).resolve().parents[2] / "conevo" / "cli"
LONGEST = 30


def handlers():
    """(module, name, lines) of every ``cmd_*`` function in ``conevo/cli/``."""
    for path in sorted(CLI.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and node.name.startswith("cmd_"):
                yield path.name, node.name, node.end_lineno - node.lineno + 1


def subcommands(parser, prefix=()):
    """(words, parser) of every command that runs something, ``speed engine`` included."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from subcommands(sub, (*prefix, name))
            return
    yield prefix, parser


def test_every_handler_is_at_most_30_lines():
    found = list(handlers())
    assert {"cmd_simulate", "cmd_evolve", "cmd_reproduce", "cmd_benchmark"} <= \
        {n for _, n, _ in found}
    long = [(m, n, lines) for m, n, lines in found if lines > LONGEST]
    assert not long, long


def test_every_command_runs_a_cmd_function_of_the_cli():
    names = {n for _, n, _ in handlers()}
    commands = dict(subcommands(build_parser()))
    assert {("speed", "engine"), ("speed", "generation"), ("bench",), ("timing",),
            ("benchmark",), ("evolve",), ("replay",), ("reproduce",)} <= set(commands)
    for words, parser in commands.items():
        func = parser.get_default("func")
        assert func.__name__ in names and func.__module__.startswith("conevo.cli."), words


@pytest.mark.parametrize("alias, command", [(("bench",), ("speed", "engine")),
                                            (("timing",), ("speed", "generation"))])
def test_a_former_name_is_the_same_command(alias, command):
    commands = dict(subcommands(build_parser()))
    old, new = commands[alias], commands[command]
    assert old.get_default("func") is new.get_default("func")
    assert [a.option_strings for a in old._actions] == [a.option_strings for a in new._actions]


def test_bench_and_speed_engine_measure_the_same_trials(conevo):
    argv = ["--trials", "3", "--robots", "2", "--iterations", "40", "--json"]
    old, new = (json.loads(conevo(*words, *argv)[1]) for words in (["bench"], ["speed", "engine"]))
    for key in ("trials", "robots", "iterations", "robot_steps", "environment", "model"):
        assert old[key] == new[key]
    assert new["robot_steps_per_s"] > 0


def test_timing_and_speed_generation_time_the_same_generation(conevo):
    argv = ["--method", "neat", "--env", "1", "--profile", "smoke", "--json"]
    old, new = (json.loads(conevo(*words, *argv)[1]) for words in (["timing"],
                                                                    ["speed", "generation"]))
    for key in ("method", "env", "team_trials", "team_size", "robot_steps"):
        assert old[key] == new[key]
    assert new["generation_s"] > 0 and new["engine_s"] > 0
