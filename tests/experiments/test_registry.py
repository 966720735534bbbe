"""One registry of methods: seeds from a fixed seed id (those ``METHODS.index`` gave), and a
new method is one file plus one registration: a toy one runs a study, its report and its
figures with no other file changed."""

import csv

import numpy as np
import pytest

from conevo import registry
from conevo.analysis.report import write_report
from conevo.experiments.config import load_profile, resolve
from conevo.experiments.executors import SerialExecutor
from conevo.experiments.study import Study, run_seed
from conevo.registry import MethodSpec, method_names, method_spec, register
from conevo.validation import InputError

TOY = MethodSpec("toy", 7, "Toy", "#2ca02c", "tests.experiments.toy_method:ToyMethod")


@pytest.fixture
def toy(monkeypatch):
    """The toy method registered for one test (the registry as it was afterwards)."""
    monkeypatch.setattr(registry, "_METHODS", dict(registry._METHODS))
    return register(TOY)


def test_the_seeds_are_those_of_the_order_of_old():
    # every committed study's seeds: METHODS.index of ("cone2", "neat") was the method's word
    assert method_names() == ("cone2", "neat")
    for word, method in enumerate(("cone2", "neat")):
        assert method_spec(method).seed_id == word
        for study_seed, env, run in ((0, 1, 0), (4, 6, 3), (123, 10, 19)):
            seq = np.random.SeedSequence([study_seed, env, word, run])
            assert run_seed(study_seed, env, method, run) == \
                int(seq.generate_state(1, np.uint32)[0])


def test_a_registered_method_keeps_the_seeds_of_the_others(toy):
    assert method_names() == ("cone2", "neat", "toy")
    assert run_seed(4, 1, "neat", 0) == int(
        np.random.SeedSequence([4, 1, 1, 0]).generate_state(1, np.uint32)[0])


@pytest.mark.parametrize("spec", [MethodSpec("neat", 9, "x", "k", "m:C"),
                                  MethodSpec("other", 1, "x", "k", "m:C"),
                                  MethodSpec("two words", 9, "x", "k", "m:C")])
def test_a_name_or_seed_id_is_never_reused(monkeypatch, spec):
    monkeypatch.setattr(registry, "_METHODS", dict(registry._METHODS))
    with pytest.raises(InputError):
        register(spec)


def test_an_unknown_method_names_the_choices():
    with pytest.raises(InputError, match="unknown method 'neet' \\(did you mean neat\\?\\): "
                                         "choose from cone2, neat"):
        method_spec("neet")


def test_a_toy_method_runs_a_study_its_report_and_figures(toy, tmp_path):
    profile = load_profile("smoke")
    assert profile["toy"] == {} and resolve(profile, "toy", 1, 0).method == "toy"
    Study(profile, [1], ["neat", "toy"], 1, 4, tmp_path / "study").execute(SerialExecutor())
    with open(tmp_path / "study" / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["method"] for r in rows] == ["neat", "toy"]
    assert rows[1]["seed"] == str(run_seed(4, 1, "toy", 0)) and rows[0]["seed"] != rows[1]["seed"]
    write_report(tmp_path / "study", tmp_path / "report")
    text = (tmp_path / "report" / "report.md").read_text()
    assert "| 1 | Toy |" in text and "NEAT, Toy" in text
    for figure in ("figure4.png", "curves.png"):
        assert (tmp_path / "report" / figure).stat().st_size > 0
