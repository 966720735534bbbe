"""The README keeps its promises: it is short, starts with the two commands (the second is what
CI runs), its Python example runs, its commands table lists every command, and every path it
links exists."""

import argparse
import contextlib
import io
import re
from pathlib import Path

from conevo.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
#: The line .ci/run greps and runs.
CI_LINE = re.compile(r"^python3? -m pip install .* pytest.*$", re.M)


def test_the_readme_is_short():
    assert len(README) <= 6000, len(README)


def test_it_starts_with_the_two_commands():
    first = re.search(r"```(\w*)\n(.*?)```", README, re.S)
    assert first.group(1) == "bash" and README[:first.start()].count("\n") <= 2
    lines = first.group(2).strip().splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("python3 -m pip install -e . && conevo reproduce --profile first")
    assert CI_LINE.match(lines[1]) and CI_LINE.findall(README) == [lines[1]]


def test_the_python_example_runs(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README, re.S)
    assert len(blocks) == 1 and len(blocks[0].splitlines()) <= 15
    monkeypatch.chdir(tmp_path)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(blocks[0], "README.md", "exec"), {})
    lines = printed.getvalue().splitlines()
    assert re.fullmatch(r"team fitness \d\.\d{3}, on 3 new lifetimes \d\.\d{3}", lines[0])
    assert lines[1] == "22 inputs per robot, 78 in the state"
    assert (tmp_path / "runs" / "neat-env1" / "final.json").exists()


def test_the_commands_table_lists_every_command():
    commands = next(a for a in build_parser()._actions
                    if isinstance(a, argparse._SubParsersAction))
    listed = {a.dest for a in commands._choices_actions}   # bench and timing are unlisted
    table = {m[1] for m in re.finditer(r"^\| `conevo (\w+)", README, re.M)}
    assert table == listed, (listed - table, table - listed)


def test_every_linked_path_exists():
    for target in re.findall(r"\]\(([^)#]+)\)|src=\"([^\"]+)\"", README):
        path = next(t for t in target if t)
        assert (ROOT / path).exists(), path
    assert (ROOT / "docs" / "results" / "README.md").exists()
