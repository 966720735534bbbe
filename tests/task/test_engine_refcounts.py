"""The engine's per-step functions keep no array reference counts (docs/performance.md).

Each count left in a function that runs every step is an atomic instruction per call; they
were about a fifth of the engine's CPU time. ``scripts/engine_refcounts.py`` compiles the
engine afresh and reads the optimised IR; this guards the result.
"""

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "engine_refcounts.py"


def _script():
    import importlib.util

    spec = importlib.util.spec_from_file_location("engine_refcounts", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_per_step_functions_keep_no_reference_counts():
    done = subprocess.run([sys.executable, str(SCRIPT), "--check"], capture_output=True,
                          text=True, check=False, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    rows = [line.split() for line in done.stdout.splitlines()]
    listed = {row[1]: int(row[0]) for row in rows}
    # the once-per-lifetime function keeps its own (its arrays are made there), which shows
    # that the IR was read at all
    assert listed.get("conevo.task.engine.lifetime", 0) > 0
    assert "conevo.task.engine.sense" not in listed
    assert "conevo.networks.dense.dense_forward_members" not in listed
    assert "conevo.networks.graph.graph_forward_members" not in listed


def test_mangled_names_are_read_back():
    readable = _script().readable
    assert readable("_ZN6conevo4task6engine5sense") == "conevo.task.engine.sense"
    assert readable("_ZN6conevo8networks5dense21dense_forward_members") == (
        "conevo.networks.dense.dense_forward_members")
    assert readable("cfunc.x") == "cfunc.x"
