"""Studies: the same results.csv whatever executes them; finished runs skipped; Ray retries."""

import sys

import pytest

from conevo.experiments.config import load_profile
from conevo.experiments.executors import (
    ProcessExecutor,
    RayExecutor,
    SerialExecutor,
    make_executor,
)
from conevo.experiments.study import RESULT_COLUMNS, Study, read_results, run_seed
from conevo.storage import without_seal
from conevo.validation import InputError

SEEDED = [c for c in RESULT_COLUMNS if c != "wall_s"]


def study(out, runs=2):
    return Study(load_profile("smoke"), [1, 6], ["cone2", "neat"], runs, 11, out)


def table(rows):
    return [{k: r[k] for k in SEEDED} for r in rows]


class Refuse:
    """An executor that fails if it is given any run to do."""

    def run(self, fn, items, shared):
        assert items == []  # nothing left to do
        return iter(())


@pytest.mark.slow
def test_serial_and_process_pool_give_the_same_results(tmp_path):
    serial = study(tmp_path / "serial").execute(SerialExecutor())
    pooled = study(tmp_path / "pool").execute(ProcessExecutor(2))
    assert len(serial) == 8 and table(serial) == table(pooled)
    assert [(r["env"], r["method"], r["run"]) for r in serial][:3] == [
        ("1", "cone2", "0"), ("1", "cone2", "1"), ("1", "neat", "0")]


@pytest.mark.slow
def test_resume_skips_finished_runs(tmp_path):
    first = study(tmp_path).execute(SerialExecutor())
    again = study(tmp_path).execute(Refuse(), resume=True)
    assert table(again) == table(first)
    with pytest.raises(ValueError, match="already holds a study"):
        study(tmp_path).execute(SerialExecutor())
    with pytest.raises(ValueError, match=r"another configuration: --runs \(stored 2, given 3\)"):
        study(tmp_path, runs=3).execute(SerialExecutor(), resume=True)


@pytest.mark.slow
def test_a_moved_study_resumes_where_it_lies(tmp_path, monkeypatch):
    first = study(tmp_path / "here", runs=1).execute(SerialExecutor())
    (tmp_path / "here").rename(tmp_path / "there")
    monkeypatch.chdir(tmp_path)  # and named by a relative path
    assert table(study("there", runs=1).execute(Refuse(), resume=True)) == table(first)


class FirstOnly:
    """An executor that runs the first item only, as a study stopped after one run."""

    def run(self, fn, items, shared):
        return SerialExecutor().run(fn, items[:1], shared)


def test_controls_of_a_study_in_progress_and_no_new_run(tmp_path):
    import json
    import shutil

    part = Study(load_profile("smoke"), [6], ["cone2"], 2, 11, tmp_path)
    assert len(part.execute(FirstOnly())) == 1
    first, second = (tmp_path / "runs" / f"env06-cone2-run0{i}" for i in (0, 1))
    control = json.loads((first / "homogeneous.json").read_text())
    (first / "homogeneous.json").unlink()
    shutil.rmtree(tmp_path / "controls")
    part = Study(load_profile("smoke"), [6], ["cone2"], 2, 11, tmp_path)
    assert len(part.execute(Refuse(), resume=True, start_runs=False)) == 1
    assert json.loads((first / "homogeneous.json").read_text()) == control
    assert (tmp_path / "controls" / "floor_env06.json").exists()
    assert not (second / "final.json").exists()


def test_run_seeds_differ_per_cell_and_repeat():
    seeds = {run_seed(0, e, m, r) for e in (1, 2) for m in ("cone2", "neat") for r in (0, 1)}
    assert len(seeds) == 8 and run_seed(0, 1, "neat", 1) == run_seed(0, 1, "neat", 1)


def test_bad_study_options_are_named(tmp_path):
    with pytest.raises(ValueError, match="--runs"):
        Study(load_profile("smoke"), [1], ["neat"], 0, 0, tmp_path)
    with pytest.raises(ValueError, match="unknown method"):
        Study(load_profile("smoke"), [1], ["cmaes"], 1, 0, tmp_path)
    with pytest.raises(ValueError, match="environment"):
        Study(load_profile("smoke"), [12], ["neat"], 1, 0, tmp_path)
    with pytest.raises(ValueError, match="either --workers or --ray"):
        make_executor(2, "local")


def test_missing_ray_is_a_clear_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ValueError, match=r"pip install 'conevo\[ray\]'"):
        RayExecutor()


@pytest.fixture(scope="module")
def ray_local():
    ray = pytest.importorskip("ray", reason="the [ray] extra is not installed")
    executor = RayExecutor("local")
    yield executor
    ray.shutdown()


@pytest.mark.slow
@pytest.mark.xdist_group("ray")
def test_ray_gives_the_same_results_and_retries_a_failed_task(tmp_path, ray_local):
    serial = study(tmp_path / "serial").execute(SerialExecutor())
    on_ray = study(tmp_path / "ray").execute(ray_local)
    assert table(on_ray) == table(serial)
    marker = tmp_path / "failed-once"

    def flaky(item, shared):
        if not marker.exists():
            marker.write_text("x")
            raise RuntimeError("a worker fell over")
        return item * shared

    assert sorted(ray_local.run(flaky, [1, 2], 10)) == [10, 20]
    assert marker.exists()

    def refused(item, shared):
        raise InputError(f"{item} is in use by another conevo process")

    with pytest.raises(InputError, match="^runs/x is in use by another conevo process$"):
        list(ray_local.run(refused, ["runs/x"], None))


def test_results_file_has_the_documented_columns(tmp_path):
    study(tmp_path, runs=1).execute(SerialExecutor())
    rows = read_results(tmp_path / "results.csv")
    assert list(rows[0]) == list(RESULT_COLUMNS) and len(rows) == 4


def test_cooperation_is_recorded_in_every_file_of_a_run(tmp_path):
    import csv
    import json

    rows = study(tmp_path, runs=1).execute(SerialExecutor())
    for row in rows:
        folder = tmp_path / "runs" / f"env{int(row['env']):02d}-{row['method']}-run00"
        final = json.loads((folder / "final.json").read_text())
        per_life = final["cooperative_joins_per_lifetime"]
        assert final["cooperative_joins"] == sum(per_life) / len(per_life)
        assert float(row["cooperative_joins"]) == final["cooperative_joins"]
        assert float(row["co_hold_steps"]) == final["co_hold_steps"]
        assert len(final["joins_by_robots_required"][0]) == 3
        assert sum(map(sum, final["joins_by_robots_required"])) == sum(final["connections"])
        with open(folder / "metrics.csv", newline="") as f:
            metrics = list(csv.DictReader(f))
        assert all(float(m["best_cooperative_joins"]) >= 0 for m in metrics)
    floor = json.loads((tmp_path / "controls" / "floor_env06.json").read_text())
    ceiling = json.loads((tmp_path / "controls" / "ceiling_env06.json").read_text())
    assert len(floor["cooperative_joins_per_team"]) == len(floor["team_fitness_per_team"])
    assert ceiling["solo_ceiling"] == 10 / 75
    assert ceiling["solo_team_fitness"] <= ceiling["solo_ceiling"]


@pytest.mark.slow
def test_runs_finished_by_an_older_conevo_resume_with_empty_cooperation(tmp_path):
    import json

    first = study(tmp_path, runs=1).execute(SerialExecutor())
    final_path = tmp_path / "runs" / "env06-neat-run00" / "final.json"
    final = json.loads(final_path.read_text())
    for key in ("cooperative_joins", "co_hold_steps", "cooperative_fitness",
                "__sha256__"):  # an older conevo wrote neither these nor a seal
        del final[key]
    final_path.write_text(json.dumps(final))
    config_path = final_path.parent / "config.json"
    config_path.write_text(json.dumps(without_seal(json.loads(config_path.read_text()))))
    again = study(tmp_path, runs=1).execute(Refuse(), resume=True)
    old = [r for r in again if r["env"] == "6" and r["method"] == "neat"][0]
    assert old["cooperative_joins"] == "" and old["team_fitness"] == [
        r for r in first if r["env"] == "6" and r["method"] == "neat"][0]["team_fitness"]
