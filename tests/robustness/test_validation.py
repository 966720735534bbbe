"""Class 5: every option is validated, every option can be set, every bad file is named.

A refused case is ``(name, setup, culprit)``: ``setup(tmp_path, copy_of, study)`` returns the
arguments of a conevo command that must exit 2 with one line naming ``culprit``, before
anything is written. ``VALUES`` and ``LISTS`` (issue 35) are the numbers that are not finite or
that over- or underflow the task's sums (decisions P11), through ``--set``, profiles and
readings files alike, and the lists that are empty or name a value twice.
"""

import json
import shutil

import pytest

from conevo.experiments.sweep import load_readings
from tests.robustness.helpers import STUDY, one_line, write

RUN = ["--env", "1", "--profile", "smoke", "--quiet"]
#: A tiny profile; its [task] table comes last, for cases to add options to.
PROFILE = ("[run]\ngenerations = 1\nteam_trials_per_generation = 4\nlifetimes = 1\n"
           "eval_lifetimes = 1\nmax_robots = 3\ncheckpoint_every = 1\n[task]\niterations = 20\n")


def other_section(method, key):
    """A bad key in the section of the method that is not run."""
    return lambda tmp, copy_of, study: ["evolve", "--method", method, *RUN, "--set", key,
                                        "--out", tmp / "run"]


def with_profile(text):
    def setup(tmp, copy_of, study):
        return ["evolve", "--method", "neat", "--env", "1", "--quiet", "--out", tmp / "run",
                "--profile", write(tmp / "profile.toml", text)]

    return setup


def with_readings(text):
    def setup(tmp, copy_of, study):
        return ["sweep", "--readings", write(tmp / "readings.toml", text), *STUDY,
                "--out", tmp / "sweep"]

    return setup


def reported_with(name, data):
    def setup(tmp, copy_of, study):
        folder = tmp / "study"
        shutil.copytree(study, folder)
        write(folder / name, data)
        return ["report", folder, "--out", tmp / "report"]

    return setup


def evolve_set(*items, method="neat"):
    """``conevo evolve`` with ``--set`` items."""
    sets = [arg for item in items for arg in ("--set", item)]
    return lambda tmp, copy_of, study: ["evolve", "--method", method, *RUN, *sets,
                                        "--out", tmp / "run"]


def study_with(*options, command="study"):
    return lambda tmp, copy_of, study: [command, "--profile", "smoke", "--runs", "1",
                                        "--quiet", *options, "--out", tmp / "s"]


def gif(target):
    def setup(tmp, copy_of, study):
        (tmp / "folder").mkdir(exist_ok=True)
        return ["simulate", "--env", "1", "--controller", "scripted", "--gif", target(tmp)]

    return setup


def replay_gif(tmp, copy_of, study):
    return ["replay", study / "runs" / "env01-neat-run00", "--gif", tmp]


REFUSED = [
    ("neat section of a CONE-2 run", other_section("cone2", "neat.bogus=1"), "'bogus'"),
    ("cone2 section of a NEAT run", other_section("neat", "cone2.subpop_size=1"),
     "subpop_size"),
    ("cone2 section of a NEAT study",
     lambda tmp, copy_of, study: ["study", "--methods", "neat", *STUDY[:-1], "--set",
                                  "cone2.credit=nobody", "--out", tmp / "s"], "credit"),
    ("a tuple of the wrong length from TOML", with_profile(PROFILE + "rewards = [1.0, 2.0]\n"),
     "rewards"),
    ("a tuple of the wrong length from --set", other_section("neat", "task.zone_center=0.5"),
     "zone_center"),
    ("a binary profile", with_profile(b"\x89PNG\r\n\x1a\n\x00"), "profile.toml"),
    ("a binary readings file", with_readings(b"\xff\xfe\x00\x01"), "readings.toml"),
    ("a readings file with a top-level scalar", with_readings("literal = 1\n"),
     "readings.toml"),
    ("a binary results.csv", reported_with("results.csv", b"\xff\xfe\x00"), "results.csv"),
    ("a binary metrics.csv", reported_with("runs/env01-cone2-run00/metrics.csv", b"\x89\x00"),
     "metrics.csv"),
    ("--gif a folder", gif(lambda tmp: tmp / "folder"), "is a folder"),
    ("--gif without .gif", gif(lambda tmp: tmp / "team.png"), "must end in .gif"),
    ("replay --gif a folder", replay_gif, "is a folder"),
]
VALUES = [
    ("NaN rewards", evolve_set("rewards=nan,5,10"), "task.rewards"),
    ("infinite rewards", evolve_set("rewards=inf,5,10"), "task.rewards"),
    ("rewards that underflow", evolve_set("rewards=1e-320,1e-320,1e-320"), "task.rewards"),
    ("rewards whose sums overflow", evolve_set("rewards=1e308,1e308,1e308"), "task.rewards"),
    ("NaN rewards to simulate",
     lambda tmp, copy_of, study: ["simulate", "--env", "1", "--controller", "scripted",
                                  "--set", "rewards=nan,5,10"], "task.rewards"),
    ("a block whose square overflows", evolve_set("task.block_size=1e308"), "task.block_size"),
    ("a length too large for a float", evolve_set(f"task.d_max={10 ** 400}"), "task.d_max"),
    ("a delivery credit that overflows", evolve_set("delivery_credit=1e300"),
     "task.delivery_credit"),
    ("an infinite NEAT weight clip", evolve_set("neat.weight_clip=inf"), "neat.weight_clip"),
    ("a NaN in the section not run", evolve_set("neat.weight_clip=nan", method="cone2"),
     "neat.weight_clip"),
    ("a CONE-2 range whose draw overflows", evolve_set("cone2.init_range=1e308",
                                                       method="cone2"), "cone2.init_range"),
    ("a CONE-2 mutation scale that no capped draw survives",
     evolve_set("cone2.mutation_scale=1e50", method="cone2"), "mutation_scale"),
    ("NaN rewards in a profile", with_profile(PROFILE + "rewards = [nan, 5.0, 10.0]\n"),
     "task.rewards"),
    ("an infinite CONE-2 option in a profile",
     with_profile(PROFILE + "[cone2]\nmutation_scale = inf\n"), "cone2.mutation_scale"),
    ("rewards that overflow in a readings file",
     with_readings("[big]\nrewards = [1e308, 1e308, 1e308]\n"), "task.rewards"),
    ("a NaN NEAT option in a readings file",
     with_readings("[odd]\n[odd.neat]\nweight_coeff = nan\n"), "neat.weight_coeff"),
]
LISTS = [
    ("--envs repeated", study_with("--envs", "1,1"), "--envs gives 1 twice"),
    ("--methods repeated", study_with("--envs", "1", "--methods", "neat,neat"),
     "--methods gives 'neat' twice"),
    ("--envs empty", study_with("--envs", ""), "--envs is empty"),
    ("--methods empty", study_with("--envs", "1", "--methods", ""), "--methods is empty"),
    ("reproduce --envs repeated", study_with("--envs", "6,6", command="reproduce"),
     "--envs gives 6 twice"),
    ("sweep --envs empty", study_with("--readings", "literal", "--envs", "", command="sweep"),
     "--envs is empty"),
    ("sweep --readings repeated",
     study_with("--readings", "literal,literal", "--envs", "1", command="sweep"),
     "--readings gives 'literal' twice"),
    ("sweep --readings empty", study_with("--readings", "", "--envs", "1", command="sweep"),
     "--readings is empty"),
    ("a reading's methods repeated", with_readings('[r]\nmethods = ["neat", "neat"]\n'),
     "reading r: methods gives 'neat' twice"),
]


@pytest.mark.parametrize("name, setup, culprit", REFUSED + VALUES + LISTS,
                         ids=[c[0] for c in REFUSED + VALUES + LISTS])
def test_bad_options_and_files_are_named(name, setup, culprit, tmp_path, copy_of, study,
                                         conevo):
    code, _, err = conevo(*setup(tmp_path, copy_of, study))
    assert code == 2 and one_line(err, culprit), err
    for written in ("run", "s", "sweep", "report"):
        assert not (tmp_path / written).exists()


def test_tuple_options_can_be_set_from_toml(tmp_path, conevo):
    profile = write(tmp_path / "tuples.toml",
                    PROFILE + "rewards = [1.0, 2.0, 3.0]\nzone_center = [0.3, 0.7]\n")
    code, _, err = conevo("evolve", "--method", "neat", "--env", "2", "--profile", profile,
                          "--quiet", "--out", tmp_path / "run")
    assert code == 0, err
    task = json.loads((tmp_path / "run" / "config.json").read_text())["config"]["task"]
    assert task["rewards"] == [1.0, 2.0, 3.0] and task["zone_center"] == [0.3, 0.7]
    readings = write(tmp_path / "readings.toml", "[cheap]\nrewards = [1, 1, 1]\n")
    assert load_readings(str(readings)) == {"cheap": {"rewards": [1, 1, 1]}}
