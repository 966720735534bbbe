"""Where the compiled engine spends its time, function by function, sampled by ``perf``.

A child process compiles the engine afresh (a private cache folder, so that Numba keeps each
compiled function's address), writes the entry address of every compiled function, and runs
the benchmark batch of ``conevo speed engine`` (random teams, environment 3, one thread) in a
loop; ``perf record`` samples it, and each sample in compiled code is given to the function
whose entry is the nearest below it. Needs Linux ``perf``::

    python scripts/engine_profile.py --model literal
    python scripts/engine_profile.py --model plausible \
        --team docs/results/engine-teams/env06-cone2-run00.npz:6

Shares are of the process's samples while the batch runs (one thread; a busy machine slows
every function alike, so the shares hold where absolute times would not).
"""

from __future__ import annotations

import argparse
import bisect
import collections
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from engine_refcounts import readable  # the same folder: the mangled names' reader

CHILD = r"""
import json, os, sys, time
import numpy as np
from numba.core.registry import CPUDispatcher
from conevo.experiments.teamfile import load_team
from conevo.networks import dense, graph
from conevo.task import engine
from conevo.task.environments import get_environment
from conevo.task.options import task_params
from conevo.task.random_team import random_team_batch
from conevo.task.scenario import draw_scenarios
from conevo.task.trials import Trials

model, team, trials, seconds, folder = sys.argv[1:6]
params = task_params({}, model)
env, nets, batch = random_team_batch(params, 3, int(trials), 10, 1, np.random.default_rng(0))
if team != "random":
    path, env_id = team.rsplit(":", 1)
    env = get_environment(int(env_id))
    loaded = load_team(path)
    nets, rows = loaded.nets, loaded.rows_for(10 if loaded.rows.size == 1 else loaded.rows.size)
    scen = draw_scenarios(params, env, rows.size, int(trials), np.random.default_rng(0))
    batch = Trials(np.tile(rows[None], (int(trials), 1)), scen.robots[:, None],
                   scen.blocks[:, None], scen.keys[:, None])
engine.simulate(params, env, nets, batch)
addresses = {}
for module in (engine, dense, graph):
    for dispatcher in vars(module).values():
        if isinstance(dispatcher, CPUDispatcher):
            for cres in dispatcher.overloads.values():
                for fn in cres.library._final_module.functions:
                    if not fn.is_declaration:
                        addresses[fn.name] = cres.library.get_pointer_to_function(fn.name)
json.dump(addresses, open(os.path.join(folder, "addresses.json"), "w"))
steps, start, clock = 0, time.time(), time.process_time()
open(os.path.join(folder, "ready"), "w").close()
while time.time() - start < float(seconds):
    steps += engine.simulate(params, env, nets, batch).robot_steps()
print(steps / (time.process_time() - clock) / 1e6)
"""


def attribute(samples: list[tuple[int, str]], addresses: dict[str, int]) -> collections.Counter:
    """Samples per compiled function (the nearest entry below), or per native symbol."""
    entries = sorted((a, name) for name, a in addresses.items())
    starts = [a for a, _ in entries]
    counts: collections.Counter = collections.Counter()
    for ip, symbol in samples:
        if symbol and "[unknown]" not in symbol:
            counts[f"(native) {symbol}"] += 1
            continue
        k = bisect.bisect_right(starts, ip) - 1
        counts[readable(entries[k][1]) if k >= 0 else "(unknown)"] += 1
    return counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="literal")
    parser.add_argument("--team", default="random", help="FILE.npz:ENV, or random")
    parser.add_argument("--trials", type=int, default=48)
    parser.add_argument("--seconds", type=float, default=20.0, help="how long perf samples")
    parser.add_argument("--top", type=int, default=15)
    args = parser.parse_args()
    if shutil.which("perf") is None:
        parser.exit(2, "engine_profile.py: needs Linux perf on the PATH\n")
    with tempfile.TemporaryDirectory() as folder:
        env = {**os.environ, "NUMBA_NUM_THREADS": "1",
               "NUMBA_CACHE_DIR": str(Path(folder) / "cache")}
        child = subprocess.Popen(
            [sys.executable, "-c", CHILD, args.model, args.team, str(args.trials),
             str(args.seconds + 5), folder], env=env, stdout=subprocess.PIPE, text=True)
        while not (Path(folder) / "ready").exists():
            if child.poll() is not None:
                parser.exit(2, "engine_profile.py: the batch failed to start\n")
            time.sleep(0.5)
        data = str(Path(folder) / "perf.data")
        subprocess.run(["perf", "record", "-q", "-F", "2000", "-p", str(child.pid), "-o", data,
                        "--", "sleep", str(args.seconds)], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        rate = float(child.communicate()[0])
        lines = subprocess.run(["perf", "script", "-i", data, "-F", "ip,sym"], check=True,
                               capture_output=True, text=True).stdout.splitlines()
        addresses = json.loads((Path(folder) / "addresses.json").read_text())
    samples = [(int(p[0], 16), " ".join(p[1:])) for p in (ln.split() for ln in lines) if p]
    counts = attribute(samples, addresses)
    total = sum(counts.values())
    print(f"{args.model}, {args.team}: {rate:.2f} M robot-steps/s (CPU time, 1 thread), "
          f"{total} samples")
    for name, n in counts.most_common(args.top):
        print(f"{100 * n / total:6.1f} %  {name}")


if __name__ == "__main__":
    main()
