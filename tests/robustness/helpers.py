"""What the battery's tests share: the smoke run and study they use, running conevo as a user
does, and comparing two runs bit for bit."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from conevo.experiments.run import CLOCK_COLUMNS
from conevo.storage import is_temporary, load_npz, read_csv

ROOT = Path(__file__).resolve().parents[2]
#: A smoke run (4 generations, a checkpoint every 2), less its method, seed and folder.
RUN = ["--env", "1", "--profile", "smoke", "--quiet"]
#: A serial smoke study: one CONE-2 and one NEAT run of environment 1, less its folder.
STUDY = ["--envs", "1", "--runs", "1", "--profile", "smoke", "--seed", "4", "--quiet"]


def evolve_args(method, seed, out):
    return ["evolve", "--method", method, "--seed", str(seed), *RUN, "--out", str(out)]


def conevo_process(*argv, **kwargs):
    """``conevo argv`` in a process of its own (what a user's shell runs)."""
    kwargs.setdefault("timeout", 300)
    return subprocess.run([sys.executable, "-m", "conevo", *map(str, argv)], cwd=ROOT,
                          capture_output=True, text=True, **kwargs)


def one_line(err, culprit):
    """Whether ``err`` is one error line naming ``culprit`` (no traceback)."""
    return err.count("\n") == 1 and culprit in err and "Traceback" not in err


def write(path, data):
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


def died_after_generation_4(folder):
    """Make a finished smoke run what a kill after generation 4, before its checkpoint,
    leaves."""
    for name in ("final.json", "fittest_team.npz", "checkpoints/gen_000004.npz"):
        (folder / name).unlink()


def unfinished_with(name, data):
    """Damage: a smoke run that died after generation 4, with ``name`` holding ``data``
    (bytes, text, or a function of the folder giving them)."""
    def damage(folder):
        died_after_generation_4(folder)
        return write(folder / name, data(folder) if callable(data) else data)

    return damage


def without_clock(rows):
    return [{k: v for k, v in row.items() if k not in CLOCK_COLUMNS} for row in rows]


def final(folder):
    data = json.loads((folder / "final.json").read_text())
    data.pop("wall_s")
    data.pop("__sha256__")  # the seal covers the clock
    return data


def team_arrays(folder):
    return load_npz(folder / "fittest_team.npz")


def assert_same_run(folder, reference):
    """``folder`` holds the run of ``reference``, bit for bit (the clock aside), and no
    temporary."""
    assert without_clock(read_csv(folder / "metrics.csv", ())) == \
        without_clock(read_csv(reference / "metrics.csv", ()))
    assert final(folder) == final(reference)
    team, ref = team_arrays(folder), team_arrays(reference)
    assert team.keys() == ref.keys() and all(np.array_equal(team[k], ref[k]) for k in team)
    assert not [p for p in folder.rglob("*") if is_temporary(p)]
