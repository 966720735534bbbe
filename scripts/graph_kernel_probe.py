"""Is NEAT's lane kernel held back by the latency of its logistic units? A probe.

A team of clones runs its graph for all ten robots at once, one lane each
(``graph_forward_members``): every unit's logistic is a chain of about thirty dependent
operations. If the kernel waited on that chain, two graphs stepped in one loop, unit by unit
(two independent chains side by side), would run nearly twice as fast per unit. This script
measures that on the graphs of a committed fixture (docs/results/engine-fixtures/), with
random inputs in [0, 1] each step, one thread, CPU time::

    python scripts/graph_kernel_probe.py docs/results/engine-fixtures/x25-env06-neat-gen500

It prints ns per unit (a team's padded lanes) of the engine's kernel, of the probe's loop
stepping one graph, and of the same loop stepping two, round by round, after checking that
they give every node the same value bit for bit
(docs/performance.md, *Where the limit is*).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from conevo.experiments.run import Run
from conevo.experiments.timing import load_fixture
from conevo.networks.activation import sigmoid
from conevo.networks.dense import lanes_for
from conevo.networks.graph import graph_forward_members
from conevo.task.engine import Graph

TEAM = 10


@numba.njit(error_model="numpy")
def engine_steps(graph, net, xs, work, stable, out):
    """``xs.shape[0]`` steps of graph ``net`` for a team of clones, by the engine's kernel."""
    rows = np.full(TEAM, net, np.int64)
    due = np.ones(TEAM, np.bool_)
    for s in range(xs.shape[0]):
        graph_forward_members(graph, rows, TEAM, due, xs[s], stable, out, work)


@numba.njit(error_model="numpy", inline="always")
def link_sums(graph, net, c, work, lanes):
    """Unit ``c`` of graph ``net``: the sum over its links into ``work``'s scratch row."""
    in_start, in_src, in_w = graph[2], graph[3], graph[4]
    tmp = work.shape[0] - 1
    for m in range(lanes):
        work[tmp, m] = 0.0
    for link in range(in_start[net, c], in_start[net, c + 1]):
        w, src = in_w[net, link], in_src[net, link]
        for m in range(lanes):
            work[tmp, m] += w * work[src, m]


@numba.njit(error_model="numpy")
def paired_steps(graph, a, b, xs, work_a, work_b):
    """The same steps for graphs ``a`` and ``b`` at once: unit ``c`` of each in turn, the
    lanes innermost, each lane's operations in the engine kernel's order (``b < 0``: graph
    ``a`` alone, by the same loop)."""
    order, n_compute, slope, p = graph[0], graph[1], graph[5], graph[6]
    tmp = work_a.shape[0] - 1
    lanes = work_a.shape[1]
    for s in range(xs.shape[0]):
        for m in range(TEAM):
            for k in range(p):
                work_a[k, m] = xs[s, k, m]
                work_b[k, m] = xs[s, k, m]
            work_a[p, m] = 1.0
            work_b[p, m] = 1.0
        n_b = n_compute[b] if b >= 0 else 0
        for c in range(max(n_compute[a], n_b)):
            if c < n_compute[a]:
                link_sums(graph, a, c, work_a, lanes)
            if c < n_b:
                link_sums(graph, b, c, work_b, lanes)
            if c < n_compute[a]:
                node = order[a, c]
                for m in range(lanes):
                    work_a[node, m] = sigmoid(work_a[tmp, m], slope)
            if c < n_b:
                node = order[b, c]
                for m in range(lanes):
                    work_b[node, m] = sigmoid(work_b[tmp, m], slope)


def fixture_graphs(folder: Path):
    """The live graphs of the generation after a NEAT fixture's checkpoint."""
    cfg, state = load_fixture(folder)
    with tempfile.TemporaryDirectory() as tmp:
        run = Run(cfg, Path(tmp))
        strategy = run.method.restore(state["strategy"])
        nets, _ = run.method.teams(strategy, strategy.ask())
    if not hasattr(nets, "live"):
        raise SystemExit(f"{folder} is not a NEAT fixture")
    return nets.live()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("fixture", type=Path)
    parser.add_argument("--graphs", type=int, default=40, help="graphs timed (pairs of them)")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    try:
        nets = fixture_graphs(args.fixture)
    except ValueError as exc:  # a missing, damaged or foreign fixture, named in one line
        raise SystemExit(f"graph_kernel_probe: {exc}") from None
    count = min(args.graphs, nets.size) // 2 * 2
    p = nets.n_inputs
    graph = Graph(nets.order, nets.n_compute, nets.in_start, nets.in_src, nets.in_w,
                  nets.slope, p)
    lanes = int(lanes_for(TEAM))  # the engine's padded width for a team of ten
    xs = np.random.default_rng(0).random((args.steps, p, lanes))
    work = [np.zeros((nets.n_slots + 2, lanes)) for _ in range(3)]
    stable, out = np.zeros(lanes, np.bool_), np.zeros((3, lanes))
    for a in range(0, count, 2):  # compiles, and checks the bits on every pair
        for w in work:
            w[:] = 0.0
        paired_steps(graph, a, a + 1, xs, work[1], work[2])
        for g, paired in ((a, work[1]), (a + 1, work[2])):
            work[0][:] = 0.0
            engine_steps(graph, g, xs, work[0], stable, out)
            if not np.array_equal(work[0][:-2, :TEAM], paired[:-2, :TEAM]):
                raise SystemExit(f"graph {g}: the two loops disagree (a bug of this probe)")
    units = int(nets.n_compute[:count].sum()) * args.steps
    rounds = []
    for _ in range(args.rounds):
        start = time.process_time()
        for g in range(count):
            engine_steps(graph, g, xs, work[0], stable, out)
        engine_s = time.process_time() - start
        start = time.process_time()
        for g in range(count):
            paired_steps(graph, g, -1, xs, work[1], work[2])
        alone_s = time.process_time() - start
        start = time.process_time()
        for a in range(0, count, 2):
            paired_steps(graph, a, a + 1, xs, work[1], work[2])
        paired_s = time.process_time() - start
        rounds.append({"engine_ns_per_unit": 1e9 * engine_s / units,
                       "alone_ns_per_unit": 1e9 * alone_s / units,
                       "paired_ns_per_unit": 1e9 * paired_s / units,
                       "alone_over_paired": alone_s / paired_s})
    if args.json:
        print(json.dumps({"fixture": str(args.fixture), "graphs": count, "lanes": lanes,
                          "rounds": rounds}))
        return
    for r in rounds:
        print(f"ns per unit: engine kernel {r['engine_ns_per_unit']:.1f}, probe one graph "
              f"{r['alone_ns_per_unit']:.1f}, two graphs at once {r['paired_ns_per_unit']:.1f}"
              f" (one / two: {r['alone_over_paired']:.2f}x)")


if __name__ == "__main__":
    main()
