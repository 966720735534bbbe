"""The committed late-generation populations that ``conevo speed fixture`` times."""

import json
import shutil
from pathlib import Path

import pytest

from conevo.experiments.checkpoints import load_state
from conevo.experiments.run import load_config
from conevo.experiments.timing import FIXTURE_CHECKPOINT, fixture_speed

FIXTURES = Path(__file__).resolve().parents[2] / "docs" / "results" / "engine-fixtures"


@pytest.mark.parametrize("name, method, generation, genomes", [
    ("x25-env06-neat-gen500", "neat", 500, 300),
    ("x5-env06-cone2-gen300", "cone2", 300, 10 * 10 * 20),
])
def test_each_fixture_is_the_population_it_says(name, method, generation, genomes):
    cfg = load_config(FIXTURES / name, same_version=False)[0]
    state = load_state(FIXTURES / name / FIXTURE_CHECKPOINT)
    assert cfg.method == method and cfg.task.model == "cooperative" and cfg.env == 6
    assert state["generation"] == generation and state["run"] == cfg.fingerprint()
    strategy = state["strategy"]
    # NEAT: genomes; CONE-2: neuron genotypes of its 10 populations (robots)
    found = (len(strategy["population.start"]) - 1 if method == "neat"
             else strategy["populations"].size // strategy["populations"].shape[-1])
    assert found == genomes


@pytest.mark.slow
def test_a_fixture_generation_is_timed_phase_by_phase(conevo):
    result = fixture_speed(FIXTURES / "x5-env06-cone2-gen300")
    assert result["generation"] == 301 and result["team_trials"] == 100
    assert result["robot_steps"] == 100 * 10 * 3000
    assert result["engine_s"] > 0 and result["ask_s"] >= 0 and result["tell_s"] >= 0
    assert 0 < result["skipped_share"] < 1 and result["units_per_network"] == 13.0
    code, out, _ = conevo("speed", "fixture", FIXTURES / "x5-env06-cone2-gen300", "--json")
    assert code == 0 and json.loads(out)["robot_steps"] == result["robot_steps"]


def test_a_damaged_or_foreign_fixture_is_named(tmp_path, conevo):
    folder = tmp_path / "fixture"
    shutil.copytree(FIXTURES / "x5-env06-cone2-gen300", folder)
    data = (folder / FIXTURE_CHECKPOINT).read_bytes()
    (folder / FIXTURE_CHECKPOINT).write_bytes(data[: len(data) // 2])
    code, _, err = conevo("speed", "fixture", folder)
    assert code == 2 and err.count("\n") == 1 and FIXTURE_CHECKPOINT in err
    shutil.copy(FIXTURES / "x25-env06-neat-gen500" / FIXTURE_CHECKPOINT, folder)
    code, _, err = conevo("speed", "fixture", folder)
    assert code == 2 and err.count("\n") == 1 and "does not belong" in err
    (folder / FIXTURE_CHECKPOINT).unlink()
    code, _, err = conevo("speed", "fixture", folder)
    assert code == 2 and "holds no population.npz" in err
