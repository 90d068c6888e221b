"""SIGTERM, SIGINT and SIGHUP in the middle of a write: the command exits with 128 + the signal,
removes its temporaries, and leaves the old output byte for byte.

Two ways to stop a write mid-way: the process signals itself at the worst moment (its temporary
complete, not yet renamed: a hook on the read-back check of ``io._atomic``), for each format and
signal; and a real kill from outside while a big GeoTIFF streams.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.slow

#: Runs the CLI in a child; ``verify_output`` (called on each complete temporary before the
#: renames) first sends the process the signal named by argv[1].
CHILD = """
import os, signal, sys, time
import anisoterrain.io._atomic as atomic
real = atomic.verify_output
def stop_here(path, shown=None):
    os.kill(os.getpid(), getattr(signal, sys.argv[1]))
    time.sleep(5)  # the handler runs at once; a write that went on would be seen below
    real(path, shown)
atomic.verify_output = stop_here
from anisoterrain.cli import main
main(sys.argv[2:])
"""


def _hidden(folder):
    """The temporaries of io._atomic under ``folder``: ``.NAME.tmp-*``, ``.NAME.stage-*``, ``.NAME.old-*``."""
    return sorted(p.name for p in folder.rglob(".*") if any(tag in p.name for tag in (".tmp-", ".stage-", ".old-")))


def _snapshot(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _child(args, name, disposition=signal.SIG_DFL):
    """The CLI in a child that signals itself with ``name``, the signal's disposition set to
    ``disposition`` before the child starts: by default as from a terminal (a parent under
    ``nohup`` would pass SIGHUP ignored, and an ignored signal stays ignored)."""
    number = getattr(signal, name)
    return subprocess.run(
        [sys.executable, "-c", CHILD, name, *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=lambda: signal.signal(number, disposition),
    )


CASES = [
    (".tif", "SIGTERM"),
    (".tif", "SIGINT"),
    (".tif", "SIGHUP"),
    (".nc", "SIGTERM"),
    (".zarr", "SIGTERM"),
    (".npy", "SIGINT"),
    (".png", "SIGHUP"),
    (".r16", "SIGTERM"),
    (".hdr", "SIGTERM"),
    (".obj", "SIGINT"),
    (".glb", "SIGTERM"),
]


@pytest.mark.parametrize(("ext", "name"), CASES)
def test_a_signal_mid_write_removes_the_temporaries_and_keeps_the_old_file(tmp_path, run, ext, name):
    target = tmp_path / f"old{ext}"
    command = ["generate", "fbs", "--hurst", "0.5", "--seed", "1", "-q", "-o", target]
    assert run([*command, "--size", "17"]).exit_code == 0
    before = _snapshot(tmp_path)
    done = _child([*command, "--size", "129", "--force"], name)
    number = getattr(signal, name)
    assert done.returncode == 128 + number, done.stderr
    assert done.stderr.strip().splitlines()[-1] == (
        f"anisoterrain: error: stopped by {name}; temporary files removed"
    ), done.stderr
    assert _hidden(tmp_path) == [] and _snapshot(tmp_path) == before


def test_a_signal_the_parent_ignores_stays_ignored(tmp_path):
    """Under ``nohup`` (SIGHUP ignored) a command is not stopped by SIGHUP: it finishes its write."""
    target = tmp_path / "out.tif"
    command = ["generate", "fbs", "--hurst", "0.5", "--seed", "1", "-q", "--size", "33", "-o", target]
    done = _child(command, "SIGHUP", signal.SIG_IGN)
    assert done.returncode == 0, done.stderr
    assert target.is_file() and _hidden(tmp_path) == []


def test_a_signal_mid_tiles_removes_the_stage_folder(tmp_path, run):
    out = tmp_path / "tiles"
    command = ["tiles", "fbs", "--hurst", "0.5", "--tile", "33", "-q", "-o", out]
    assert run([*command, "--grid", "1x1"]).exit_code == 0
    before = _snapshot(tmp_path)
    done = _child([*command, "--grid", "2x2", "--force"], "SIGTERM")
    assert done.returncode == 128 + signal.SIGTERM, done.stderr
    assert _hidden(tmp_path) == [] and _snapshot(tmp_path) == before


def test_a_kill_from_outside_while_a_big_geotiff_streams(tmp_path, run):
    target = tmp_path / "old.tif"
    command = ["anisoterrain", "generate", "fbs", "--hurst", "0.5", "-q", "-o", str(target)]
    assert run([*command[1:], "--size", "17"]).exit_code == 0
    before = _snapshot(tmp_path)
    exe = os.path.join(os.path.dirname(sys.executable), "anisoterrain")
    child = subprocess.Popen([exe, *command[1:], "--size", "4097", "--force"], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not _hidden(tmp_path) and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert _hidden(tmp_path), "the write never started"
    child.send_signal(signal.SIGTERM)
    _, err = child.communicate(timeout=120)
    assert child.returncode == 128 + signal.SIGTERM, err
    assert _hidden(tmp_path) == [] and _snapshot(tmp_path) == before
