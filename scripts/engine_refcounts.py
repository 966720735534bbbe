"""Reference-count operations left in the compiled engine, function by function.

Numba counts references to every array: an atomic increment when a function takes an array
and a decrement when it lets go, unless LLVM's reference-count pruning proves the pair
redundant. Left in a function that runs every step, each costs an atomic instruction per
call; before issue 14's last change they were about a fifth of the engine's CPU time
(docs/performance.md). This script compiles the engine afresh (a private cache folder, so
that Numba keeps the LLVM IR) for a dense and a graph team, and prints how many
``NRT_incref`` calls remain in the optimised IR of each compiled function; ``--check``
exits with status 1 when a function that runs every step keeps any::

    python scripts/engine_refcounts.py            # a table
    python scripts/engine_refcounts.py --check    # the test suite's guard

``lifetime`` and the trial loop keep theirs on purpose (they run once per lifetime), and
``connect`` runs once per join.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

#: Functions that run once per lifetime, per batch or per join, not every step.
NOT_PER_STEP = ("engine.lifetime", "engine._simulate", "numba_parfor_gufunc", "engine.connect")

COUNT = r"""
import json, re
import numpy as np
from conevo.networks import GraphNets, GraphSpec
from conevo.task import engine
from conevo.task.environments import get_environment
from conevo.task.params import TaskParams
from conevo.task.scenario import draw_scenarios
from conevo.task.trials import Trials

params = TaskParams.from_model("plausible", iterations=5)
env = get_environment(1)
scen = draw_scenarios(params, env, 2, 1, np.random.default_rng(0))
trials = Trials.build(np.zeros((1, 2), np.int64), scen)
dense = params.network_layout().assemble(np.zeros((1, 10, 25)))
graph = GraphNets.from_specs([GraphSpec(22, 3, ())])
counts = {}
for nets in (dense, graph):
    engine.simulate(params, env, nets, trials)
for sig in engine.lifetime.signatures:
    ir = engine.lifetime.inspect_llvm(sig)
    for body in re.split(r"\ndefine ", ir)[1:]:
        found = re.search(r"@([\w.$]+)\(", body.split("\n", 1)[0])
        name = re.sub(r"B\d+v\d+B.*$", "", found.group(1)) if found else "?"
        n = body.count("call void @NRT_incref")
        if n and not name.startswith("NRT_"):
            counts[name] = max(counts.get(name, 0), n)
print(json.dumps(counts))
"""


def count_increfs() -> dict[str, int]:
    """``NRT_incref`` calls per compiled function (the most over the network kinds)."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        done = subprocess.run([sys.executable, "-c", COUNT], env=env, capture_output=True,
                              text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"engine_refcounts: {done.stderr.strip().splitlines()[-1]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def readable(mangled: str) -> str:
    """``_ZN6conevo4task6engine5sense`` -> ``conevo.task.engine.sense``."""
    rest, names = mangled.removeprefix("_ZN"), []
    while (m := re.match(r"(\d+)", rest)) and len(rest) > len(m.group(1)):
        size = int(m.group(1))
        names.append(rest[len(m.group(1)): len(m.group(1)) + size])
        rest = rest[len(m.group(1)) + size:]
    return ".".join(names) or mangled


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="exit 1 if a per-step function keeps a reference count")
    args = parser.parse_args()
    counts = {readable(k): v for k, v in count_increfs().items()}
    per_step = {k: v for k, v in counts.items() if not any(p in k for p in NOT_PER_STEP)}
    for name, n in sorted(counts.items(), key=lambda kv: -kv[1]):
        where = "per step" if name in per_step else "not per step"
        print(f"{n:4d}  {name}  ({where})")
    over = sorted(k for k, v in per_step.items() if v > 0)
    if args.check and over:
        print(f"per-step functions keep reference counts: {', '.join(over)}")
        raise SystemExit(1)


if __name__ == "__main__":
    main()
