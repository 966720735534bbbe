"""XOR, the first benchmark of Stanley & Miikkulainen (2002, section 4.1).

Two inputs and a bias, one output. Fitness is (4 − Σ|o − t|)² over the four patterns; a network
solves XOR when every output is on the correct side of 0.5 (``o >= 0.5`` exactly for targets of
1, as in NEAT C++'s ``xor_evaluate``).

Each pattern starts from zero activations. A feed-forward graph is exact after one step (see
:mod:`conevo.networks.graph`) and is stepped once; a graph with a recurrent link (crossover can
assemble one even when add-link makes none) and a dense network with a context are stepped
``STEPS`` times, a short relaxation (for a feed-forward network the further steps would only
recompute the same values). Dense (ESP) networks take the two inputs and use their own hidden
and output biases.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from conevo.algorithms.base import Candidates
from conevo.algorithms.esp import ESPConfig
from conevo.algorithms.neat import NEATConfig
from conevo.benchmarks.base import BenchmarkTask, Evaluation, esp_preset, neat_preset
from conevo.networks import DenseLayout, DenseNets, GraphNets, dense_forward, graph_forward
from conevo.validation import InputError

INPUTS = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
TARGETS = np.array([0.0, 1.0, 1.0, 0.0])
#: Network steps per pattern (from zero activations).
STEPS = 5


@numba.njit(cache=True)
def xor_outputs(order, n_compute, in_start, in_src, in_w, n_slots, n_inputs, slope, inputs,
                steps):
    """Output ``[N, patterns]`` of every graph of a batch (first output node).

    A graph without a recurrent link (one whose source is computed at or after its target)
    is exact after one step and runs one; the others run ``steps``.
    """
    n_nets, n_pat = order.shape[0], inputs.shape[0]
    out = np.empty((n_nets, n_pat))
    act = np.zeros(n_slots)
    position = np.full(n_slots, -1)
    for n in range(n_nets):
        position[:] = -1
        for c in range(n_compute[n]):
            position[order[n, c]] = c
        recurrent = False
        for c in range(n_compute[n]):
            for link in range(in_start[n, c], in_start[n, c + 1]):
                if position[in_src[n, link]] >= c:
                    recurrent = True
        n_steps = steps if recurrent else 1
        for p in range(n_pat):
            act[:] = 0.0
            act[:n_inputs] = inputs[p]
            act[n_inputs] = 1.0
            for _ in range(n_steps):
                graph_forward(order[n], n_compute[n], in_start[n], in_src[n], in_w[n], slope,
                              act)
            out[n, p] = act[n_inputs + 1]
    return out


@numba.njit(cache=True)
def xor_outputs_dense(w_in, w_ctx, b_hid, w_out, b_out, slope, inputs, steps):
    """Output ``[N, patterns]`` of every dense network of a batch (first output)."""
    n_nets, n_pat, n_hid = w_in.shape[0], inputs.shape[0], w_in.shape[2]
    out = np.empty((n_nets, n_pat))
    hidden, pre, y = np.zeros(n_hid), np.zeros(n_hid), np.zeros(w_out.shape[2])
    n_steps = steps if w_ctx.shape[1] > 0 else 1
    for n in range(n_nets):
        for p in range(n_pat):
            hidden[:] = 0.0
            for _ in range(n_steps):
                dense_forward(w_in[n], w_ctx[n], b_hid[n], w_out[n], b_out[n], slope, inputs[p],
                              hidden, y, pre)
            out[n, p] = y[0]
    return out


def evaluate_nets(nets: GraphNets | DenseNets) -> tuple[np.ndarray, np.ndarray]:
    """``(fitness, solved)`` of every network of ``nets`` (2 inputs, first output read)."""
    if isinstance(nets, GraphNets) and nets.n_inputs == 2:
        out = xor_outputs(nets.order, nets.n_compute, nets.in_start, nets.in_src, nets.in_w,
                          nets.n_slots, nets.n_inputs, nets.slope, INPUTS, STEPS)
    elif isinstance(nets, DenseNets) and nets.n_inputs == 2:
        out = xor_outputs_dense(nets.w_in, nets.w_ctx, nets.b_hid, nets.w_out, nets.b_out,
                                nets.slope, INPUTS, STEPS)
    else:
        raise InputError(f"XOR evaluates networks with 2 inputs, got {type(nets).__name__} "
                         f"with {nets.n_inputs}")
    fitness = (4.0 - np.abs(out - TARGETS).sum(axis=1)) ** 2
    solved = ((out >= 0.5) == (TARGETS >= 0.5)).all(axis=1)
    return fitness, solved


class XOR(BenchmarkTask):
    """XOR: NEAT with its 2002 settings (population 150); ESP with Gomez's code settings on a
    2-2-1 network with biases (no published ESP figure)."""

    name = "xor"
    num_inputs = 2
    num_outputs = 1
    #: 100 generations of 150 (the run length of NEAT C++'s ``xor_test``).
    max_evaluations = 15_000

    def evaluate(self, candidates: Candidates) -> Evaluation:
        if candidates.team_size != 1:
            raise InputError("XOR evaluates single networks, not teams")
        fitness, solved = evaluate_nets(candidates.nets)
        rows = candidates.rows[:, 0]
        return Evaluation(fitness[rows], solved[rows], len(candidates))

    def neat_config(self, **overrides: Any) -> NEATConfig:
        """:meth:`NEATConfig.stanley2002` (population 150)."""
        return neat_preset(NEATConfig.stanley2002(self.num_inputs, self.num_outputs), overrides)

    def esp_config(self, **overrides: Any) -> ESPConfig:
        """Gomez's ESP code on a 2-2-1 network with hidden and output biases."""
        layout = DenseLayout(self.num_inputs, 2, self.num_outputs, hidden_bias=True,
                             output_bias=True)
        return esp_preset(layout, overrides)
