"""The shipped profiles: ``first``, ``quick`` and ``paper`` start from the preferred reading,
named once (``PREFERRED_MODEL``) and stored by its own name; ``smoke`` stays literal; the
committed studies resume with nothing to redo."""

from pathlib import Path

import pytest

from conevo.experiments.config import (
    apply_overrides,
    load_profile,
    profile_names,
    resolve,
)
from conevo.experiments.resume import refuse_changes
from conevo.experiments.study import Study, default_runs
from conevo.task.params import MODELS, PREFERRED, PREFERRED_MODEL, TaskParams

BUDGET = Path(__file__).resolve().parents[2] / "docs" / "results" / "budget"


def test_the_shipped_profiles_and_their_readings():
    assert profile_names() == ["first", "paper", "quick", "smoke"]
    assert PREFERRED_MODEL in MODELS
    for name in ("first", "quick", "paper"):
        profile = load_profile(name)
        assert profile["task"]["model"] == PREFERRED_MODEL, name   # never the alias
        assert resolve(profile, "neat", 1, 0).task == TaskParams.from_model(
            PREFERRED_MODEL, iterations=profile["task"]["iterations"])
    assert load_profile("smoke")["task"]["model"] == "literal"
    assert default_runs("first") == 4 and default_runs("quick") == 5


def test_the_alias_is_resolved_wherever_a_reading_is_named(tmp_path):
    assert TaskParams.from_model(PREFERRED) == TaskParams.from_model(PREFERRED_MODEL)
    assert TaskParams.from_model(PREFERRED).model == PREFERRED_MODEL
    changed = apply_overrides(load_profile("smoke"), {"task.model": PREFERRED})
    assert changed["task"]["model"] == PREFERRED_MODEL
    literal = apply_overrides(load_profile("quick"), {"model": "literal"})
    assert literal["task"]["model"] == "literal"
    own = tmp_path / "own.toml"
    own.write_text((Path(__file__).resolve().parents[2] / "conevo" / "experiments" /
                    "profiles" / "first.toml").read_text())
    assert load_profile(str(own))["task"]["model"] == PREFERRED_MODEL
    with pytest.raises(ValueError, match="did you mean preferred"):
        TaskParams.from_model("preferd")


@pytest.mark.parametrize("rung, profile, runs", [("x1", "quick", 3), ("paper", "paper", 2)])
def test_a_committed_study_resumes_with_nothing_to_redo(rung, profile, runs):
    """The command that made the study, given again with --resume, is the stored study, and
    every run is finished; without its --set the profile's preferred reading is another one,
    which --resume refuses."""
    folder = BUDGET / rung
    stored = Study.stored(folder)
    assert len(stored.finished()[0]) == len(stored.specs)
    again = Study.from_options(folder, True, profile, [1, 6], None, runs, None,
                               {"task.model": "cooperative"})
    assert again.options() == stored.options()
    preferred = Study.from_options(folder, True, profile, [1, 6], None, runs, None, {})
    assert preferred.options()["task.model"] == PREFERRED_MODEL != "cooperative"
    literal = Study.from_options(folder, True, profile, [1, 6], None, runs, None,
                                 {"task.model": "literal"})
    assert literal.options()["task.model"] == "literal" != stored.options()["task.model"]


def test_a_profile_file_resumes_from_any_path_and_is_compared_by_its_contents(tmp_path):
    """``paper-robot/x25`` stored the ×25 profile by a relative path; the same file named by
    another path resumes it, a copy with one option changed is refused with that option
    named."""
    folder = BUDGET.parent / "paper-robot" / "x25"
    stored = Study.stored(folder)
    here = BUDGET / "x25.toml"
    assert stored.profile["name"] != str(here)
    again = Study.from_options(folder, True, str(here), [1, 6, 10], None, 3, None,
                               {"task.model": "paper_robot"})
    refuse_changes(folder, "study", stored.options(), again.options())
    edited = tmp_path / "x25.toml"
    edited.write_text(here.read_text().replace("generations = 500", "generations = 499"))
    changed = Study.from_options(folder, True, str(edited), [1, 6, 10], None, 3, None,
                                 {"task.model": "paper_robot"})
    with pytest.raises(ValueError, match=r"run\.generations \(stored 500, given 499\)"):
        refuse_changes(folder, "study", stored.options(), changed.options())
