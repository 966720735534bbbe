"""Dense controllers: one hidden layer of logistic units, the CONE-2 / ESP network.

A hidden neuron is one ESP genotype. Its genes, in order::

    [ w_in (n_inputs) | w_ctx (n_hidden, if context) | b_hid (1, if hidden_bias)
      | w_out (n_outputs) | b_out share (n_outputs, if output_bias) ]

``w_ctx`` feeds the previous step's hidden activations back (an Elman context, used by ESP on
non-Markovian benchmarks). Output biases belong to no single neuron, so each neuron carries a
share and the output bias is the sum of the shares; with ``output_bias`` off (the paper's
25-gene neuron: 22 inputs + 3 outputs, decisions A8) there is none.

Batches hold many networks as stacked arrays so that a compiled evaluator runs a whole
generation in one call; :class:`DenseNet` is one stateful network for step-by-step use.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from conevo.networks.activation import check_slope, sigmoid, sigmoid_ufunc
from conevo.networks.stateful import StatefulNet
from conevo.networks.stored import check_finite, stored_array, stored_scalar
from conevo.validation import InputError


@dataclass(frozen=True)
class DenseLayout:
    """Shape of a dense controller and the meaning of each neuron gene."""

    n_inputs: int
    n_hidden: int
    n_outputs: int
    hidden_bias: bool = False
    output_bias: bool = False
    context: bool = False
    slope: float = 1.0

    def __post_init__(self) -> None:
        for name in ("n_inputs", "n_hidden", "n_outputs"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                raise InputError(f"DenseLayout.{name} must be a positive integer, got {value!r}")
        check_slope(self.slope, "DenseLayout.slope")

    @property
    def neuron_genes(self) -> int:
        """Genes of one hidden neuron (the ESP genotype length)."""
        return (
            self.n_inputs
            + (self.n_hidden if self.context else 0)
            + (1 if self.hidden_bias else 0)
            + self.n_outputs
            + (self.n_outputs if self.output_bias else 0)
        )

    def assemble(self, neurons: np.ndarray) -> DenseNets:
        """Build networks from neuron genotypes shaped ``[..., n_hidden, neuron_genes]``.

        Leading dimensions are flattened into the batch dimension.
        """
        neurons = np.asarray(neurons, dtype=np.float64)
        if neurons.ndim < 2 or neurons.shape[-2:] != (self.n_hidden, self.neuron_genes):
            raise InputError(
                f"neuron genotypes must end in shape ({self.n_hidden}, {self.neuron_genes}), "
                f"got {neurons.shape}"
            )
        g = neurons.reshape(-1, self.n_hidden, self.neuron_genes)
        n, h = g.shape[0], self.n_hidden
        col = 0

        def take(width: int) -> np.ndarray:
            nonlocal col
            part = g[:, :, col : col + width]
            col += width
            return part

        w_in = np.ascontiguousarray(take(self.n_inputs).transpose(0, 2, 1))
        w_ctx = (
            np.ascontiguousarray(take(h).transpose(0, 2, 1))
            if self.context
            else np.zeros((n, 0, h))
        )
        b_hid = np.ascontiguousarray(take(1)[:, :, 0]) if self.hidden_bias else np.zeros((n, h))
        w_out = np.ascontiguousarray(take(self.n_outputs))
        b_out = (
            take(self.n_outputs).sum(axis=1)
            if self.output_bias
            else np.zeros((n, self.n_outputs))
        )
        return DenseNets(w_in, w_ctx, b_hid, w_out, np.ascontiguousarray(b_out), self.slope)


@dataclass(frozen=True)
class DenseNets:
    """A batch of N dense networks.

    Shapes: ``w_in [N, I, H]`` (input-major, so a zero input is skipped as a whole row),
    ``w_ctx [N, H, H]`` or ``[N, 0, H]`` without context, ``b_hid [N, H]``,
    ``w_out [N, H, O]``, ``b_out [N, O]``.
    """

    w_in: np.ndarray
    w_ctx: np.ndarray
    b_hid: np.ndarray
    w_out: np.ndarray
    b_out: np.ndarray
    slope: float = 1.0

    @property
    def size(self) -> int:
        return self.w_in.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.w_in.shape[1]

    @property
    def n_hidden(self) -> int:
        return self.w_in.shape[2]

    @property
    def n_outputs(self) -> int:
        return self.w_out.shape[2]

    @property
    def has_context(self) -> bool:
        return self.w_ctx.shape[1] > 0

    def take(self, index: np.ndarray | list[int]) -> DenseNets:
        """The sub-batch of the networks at ``index``."""
        index = np.asarray(index, dtype=np.int64)
        return DenseNets(
            self.w_in[index], self.w_ctx[index], self.b_hid[index],
            self.w_out[index], self.b_out[index], self.slope,
        )

    def network(self, i: int) -> DenseNet:
        """Network ``i`` as a stateful single network."""
        return DenseNet(self.take([i]))

    def arrays(self) -> dict[str, np.ndarray]:
        """The batch as named arrays (for ``.npz`` files)."""
        return {
            "kind": np.array("dense"), "w_in": self.w_in, "w_ctx": self.w_ctx,
            "b_hid": self.b_hid, "w_out": self.w_out, "b_out": self.b_out,
            "slope": np.array(self.slope),
        }

    @classmethod
    def from_arrays(cls, d: dict[str, np.ndarray]) -> DenseNets:
        """Inverse of :meth:`arrays`; checks that the shapes fit together and that every
        weight is a finite number."""
        what = "dense network"
        dims = {"w_in": 3, "w_ctx": 3, "b_hid": 2, "w_out": 3, "b_out": 2}
        weights = {k: np.ascontiguousarray(stored_array(d, k, ndim, "iuf", what), np.float64)
                   for k, ndim in dims.items()}
        check_finite(weights, what)
        nets = cls(**weights, slope=float(stored_scalar(d, "slope", "iuf", what)))
        n, _, h = nets.w_in.shape
        o = nets.w_out.shape[2]
        if (nets.w_ctx.shape[0], nets.w_ctx.shape[2]) != (n, h) or nets.b_hid.shape != (n, h) \
                or nets.w_out.shape[:2] != (n, h) or nets.b_out.shape != (n, o) \
                or nets.w_ctx.shape[1] not in (0, h):
            raise InputError("dense network arrays have inconsistent shapes")
        check_slope(nets.slope, "dense network slope")
        return nets


class DenseNet(StatefulNet):
    """One dense network whose state is its hidden activations of the last step (the context
    of the next step)."""

    def __init__(self, nets: DenseNets) -> None:
        super().__init__(nets, np.zeros(nets.n_hidden))

    def activate(self, x: np.ndarray) -> np.ndarray:
        """One step: inputs ``[I]`` to outputs ``[O]``."""
        x = self.inputs(x)
        n = self.nets
        out = np.empty(n.n_outputs)
        dense_forward(n.w_in[0], n.w_ctx[0], n.b_hid[0], n.w_out[0], n.b_out[0], n.slope,
                      x, self.state, out, np.empty(n.n_hidden))
        return out


@numba.njit(cache=True, error_model="numpy")
def dense_forward_team(w_in, w_ctx, b_hid, w_out, b_out, slope, rows, n, x, hidden, out, pre):
    """One step of ``n`` networks at once: member m runs batch network ``rows[m]``.

    ``x [>=n, I]`` inputs, ``hidden [>=n, H]`` previous (read only with a context) and new
    hidden activations, ``out [>=n, O]`` outputs, ``pre [>=n, H]`` scratch. Inputs equal to
    zero are skipped, which leaves every sum unchanged (adding +0.0 is exact) and makes sparse
    sensor vectors cheap; sums run input by input in index order, as the NumPy reference adds.
    The logistic units of all members are evaluated in one flat loop: independent of each
    other, they compile to SIMD code, where one network alone would wait on each unit.
    """
    n_in = w_in.shape[1]
    n_hid = w_in.shape[2]
    n_out = w_out.shape[2]
    for m in range(n):
        net = rows[m]
        for j in range(n_hid):
            pre[m, j] = b_hid[net, j]
        for i in range(n_in):
            xi = x[m, i]
            if xi != 0.0:
                for j in range(n_hid):
                    pre[m, j] += xi * w_in[net, i, j]
        for i in range(w_ctx.shape[1]):
            hi = hidden[m, i]
            if hi != 0.0:
                for j in range(n_hid):
                    pre[m, j] += hi * w_ctx[net, i, j]
    for m in range(n):
        for j in range(n_hid):
            hidden[m, j] = sigmoid(pre[m, j], slope)
    for m in range(n):
        net = rows[m]
        for k in range(n_out):
            out[m, k] = b_out[net, k]
        for j in range(n_hid):
            hj = hidden[m, j]
            for k in range(n_out):
                out[m, k] += hj * w_out[net, j, k]
    for m in range(n):
        for k in range(n_out):
            out[m, k] = sigmoid(out[m, k], slope)


@numba.njit(cache=True, error_model="numpy")
def dense_forward(w_in, w_ctx, b_hid, w_out, b_out, slope, x, hidden, out, pre):
    """One step of one network given as its own arrays (``w_in [I, H]`` ...), in place.

    A convenience over :func:`dense_forward_team` for code that steps a single network.
    """
    dense_forward_team(
        w_in.reshape((1,) + w_in.shape), w_ctx.reshape((1,) + w_ctx.shape),
        b_hid.reshape((1,) + b_hid.shape), w_out.reshape((1,) + w_out.shape),
        b_out.reshape((1,) + b_out.shape), slope, np.zeros(1, np.int64), 1,
        x.reshape((1,) + x.shape), hidden.reshape((1,) + hidden.shape),
        out.reshape((1,) + out.shape), pre.reshape((1,) + pre.shape))


def _register_width() -> int:
    """float64 values in one SIMD register of this CPU, as Numba compiles for it: 8 with
    AVX-512, else 4 (AVX2). Padding to it costs nothing in results (a padding lane computes
    garbage nothing reads) and keeps every SIMD loop free of a scalar remainder."""
    from llvmlite import binding

    return 8 if binding.get_host_cpu_features().get("avx512f") else 4


#: Team-major arrays, and a dense network's units, are padded to a multiple of this many.
LANES = _register_width()


@numba.njit(cache=True)
def lanes_for(n: int) -> int:
    """Members padded up to a multiple of :data:`LANES`."""
    return ((n + LANES - 1) // LANES) * LANES


@numba.njit(cache=True, error_model="numpy")
def dense_forward_members(nets, rows, n, due, xt, stable, out, work):
    """One step of the batch networks ``rows[m]`` of the team members ``m < n`` marked in
    ``due`` (no context), each then marked ``stable`` (a dense network has no state: its
    outputs are a fixed point of its inputs). ``nets`` holds the batch's arrays ``w_in``,
    ``b_hid``, ``w_out``, ``b_out`` and its ``slope``.

    Reads the inputs ``xt[:, m]`` and writes ``out[:, m]`` with the operations of
    :func:`dense_forward_numpy` (the NumPy reference's) in the same order, so the two give
    the same bits; an input that is zero is skipped (adding +0.0 changes no sum), which
    makes sparse sensor vectors cheap. Each layer's units run for all due members in one
    flat loop (``work [2, >= M * max(H, 3)]`` holds them, one member after the other): a
    member's ten units alone would wait on the latency of a logistic unit (a chain of about
    thirty dependent operations) and leave a remainder to run one by one, where the units
    of several members fill whole SIMD registers, independent of each other. It calls no
    compiled function that LLVM does not inline, which lets LLVM prune every reference
    count of its arrays (docs/performance.md).
    """
    w_in, b_hid, w_out, b_out, slope = nets.w_in, nets.b_hid, nets.w_out, nets.b_out, nets.slope
    n_in = w_in.shape[1]
    n_hid = w_in.shape[2]
    n_out = w_out.shape[2]
    # row 0 of ``work``: the hidden units of every due member, one after the other; row 1
    # their outputs, the same way
    count = 0
    for m in range(n):
        if not due[m]:
            continue
        net = rows[m]
        base = count * n_hid
        for j in range(n_hid):
            work[0, base + j] = b_hid[net, j]
        for i in range(n_in):
            xi = xt[i, m]
            if xi != 0.0:
                for j in range(n_hid):
                    work[0, base + j] += xi * w_in[net, i, j]
        count += 1
    for u in range(count * n_hid):
        work[0, u] = sigmoid(work[0, u], slope)
    r = 0
    for m in range(n):
        if not due[m]:
            continue
        net = rows[m]
        for k in range(n_out):
            z = b_out[net, k]
            for j in range(n_hid):
                z += work[0, r * n_hid + j] * w_out[net, j, k]
            work[1, r * n_out + k] = z
        r += 1
    for u in range(count * n_out):
        work[1, u] = sigmoid(work[1, u], slope)
    r = 0
    for m in range(n):
        if not due[m]:
            continue
        for k in range(n_out):
            out[k, m] = work[1, r * n_out + k]
        stable[m] = True
        r += 1


def dense_forward_numpy(nets: DenseNets, x: np.ndarray, hidden: np.ndarray) -> np.ndarray:
    """Vectorised :func:`dense_forward` over a batch: ``x [N, I]``, ``hidden [N, H]`` (updated).

    Same operation order as the compiled version, so the results are bit-identical.
    """
    pre = nets.b_hid.copy()
    for i in range(nets.n_inputs):
        pre += x[:, i : i + 1] * nets.w_in[:, i, :]
    for i in range(nets.w_ctx.shape[1]):
        pre += hidden[:, i : i + 1] * nets.w_ctx[:, i, :]
    hidden[:] = sigmoid_ufunc(pre, nets.slope)
    out = nets.b_out.copy()
    for j in range(nets.n_hidden):
        out += hidden[:, j : j + 1] * nets.w_out[:, j, :]
    return sigmoid_ufunc(out, nets.slope)
