"""A bug is not a user's mistake: an exception that no validation raised exits 1 with a line
that says it is a bug and where its traceback was written; only an ``InputError`` (and an
operating-system error) is exit 2 and one line."""

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

import conevo.cli
from conevo.cli import main
from conevo.validation import InputError
from tests.cli.test_commands import subcommands

ROOT = Path(__file__).resolve().parents[2]


def runnable_argv(words, parser):
    """``words`` and a value for each required option of ``parser`` (its first choice, or 1),
    so that the command line parses."""
    argv = list(words)
    for action in parser._actions:
        if action.required:
            value = str(next(iter(action.choices))) if action.choices else "1"
            argv += [action.option_strings[0], value] if action.option_strings else [value]
    return argv


def every_command():
    return [(words, runnable_argv(words, p)) for words, p in subcommands(conevo.cli.build_parser())
            if words]


def traceback_file(err):
    """The file the bug line names."""
    return Path(err.split("written to ", 1)[1].split(" (", 1)[0].strip())


@pytest.fixture
def injected(monkeypatch, tmp_path):
    """Every command's handler raises ``exc`` (set it on the returned namespace)."""
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.delenv(conevo.cli.DEBUG_VARIABLE, raising=False)
    monkeypatch.setattr("tempfile.tempdir", None)
    real = conevo.cli.build_parser
    box = argparse.Namespace(exc=IndexError("index 7 is out of bounds for axis 0 with size 3"))

    def raise_it(args):
        raise box.exc

    def patched():
        parser = real()
        for _, p in subcommands(parser):
            p.set_defaults(func=raise_it)
        return parser

    monkeypatch.setattr(conevo.cli, "build_parser", patched)
    return box


@pytest.mark.parametrize("words, argv", every_command(), ids=lambda v: " ".join(v))
def test_an_unexpected_exception_in_any_command_is_a_bug(injected, capsys, words, argv):
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"conevo {words[0]}: bug: IndexError: index 7 is out of bounds")
    assert "not in your input" in err
    trace = traceback_file(err).read_text()
    assert trace.startswith("Traceback") and "raise_it" in trace


def test_a_plain_value_error_is_a_bug_an_input_error_is_not(injected, capsys):
    injected.exc = ValueError("operands could not be broadcast together with shapes (3,) (4,)")
    assert main(["envs"]) == 1
    assert ": bug: ValueError: operands could not be broadcast" in capsys.readouterr().err
    injected.exc = InputError("--env must be 1-10, got 11")
    assert main(["envs"]) == 2
    assert capsys.readouterr().err == "conevo envs: error: --env must be 1-10, got 11\n"


def test_debug_prints_the_traceback_before_or_after_the_command(injected, capsys, monkeypatch):
    for argv in (["--debug", "envs"], ["envs", "--debug"]):
        assert main(argv) == 1
        err = capsys.readouterr().err
        assert err.startswith("Traceback") and "conevo envs: bug: IndexError" in err
    monkeypatch.setenv(conevo.cli.DEBUG_VARIABLE, "1")
    assert main(["envs"]) == 1
    assert capsys.readouterr().err.startswith("Traceback")


def test_a_bug_deep_in_the_library_reaches_the_user_as_one(monkeypatch, tmp_path):
    """An exception raised where the work is done (not in the handler) is a bug too, in the
    process a user's shell runs."""
    script = ("import sys, conevo.task.engine as e\n"
              "def broken(*a, **k): raise ValueError('shape mismatch in the engine')\n"
              "e.simulate = broken\n"
              "from conevo.cli import main\n"
              "sys.exit(main(['simulate', '--env', '1', '--controller', 'random']))\n")
    proc = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True,
                          text=True, env={**_environment(), "TMPDIR": str(tmp_path)},
                          timeout=300)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.startswith("conevo simulate: bug: ValueError: shape mismatch"), proc.stderr
    assert "shape mismatch" in traceback_file(proc.stderr).read_text()


def _environment():
    import os

    env = {k: v for k, v in os.environ.items() if k != conevo.cli.DEBUG_VARIABLE}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return env
