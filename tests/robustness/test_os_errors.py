"""Class 4: operating-system errors for ``--out`` end with one line naming the path.

A case of ``OUT_CASES`` is ``(out, culprit)``: every command that writes a folder must exit 2
with one line naming ``culprit``. Errors that need a particular machine (a read-only file
system, a full disk) are made with test doubles of the system calls that would fail.
"""

import errno
import os

import pytest

from tests.robustness.helpers import STUDY, assert_same_run, evolve_args, one_line


def file_in(tmp_path):
    (tmp_path / "file").write_text("keep me")
    return tmp_path / "file"


OUT_CASES = [
    (lambda tmp: "", "--out is empty"),
    (lambda tmp: " ", "--out is empty"),
    (file_in, "is a file, not a folder"),
    (lambda tmp: file_in(tmp) / "run", "a part of the path is a file"),
    (lambda tmp: "/dev/null", "/dev/null is a file, not a folder"),
    (lambda tmp: "/proc/1/conevo-run", "/proc/1/conevo-run: cannot create it"),
    (lambda tmp: "/sys/conevo-run", "/sys/conevo-run: cannot create it"),
]
COMMANDS = {
    "evolve": lambda out: evolve_args("neat", 3, out),
    "study": lambda out: ["study", *STUDY, "--out", out],
    "sweep": lambda out: ["sweep", "--readings", "literal", *STUDY, "--out", out],
    "reproduce": lambda out: ["reproduce", *STUDY, "--out", out],
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("out, culprit", OUT_CASES, ids=[c[1] for c in OUT_CASES])
def test_a_bad_out_is_one_line(out, culprit, command, tmp_path, conevo, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = conevo(*COMMANDS[command](out(tmp_path)))
    assert code == 2 and one_line(err, culprit), err
    assert sorted(p.name for p in tmp_path.iterdir()) in ([], ["file"])
    if (tmp_path / "file").exists():
        assert (tmp_path / "file").read_text() == "keep me"


def failing(call, error, when=lambda *args: True):
    """A double of ``os.<call>`` that raises ``error`` (an errno) whenever ``when(*args)``."""
    real = getattr(os, call)

    def double(*args, **kwargs):
        if when(*args):
            raise OSError(error, os.strerror(error), str(args[0]))
        return real(*args, **kwargs)

    return double


@pytest.mark.parametrize("error", [errno.EROFS, errno.EACCES])
def test_a_folder_that_cannot_be_created_is_one_line(error, tmp_path, conevo, monkeypatch):
    monkeypatch.setattr(os, "mkdir", failing("mkdir", error))
    code, _, err = conevo(*evolve_args("neat", 3, tmp_path / "run"))
    assert code == 2 and one_line(err, f"{tmp_path / 'run'}: cannot create it "
                                       f"({os.strerror(error)})"), err


@pytest.mark.parametrize("error", [errno.EROFS, errno.EACCES])
def test_a_folder_that_cannot_be_written_is_one_line(error, tmp_path, conevo, monkeypatch):
    monkeypatch.setattr(os, "open", failing("open", error, lambda path, *a: ".lock" in str(path)))
    code, _, err = conevo(*evolve_args("neat", 3, tmp_path))
    assert code == 2 and one_line(err, f"{tmp_path}: cannot write into it "
                                       f"({os.strerror(error)})"), err


@pytest.mark.parametrize("writes", [0, 3, 7])
def test_a_full_disk_is_one_line_and_the_run_resumes(writes, tmp_path, conevo, monkeypatch,
                                                     finished):
    """The disk fills after ``writes`` successful file writes (each write fsyncs twice: the
    file, then its folder)."""
    calls = {"n": 0}

    def full_after(fd):
        calls["n"] += 1
        return calls["n"] > 2 * writes

    monkeypatch.setattr(os, "fsync", failing("fsync", errno.ENOSPC, full_after))
    folder = tmp_path / "run"
    code, _, err = conevo(*evolve_args("neat", 3, folder))
    assert code == 2 and one_line(err, f"{folder}/") and "No space left on device" in err, err
    monkeypatch.undo()  # space is freed
    code, _, err = conevo(*evolve_args("neat", 3, folder), "--resume")
    assert code == 0, err
    assert_same_run(folder, finished("neat"))


def test_a_file_system_without_locks_is_one_line(tmp_path, conevo, monkeypatch):
    def no_locks(fd, operation):
        raise OSError(errno.ENOLCK, os.strerror(errno.ENOLCK))

    monkeypatch.setattr("fcntl.flock", no_locks)
    code, _, err = conevo(*evolve_args("neat", 3, tmp_path / "run"))
    assert code == 2 and one_line(err, f"{tmp_path / 'run'}: cannot lock it"), err
