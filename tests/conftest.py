"""Fixtures shared by the test modules."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

#: Test modules that are slow as a whole (minutes of fits, example scripts, reproductions, external
#: references, the browser): ``make check`` leaves them, and the tests marked ``slow``, to ``make test``.
SLOW_MODULES = {
    "test_examples.py",
    "test_fit_afbf.py",
    "test_reproduce.py",
    "test_pyafbf_reference.py",
    "test_view_browser.py",
    "test_landforms_routing.py",
    "test_landforms_eroders.py",
    "test_landforms_erosion.py",
    "test_one_reader.py",
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.name in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)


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
