"""Task parameters: defaults, named model readings, validation."""

import dataclasses

import pytest

from conevo.contract import TASK_LABEL_KEYS
from conevo.task.params import MODELS, TaskParams


def test_literal_is_the_defaults():
    assert TaskParams.from_model("literal") == TaskParams()
    assert TaskParams().walls == "clamp" and TaskParams().motor_noise == 0.0


def test_plausible_departs_from_literal_only_in_its_options():
    literal, plausible = TaskParams().to_dict(), TaskParams.from_model("plausible").to_dict()
    changed = {k for k in literal if literal[k] != plausible[k]}
    assert changed == set(MODELS["plausible"]) | {"model"}
    assert plausible["walls"] == "torus" and plausible["motor_noise"] > 0
    # the reported fitness stays the paper's: no shaping in the preset
    assert plausible["delivery_credit"] == 0.0


def test_the_file_contract_names_the_options_that_are_labels():
    """What a report ignores when it checks that a study's runs share one reading is what
    ``TaskParams`` ignores when it compares two readings."""
    labels = tuple(f.name for f in dataclasses.fields(TaskParams) if not f.compare)
    assert labels == TASK_LABEL_KEYS


def test_paper_minimal_is_the_paper_robot_with_averaged_pushes():
    """The sweep's `structure` reading under a name (decisions P12): ``paper_robot`` less the
    pushes that add up, so every option but the pushes' rule and the label is the same."""
    minimal = TaskParams.from_model("paper_minimal")
    assert minimal == TaskParams.from_model("plausible", sigmoid_slope=4.9, hidden_bias=True,
                                            output_bias=True, structure_visible=True)
    robot = TaskParams.from_model("paper_robot").to_dict()
    changed = {k for k, v in minimal.to_dict().items() if robot[k] != v}
    assert changed == {"group_motion", "model"} and minimal.group_motion == "mean"
    assert minimal.network_layout().n_inputs == 22


def test_options_override_a_preset():
    p = TaskParams.from_model("plausible", motor_noise=0.0)
    assert p.motor_noise == 0.0 and p.walls == "torus" and p.model == "plausible"


@pytest.mark.parametrize("call, match", [
    (lambda: TaskParams.from_model("generous"), "unknown model 'generous'"),
    (lambda: TaskParams.from_model("literal", wings=2), "unknown task option 'wings'"),
    (lambda: TaskParams(walls="round"), "walls"),
    (lambda: TaskParams(motor_noise=-0.1), "motor_noise"),
    (lambda: TaskParams.from_model("plausible", wall_sensing=True), "wall_sensing"),
])
def test_bad_options_name_the_culprit(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_sigmoid_slope_unset_leaves_the_dense_network_its_logistic():
    """Unset, CONE-2's layout keeps D1's plain logistic; set, it takes the value (which NEAT's
    graphs take too: tests/experiments/test_neuron_model.py)."""
    assert TaskParams().sigmoid_slope is None
    assert TaskParams().network_layout().slope == 1.0
    assert TaskParams(sigmoid_slope=4.9).network_layout().slope == 4.9
    for p in (TaskParams(), TaskParams(sigmoid_slope=2)):
        assert TaskParams.from_dict(p.to_dict()) == p
    with pytest.raises(ValueError, match="sigmoid_slope must be a finite number"):
        TaskParams(sigmoid_slope="4.9")
