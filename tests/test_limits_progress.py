"""Progress bars draw only on a terminal (or when asked), through the one helper; and an error
tells a command-line user about --force, not a Python keyword."""

from __future__ import annotations

import io
import subprocess
import sys

import pytest

from anisoterrain._shared.progress import progress_bar


class _Stream(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self._tty = tty

    def isatty(self):
        return self._tty


@pytest.mark.parametrize(("tty", "show", "drawn"), [(True, True, True), (False, True, False), (False, "always", True)])
def test_a_bar_draws_on_a_terminal_or_when_asked(monkeypatch, tty, show, drawn):
    stream = _Stream(tty)
    monkeypatch.setattr(sys, "stderr", stream)
    with progress_bar(4, desc="demo", unit="step", show=show) as bar:
        bar.update(4)
    assert bool(stream.getvalue()) is drawn


def test_quiet_never_draws(monkeypatch):
    stream = _Stream(True)
    monkeypatch.setattr(sys, "stderr", stream)
    with progress_bar(4, desc="demo", unit="step", show=False) as bar:
        bar.update(4)
    assert stream.getvalue() == ""


@pytest.mark.slow
def test_a_chunked_run_into_a_pipe_prints_no_bar(tmp_path):
    # Before, the chunk bar of a chunked generation drew its carriage returns into logs.
    args = ["generate", "fbs", "--hurst", "0.5", "--size", "600", "--chunk", "256", "-o", str(tmp_path / "c.tif")]
    done = subprocess.run(
        [sys.executable, "-c", "from anisoterrain.cli import main; main()", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "\r" not in done.stderr and "chunks" not in done.stderr


def test_an_existing_output_tells_cli_users_about_force(tmp_path, capsys):
    from anisoterrain.cli import main

    out = tmp_path / "d.tif"
    out.write_bytes(b"old")
    with pytest.raises(SystemExit) as done:
        main(["generate", "fbs", "--hurst", "0.5", "--size", "17", "-q", "-o", str(out)])
    err = capsys.readouterr().err
    assert done.value.code == 2 and "--force" in err and "force=True" not in err
    assert out.read_bytes() == b"old"
