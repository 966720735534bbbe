"""Teams of random controllers: the floor an evolved team must beat, and ``--controller random``.

A random controller is the CONE-2 network of the task's layout with every weight drawn from
U(-1, 1), as evolution initialises its populations (decisions G1), one per robot.
"""

from __future__ import annotations

import numpy as np

from conevo.networks import DenseLayout, DenseNets
from conevo.task.environments import Environment, get_environment
from conevo.task.params import TaskParams
from conevo.task.scenario import check_placeable, draw_scenarios
from conevo.task.sizes import batch_bytes, check_fits, dense_bytes
from conevo.task.trials import Trials


def random_nets(layout: DenseLayout, count: int, rng: np.random.Generator) -> DenseNets:
    """``count`` controllers of ``layout`` with weights U(-1, 1)."""
    return layout.assemble(rng.uniform(-1, 1, (count, layout.n_hidden, layout.neuron_genes)))


def check_random_batch(params: TaskParams, env_id: int, trials: int, robots: int,
                       lifetimes: int) -> None:
    """Raise ``ValueError`` when the robots of :func:`random_team_batch` cannot be placed or
    its arrays cannot fit in memory (checked before anything is drawn)."""
    env = get_environment(env_id)
    check_placeable(params, env, robots)
    check_fits(batch_bytes(env, trials, lifetimes, robots)
               + dense_bytes(params.network_layout(), trials * robots),
               f"{trials:,} team trials x {robots:,} robots x {lifetimes:,} lifetimes")


def random_team_batch(params: TaskParams, env_id: int, trials: int, robots: int,
                      lifetimes: int, rng: np.random.Generator
                      ) -> tuple[Environment, DenseNets, Trials]:
    """``trials`` teams of ``robots`` random controllers each, on common scenes."""
    env = get_environment(env_id)
    check_random_batch(params, env_id, trials, robots, lifetimes)
    nets = random_nets(params.network_layout(), trials * robots, rng)
    scen = draw_scenarios(params, env, robots, lifetimes, rng)
    return env, nets, Trials.build(np.arange(trials * robots).reshape(trials, robots), scen)
