"""Where each input and output of a controller lives, and what a batch must fit (both engines).

Inputs (decisions A4, A5, C1): the block sensors are type-major, ``4 * type + quadrant`` for
types A, B, C and quadrants N, S, E, W (SI-0..SI-11); then the demand of A, B, C (SI-12..14),
the robot sensors N, S, E, W (SI-15..18), the previous outputs (SI-19..21), and from index 22
the inputs a reading adds (the holding input, then the four zone sensors). Outputs (D2):
MO-0 and MO-1 are the step's dx and dy, MO-2 the gripper; the highest one is executed.
"""

from __future__ import annotations

from conevo.task.environments import Environment
from conevo.task.params import TaskParams
from conevo.task.trials import Trials
from conevo.validation import InputError

N, S, E, W = 0, 1, 2, 3
DEMAND = 12
ROBOT = 15
PREV_OUT = 19
EXTRA = 22
MOVE_X, MOVE_Y, GRIP = 0, 1, 2


def check_batch(params: TaskParams, env: Environment, nets, trials: Trials) -> None:
    """Raise ``ValueError`` when the networks or trials do not fit the task."""
    trials.check(env, nets.size)
    if nets.n_inputs != params.n_inputs or nets.n_outputs != 3:
        raise InputError(f"controllers need {params.n_inputs} inputs and 3 outputs for these "
                         f"task options, got {nets.n_inputs} and {nets.n_outputs}")
