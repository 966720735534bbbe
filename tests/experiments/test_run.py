"""Runs: files, determinism, and resuming after a crash gives the same results bit for bit."""

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest

from conevo.experiments.checkpoints import load_state
from conevo.experiments.config import apply_overrides, load_profile, resolve
from conevo.experiments.run import Run
from tests.experiments.runfiles import final, metrics


def config(method="cone2", generations=6, **extra):
    overrides = {"generations": generations, "checkpoint_every": 2, **extra}
    return resolve(apply_overrides(load_profile("smoke"), overrides), method, 1, 5)


@pytest.mark.parametrize("method", ["cone2", "neat"])
def test_a_run_writes_its_files_and_repeats_exactly(tmp_path, method):
    a, b = tmp_path / "a", tmp_path / "b"
    Run(config(method), a).execute()
    Run(config(method), b).execute()
    for name in ("config.json", "metrics.csv", "final.json", "fittest_team.npz"):
        assert (a / name).exists()
    assert sorted(p.name for p in (a / "checkpoints").iterdir()) == [
        "gen_000002.npz", "gen_000004.npz", "gen_000006.npz"]
    assert metrics(a) == metrics(b) and final(a) == final(b)
    assert len(metrics(a)) == 6
    result = final(a)
    assert len(result["team_fitness_per_lifetime"]) == 2
    assert result["evaluations"] == 6 * 8


@pytest.mark.parametrize("options", [
    {},
    # ESP's elitism and, once the team has its 3 robots (generation 3), a burst at every
    # stagnant generation (decisions P5, P6)
    {"cone2.keep_elites": True, "cone2.delta_on_stagnation_at_max": True},
    {"reeval_lifetimes": 2},  # decisions P7
], ids=["defaults", "esp-options", "reevaluation"])
def test_resuming_from_a_checkpoint_continues_exactly(tmp_path, options):
    whole, part = tmp_path / "whole", tmp_path / "part"
    Run(config(generations=6, **options), whole).execute()
    Run(config(generations=6, **options), part).execute()
    # pretend the run died after generation 3: only the generation-2 checkpoint is usable
    (part / "final.json").unlink()
    for name in ("gen_000004.npz", "gen_000006.npz"):
        (part / "checkpoints" / name).unlink()
    Run(config(generations=6, **options), part).execute(resume=True)
    assert metrics(part) == metrics(whole) and final(part) == final(whole)


def test_the_esp_options_reach_the_run_and_change_it(tmp_path):
    """``--set cone2.keep_elites=true`` and ``cone2.delta_on_stagnation_at_max=true`` reach the
    strategy a run checkpoints, and change what it evolves."""
    options = {"cone2.keep_elites": True, "cone2.delta_on_stagnation_at_max": True}
    folders = {}
    for name, extra in (("plain", {}), ("esp", options)):
        folders[name] = tmp_path / name
        Run(config(generations=6, **extra), folders[name]).execute()
    state = load_state(folders["esp"] / "checkpoints" / "gen_000006.npz")["strategy"]
    assert state["config"]["breeding"]["keep_elites"] is True
    assert state["config"]["delta_on_stagnation_at_max"] is True
    plain = load_state(folders["plain"] / "checkpoints" / "gen_000006.npz")["strategy"]
    assert not np.array_equal(state["populations"], plain["populations"])


def test_a_checkpoint_resumes_under_the_same_profile_named_by_another_path(tmp_path, capsys):
    """A resume under the same options with the profile named by another path (a clone
    elsewhere) keeps the name the run began with, so its checkpoints are its own."""
    whole, part = tmp_path / "whole", tmp_path / "part"
    Run(config(generations=6), whole).execute()
    Run(config(generations=6), part).execute()
    (part / "final.json").unlink()
    for name in ("gen_000004.npz", "gen_000006.npz"):
        (part / "checkpoints" / name).unlink()
    (part / "metrics.csv").write_text("garbage")  # only a checkpoint can restore what it held
    moved = replace(config(generations=6), profile=str(tmp_path / "elsewhere" / "smoke.toml"))
    Run(moved, part).execute(resume=True)
    assert "skipping" not in capsys.readouterr().err
    assert metrics(part) == metrics(whole) and final(part) == final(whole)


def test_a_damaged_checkpoint_is_named_and_the_previous_one_used(tmp_path, capsys):
    whole, part = tmp_path / "whole", tmp_path / "part"
    Run(config(generations=6), whole).execute()
    Run(config(generations=6), part).execute()
    (part / "final.json").unlink()
    (part / "checkpoints" / "gen_000006.npz").write_bytes(b"garbage")
    Run(config(generations=6), part).execute(resume=True)
    assert "gen_000006.npz" in capsys.readouterr().err
    assert metrics(part) == metrics(whole) and final(part) == final(whole)


def test_an_existing_run_is_not_overwritten(tmp_path):
    Run(config(generations=2), tmp_path).execute()
    with pytest.raises(ValueError, match="already holds a run"):
        Run(config(generations=2), tmp_path).execute()
    with pytest.raises(ValueError, match="another configuration"):
        Run(config(generations=3), tmp_path).execute(resume=True)


def test_bad_profile_keys_are_named():
    with pytest.raises(ValueError, match="generationz"):
        config(generationz=3)
    with pytest.raises(ValueError, match="lifetimes"):
        config(lifetimes=0)
    with pytest.raises(ValueError, match="walls"):
        config(**{"task.walls": "round"})
    with pytest.raises(ValueError, match="bogus"):
        config(**{"neat.bogus": 1}, method="neat")
    with pytest.raises(ValueError, match="unknown section"):
        config(**{"tusk.walls": "torus"})
    with pytest.raises(ValueError, match="profile"):
        load_profile("no-such-profile")


def evolve_cmd(folder, resume=False):
    cmd = [sys.executable, "-m", "conevo", "evolve", "--method", "neat", "--env", "1",
           "--profile", "smoke", "--seed", "9", "--out", str(folder), "--quiet",
           "--set", "generations=30", "--set", "checkpoint_every=3",
           "--set", "task.iterations=150"]
    return cmd + (["--resume"] if resume else [])


def rows_written(folder):
    try:
        return len((folder / "metrics.csv").read_text().splitlines()) - 1
    except FileNotFoundError:
        return 0


@pytest.mark.slow
def test_sigkill_at_several_moments_then_resume_matches(tmp_path):
    whole = tmp_path / "whole"
    subprocess.run(evolve_cmd(whole), check=True, capture_output=True)
    folder = tmp_path / "killed"
    # kill mid-generation at three depths: before the first checkpoint, and between others
    for target in (2, 11, 23):
        proc = subprocess.Popen(evolve_cmd(folder, resume=folder.exists()),
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.time() + 60
        while rows_written(folder) < target and proc.poll() is None and time.time() < deadline:
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        assert not (folder / "final.json").exists()  # it really died before the end
    subprocess.run(evolve_cmd(folder, resume=True), check=True, capture_output=True)
    assert metrics(folder) == metrics(whole) and final(folder) == final(whole)
