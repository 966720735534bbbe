"""The controller formats: activation bits, gene layout, graph evaluation order."""

import math

import numpy as np
import pytest

from conevo.networks import DenseLayout, DenseNets, GraphNets, GraphSpec, load_nets
from conevo.networks.activation import exp_clamped, sigmoid, sigmoid_ufunc
from conevo.networks.dense import dense_forward_numpy


def test_exp_is_accurate_and_ufunc_matches_scalar_bit_for_bit():
    x = np.random.default_rng(0).uniform(-50, 50, 5000)
    exact = np.array([math.exp(v) for v in x])
    mine = np.array([exp_clamped(v) for v in x])
    assert np.max(np.abs(mine - exact) / exact) < 4e-16
    assert (sigmoid_ufunc(x, 4.9) == np.array([sigmoid(v, 4.9) for v in x])).all()
    assert sigmoid(0.0, 1.0) == 0.5
    assert sigmoid(1e6, 1.0) == 1.0 and 0.0 < sigmoid(-1e6, 1.0) < 1e-21


def test_exp_is_its_stated_operations_in_plain_python_floats():
    """The compiled exponential is, bit for bit, the range reduction, Taylor polynomial and
    exact power of two its docstring states, written here in Python floats (IEEE-754 double
    operations one at a time): the 2**52 trick that assembles the power of two adds nothing."""
    from conevo.networks import activation as a

    def stated(x: float) -> float:
        x = min(max(x, -a.CLAMP), a.CLAMP)
        k = math.floor(x * a._INV_LN2 + 0.5)
        r = (x - k * a._LN2_HI) - k * a._LN2_LO
        p = a._TAYLOR[0]
        for c in a._TAYLOR[1:]:
            p = p * r + c
        return p * 2.0 ** k

    x = np.concatenate((np.random.default_rng(1).uniform(-60, 60, 20000),
                        [-50.0, 50.0, -0.0, 0.0, 5e-324, 0.5 * math.log(2), -0.5 * math.log(2)]))
    assert all(exp_clamped(v) == stated(v) for v in x)


def test_dense_gene_layout_places_each_weight():
    layout = DenseLayout(2, 3, 1, hidden_bias=True, output_bias=True, context=True)
    assert layout.neuron_genes == 2 + 3 + 1 + 1 + 1
    genes = np.arange(3 * 8, dtype=float).reshape(3, 8)
    nets = layout.assemble(genes)
    assert nets.w_in[0, :, 1].tolist() == [8.0, 9.0]  # neuron 1: w_in first
    assert nets.w_ctx[0, :, 1].tolist() == [10.0, 11.0, 12.0]
    assert nets.b_hid[0].tolist() == [5.0, 13.0, 21.0]
    assert nets.w_out[0, :, 0].tolist() == [6.0, 14.0, 22.0]
    assert nets.b_out[0, 0] == 7.0 + 15.0 + 23.0  # output bias = sum of the shares


def test_dense_matches_hand_computation_and_numpy_reference():
    layout = DenseLayout(3, 2, 2)
    rng = np.random.default_rng(3)
    nets = layout.assemble(rng.uniform(-1, 1, (4, 2, 5)))
    x = np.array([[0.5, 0.0, 1.0]] * 4)
    net = nets.network(2)
    y = net.activate(x[2])
    h = 1 / (1 + np.exp(-(x[2] @ nets.w_in[2])))
    expected = 1 / (1 + np.exp(-(h @ nets.w_out[2])))
    assert np.allclose(y, expected, rtol=1e-14)
    hidden = np.zeros((4, 2))
    batch = dense_forward_numpy(nets, x, hidden)
    assert (batch[2] == y).all()  # bit-identical to the compiled step


def test_dense_context_keeps_state_and_reset_forgets_it():
    nets = DenseLayout(1, 2, 1, context=True).assemble(np.full((2, 4), 0.7))
    net = nets.network(0)
    first = net.activate(np.array([1.0]))
    second = net.activate(np.array([1.0]))
    assert not np.array_equal(first, second)
    net.reset()
    assert np.array_equal(net.activate(np.array([1.0])), first)


def test_dense_rejects_wrong_shapes():
    with pytest.raises(ValueError, match="n_hidden"):
        DenseLayout(3, 0, 1)
    with pytest.raises(ValueError, match="shape"):
        DenseLayout(3, 2, 1).assemble(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="inputs"):
        DenseLayout(3, 2, 1).assemble(np.zeros((2, 4))).network(0).activate(np.zeros(2))


def xor_like_spec():
    # inputs 0,1; bias 2; output 3; hidden 7 (ids need not be contiguous)
    return GraphSpec(2, 1, ((0, 7, 1.5), (1, 7, -1.0), (2, 3, 0.25), (7, 3, 2.0), (0, 3, -0.5)))


def test_graph_feed_forward_is_exact_in_one_step():
    net = GraphNets.from_specs([xor_like_spec()], slope=4.9).network(0)
    x = np.array([1.0, 1.0])
    h = 1 / (1 + np.exp(-4.9 * (1.5 - 1.0)))
    o = 1 / (1 + np.exp(-4.9 * (0.25 + 2.0 * h - 0.5)))
    assert np.allclose(net.activate(x), [o], rtol=1e-14)


def test_graph_recurrent_link_reads_previous_step():
    # output 2 <- hidden 3 (forward) and hidden 3 <- output 2 (recurrent, cycle)
    spec = GraphSpec(1, 1, ((0, 3, 1.0), (3, 2, 1.0), (2, 3, 1.0)))
    nets = GraphNets.from_specs([spec], slope=1.0)
    assert nets.order[0].tolist() == [2, 3]  # cycle broken at the smallest slot
    net = nets.network(0)
    # step 1: node 2 reads h=0 (previous), so o = s(0) = 0.5; h = s(1 + 0.5)
    assert net.activate(np.array([1.0]))[0] == 0.5
    h1 = 1 / (1 + math.exp(-1.5))
    assert math.isclose(net.activate(np.array([1.0]))[0], 1 / (1 + math.exp(-h1)), rel_tol=1e-14)


def test_graph_self_loop_and_unconnected_output():
    spec = GraphSpec(1, 2, ((0, 2, 1.0), (2, 2, 1.0)))
    net = GraphNets.from_specs([spec], slope=1.0).network(0)
    o1 = net.activate(np.array([0.0]))
    assert o1.tolist() == [0.5, 0.5]  # self-loop read 0; output 3 has no links
    assert math.isclose(net.activate(np.array([0.0]))[0], 1 / (1 + math.exp(-0.5)))


def test_batches_round_trip_through_arrays():
    dense = DenseLayout(4, 3, 2, output_bias=True).assemble(np.ones((2, 3, 8)))
    again = load_nets(dense.arrays())
    assert isinstance(again, DenseNets) and (again.b_out == dense.b_out).all()
    graphs = GraphNets.from_specs([xor_like_spec(), GraphSpec(2, 1, ())])
    back = load_nets(graphs.arrays())
    assert (back.in_w == graphs.in_w).all() and back.n_slots == graphs.n_slots
    bad = graphs.arrays()
    bad["in_src"] = bad["in_src"] + 100
    with pytest.raises(ValueError, match="indices"):
        load_nets(bad)
    for key, value in (("in_src", -1), ("order", -3), ("n_slots", 2)):
        bad = graphs.arrays()
        bad[key] = np.full_like(bad[key], value)
        with pytest.raises(ValueError, match="indices"):
            load_nets(bad)
    bad = dense.arrays()
    bad["w_ctx"] = np.zeros((2, 2, 3))  # a context must have one weight per hidden unit
    with pytest.raises(ValueError, match="shapes"):
        load_nets(bad)
    bad = dense.arrays()
    bad["slope"] = np.array(0.0)
    with pytest.raises(ValueError, match="slope"):
        load_nets(bad)
    with pytest.raises(ValueError, match="kind"):
        load_nets({"kind": np.array("pickle")})


def test_one_layout_orders_every_link_after_its_source_and_keeps_repeated_links():
    # 0, 1 inputs, 2 bias, 3 output, 7 and 5 hidden (slots 4 and 5: ids in increasing order)
    spec = GraphSpec(2, 1, ((7, 3, 0.5), (0, 5, 2.0), (5, 7, -1.0), (1, 7, 0.25), (0, 5, 1.0),
                            (3, 3, 0.1)))
    nets = GraphNets.from_specs([spec])
    order = nets.order[0, : nets.n_compute[0]].tolist()
    assert order == [4, 5, 3]                   # 5 (slot 4) before 7 (slot 5) before output
    incoming = {node: [(int(s), float(w)) for s, w in zip(
        nets.in_src[0, nets.in_start[0, c]:nets.in_start[0, c + 1]],
        nets.in_w[0, nets.in_start[0, c]:nets.in_start[0, c + 1]], strict=True)]
        for c, node in enumerate(order)}
    assert incoming == {4: [(0, 1.0), (0, 2.0)], 5: [(1, 0.25), (4, -1.0)],
                        3: [(3, 0.1), (5, 0.5)]}
