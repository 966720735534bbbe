"""Readings sweeps: the standard set, reading files and names, the summary table."""

import csv

import numpy as np
import pytest

from conevo.analysis.readings import COLUMNS, p_greater
from conevo.experiments.config import load_profile
from conevo.experiments.executors import SerialExecutor
from conevo.experiments.sweep import OPTIONS, Sweep, load_readings, standard_readings


def test_standard_readings_cover_literal_each_alone_all_and_all_but_one():
    r = standard_readings()
    assert r["literal"] == {}
    assert all(r[name] == {name: value} for name, value in OPTIONS.items())
    assert r["all"]["walls"] == "torus" and "wall_sensing" not in r["all"]
    assert "walls" not in r["all_bounded"] and r["all_bounded"]["wall_sensing"] is True
    for name in r["all"]:
        assert set(r[f"all_but_{name}"]) == set(r["all"]) - {name}
    assert len(r) == 1 + len(OPTIONS) + 2 + (len(OPTIONS) - 1)


def test_readings_from_names_and_files(tmp_path):
    assert load_readings("literal,hidden_bias") == {"literal": {}, "hidden_bias":
                                                    {"hidden_bias": True}}
    path = tmp_path / "r.toml"
    path.write_text('[fast]\nsigmoid_slope = 4.9\nwalls = "torus"\n')
    assert load_readings(str(path)) == {"fast": {"sigmoid_slope": 4.9, "walls": "torus"}}
    path.write_text('[bad]\nwalls = "round"\n')
    with pytest.raises(ValueError, match="walls"):
        load_readings(str(path))
    with pytest.raises(ValueError, match="unknown reading 'nope'"):
        load_readings("literal,nope")
    path.write_text('[x]\nwall_sensing = true\nwalls = "torus"\n')
    with pytest.raises(ValueError, match="wall_sensing"):
        load_readings(str(path))


def test_one_sided_test_against_the_floor():
    floor = np.zeros(20)
    assert p_greater(np.array([0.2, 0.3, 0.25]), floor) < 0.01
    assert p_greater(np.zeros(3), floor) == 1.0
    assert p_greater(np.array([0.5]), floor) != p_greater(np.array([0.5]), floor)  # NaN


def test_a_small_sweep_writes_its_summary(tmp_path):
    readings = load_readings("literal,sigmoid_slope")
    sweep = Sweep(load_profile("smoke"), readings, [1], ["cone2", "neat"], 2, 3, tmp_path)
    sweep.execute(SerialExecutor())
    with open(tmp_path / "readings.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(COLUMNS) and len(rows) == 4
    assert {r["reading"] for r in rows} == {"literal", "sigmoid_slope"}
    assert (tmp_path / "readings.png").stat().st_size > 1000
    with open(tmp_path / "gaps.csv") as f:
        gaps = list(csv.DictReader(f))
    assert [(g["reading"], g["measure"]) for g in gaps] == [
        ("literal", "team_fitness"), ("literal", "cooperative_joins"),
        ("sigmoid_slope", "team_fitness"), ("sigmoid_slope", "cooperative_joins")]
    assert all(g["neat_from"] == g["reading"] for g in gaps)
    # each method's change against the baseline (the first reading): none for the baseline,
    # none for NEAT under the slope NEAT has anyway, CONE-2's mean difference otherwise
    base, slope = gaps[0], gaps[2]
    assert float(base["cone2_change"]) == 0 and float(slope["neat_change"]) == 0
    assert float(slope["cone2_change"]) == pytest.approx(
        float(slope["cone2_mean"]) - float(base["cone2_mean"]))
    # the same run seeds under every reading
    seeds = {name: [s.seed for s in study.specs] for name, study in sweep.studies.items()}
    assert seeds["literal"] == seeds["sigmoid_slope"]


def test_a_reading_may_set_algorithm_options_and_pick_its_methods(tmp_path):
    path = tmp_path / "r.toml"
    path.write_text('[base]\nwalls = "torus"\n\n[elites]\nwalls = "torus"\nmethods = ["cone2"]\n'
                    '[elites.cone2]\nsubpop_size = 12\n')
    readings = load_readings(str(path))
    sweep = Sweep(load_profile("smoke"), readings, [1], ["cone2", "neat"], 1, 3, tmp_path / "s")
    assert [s.method for s in sweep.studies["elites"].specs] == ["cone2"]
    assert sweep.studies["elites"].profile["cone2"]["subpop_size"] == 12
    assert sweep.studies["elites"].profile["task"] == {**load_profile("smoke")["task"],
                                                      "walls": "torus"}
    assert sweep.studies["base"].profile["cone2"] == load_profile("smoke")["cone2"]
    path.write_text('[bad]\nmethods = ["esp"]\n')
    with pytest.raises(ValueError, match="methods"):
        load_readings(str(path))
    path.write_text('[bad]\ncone2 = 3\n')
    with pytest.raises(ValueError, match="cone2 must be a table"):
        load_readings(str(path))
    path.write_text('[bad.cone2]\nsubpop_size = 0\n')
    with pytest.raises(ValueError, match="subpop_size"):
        Sweep(load_profile("smoke"), load_readings(str(path)), [1], ["cone2"], 1, 3,
              tmp_path / "t")


def test_the_first_reading_stays_the_baseline_after_a_resume(tmp_path):
    """sweep.json keeps the readings' order (a JSON object would sort them), so a resumed
    sweep's gaps.csv measures every change against the same first reading."""
    readings = load_readings("sigmoid_slope,literal")
    Sweep(load_profile("smoke"), readings, [1], ["cone2", "neat"], 2, 3, tmp_path).execute(
        SerialExecutor())
    resumed = Sweep.from_options(tmp_path, resume=True)
    assert list(resumed.readings) == ["sigmoid_slope", "literal"]
    resumed.execute(SerialExecutor(), resume=True)
    with open(tmp_path / "gaps.csv") as f:
        gaps = list(csv.DictReader(f))
    assert gaps[0]["reading"] == "sigmoid_slope" and float(gaps[0]["cone2_change"]) == 0


class CountingExecutor(SerialExecutor):
    """A serial executor that records the items of each ``run`` call."""

    def __init__(self) -> None:
        self.calls: list[int] = []

    def run(self, fn, items, shared):
        self.calls.append(len(items))
        yield from super().run(fn, items, shared)


def test_every_readings_runs_go_to_the_executor_at_once(tmp_path):
    """One pool for the whole sweep (no core idles at the end of each reading), and each
    reading's results are those of its study run alone, row for row."""
    readings = load_readings("literal,sigmoid_slope")
    sweep = Sweep(load_profile("smoke"), readings, [1], ["cone2", "neat"], 1, 3, tmp_path / "s")
    counting = CountingExecutor()
    sweep.execute(counting)
    assert counting.calls == [4]
    alone = sweep.studies["sigmoid_slope"]
    alone = type(alone)(alone.profile, alone.envs, alone.methods, alone.runs, alone.seed,
                        tmp_path / "alone")
    rows = alone.execute(SerialExecutor())
    with open(tmp_path / "s" / "readings" / "sigmoid_slope" / "results.csv") as f:
        pooled = list(csv.DictReader(f))
    assert [{k: v for k, v in r.items() if k != "wall_s"} for r in pooled] == \
        [{k: str(v) for k, v in r.items() if k != "wall_s"} for r in rows]
