"""Class 7: the sensors read what ``docs/model.md`` says (Detection value).

A case is ``(what, offset, input, value)``: an object placed ``offset`` from a robot's centre
must give ``input`` the documented ``value``; ``d_min^2 / max(d^2, d_min^2)`` with the bound
on the centre distance, so touching objects read less than 1.
"""

import pytest

from tests.task.scenes import world

ROBOT = (0.3, 0.3)
CASES = [
    ("a block touching the robot's edge", "block", (0.015, 0.0), "block_A_E", 4 / 9),
    ("a block with its centre within d_min", "block", (0.0, 0.009), "block_A_N", 1.0),
    ("a block at the edge of the range", "block", (-0.04, 0.0), "block_A_W", 0.0625),
    ("a block beyond the range", "block", (0.0, -0.0401), "block_A_S", 0.0),
    ("a touching robot", "robot", (0.0, 0.02), "robot_N", 0.25),
    ("a robot at the edge of the range", "robot", (0.04, 0.0), "robot_E", 0.0625),
]


@pytest.mark.parametrize("what, kind, offset, name, value", CASES, ids=[c[0] for c in CASES])
def test_sensor_values_are_the_documented_ones(what, kind, offset, name, value):
    other = (ROBOT[0] + offset[0], ROBOT[1] + offset[1])
    robots, blocks = ([ROBOT, other], []) if kind == "robot" else ([ROBOT], [other])
    w = world(robots, blocks)
    inputs = dict(zip(w.p.input_names, w.observe()[0, 0], strict=True))
    assert inputs[name] == pytest.approx(value, rel=1e-12)
    assert sum(v > 0 for k, v in inputs.items() if k.startswith(kind)) == (value > 0)
