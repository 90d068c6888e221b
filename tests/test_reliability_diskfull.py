"""A full disk, for every output format: a non-zero exit with one line naming the path and the
cause, the old file byte for byte as it was, and no temporary left.

The disk is real: a 4 MiB tmpfs mounted for the test (root, as in CI), filled up but for a few
kilobytes, so that GDAL, HDF5, Zarr and NumPy meet ``ENOSPC`` as they would on a full volume. Where
mounting is not permitted the test is skipped with the reason; ``tests/test_reliability_writes.py``
holds the same guarantee through a write hook that needs no mount.
"""

from __future__ import annotations

import os
import subprocess

import pytest

pytestmark = pytest.mark.slow

#: Free bytes left on the small disk before the write: room for a small file's metadata, not for the output.
LEFT = 48 * 1024


@pytest.fixture(scope="module")
def small_disk(tmp_path_factory):
    """A 4 MiB tmpfs, unmounted after the module."""
    folder = tmp_path_factory.mktemp("small_disk")
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(folder)], capture_output=True, text=True
    )
    if done.returncode != 0:
        reason = (done.stderr or done.stdout).strip() or f"mount exited {done.returncode}"
        print(f"cannot mount a tmpfs here: {reason}")
        pytest.skip(f"mounting a tmpfs is not permitted here ({reason}); the write hook tests cover it")
    yield folder
    subprocess.run(["umount", "-l", str(folder)], check=False)


@pytest.fixture
def disk(small_disk):
    """The small disk, emptied before each test."""
    for entry in list(small_disk.iterdir()):
        subprocess.run(["rm", "-rf", str(entry)], check=True)
    return small_disk


def _fill(folder, leave=LEFT):
    """Fill ``folder``'s file system with one file until ``leave`` bytes are free."""
    free = os.statvfs(folder).f_bavail * os.statvfs(folder).f_frsize
    with open(folder / "filler", "wb") as out:
        out.write(b"\0" * max(0, free - leave))


def _snapshot(folder):
    """{relative path: bytes} of every file under ``folder`` but the filler (hidden ones included)."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != "filler"
    }


def _check_refused(done, target, before, folder):
    """A full disk ended the command: status 2, one line naming the path and the cause, nothing changed."""
    assert done.exit_code == 2, done.output
    last = done.stderr.strip().splitlines()[-1]
    named = str(target.with_suffix("")) if target.suffix in (".hdr", ".dat") else str(target)  # an ENVI pair: either
    assert last.startswith("anisoterrain: error: cannot write ") and named in last, done.stderr
    assert any(word in last for word in ("No space left", "full", "does not read back")), last
    assert _snapshot(folder) == before  # the old output byte for byte, and no temporary file


#: (extension, extra options) of each DEM format `generate` writes.
DEM_FORMATS = [
    (".tif", []),
    (".tif", ["--cog"]),
    (".nc", []),
    (".zarr", []),
    (".npy", []),
    (".png", []),
    (".r16", []),
    (".hdr", []),
    (".obj", []),
    (".glb", []),
]


@pytest.mark.parametrize(("ext", "extra"), DEM_FORMATS, ids=[e + "".join(x) for e, x in DEM_FORMATS])
def test_generate_on_a_full_disk_keeps_the_old_file(disk, run, ext, extra):
    target = disk / f"old{ext}"
    small = ["generate", "fbs", "--hurst", "0.5", "--seed", "1", "-q", "-o", target]
    assert run([*small, "--size", "33", *extra]).exit_code == 0
    before = _snapshot(disk)
    _fill(disk)
    done = run([*small, "--size", "513", "--force", *extra])
    _check_refused(done, target, before, disk)


@pytest.mark.parametrize("ext", [".tif", ".nc", ".png"])
def test_sar_on_a_full_disk_keeps_the_old_image(disk, run, tmp_path, ext):
    dem = tmp_path / "dem.tif"
    assert run(["generate", "fbs", "--hurst", "0.5", "--size", "257", "--seed", "2", "-q", "-o", dem]).exit_code == 0
    target = disk / f"sar{ext}"
    assert run(["sar", dem, "-o", target, "-q"]).exit_code == 0
    before = _snapshot(disk)
    _fill(disk, leave=4096)
    _check_refused(run(["sar", dem, "-o", target, "-q", "--force"]), target, before, disk)


def test_view_analyze_and_tiles_on_a_full_disk(disk, run, tmp_path):
    dem = tmp_path / "dem.tif"
    assert run(["generate", "fbs", "--hurst", "0.5", "--size", "129", "--seed", "3", "-q", "-o", dem]).exit_code == 0
    tiles = ["tiles", "fbs", "--hurst", "0.5", "--tile", "65", "-q", "-o", disk / "tiles"]
    assert run([*tiles, "--grid", "1x1"]).exit_code == 0
    (disk / "view.html").write_text("old page")
    (disk / "h.json").write_text("{}")
    before = _snapshot(disk)
    _fill(disk, leave=4096)
    _check_refused(run(["view", dem, "-o", disk / "view.html", "--force"]), disk / "view.html", before, disk)
    _check_refused(run([*tiles, "--grid", "3x3", "--force"]), disk / "tiles", before, disk)
    done = run(["analyze", dem, "--json", disk / "h.json", "--plot", disk / "p.png", "--force"])
    _check_refused(done, disk, before, disk)  # (the JSON or the plot, whichever meets the full disk first)


@pytest.mark.parametrize("ext", [".tif", ".nc"])
def test_convert_and_refine_on_a_full_disk_keep_the_old_file(disk, run, tmp_path, ext):
    dem = tmp_path / "dem.tif"
    assert run(["generate", "fbs", "--hurst", "0.5", "--size", "257", "--seed", "5", "-q", "-o", dem]).exit_code == 0
    converted, refined = disk / f"c{ext}", disk / f"r{ext}"
    assert run(["convert", dem, converted]).exit_code == 0
    assert run(["refine", dem, "-o", refined, "--factor", "2", "-q"]).exit_code == 0
    before = _snapshot(disk)
    _fill(disk, leave=4096)
    _check_refused(run(["convert", dem, converted, "--force"]), converted, before, disk)
    _check_refused(run(["refine", dem, "-o", refined, "--factor", "2", "-q", "--force"]), refined, before, disk)


@pytest.mark.parametrize("extra", [[], ["--cog"]], ids=["tif", "cog"])
def test_a_full_disk_prints_one_line_on_the_real_stderr(disk, extra):
    # GDAL's TIFF layer prints "_tiffWriteProc: No space left on device." on descriptor 2 (past
    # rasterio's logging) once per failed block; a subprocess sees the real descriptor, and its
    # stderr is our one line, with those messages in it as the cause.
    import sys

    command = [sys.executable, "-c", "from anisoterrain.cli import main; main()", "generate", "fbs", "--hurst"]
    command += ["0.5", "--seed", "1", "-q", "-o", str(disk / "old.tif"), *extra]
    assert subprocess.run([*command, "--size", "33"], capture_output=True).returncode == 0
    before = _snapshot(disk)
    _fill(disk)
    done = subprocess.run([*command, "--size", "513", "--force"], capture_output=True, text=True)
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("anisoterrain: error: cannot write "), done.stderr
    assert str(disk / "old.tif") in done.stderr and "No space left on device" in done.stderr, done.stderr
    assert _snapshot(disk) == before
