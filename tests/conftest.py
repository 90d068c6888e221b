"""Fixtures shared by the test modules."""

from __future__ import annotations

from dataclasses import dataclass

import pytest


@dataclass(frozen=True)
class CliResult:
    """What one run of the command line gave: its exit status, stdout and stderr."""

    exit_code: int
    stdout: str
    stderr: str

    @property
    def output(self) -> str:
        return self.stdout + self.stderr


@pytest.fixture
def run(capsys):
    """Run the CLI in this process as a user types it (every argument made a string), and return
    its :class:`CliResult`; the CLI always exits, so a return without an exit status fails."""
    from anisoterrain.cli import main

    def invoke(args):
        try:
            main([str(a) for a in args])
        except SystemExit as done:
            out, err = capsys.readouterr()
            return CliResult(done.code, out, err)
        raise AssertionError("the CLI returned without an exit status")

    return invoke
