"""One ``--set`` grammar for every command: ``task.motor_noise`` everywhere, a bare
``motor_noise`` wherever one section has it, and a line saying which keys were meant when a
key is unknown or ambiguous."""

import json

import pytest

#: A tiny command of each kind, less its ``--set`` and (for the experiments) its folder.
SMALL = ["--envs", "1", "--methods", "neat", "--runs", "1", "--profile", "smoke", "--quiet",
         "--set", "generations=1"]
COMMANDS = {
    "simulate": ["simulate", "--env", "1", "--controller", "random", "--robots", "2", "--json",
                 "--set", "iterations=30"],
    "evolve": ["evolve", "--method", "neat", "--env", "1", "--profile", "smoke", "--quiet",
               "--set", "generations=1"],
    "study": ["study", *SMALL],
    "sweep": ["sweep", "--readings", "literal", *SMALL],
    "reproduce": ["reproduce", *SMALL],
}


def motor_noise(command, out, folder):
    """The motor noise the command ran with, read from what it wrote."""
    if command == "simulate":
        return json.loads(out)["task_options"]["motor_noise"]
    if command == "evolve":
        config = json.loads((folder / "config.json").read_text())["config"]
        return config["task"]["motor_noise"]
    if command == "sweep":
        folder = folder / "readings" / "literal"
    config = json.loads(next((folder / "runs").glob("*/config.json")).read_text())["config"]
    assert json.loads((folder / "study.json").read_text())["profile"]["task"]["motor_noise"] \
        == config["task"]["motor_noise"]
    return config["task"]["motor_noise"]


@pytest.mark.slow
@pytest.mark.parametrize("key", ["motor_noise", "task.motor_noise"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_command_takes_a_task_option_bare_or_sectioned(command, key, conevo, tmp_path):
    argv = [*COMMANDS[command], "--set", f"{key}=0.005"]
    if command != "simulate":
        argv += ["--out", tmp_path / "out"]
    code, out, err = conevo(*argv)
    assert code == 0, err
    assert motor_noise(command, out, tmp_path / "out") == 0.005


@pytest.mark.parametrize("item, meant", [
    ("weight_clip=0.5", "give cone2.weight_clip or neat.weight_clip"),
    ("motor_nose=0.1", "did you mean task.motor_noise?"),
    ("task.motor_nose=0.1", "unknown task option 'motor_nose': did you mean task.motor_noise?"),
    ("tusk.walls=torus", "unknown section 'tusk'"),
])
@pytest.mark.parametrize("command", ["evolve", "study", "sweep", "reproduce"])
def test_an_unknown_or_ambiguous_key_says_which_keys_were_meant(command, item, meant, conevo,
                                                                tmp_path):
    code, out, err = conevo(*COMMANDS[command], "--set", item, "--out", tmp_path / "out")
    assert code == 2 and out == "" and err.count("\n") == 1 and meant in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv, meant", [
    (["simulate", "--env", "1", "--controller", "scripted", "--set", "motor_nose=0.1"],
     "did you mean task.motor_noise?"),
    (["simulate", "--env", "1", "--controller", "scripted", "--set", "cone2.credit=team"],
     "unknown section 'cone2'"),
    (["speed", "engine", "--set", "walls=round"], "walls"),
    (["speed", "engine", "--set", "iterations=10"], "--iterations"),
    (["speed", "generation", "--method", "neat", "--set", "weight_clip=0.5"],
     "give cone2.weight_clip or neat.weight_clip"),
    (["simulate", "--env", "1", "--controller", "scripted", "--model", "literal", "--set",
      "model=plausible"], "two model readings"),
])
def test_the_task_and_speed_commands_follow_the_grammar(argv, meant, conevo):
    code, out, err = conevo(*argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and meant in err, err


def test_a_model_reading_is_a_task_option_like_any_other(conevo):
    base = ["simulate", "--env", "1", "--controller", "random", "--robots", "2", "--json",
            "--set", "iterations=30"]
    results = [json.loads(conevo(*base, *extra)[1]) for extra in
               (["--model", "plausible"], ["--set", "model=plausible"],
                ["--set", "task.model=plausible"])]
    assert results[0] == results[1] == results[2]
    assert results[0]["model"] == "plausible" and results[0]["task_options"]["walls"] == "torus"
