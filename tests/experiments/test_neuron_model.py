"""The neuron model is one setting for both methods (decisions P4): ``task.sigmoid_slope``
reaches the dense CONE-2 networks and the NEAT graphs that a run builds and simulates."""

import numpy as np
import pytest

from conevo.experiments import run as run_module
from conevo.experiments.config import apply_overrides, load_profile, resolve
from conevo.experiments.methods import make_method
from conevo.experiments.run import Run
from conevo.experiments.teamfile import load_team
from conevo.networks import DenseNets, GraphNets


def config(method, **overrides):
    return resolve(apply_overrides(load_profile("smoke"), overrides), method, 1, 3)


def slopes_simulated(monkeypatch, cfg, folder):
    """Run ``cfg`` in ``folder`` and return the slope of every batch the engine simulated,
    with the kind of its networks."""
    seen = []
    simulate = run_module.engine.simulate

    def recording(params, env, nets, trials):
        seen.append((type(nets), nets.slope))
        return simulate(params, env, nets, trials)

    monkeypatch.setattr(run_module.engine, "simulate", recording)
    Run(cfg, folder).execute()
    return seen


@pytest.mark.parametrize("method, kind", [("cone2", DenseNets), ("neat", GraphNets)])
def test_one_task_option_sets_the_slope_of_both_methods_networks(monkeypatch, tmp_path,
                                                                  method, kind):
    cfg = config(method, **{"task.sigmoid_slope": 2.5, "generations": 2})
    seen = slopes_simulated(monkeypatch, cfg, tmp_path / method)
    # two generations, then the final evaluation of the fittest team
    assert seen == [(kind, 2.5)] * 3
    assert load_team(tmp_path / method / "fittest_team.npz").nets.slope == 2.5


@pytest.mark.parametrize("method, kind, slope", [("cone2", DenseNets, 1.0),
                                                 ("neat", GraphNets, 4.9)])
def test_unset_each_method_keeps_its_own_unit(monkeypatch, tmp_path, method, kind, slope):
    cfg = config(method, generations=1)
    assert cfg.task.sigmoid_slope is None
    assert slopes_simulated(monkeypatch, cfg, tmp_path / method) == [(kind, slope)] * 2


def test_the_slope_changes_what_the_engine_computes(tmp_path):
    """The same NEAT run with another slope: the same first generation of genomes (the slope
    draws nothing), other outputs, so other fitness."""
    steep, flat = (make_method(config("neat", **{"task.sigmoid_slope": s})).make_strategy(0)
                   for s in (4.9, 0.5))
    a, b = steep.ask().nets, flat.ask().nets
    assert (a.in_w == b.in_w).all() and (a.slope, b.slope) == (4.9, 0.5)
    x = np.full(a.n_inputs, 0.3)
    assert not np.allclose(a.network(0).activate(x), b.network(0).activate(x))


def test_neat_slope_is_not_a_second_setting():
    with pytest.raises(ValueError, match="neat.slope .* task.sigmoid_slope"):
        config("neat", **{"neat.slope": 1.0})
    with pytest.raises(ValueError, match="neat.slope"):  # the other method's section too
        config("cone2", **{"neat.slope": 1.0})


@pytest.mark.parametrize("value, culprit", [("steep", "sigmoid_slope must be a finite"),
                                            (0, "sigmoid_slope must be > 0"),
                                            (-4.9, "sigmoid_slope must be > 0"),
                                            (True, "sigmoid_slope must be a finite")])
def test_bad_slopes_are_named(value, culprit):
    with pytest.raises(ValueError, match=culprit):
        config("cone2", **{"task.sigmoid_slope": value})


def test_the_bias_rule_of_each_format():
    """Dense networks carry biases only with the options; every NEAT graph links its bias
    input to each output from the first generation, whatever the options (decisions H2, P4)."""
    plain = make_method(config("cone2")).make_strategy(0).ask().nets
    assert not plain.b_hid.any() and not plain.b_out.any()
    biased_cfg = config("cone2", **{"task.hidden_bias": True, "task.output_bias": True})
    biased = make_method(biased_cfg).make_strategy(0).ask().nets
    assert (biased.b_hid != 0).all() and (biased.b_out != 0).all()
    for options in ({}, {"task.hidden_bias": True, "task.output_bias": True}):
        graphs = make_method(config("neat", **options)).make_strategy(0).ask().nets
        bias, outputs = graphs.n_inputs, set(graphs.output_slots.tolist())
        for g in range(graphs.size):
            fed = set()
            for c in range(graphs.n_compute[g]):
                links = slice(graphs.in_start[g, c], graphs.in_start[g, c + 1])
                if bias in graphs.in_src[g, links]:
                    fed.add(int(graphs.order[g, c]))
            assert fed == outputs


@pytest.mark.parametrize("method, kind", [("cone2", DenseNets), ("neat", GraphNets)])
def test_the_cooperative_preset_gives_both_methods_one_neuron_model(monkeypatch, tmp_path,
                                                                     method, kind):
    """Slope 4.9 in every batch either engine path simulates, and a bias on every unit: the
    dense networks' bias genes are drawn, and NEAT's graphs have their bias input anyway."""
    cfg = config(method, **{"task.model": "cooperative", "generations": 1})
    assert slopes_simulated(monkeypatch, cfg, tmp_path / method) == [(kind, 4.9)] * 2
    nets = load_team(tmp_path / method / "fittest_team.npz").nets
    if kind is DenseNets:
        assert (nets.b_hid != 0).all() and (nets.b_out != 0).all()
    else:  # the bias node, the slot after the inputs, feeds the graph
        links = nets.in_src[0, : nets.in_start[0, nets.n_compute[0]]]
        assert (links == nets.n_inputs).any()
    assert cfg.task.n_inputs == 22 + 1 + 4  # the holding input and the four zone quadrants
