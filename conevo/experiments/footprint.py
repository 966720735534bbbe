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

from typing import TYPE_CHECKING, Any

from conevo.experiments.methods import make_method
from conevo.task.environments import get_environment
from conevo.task.scenario import check_placeable
from conevo.task.sizes import batch_bytes, check_fits, dense_bytes

if TYPE_CHECKING:
    from conevo.experiments.config import RunConfig

#: Random teams evaluated for the floor (one value per team for the statistics).
FLOOR_TEAMS = 20


def run_needs(cfg: RunConfig, algorithm: Any) -> list[dict[str, int]]:
    """Bytes a run holds at once in each of its steps (evolution, the final evaluation, the
    random-floor control), by what a message should name; ``algorithm`` is the method's
    resolved configuration (:meth:`Method.config`), whose join costs its own arrays
    (:meth:`Method.memory`)."""
    env = get_environment(cfg.env)
    robots, trials = cfg.max_robots, cfg.team_trials_per_generation
    team, candidates, method = make_method(cfg).memory(algorithm)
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


def check_run_fits(cfg: RunConfig, algorithm: Any) -> None:
    """Raise ``ValueError`` when the run's robots cannot be placed or its largest step cannot
    fit in this machine's memory (naming what takes most of that step)."""
    check_placeable(cfg.task, get_environment(cfg.env), cfg.max_robots)
    peak = max(run_needs(cfg, algorithm), key=lambda step: sum(step.values()))
    check_fits(sum(peak.values()), "this run", most=max(peak, key=peak.get))
