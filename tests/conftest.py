"""Fixtures shared by every test folder: ``conevo`` runs the command line in-process and
captures what it prints."""

import pytest

from conevo.cli import main


@pytest.fixture
def conevo(capsys):
    """``conevo(*argv)`` -> (exit code, stdout, stderr); argparse errors exit with code 2."""
    def run(*argv):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return run
