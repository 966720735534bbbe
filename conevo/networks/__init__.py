"""Controller formats shared by the task engine, the benchmarks and the algorithms."""

from conevo.networks.activation import sigmoid, sigmoid_ufunc
from conevo.networks.dense import (
    DenseLayout,
    DenseNet,
    DenseNets,
    dense_forward,
    dense_forward_team,
)
from conevo.networks.graph import (
    GraphNet,
    GraphNets,
    GraphSpec,
    graph_forward,
    graph_forward_row,
)
from conevo.validation import InputError

__all__ = [
    "DenseLayout", "DenseNet", "DenseNets", "GraphNet", "GraphNets", "GraphSpec",
    "dense_forward", "dense_forward_team", "graph_forward", "graph_forward_row", "sigmoid",
    "sigmoid_ufunc",
]


def load_nets(arrays: dict) -> DenseNets | GraphNets:
    """Rebuild a batch saved with ``.arrays()`` (the ``kind`` entry picks the format)."""
    kind = str(arrays.get("kind", ""))
    if kind == "dense":
        return DenseNets.from_arrays(arrays)
    if kind == "graph":
        return GraphNets.from_arrays(arrays)
    raise InputError(f"unknown network kind {kind!r} (expected 'dense' or 'graph')")
