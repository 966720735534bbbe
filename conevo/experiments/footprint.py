"""The memory a run will need, estimated from its configuration before it starts.

A run's large allocations are the engine batches (:func:`conevo.task.sizes.batch_bytes`) of a
generation (with the re-evaluation of its best team, ``run.reeval_lifetimes``), of the final
evaluation and of the random-floor control, and the method's own
arrays, held throughout the run: CONE-2's populations and the controllers it assembles for
every team trial, NEAT's genomes and their packed graphs. Teams are counted at their largest.
:func:`check_run_fits` refuses a configuration whose largest step exceeds the memory of this
machine, naming the options that take most of it, and a scene its robots could not be placed
in; both before anything is written or allocated.
"""

from __future__ import annotations

from conevo.experiments.config import RunConfig
from conevo.task.environments import get_environment
from conevo.task.scenario import check_placeable
from conevo.task.sizes import NUMBER, batch_bytes, check_fits, dense_bytes

#: Bytes a NEAT genome's Python objects take beyond its gene arrays (an upper estimate).
GENOME_OVERHEAD = 2048


def run_needs(cfg: RunConfig, algorithm) -> list[dict[str, int]]:
    """Bytes a run holds at once in each of its steps (evolution, the final evaluation, the
    random-floor control), by what a message should name; ``algorithm`` is the method's
    resolved configuration (:meth:`Method.config`)."""
    from conevo.experiments.controls import FLOOR_TEAMS

    env = get_environment(cfg.env)
    robots, trials = cfg.max_robots, cfg.team_trials_per_generation
    if cfg.method == "cone2":
        layout = algorithm.layout
        team = algorithm.max_populations
        # every trial's team: its genotypes, then the networks assembled from them
        candidates = dense_bytes(layout, trials * team)
        # the populations, the offspring bred from them, and the checkpoint's copy
        method = ("CONE-2's populations: cone2.max_populations x task.hidden_neurons x "
                  "cone2.subpop_size",
                  NUMBER * 3 * team * layout.n_hidden * algorithm.subpop_size
                  * layout.neuron_genes)
    else:
        team = robots
        links = (algorithm.num_inputs + 1) * algorithm.num_outputs
        candidates = NUMBER * trials * 2 * links  # the packed graphs of the generation
        method = ("NEAT's genomes: team_trials_per_generation",
                  trials * (NUMBER * 5 * links + GENOME_OVERHEAD))
    generation = {"a generation: team_trials_per_generation x lifetimes x max_robots":
                  batch_bytes(env, trials, cfg.lifetimes, robots, team) + candidates,
                  method[0]: method[1]}
    if cfg.reeval_lifetimes:  # its best team runs again while the generation's batch lives
        generation["the re-evaluation: reeval_lifetimes x max_robots"] = batch_bytes(
            env, 1, cfg.reeval_lifetimes, robots, team)
    return [
        generation,
        {"the final evaluation: eval_lifetimes x max_robots":
            batch_bytes(env, 1, cfg.eval_lifetimes, robots, team),
         method[0]: method[1]},
        {f"the random-floor control: {FLOOR_TEAMS} teams x eval_lifetimes x max_robots":
            batch_bytes(env, FLOOR_TEAMS, cfg.eval_lifetimes, robots)
            + dense_bytes(cfg.task.network_layout(), FLOOR_TEAMS * robots)},
    ]


def check_run_fits(cfg: RunConfig, algorithm) -> None:
    """Raise ``ValueError`` when the run's robots cannot be placed or its largest step cannot
    fit in this machine's memory (naming what takes most of that step)."""
    check_placeable(cfg.task, get_environment(cfg.env), cfg.max_robots)
    peak = max(run_needs(cfg, algorithm), key=lambda step: sum(step.values()))
    check_fits(sum(peak.values()), "this run", most=max(peak, key=peak.get))
