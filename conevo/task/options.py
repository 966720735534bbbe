"""Task parameters from overrides in the grammar of :mod:`conevo.overrides`.

The task commands (``simulate``, ``speed engine``) take ``--set motor_noise=0.005`` or
``--set task.motor_noise=0.005`` alike; ``model`` (or ``task.model``) names the model reading
the other options start from, as ``[task] model = ...`` does in a profile.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from conevo.overrides import split_sections
from conevo.task.params import TaskParams
from conevo.validation import InputError

#: The keys of a ``task`` section: every option of :class:`TaskParams`, ``model`` included.
TASK_KEYS = frozenset(f.name for f in dataclasses.fields(TaskParams))


def task_params(overrides: Mapping[str, Any], model: str | None = None,
                base: TaskParams | None = None) -> TaskParams:
    """The options of ``overrides`` on top of the model reading ``model`` (given here or as
    an override, not both) or, without one, of ``base`` (default: the literal reading)."""
    options = split_sections(overrides, {"task": TASK_KEYS})["task"]
    if "model" in options and model is not None and options["model"] != model:
        raise InputError(f"two model readings, {model!r} and task.model={options['model']!r}: "
                         "give one")
    model = options.pop("model", model)
    if model is not None:
        return TaskParams.from_model(model, **options)
    return (base or TaskParams()).replace(**options)
