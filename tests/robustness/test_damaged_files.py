"""Class 2: files that would crash a command are refused with a line naming them, or, where
conevo wrote them and can write them again, recreated.

A refused case is ``(name, damage, command)``: ``damage(folder)`` spoils a copy of a finished
run or study and returns the file it spoiled; ``command(folder)`` is the conevo command that
must then exit 2 with one line naming that file. Team files are tried in a process of their
own, because the engine indexes their arrays without checks (a bad index would crash it).
"""

import json
import shutil

import numpy as np
import pytest

from conevo.storage import load_npz, save_npz
from tests.robustness.helpers import (
    STUDY,
    assert_same_run,
    conevo_process,
    evolve_args,
    one_line,
    write,
)

NOT_UTF8 = b"{\"config\": \"\xff\xfe\"}"


def team_with(**arrays):
    """Damage: the NEAT team file with some arrays replaced (its checksum stays valid)."""
    def damage(folder):
        path = folder / "fittest_team.npz"
        stored = load_npz(path)
        stored.update({k: v(stored) for k, v in arrays.items()})
        save_npz(path, stored)
        return path

    return damage


def rows_doubled(stored):
    return np.repeat(stored["net_order"], 2, axis=0)


def hidden(count):
    """The NEAT graph with ``count`` hidden neurons computed after its outputs, one link into
    each: arrays whose indices all fit (issue 35: 200,000 took 212 s to replay)."""
    def arrays(stored):
        fixed = int(stored["net_n_inputs"]) + 1 + int(stored["net_n_outputs"])
        outputs = stored["net_order"][0]
        order = np.concatenate([np.arange(fixed, fixed + count), outputs])[None, :]
        return {"net_n_slots": np.array(fixed + count), "net_order": order.astype(np.int32),
                "net_n_compute": np.array([order.shape[1]], np.int32),
                "net_in_start": np.concatenate([np.zeros(count + 1, np.int32),
                                                stored["net_in_start"][0, 1:]])[None, :],
                "net_in_src": stored["net_in_src"], "net_in_w": stored["net_in_w"]}

    return arrays


def team_replaced(make):
    """Damage: the NEAT team file with the arrays ``make(stored)`` gives."""
    def damage(folder):
        path = folder / "fittest_team.npz"
        stored = load_npz(path)
        stored.update(make(stored))
        save_npz(path, stored)
        return path

    return damage


def nested(depth):
    return '{"rewards": ' + "[" * depth + "]" * depth + "}"


def simulate(folder):
    return ["simulate", "--env", "1", "--controller", folder / "fittest_team.npz"]


def resume_run(folder):
    return [*evolve_args("neat", 3, folder), "--resume"]


def resume_study(folder):
    return ["study", *STUDY, "--out", folder, "--resume"]


def report(folder):
    return ["report", folder, "--out", folder.parent / "report"]


def replay(folder):
    return ["replay", folder, "--gif", folder.parent / "r.gif"]


def profile(text):
    """Damage: a profile file with ``text``; the command runs with it."""
    def damage(folder):
        return write(folder / "profile.toml", text)

    return damage


def with_profile(folder):
    return ["evolve", "--method", "neat", "--env", "1", "--profile", folder / "profile.toml",
            "--out", folder / "new"]


def spoil(name, data):
    """Damage: the file ``name`` (a path in the folder) holds ``data``."""
    return lambda folder: write(folder / name, data)


TEAM_FILES = [
    ("graph rows fewer than the team refers to",
     team_with(net_order=rows_doubled, net_n_compute=lambda s: np.repeat(s["net_n_compute"], 2),
               team=lambda s: np.ones_like(s["team"]))),
    ("one-dimensional order", team_with(net_order=lambda s: s["net_order"][0])),
    ("a list for n_inputs", team_with(net_n_inputs=lambda s: np.array([22, 1]))),
    ("weights as text", team_with(net_in_w=lambda s: s["net_in_w"].astype(str))),
    ("task options a JSON list", team_with(task_options=lambda s: np.array("[1, 2]"))),
    ("task options not JSON", team_with(task_options=lambda s: np.array("{oops"))),
    ("an unknown task option", team_with(task_options=lambda s: np.array('{"bogus": 1}'))),
    ("team rows of two dimensions", team_with(team=lambda s: s["team"][None, :])),
    ("2**31 - 1 slots", team_with(net_n_slots=lambda s: np.array(2**31 - 1))),
    ("200,000 hidden neurons", team_replaced(hidden(200_000))),
    ("1,001 hidden neurons", team_replaced(hidden(1_001))),
    ("5,000 robots", team_with(team=lambda s: np.zeros(5000, np.int64))),
    ("networks of other inputs than its task options",
     team_with(task_options=lambda s: np.array(
         str(s["task_options"]).replace('"holding_input": false', '"holding_input": true')))),
    ("task options nested 100,000 deep", team_with(task_options=lambda s: np.array(
        nested(100_000)))),
    ("task options nested 40 deep", team_with(task_options=lambda s: np.array(nested(40)))),
]

RUN_FILES = [
    ("config.json not UTF-8", spoil("config.json", NOT_UTF8), resume_run),
    ("config.json a list", spoil("config.json", "[1, 2]"), resume_run),
    ("config.json empty object", spoil("config.json", "{}"), resume_run),
    ("config.json not JSON", spoil("config.json", "{"), resume_run),
    ("config.json of a replay a list", spoil("config.json", "[1]"), replay),
    ("config.json of a replay lacking keys", spoil("config.json", '{"config": {}}'),
     replay),
    ("final.json of a replay empty", spoil("final.json", "{}"), replay),
    ("profile with a top-level scalar", profile("run = 5\n"), with_profile),
    ("profile with a task list", profile("task = [1, 2]\n"), with_profile),
    ("profile nested 5,000 deep", profile("[task]\nrewards = " + "[" * 5000 + "]" * 5000),
     with_profile),
    ("profile of tables nested 5,000 deep", profile("[" + ".".join(["task"] * 5000) + "]\n"),
     with_profile),
    ("config.json nested 100,000 deep", spoil("config.json", "[" * 100_000 + "]" * 100_000),
     resume_run),
]

STUDY_FILES = [
    ("study.json not UTF-8", spoil("study.json", NOT_UTF8), resume_study),
    ("study.json a list", spoil("study.json", "[1, 2]"), resume_study),
    ("study.json a list, reported", spoil("study.json", "[1, 2]"), report),
    ("study.json empty, reported", spoil("study.json", "{}"), report),
    ("final.json not UTF-8, reported", spoil("runs/env01-neat-run00/final.json", NOT_UTF8), report),
    ("final.json empty, reported", spoil("runs/env01-neat-run00/final.json", "{}"), report),
]


@pytest.mark.slow
@pytest.mark.parametrize("name, damage", TEAM_FILES, ids=[c[0] for c in TEAM_FILES])
def test_a_damaged_team_file_is_named(name, damage, copy_of):
    folder = copy_of("neat")
    culprit = damage(folder)
    proc = conevo_process(*simulate(folder))
    assert proc.returncode == 2 and one_line(proc.stderr, str(culprit)), proc.stderr


@pytest.mark.parametrize("name, damage, command", RUN_FILES + STUDY_FILES,
                         ids=[c[0] for c in RUN_FILES + STUDY_FILES])
def test_a_damaged_file_is_named(name, damage, command, copy_of, study, tmp_path, conevo):
    if (name, damage, command) in STUDY_FILES:
        folder = tmp_path / "study"
        shutil.copytree(study, folder)
    else:
        folder = copy_of("neat")
    culprit = damage(folder)
    code, _, err = conevo(*command(folder))
    assert code == 2 and one_line(err, str(culprit)), err


def leftover_temporaries(folder):
    """A kill during the first write of config.json, and stray temporaries elsewhere."""
    for name in ("final.json", "fittest_team.npz", "metrics.csv", "config.json"):
        (folder / name).unlink()
    shutil.rmtree(folder / "checkpoints")
    write(folder / ".config.json.x1y2z3.tmp", '{"conf')


def final_not_utf8(folder):
    write(folder / "final.json", NOT_UTF8)


def checkpoint_of_the_wrong_shape(folder):
    """A crafted checkpoint whose checksum is right and whose state is not a dict."""
    (folder / "final.json").unlink()
    path = folder / "checkpoints" / "gen_000004.npz"
    save_npz(path, {"__state__": np.array(json.dumps([1, 2]))})


@pytest.mark.parametrize("damage", [leftover_temporaries, final_not_utf8,
                                    checkpoint_of_the_wrong_shape])
def test_what_conevo_can_write_again_is_recreated(damage, copy_of, finished, conevo):
    folder = copy_of("neat")
    damage(folder)
    code, _, err = conevo(*resume_run(folder))
    assert code == 0 and "Traceback" not in err, err
    assert_same_run(folder, finished("neat"))


def test_a_damaged_control_is_evaluated_again(study, tmp_path, conevo):
    folder = tmp_path / "study"
    shutil.copytree(study, folder)
    write(folder / "controls" / "floor_env01.json", b"\xff")
    code, _, err = conevo(*resume_study(folder))
    assert code == 0 and "floor_env01.json" in err and "evaluating it again" in err
    assert json.loads((folder / "controls" / "floor_env01.json").read_text()) == \
        json.loads((study / "controls" / "floor_env01.json").read_text())
