"""NEAT's phenotypes: genomes as one :class:`~conevo.networks.GraphNets` batch, each topology laid
out once by compiled kernels."""

from __future__ import annotations

import numba
import numpy as np

from conevo.algorithms.neat_genome import Genome, pack
from conevo.networks import GraphNets
from conevo.networks.graph import topology_layout


class PhenotypeCache:
    """The networks of genomes as one :class:`GraphNets` batch, packed once per topology.

    A genome's packed network depends on its weights only through ``in_w``: the evaluation
    order and the link layout are those of its topology, the set of its enabled innovation
    numbers (each number always names the same link). A new topology is laid out once by
    :func:`~conevo.networks.graph.topology_layout` (compiled, the layout of
    :meth:`GraphNets.from_specs`), which also
    maps its enabled genes to their link slots; every later genome of that topology only
    scatters its weights. Topologies absent from the last batch are forgotten.
    """

    def __init__(self, num_inputs: int, num_outputs: int, slope: float) -> None:
        self.num_inputs, self.num_outputs, self.slope = num_inputs, num_outputs, slope
        self._layouts: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}

    def nets(self, genomes: list[Genome],
             packed: dict[str, np.ndarray] | None = None) -> GraphNets:
        """The batch that ``GraphNets.from_specs([g.spec() for g in genomes])`` would give
        (``packed`` is ``pack(genomes)`` when the caller has it already)."""
        packed = pack(genomes) if packed is None else packed
        on = packed["enabled"]
        bounds = np.concatenate([[0], np.cumsum(on)])[packed["start"]]  # enabled genes
        innov_on = packed["innov"][on]
        keys = [innov_on[a:b].tobytes() for a, b in zip(bounds[:-1].tolist(), bounds[1:].tolist(),
                                                       strict=True)]
        used: dict[bytes, int] = {}
        layouts = []
        topo = np.empty(len(genomes), np.int64)
        for k, key in enumerate(keys):
            if key not in used:
                used[key] = len(layouts)
                layout = self._layouts.get(key)
                if layout is None:
                    g = genomes[k]
                    layout = topology_layout(g.src[g.enabled], g.dst[g.enabled],
                                             self.num_inputs, self.num_outputs)
                layouts.append(layout)
            topo[k] = used[key]
        self._layouts = {key: layouts[t] for key, t in used.items()}
        flat = [np.concatenate([lay[i] for lay in layouts]) for i in range(4)]
        starts = [np.concatenate([[0], np.cumsum([lay[i].shape[0] for lay in layouts])])
                  for i in (0, 2)]
        order, n_compute, in_start, in_src, in_w = assemble(
            topo, flat[0], starts[0], flat[1], flat[2], starts[1], flat[3], packed["weight"][on],
            bounds)
        n_slots = self.num_inputs + 1 + int(n_compute.max())
        return GraphNets(self.num_inputs, self.num_outputs, order, n_compute, in_start, in_src,
                         in_w, n_slots, self.slope)


@numba.njit(cache=True)
def assemble(topo, order, order_start, in_start, in_src, link_start, slot, weight, weight_start):
    """A batch's padded arrays ``(order, n_compute, in_start, in_src, in_w)`` from the
    layouts of its topologies, concatenated (topology t: ``order_start[t] ..`` of ``order``,
    ``order_start[t] + t ..`` of ``in_start``, ``link_start[t] ..`` of ``in_src`` and ``slot``),
    ``topo [n]`` the topology of each network and ``weight`` its enabled weights in gene order
    (network k: ``weight_start[k] .. weight_start[k + 1]``)."""
    n = topo.shape[0]
    c_max, l_max = 1, 1
    for k in range(n):
        t = topo[k]
        c_max = max(c_max, order_start[t + 1] - order_start[t])
        l_max = max(l_max, link_start[t + 1] - link_start[t])
    out_order = np.zeros((n, c_max), np.int32)
    n_compute = np.zeros(n, np.int32)
    out_start = np.zeros((n, c_max + 1), np.int32)
    out_src = np.zeros((n, l_max), np.int32)
    out_w = np.zeros((n, l_max))
    for k in range(n):
        t = topo[k]
        o0, c = order_start[t], order_start[t + 1] - order_start[t]
        l0, m = link_start[t], link_start[t + 1] - link_start[t]
        n_compute[k] = c
        out_order[k, :c] = order[o0:o0 + c]
        out_start[k, :c + 1] = in_start[o0 + t:o0 + t + c + 1]
        out_start[k, c + 1:] = m
        out_src[k, :m] = in_src[l0:l0 + m]
        w0 = weight_start[k]
        for e in range(m):
            out_w[k, slot[l0 + e]] = weight[w0 + e]
    return out_order, n_compute, out_start, out_src, out_w
