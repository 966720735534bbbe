"""A run records the software stack it started on, and a resume on another stack says so."""

import ast
import json
from pathlib import Path

import numba
import numpy as np

import conevo
from conevo.experiments.config import apply_overrides, load_profile, resolve
from conevo.experiments.provenance import software_stack, stack_changes
from conevo.experiments.run import Run
from conevo.storage import save_json, sealed, without_seal
from tests.experiments.runfiles import final, metrics


def config():
    overrides = {"generations": 4, "checkpoint_every": 2}
    return resolve(apply_overrides(load_profile("smoke"), overrides), "cone2", 1, 5)


def test_the_stack_names_the_installed_releases():
    stack = software_stack()
    assert stack["numpy"] == np.__version__ and stack["numba"] == numba.__version__
    assert stack["cpu"] and stack["python"].count(".") == 2


def test_stack_changes_lists_each_difference():
    stack = software_stack()
    assert stack_changes(stack, stack) == []
    assert stack_changes(None, stack) == []  # a folder from before stacks were recorded
    older = {**stack, "numba": "0.1.0", "cpu": "another CPU"}
    assert stack_changes(older, stack) == [f"cpu another CPU -> {stack['cpu']}",
                                           f"numba 0.1.0 -> {stack['numba']}"]


def test_a_resume_on_another_stack_is_named_and_still_continues(tmp_path, capsys):
    whole, part = tmp_path / "whole", tmp_path / "part"
    Run(config(), whole).execute()
    assert json.loads((whole / "config.json").read_text())["stack"] == software_stack()
    Run(config(), part).execute()
    (part / "final.json").unlink()
    (part / "checkpoints" / "gen_000004.npz").unlink()
    record = json.loads((part / "config.json").read_text())
    record = without_seal(record)  # as a conevo on that stack wrote it
    save_json(part / "config.json", sealed({**record, "stack": {**record["stack"],
                                                               "numba": "0.1.0"}}, part))
    capsys.readouterr()
    Run(config(), part).execute(resume=True)
    err = capsys.readouterr().err
    assert "part started on another software stack" in err and "numba 0.1.0 ->" in err
    assert metrics(part) == metrics(whole) and final(part) == final(whole)


def test_a_resume_on_the_same_stack_says_nothing(tmp_path, capsys):
    Run(config(), tmp_path).execute()
    (tmp_path / "final.json").unlink()
    (tmp_path / "checkpoints" / "gen_000004.npz").unlink()
    capsys.readouterr()
    Run(config(), tmp_path).execute(resume=True)
    assert "software stack" not in capsys.readouterr().err


#: NumPy functions whose SIMD kernels round differently on different CPUs.
CPU_DEPENDENT = {"exp", "expm1", "log", "log1p", "log2", "log10", "sin", "cos", "tan", "arcsin",
                 "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh", "power", "float_power"}
#: What a run computes: the strategies, the networks, the engine and the scenes.
RUN_PATH = ("algorithms", "networks", "task")


def test_nothing_a_run_computes_calls_a_cpu_dependent_numpy_function():
    """The reason one seed gives the same bits on every CPU: ``np.tan`` and its kind never
    appear on the run's path (the scripted team and the figures are not on it)."""
    root = Path(conevo.__file__).parent
    found = []
    for layer in RUN_PATH:
        for path in sorted((root / layer).rglob("*.py")):
            if path.name == "scripted.py":  # a hand-written team for feasibility, never evolved
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                if (isinstance(node, ast.Attribute) and node.attr in CPU_DEPENDENT
                        and isinstance(node.value, ast.Name) and node.value.id == "np"):
                    found.append(f"{path.relative_to(root)}:{node.lineno} np.{node.attr}")
    assert not found, found
