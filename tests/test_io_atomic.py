"""Outputs land whole or not at all; existing outputs are never replaced without force."""

from __future__ import annotations

import numpy as np
import pygltflib
import pytest
import rasterio.shutil

from anisoterrain.io import envi, geotiff, mesh, netcdf_zarr, npy, raster16, read_dem, write_dem

HEIGHTS = np.add.outer(np.arange(20.0), 0.5 * np.arange(30.0)).astype(np.float32)
OUTPUTS = {  # the files each format writes for the name "dem<ext>"
    ".tif": ["dem.tif"],
    ".npy": ["dem.npy", "dem.npy.json"],
    ".png": ["dem.png", "dem.png.json"],
    ".r16": ["dem.r16", "dem.r16.json"],
    ".hdr": ["dem.dat", "dem.hdr"],
    ".obj": ["dem.obj"],
    ".glb": ["dem.glb"],
    ".nc": ["dem.nc"],
    ".zarr": ["dem.zarr"],
}


def _listing(folder):
    return sorted(p.name for p in folder.iterdir())


def _fail_after(monkeypatch, owner, name, calls=1):
    """Replace ``owner.name`` by a version that runs the original, then raises on call ``calls``."""
    original = getattr(owner, name)
    count = {"n": 0}

    def wrapper(*args, **kwargs):
        result = original(*args, **kwargs)
        count["n"] += 1
        if count["n"] >= calls:
            raise RuntimeError(f"simulated failure in {name}")
        return result

    monkeypatch.setattr(owner, name, wrapper)


# each failure happens after part of the output is already on disk
FAILURES = {
    ".tif": lambda mp: _fail_after(mp, geotiff.GeoTiffWriter, "_write"),
    ".npy": lambda mp: _fail_after(mp, npy, "write_sidecar"),
    ".png": lambda mp: _fail_after(mp, raster16, "write_sidecar"),
    ".r16": lambda mp: _fail_after(mp, raster16, "write_sidecar"),
    ".hdr": lambda mp: _fail_after(mp, envi, "envi_header"),
    ".obj": lambda mp: _fail_after(mp, mesh, "_write_rows", calls=2),  # after the vertices, with the faces
    ".glb": lambda mp: _fail_after(mp, pygltflib.GLTF2, "save_binary"),
    ".nc": lambda mp: _fail_after(mp, netcdf_zarr, "write_bytes"),  # the built file is on disk
    ".zarr": lambda mp: _fail_after(mp, netcdf_zarr.ZarrWriter, "_write"),
}


@pytest.mark.parametrize("ext", sorted(OUTPUTS))
def test_failure_mid_write_leaves_nothing(tmp_path, monkeypatch, ext):
    FAILURES[ext](monkeypatch)
    with pytest.raises(RuntimeError, match="simulated failure"):
        write_dem(tmp_path / f"dem{ext}", HEIGHTS, pixel_size=1.0)
    assert _listing(tmp_path) == []


@pytest.mark.parametrize("ext", sorted(OUTPUTS))
def test_failure_with_force_keeps_the_old_outputs(tmp_path, monkeypatch, ext):
    write_dem(tmp_path / f"dem{ext}", HEIGHTS, pixel_size=1.0)
    before = {name: _snapshot(tmp_path / name) for name in OUTPUTS[ext]}
    FAILURES[ext](monkeypatch)
    with pytest.raises(RuntimeError, match="simulated failure"):
        write_dem(tmp_path / f"dem{ext}", HEIGHTS * 2, pixel_size=1.0, force=True)
    assert _listing(tmp_path) == OUTPUTS[ext]
    assert {name: _snapshot(tmp_path / name) for name in OUTPUTS[ext]} == before


def _snapshot(path):
    if path.is_dir():
        return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}
    return path.read_bytes()


def test_cog_conversion_failure_leaves_nothing(tmp_path, monkeypatch):
    _fail_after(monkeypatch, rasterio.shutil, "copy")
    with pytest.raises(RuntimeError, match="simulated failure"):
        write_dem(tmp_path / "dem.tif", HEIGHTS, pixel_size=1.0, cog=True)
    assert _listing(tmp_path) == []  # neither the COG nor its staging file


def test_interrupt_leaves_nothing(tmp_path, monkeypatch):
    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(raster16, "write_sidecar", interrupt)
    with pytest.raises(KeyboardInterrupt):
        write_dem(tmp_path / "dem.png", HEIGHTS, pixel_size=1.0)
    assert _listing(tmp_path) == []


def test_second_rename_failing_restores_both_old_files(tmp_path, monkeypatch):
    """Both files of a pair land or neither: a failure between the two renames rolls back."""
    from anisoterrain.io import _atomic

    write_dem(tmp_path / "dem.png", HEIGHTS, pixel_size=1.0)
    before = {name: (tmp_path / name).read_bytes() for name in OUTPUTS[".png"]}
    real_replace, calls = _atomic.os.replace, []

    def replace(src, dst):
        calls.append((src, dst))
        if len(calls) == 4:  # 2 moves aside, the PNG renamed into place, then its sidecar
            raise OSError("simulated rename failure")
        return real_replace(src, dst)

    monkeypatch.setattr(_atomic.os, "replace", replace)
    with pytest.raises(OSError, match="simulated rename failure"):
        write_dem(tmp_path / "dem.png", HEIGHTS[::-1], pixel_size=1.0, force=True)
    assert _listing(tmp_path) == OUTPUTS[".png"]
    assert {name: (tmp_path / name).read_bytes() for name in OUTPUTS[".png"]} == before


@pytest.mark.parametrize("ext", sorted(OUTPUTS))
def test_existing_output_is_refused_then_replaced_with_force(tmp_path, ext):
    path = tmp_path / f"dem{ext}"
    write_dem(path, HEIGHTS, pixel_size=1.0)
    first = {name: _snapshot(tmp_path / name) for name in OUTPUTS[ext]}
    with pytest.raises(FileExistsError, match=r"dem\.\w+ exists; pass force=True"):
        write_dem(path, HEIGHTS + 1, pixel_size=1.0)
    assert {name: _snapshot(tmp_path / name) for name in OUTPUTS[ext]} == first
    write_dem(path, HEIGHTS + 1, pixel_size=1.0, force=True)
    assert _listing(tmp_path) == OUTPUTS[ext]
    assert {name: _snapshot(tmp_path / name) for name in OUTPUTS[ext]} != first
    if ext not in (".obj", ".glb"):
        np.testing.assert_allclose(read_dem(path).values, HEIGHTS + 1, atol=(34.5 / 65535) / 2 * (1 + 1e-9))


@pytest.mark.parametrize(("ext", "present"), [(".hdr", "dem.dat"), (".dat", "dem.hdr"), (".png", "dem.png.json")])
def test_either_file_of_a_pair_blocks_the_write(tmp_path, ext, present):
    (tmp_path / present).write_text("someone else's")
    with pytest.raises(FileExistsError, match=present.replace(".", r"\.")):
        write_dem(tmp_path / f"dem{ext}", HEIGHTS, pixel_size=1.0)
    assert _listing(tmp_path) == [present]


def test_missing_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_dem(tmp_path / "no" / "dem.tif", HEIGHTS, pixel_size=1.0)


def test_what_c_code_prints_during_a_write_joins_a_failure_and_is_replayed_after_a_success(tmp_path, capfd):
    # Descriptor 2 is held for the block (libtiff prints there, past rasterio's logging): a
    # failure quotes the distinct lines once each, with their count; a success prints them as they came.
    import errno
    import os

    from anisoterrain.io import atomic_outputs

    with atomic_outputs([tmp_path / "ok.txt"]) as (tmp,):
        os.write(2, b"_tiffWriteProc: a warning.\n")
        tmp.write_text("fine")
    assert capfd.readouterr().err == "_tiffWriteProc: a warning.\n"
    with pytest.raises(OSError) as failed, atomic_outputs([tmp_path / "bad.txt"]) as (tmp,):
        for _ in range(3):
            os.write(2, b"_tiffWriteProc: No space left on device.\n")
        os.write(2, b"_tiffSeekProc: No space left on device.\n")
        raise OSError(errno.ENOSPC, "No space left on device")
    assert capfd.readouterr().err == ""
    message = str(failed.value)
    assert message.startswith(f"cannot write {tmp_path / 'bad.txt'}: No space left on device; the libraries said: ")
    assert message.endswith("_tiffWriteProc: No space left on device (3 times); _tiffSeekProc: No space left on device")
    assert not (tmp_path / "bad.txt").exists() and sorted(p.name for p in tmp_path.iterdir()) == ["ok.txt"]
