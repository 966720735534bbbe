"""Graph controllers: any recurrent network of logistic units, the NEAT phenotype.

Node ids follow one convention for every graph (NEAT's genomes use the same ids)::

    0 .. P-1        sensor inputs (the pool; a graph may use any subset of them)
    P               bias input, always 1.0
    P+1 .. P+O      outputs
    P+O+1 ..        hidden nodes (any ids)

A batch stores many graphs as flat padded arrays so that one compiled call runs a whole
generation of different topologies. Each graph is evaluated once per step, node by node in a
fixed *evaluation order*: a topological order of its links (Kahn's algorithm, ties and cycles
broken by the smallest slot). Every node's value is updated in place, so a link whose source
comes earlier in the order carries this step's value (feed-forward, exact for a DAG in one
step), and a link whose source comes at or after its target (a recurrent link or self-loop)
carries the previous step's value. Activations start at 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from conevo.networks.activation import check_slope, sigmoid
from conevo.networks.stateful import StatefulNet
from conevo.networks.stored import check_finite, stored_array, stored_scalar
from conevo.validation import InputError


@dataclass(frozen=True)
class GraphSpec:
    """One network as a list of enabled links ``(source id, target id, weight)``."""

    n_inputs: int
    n_outputs: int
    links: tuple[tuple[int, int, float], ...]

    def __post_init__(self) -> None:
        if self.n_inputs < 1 or self.n_outputs < 1:
            raise InputError("GraphSpec needs at least one input and one output")
        first_compute = self.n_inputs + 1
        for src, dst, w in self.links:
            if src < 0 or dst < first_compute:
                raise InputError(f"link {src}->{dst}: targets must be outputs or hidden nodes")
            if not np.isfinite(w):
                raise InputError(f"link {src}->{dst} has a non-finite weight {w!r}")

    @property
    def hidden_ids(self) -> list[int]:
        """Hidden node ids in increasing order."""
        first_hidden = self.n_inputs + 1 + self.n_outputs
        return sorted({i for s, d, _ in self.links for i in (s, d) if i >= first_hidden})


@numba.njit(cache=True)
def topology_layout(src, dst, n_inputs, n_outputs):
    """The layout of the network of links ``src -> dst`` (node ids): ``(order [C],
    in_start [C + 1], in_src [L], slot [L])``, slot ``e`` being the place of link ``e`` in
    ``in_src``; the one layout of every graph (:meth:`GraphNets.from_specs`, NEAT's phenotypes).

    Hidden ids take the slots after the outputs in increasing order; each node's links are
    ordered by source slot (links of one source in their given order); the evaluation order is
    Kahn's algorithm over the links between compute nodes (self-loops aside) taking the
    smallest ready slot first, and when a cycle leaves none ready, releasing the smallest slot
    not yet placed (its back links read the previous step).
    """
    first = n_inputs + 1
    first_hidden = first + n_outputs
    n = src.shape[0]
    ends = np.concatenate((src, dst))
    hidden = np.unique(ends[ends >= first_hidden])
    n_compute = n_outputs + hidden.shape[0]
    s_slot = np.empty(n, np.int64)
    d_slot = np.empty(n, np.int64)
    for e in range(n):
        s_slot[e] = src[e] if src[e] < first_hidden else \
            first_hidden + np.searchsorted(hidden, src[e])
        d_slot[e] = dst[e] if dst[e] < first_hidden else \
            first_hidden + np.searchsorted(hidden, dst[e])
    indeg = np.zeros(n_compute, np.int64)
    for e in range(n):
        if s_slot[e] >= first and s_slot[e] != d_slot[e]:
            indeg[d_slot[e] - first] += 1
    done = np.zeros(n_compute, np.bool_)
    order = np.empty(n_compute, np.int32)
    for placed in range(n_compute):
        c = -1
        for k in range(n_compute):
            if not done[k] and indeg[k] == 0:
                c = k
                break
        if c < 0:  # a cycle: its smallest slot goes first, its back links read the past
            for k in range(n_compute):
                if not done[k]:
                    c = k
                    break
        done[c] = True
        order[placed] = first + c
        for e in range(n):
            d = d_slot[e] - first
            if s_slot[e] == first + c and d != c and not done[d]:
                indeg[d] -= 1
    key = s_slot * (first_hidden + hidden.shape[0]) + d_slot
    by_source = np.argsort(key, kind="mergesort")
    in_start = np.empty(n_compute + 1, np.int32)
    in_src = np.empty(n, np.int32)
    slot = np.empty(n, np.int64)
    pos = 0
    for placed in range(n_compute):
        in_start[placed] = pos
        for e in by_source:
            if d_slot[e] == order[placed]:
                in_src[pos] = s_slot[e]
                slot[e] = pos
                pos += 1
    in_start[n_compute] = pos
    return order, in_start, in_src, slot


@dataclass(frozen=True)
class GraphNets:
    """A batch of N graphs as padded arrays.

    ``order [N, C]`` compute slots in evaluation order (``n_compute [N]`` valid), incoming links
    of the node at order position c are ``in_start[n, c] .. in_start[n, c+1]`` in
    ``in_src [N, L]`` (source slots) and ``in_w [N, L]``. ``n_slots`` is the activation vector
    length (inputs, bias, outputs, the largest hidden count).
    """

    n_inputs: int
    n_outputs: int
    order: np.ndarray
    n_compute: np.ndarray
    in_start: np.ndarray
    in_src: np.ndarray
    in_w: np.ndarray
    n_slots: int
    slope: float = 4.9

    @property
    def size(self) -> int:
        return self.order.shape[0]

    @property
    def output_slots(self) -> np.ndarray:
        return np.arange(self.n_inputs + 1, self.n_inputs + 1 + self.n_outputs)

    @classmethod
    def from_specs(cls, specs: list[GraphSpec], slope: float = 4.9) -> GraphNets:
        """Pack graphs that share the same input pool and outputs."""
        if not specs:
            raise InputError("from_specs needs at least one graph")
        p, o = specs[0].n_inputs, specs[0].n_outputs
        if any(s.n_inputs != p or s.n_outputs != o for s in specs):
            raise InputError("all graphs of a batch must share n_inputs and n_outputs")
        packed = []
        for spec in specs:
            hidden = spec.hidden_ids
            slot = {i: i for i in range(p + 1 + o)}
            slot.update({h: p + 1 + o + k for k, h in enumerate(hidden)})
            # links of one source and target (a repeated link) in the order of their weights
            links = sorted(spec.links, key=lambda link: (slot[link[0]], slot[link[1]], link[2]))
            src = np.array([s for s, _, _ in links], np.int64)
            dst = np.array([d for _, d, _ in links], np.int64)
            order, starts, sources, place = topology_layout(src, dst, p, o)
            weights = np.zeros(len(links))
            weights[place] = [w for _, _, w in links]
            packed.append((order, starts, sources, weights, len(hidden)))
        n = len(specs)
        c_max = max(len(order) for order, *_ in packed)
        l_max = max(1, max(len(s.links) for s in specs))
        order_a = np.zeros((n, c_max), np.int32)
        n_compute = np.zeros(n, np.int32)
        in_start = np.zeros((n, c_max + 1), np.int32)
        in_src = np.zeros((n, l_max), np.int32)
        in_w = np.zeros((n, l_max))
        for k, (order, starts, sources, weights, _) in enumerate(packed):
            c, m = len(order), len(sources)
            n_compute[k] = c
            order_a[k, :c] = order
            in_start[k, :c + 1] = starts
            in_start[k, c + 1:] = m
            in_src[k, :m], in_w[k, :m] = sources, weights
        n_slots = p + 1 + o + max(h for *_, h in packed)
        return cls(p, o, order_a, n_compute, in_start, in_src, in_w, n_slots, float(slope))

    @classmethod
    def concat(cls, batches: list[GraphNets]) -> GraphNets:
        """One batch of the graphs of ``batches``, in order (padding changes no result: a
        graph reads only its own ``n_compute`` nodes and their links)."""
        first = batches[0]
        if any((b.n_inputs, b.n_outputs, b.slope) != (first.n_inputs, first.n_outputs,
                                                       first.slope) for b in batches):
            raise InputError("graphs of one batch must share inputs, outputs and slope")
        c_max = max(b.order.shape[1] for b in batches)
        l_max = max(b.in_src.shape[1] for b in batches)

        def padded(a: np.ndarray, width: int, edge: bool = False) -> np.ndarray:
            return np.pad(a, ((0, 0), (0, width - a.shape[1])), mode="edge" if edge else
                          "constant")

        return cls(first.n_inputs, first.n_outputs,
                   np.concatenate([padded(b.order, c_max) for b in batches]),
                   np.concatenate([b.n_compute for b in batches]),
                   np.concatenate([padded(b.in_start, c_max + 1, edge=True) for b in batches]),
                   np.concatenate([padded(b.in_src, l_max) for b in batches]),
                   np.concatenate([padded(b.in_w, l_max) for b in batches]),
                   max(b.n_slots for b in batches), first.slope)

    def live(self) -> GraphNets:
        """The batch without the nodes no output depends on.

        A node that reaches no output cannot change an output: leaving it out, with its
        links, changes no output and no remaining node's value (no remaining node reads it,
        and the others keep their order), so every result is the same bit for bit.
        """
        order, n_compute, in_start, in_src, in_w = live_layout(
            self.order, self.n_compute, self.in_start, self.in_src, self.in_w, self.n_inputs,
            self.n_outputs, self.n_slots)
        return GraphNets(self.n_inputs, self.n_outputs, order, n_compute, in_start, in_src,
                         in_w, self.n_slots, self.slope)

    def take(self, index: np.ndarray | list[int]) -> GraphNets:
        """The sub-batch of the graphs at ``index``."""
        index = np.asarray(index, dtype=np.int64)
        return GraphNets(self.n_inputs, self.n_outputs, self.order[index], self.n_compute[index],
                         self.in_start[index], self.in_src[index], self.in_w[index],
                         self.n_slots, self.slope)

    def network(self, i: int) -> GraphNet:
        """Graph ``i`` as a stateful single network."""
        return GraphNet(self.take([i]))

    def arrays(self) -> dict[str, np.ndarray]:
        """The batch as named arrays (for ``.npz`` files)."""
        return {
            "kind": np.array("graph"), "n_inputs": np.array(self.n_inputs),
            "n_outputs": np.array(self.n_outputs), "order": self.order,
            "n_compute": self.n_compute, "in_start": self.in_start, "in_src": self.in_src,
            "in_w": self.in_w, "n_slots": np.array(self.n_slots), "slope": np.array(self.slope),
        }

    @classmethod
    def from_arrays(cls, d: dict[str, np.ndarray]) -> GraphNets:
        """Inverse of :meth:`arrays`; checks that every array has a row per graph, that every
        index stays inside its array and that every weight is a finite number (the compiled
        evaluator indexes without checks)."""
        what = "graph network"
        p, o, n_slots = (stored_scalar(d, k, "iu", what)
                         for k in ("n_inputs", "n_outputs", "n_slots"))
        order, in_start, in_src = (stored_array(d, k, 2, "iu", what)
                                   for k in ("order", "in_start", "in_src"))
        n_compute = stored_array(d, "n_compute", 1, "iu", what)
        in_w = stored_array(d, "in_w", 2, "iuf", what)
        check_finite({"in_w": in_w}, what)
        graphs, slots = order.shape
        if not (p >= 1 and o >= 1
                and n_compute.shape[0] == in_start.shape[0] == in_src.shape[0] == graphs
                and in_start.shape[1] == slots + 1 and in_src.shape == in_w.shape):
            raise InputError("graph network arrays have inconsistent shapes")
        computed = np.arange(slots)[None, :] < n_compute[:, None]
        if not (p + 1 + o <= n_slots < 2**31
                and (n_compute >= 0).all() and (n_compute <= slots).all()
                and (order >= 0).all() and (order < n_slots).all()
                and (order[computed] > p).all()  # computed nodes are outputs or hidden ones
                and (in_src >= 0).all() and (in_src < n_slots).all()
                and (in_start >= 0).all() and (in_start <= in_src.shape[1]).all()
                and (np.diff(in_start, axis=1) >= 0).all()):
            raise InputError("graph network arrays have indices outside their arrays")
        nets = cls(int(p), int(o), *(np.ascontiguousarray(a, np.int32)
                                     for a in (order, n_compute, in_start, in_src)),
                   np.ascontiguousarray(in_w, np.float64), int(n_slots),
                   float(stored_scalar(d, "slope", "iuf", what)))
        check_slope(nets.slope, "graph network slope")
        return nets


class GraphNet(StatefulNet):
    """One graph network whose state is every node's activation (row 0 of ``state``)."""

    def __init__(self, nets: GraphNets) -> None:
        super().__init__(nets, np.zeros((1, nets.n_slots)))

    def activate(self, x: np.ndarray) -> np.ndarray:
        """One step: inputs ``[P]`` to outputs ``[O]``."""
        x = self.inputs(x)
        n = self.nets
        self.state[0, : n.n_inputs] = x
        self.state[0, n.n_inputs] = 1.0
        graph_forward_row(n.order, n.n_compute, n.in_start, n.in_src, n.in_w, n.slope, 0,
                          self.state, 0)
        return self.state[0, n.output_slots].copy()


@numba.njit(cache=True, error_model="numpy")
def graph_forward_row(order, n_compute, in_start, in_src, in_w, slope, net, act, row):
    """One step of graph ``net`` of a batch, in place on ``act[row]`` (inputs, bias written).

    Sums run over each node's links in stored order; see the module docstring for why the
    in-place update gives feed-forward links this step's values and recurrent ones the last.
    The batch arrays are indexed, not sliced, so no array view is made per call.
    """
    for c in range(n_compute[net]):
        s = 0.0
        for link in range(in_start[net, c], in_start[net, c + 1]):
            s += in_w[net, link] * act[row, in_src[net, link]]
        act[row, order[net, c]] = sigmoid(s, slope)


@numba.njit(cache=True, error_model="numpy")
def graph_forward(order, n_compute, in_start, in_src, in_w, slope, act):
    """One step of one graph given as its own arrays (``order [C]`` ...), in place on ``act``.

    A convenience over :func:`graph_forward_row` for code that steps a single graph.
    """
    graph_forward_row(order.reshape((1,) + order.shape), np.array([n_compute]),
                      in_start.reshape((1,) + in_start.shape),
                      in_src.reshape((1,) + in_src.shape), in_w.reshape((1,) + in_w.shape),
                      slope, 0, act.reshape((1,) + act.shape), 0)


@numba.njit(cache=True)
def live_layout(order, n_compute, in_start, in_src, in_w, n_inputs, n_outputs, n_slots):
    """The arrays of :meth:`GraphNets.live`: each graph's nodes that some output depends on
    (found from the outputs back along the links), in their evaluation order, with their
    links in stored order."""
    n, width = order.shape
    out_order = np.zeros_like(order)
    out_count = np.zeros_like(n_compute)
    out_start = np.zeros_like(in_start)
    out_src = np.zeros_like(in_src)
    out_w = np.zeros_like(in_w)
    first_compute = n_inputs + 1
    pos = np.full(n_slots, -1, np.int64)
    live = np.zeros(n_slots, np.bool_)
    stack = np.zeros(n_slots, np.int64)
    for g in range(n):
        nc = n_compute[g]
        pos[:] = -1
        live[:] = False
        for c in range(nc):
            pos[order[g, c]] = c
        top = 0
        for node in range(first_compute, first_compute + n_outputs):
            live[node] = True
            stack[top] = node
            top += 1
        while top > 0:
            top -= 1
            c = pos[stack[top]]
            if c < 0:
                continue
            for link in range(in_start[g, c], in_start[g, c + 1]):
                src = in_src[g, link]
                if src >= first_compute and not live[src]:
                    live[src] = True
                    stack[top] = src
                    top += 1
        kept = 0
        links = 0
        for c in range(nc):
            node = order[g, c]
            if not live[node]:
                continue
            out_order[g, kept] = node
            out_start[g, kept] = links
            for link in range(in_start[g, c], in_start[g, c + 1]):
                src = in_src[g, link]
                out_src[g, links] = src
                out_w[g, links] = in_w[g, link]
                links += 1
            kept += 1
        out_count[g] = kept
        out_start[g, kept:] = links
    return out_order, out_count, out_start, out_src, out_w


#: A homogeneous team runs its graph for all members at once (lanes) when at least this
#: many members are due, member by member otherwise (both give the same bits).
LANES_FROM = 4


@numba.njit(cache=True, error_model="numpy")
def graph_forward_members(nets, rows, n, due, xt, stable, out, work):
    """One step of the batch graphs ``rows[m]`` of the team members ``m < n`` marked in
    ``due``, in place on their activations ``work [slots+2, M]`` (one lane per member; the
    last two rows are scratch). ``nets`` holds the batch's arrays ``order``, ``n_compute``,
    ``in_start``, ``in_src``, ``in_w``, its ``slope`` and ``n_pool`` (the sensor inputs).

    Each due member gets its inputs ``xt[:, m]`` and the bias, is stepped, and its outputs
    go to ``out[:, m]``; ``stable[m]`` says whether no node took a new value (with the same
    inputs, the next step would then repeat this one). A homogeneous team with at least
    :data:`LANES_FROM` due members runs its one graph for all lanes at once, the lanes
    innermost (one stream of SIMD operations; a lane not due recomputes its own fixed point
    from its unchanged inputs and state, which leaves it as it was); otherwise member by
    member. Either way each member adds its links in the same order as
    :func:`graph_forward_row`: the same bits. One function that calls no compiled function
    that is not inlined, so that LLVM prunes the reference counts of its arrays
    (docs/performance.md).
    """
    order, n_compute, in_start, in_src, in_w, slope, p = (
        nets.order, nets.n_compute, nets.in_start, nets.in_src, nets.in_w, nets.slope,
        nets.n_pool)
    lanes = work.shape[1]
    tmp = work.shape[0] - 1  # scratch row: a self-loop must read the old value
    moved = work.shape[0] - 2  # scratch row: per lane, how many nodes took a new value
    count = 0
    homogeneous = True
    for m in range(n):
        if due[m]:
            count += 1
        if rows[m] != rows[0]:
            homogeneous = False
    together = homogeneous and count >= LANES_FROM
    # each branch copies its due members' inputs itself: copied in the loop above, ``xt``
    # would die after a first loop, which defeats LLVM's reference-count pruning
    if together:
        net = rows[0]
        for m in range(n):
            if due[m]:
                for k in range(p):
                    work[k, m] = xt[k, m]
                work[p, m] = 1.0
        for m in range(lanes):
            work[moved, m] = 0.0
        for c in range(n_compute[net]):
            node = order[net, c]
            for m in range(lanes):
                work[tmp, m] = 0.0
            for link in range(in_start[net, c], in_start[net, c + 1]):
                w = in_w[net, link]
                src = in_src[net, link]
                for m in range(lanes):
                    work[tmp, m] += w * work[src, m]
            # the count is kept as float64 beside the values: a boolean per lane would mix
            # byte and double lanes in this loop, which costs a quarter of its time
            for m in range(lanes):
                value = sigmoid(work[tmp, m], slope)
                work[moved, m] += 0.0 if value == work[node, m] else 1.0
                work[node, m] = value
        for m in range(lanes):
            stable[m] = work[moved, m] == 0.0
    if not together:  # not ``else``: LLVM can then prune the reference counts
        for m in range(n):
            if not due[m]:
                continue
            for k in range(p):
                work[k, m] = xt[k, m]
            work[p, m] = 1.0
            net = rows[m]
            settled = True
            for c in range(n_compute[net]):
                z = 0.0
                for link in range(in_start[net, c], in_start[net, c + 1]):
                    z += in_w[net, link] * work[in_src[net, link], m]
                value = sigmoid(z, slope)
                node = order[net, c]
                settled &= value == work[node, m]
                work[node, m] = value
            stable[m] = settled
    for m in range(n):
        for k in range(3):
            out[k, m] = work[p + 1 + k, m]
