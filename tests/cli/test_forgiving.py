"""A command line that forgives: a misspelt option, command or choice is one line naming the
closest valid spelling, exit code 2, nothing written; no option is abbreviated; every command's
help says what it does and shows an example."""

import json

import pytest

from conevo.cli import build_parser
from conevo.task.params import MODELS, PREFERRED
from tests.cli.test_commands import subcommands

#: (command line, the spelling the error must suggest); ``OUT`` is a folder that must stay
#: unwritten.
TYPOS = [
    (["simulate", "--env", "1", "--controler", "scripted"],
     "unknown option --controler (did you mean --controller?)"),
    (["simulate", "--env", "1", "--controller", "scripted", "--robts", "5"],
     "unknown option --robts (did you mean --robots?)"),
    (["simulate", "--env", "1", "--controller", "scriptd"], "did you mean scripted"),
    (["reproduce", "--profil", "smoke", "--out", "OUT"],
     "unknown option --profil (did you mean --profile?)"),
    (["study", "--profile", "smoke", "--worker", "2", "--out", "OUT"],
     "unknown option --worker (did you mean --workers?)"),
    (["simulat", "--env", "1"], "unknown command 'simulat' (did you mean simulate?)"),
    (["evolve", "--method", "neet", "--env", "1", "--out", "OUT"],
     "--method: no choice 'neet' (did you mean neat?)"),
    (["reproduce", "--profile", "smok", "--out", "OUT"], "(did you mean smoke?)"),
    (["simulate", "--env", "1", "--controller", "random", "--model", "cooprative"],
     "unknown model 'cooprative' (did you mean cooperative?)"),
    (["speed", "engin"], "unknown command 'engin' (did you mean engine?)"),
    (["study", "--profile", "smoke", "--methods", "cone2,nat", "--out", "OUT"],
     "(did you mean neat?)"),
    (["simulate", "--env", "1", "--controller", "random", "--set", "task.model=plausble"],
     "(did you mean plausible?)"),
    (["sweep", "--readings", "standrd", "--out", "OUT"], "(did you mean standard?)"),
    (["benchmark", "xr"], "no choice 'xr' (did you mean xor?)"),
    (["replay", "RUN", "--labels", "lifetme"], "(did you mean lifetime?)"),
    (["--verison"], "unknown option --verison (did you mean --version?)"),
]


@pytest.mark.parametrize("argv, suggestion", TYPOS, ids=[" ".join(a[:3]) for a, _ in TYPOS])
def test_a_misspelling_is_answered_with_the_closest_spelling(argv, suggestion, conevo,
                                                             tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    code, stdout, err = conevo(*(str(out) if a == "OUT" else a for a in argv))
    assert code == 2 and stdout == "", err
    assert err.count("\n") == 1 and err.startswith("conevo") and suggestion in err, err
    assert not any(tmp_path.iterdir()), "nothing is written"


def test_there_are_at_least_ten_cases():
    assert len(TYPOS) >= 10


@pytest.mark.parametrize("argv", [
    ["reproduce", "--prof", "smoke", "--out", "OUT"],
    ["study", "--work", "2", "--out", "OUT"],
    ["simulate", "--env", "1", "--contr", "scripted"],
])
def test_no_option_is_abbreviated(argv, conevo, tmp_path):
    code, _, err = conevo(*(str(tmp_path / "out") if a == "OUT" else a for a in argv))
    assert code == 2 and "unknown option" in err and not any(tmp_path.iterdir()), err


def test_every_command_says_what_it_does_and_shows_an_example():
    for words, parser in subcommands(build_parser()):
        help_text = parser.format_help()
        assert parser.description and len(parser.description) > 40, words
        assert "examples:\n  conevo " in help_text, words


def test_the_top_level_help_is_for_users_and_hides_the_former_names():
    text = build_parser().format_help()
    flat = " ".join(text.split())
    assert "Behavioral Heterogeneity, Cooperation, and Collective Construction" in flat
    assert "conevo reproduce --profile first" in text and "``" not in text
    listed = {line.split()[0] for line in text.splitlines() if line.startswith("    ")}
    assert {"envs", "simulate", "reproduce", "ladder", "options", "speed"} <= listed
    assert not {"bench", "timing"} & listed


@pytest.mark.parametrize("words", [("simulate",), ("speed", "engine"), ("evolve",),
                                   ("study",), ("reproduce",)])
def test_the_readings_are_listed_where_a_model_is_taken(words):
    text = " ".join(dict(subcommands(build_parser()))[words].format_help().split())
    assert all(name in text for name in (*MODELS, PREFERRED)), text


def test_options_lists_every_set_key_with_its_value(conevo):
    code, out, _ = conevo("options", "--profile", "first")
    assert code == 0
    assert "  run.generations=30\n" in out and "  task.iterations=2000\n" in out
    assert "  task.walls=torus   (clamp, torus)\n" in out   # under the preferred reading
    assert "  neat.pop_size=40\n" in out and "  cone2.subpop_size=10\n" in out
    assert "neat.slope" not in out                          # refused in a profile
    code, out, _ = conevo("options", "--profile", "smoke", "--json")
    values = json.loads(out)
    assert values["task"]["walls"] == "clamp" and values["task"]["model"] == "literal"
    assert set(values) == {"run", "task", "cone2", "neat"}


def test_evolve_prints_text_and_json_on_request(conevo, tmp_path):
    argv = ["evolve", "--method", "neat", "--env", "1", "--profile", "smoke", "--quiet"]
    code, out, _ = conevo(*argv, "--out", tmp_path / "a")
    assert code == 0 and out.startswith("NEAT, environment 1, seed 0: team fitness ")
    assert f"run folder: {tmp_path / 'a'}" in out
    code, out, _ = conevo(*argv, "--out", tmp_path / "b", "--json")
    summary = json.loads(out)
    assert code == 0 and summary["method"] == "neat" and summary["evaluations"] == 32
