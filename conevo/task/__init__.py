"""The collective construction task: rules, environments, engines. Knows nothing of evolution.

``environments`` (Table I/II), ``params`` (Table III and every reading of the paper's silences),
``rules`` (construction lookup tables), ``scenario`` (starting scenes), ``reference`` (the rules
in NumPy), ``engine`` (the same rules compiled), ``scripted`` (the feasibility ceiling),
``pettingzoo`` (the task for other learners), ``animation`` (the arena drawn: GIF and
PettingZoo frames).
"""

from conevo.task.environments import ENVIRONMENTS, Environment, get_environment
from conevo.task.outcome import Outcome
from conevo.task.params import MODELS, TaskParams
from conevo.task.scenario import Scenarios, draw_scenarios
from conevo.task.trials import Trials

__all__ = ["ENVIRONMENTS", "MODELS", "Environment", "Outcome", "Scenarios", "TaskParams",
           "Trials", "draw_scenarios", "get_environment"]
