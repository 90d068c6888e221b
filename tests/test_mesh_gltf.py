"""The glTF mesh is complete: positions, unit normals, texture coordinates and a material (and a
texture from the hillshade or an image file), checked by loading it with trimesh, by its
accessors' declared bounds, and by the Khronos glTF validator."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain._shared.errors import AnisoterrainError
from anisoterrain.io import write_dem

#: The Khronos validator's npm release the test installs.
GLTF_VALIDATOR = "gltf-validator@2.0.0-dev.3.10"


def _plane(tmp_path, slope=(0.3, -0.2), shape=(9, 13), pixel=2.0):
    """A tilted plane h = a x + b y: its normal is exactly (-a, -b, 1) / |.| everywhere."""
    import xarray as xr

    rows, cols = shape
    y, x = np.arange(rows) * pixel, np.arange(cols) * pixel
    heights = slope[0] * x[None, :] + slope[1] * y[:, None]
    return xr.DataArray(heights, dims=("y", "x"), coords={"y": y, "x": x}, attrs={"pixel_size": pixel})


def _load(path):
    import pygltflib

    return pygltflib.GLTF2().load(str(path))


def _accessor(gltf, index):
    view = gltf.bufferViews[gltf.accessors[index].bufferView]
    width = {"SCALAR": 1, "VEC2": 2, "VEC3": 3}[gltf.accessors[index].type]
    dtype = "<u4" if gltf.accessors[index].componentType == 5125 else "<f4"
    blob = gltf.binary_blob()
    return np.frombuffer(blob[view.byteOffset : view.byteOffset + view.byteLength], dtype=dtype).reshape(-1, width)


def test_normals_of_a_plane_are_its_exact_normal(tmp_path):
    dem = _plane(tmp_path)
    write_dem(tmp_path / "p.glb", dem)
    gltf = _load(tmp_path / "p.glb")
    attributes = gltf.meshes[0].primitives[0].attributes
    normals = _accessor(gltf, attributes.NORMAL)
    # glTF axes: x east, y up, z = -north; the plane's up normal is (-a, 1, b) / sqrt(1 + a^2 + b^2).
    want = np.array([-0.3, 1.0, -0.2]) / np.sqrt(1 + 0.3**2 + 0.2**2)
    np.testing.assert_allclose(normals, np.broadcast_to(want, normals.shape), atol=1e-6)  # float32


def test_every_accessor_declares_its_true_bounds_and_normals_are_unit(tmp_path):
    dem = at.generate(at.FBS(0.5, sigma=5.0), 33, seed=2, pixel_size=10.0)
    write_dem(tmp_path / "t.glb", dem)
    gltf = _load(tmp_path / "t.glb")
    for index, accessor in enumerate(gltf.accessors):
        values = _accessor(gltf, index)
        assert len(values) == accessor.count
        np.testing.assert_array_equal(values.min(axis=0), accessor.min)
        np.testing.assert_array_equal(values.max(axis=0), accessor.max)
    attributes = gltf.meshes[0].primitives[0].attributes
    np.testing.assert_allclose(np.linalg.norm(_accessor(gltf, attributes.NORMAL), axis=1), 1.0, atol=1e-6)
    uv = _accessor(gltf, attributes.TEXCOORD_0)
    assert uv.min() == 0.0 and uv.max() == 1.0
    assert (_accessor(gltf, attributes.NORMAL)[:, 1] > 0).all()  # a height field's normals point up
    material = gltf.materials[gltf.meshes[0].primitives[0].material]
    assert material.pbrMetallicRoughness.metallicFactor == 0.0


def test_texture_coordinates_put_the_north_west_corner_at_the_image_origin(tmp_path):
    dem = _plane(tmp_path)
    write_dem(tmp_path / "p.glb", dem)
    gltf = _load(tmp_path / "p.glb")
    attributes = gltf.meshes[0].primitives[0].attributes
    position, uv = _accessor(gltf, attributes.POSITION), _accessor(gltf, attributes.TEXCOORD_0)
    north_west = np.argmin(position[:, 0] + position[:, 2])  # west: small x; north: small z = -north
    np.testing.assert_array_equal(uv[north_west], [0.0, 0.0])


@pytest.mark.slow
def test_trimesh_loads_the_mesh_with_its_normals_uvs_and_hillshade(tmp_path):
    import trimesh

    dem = at.generate(at.FBS(0.5, sigma=5.0), 33, seed=2, pixel_size=10.0)
    write_dem(tmp_path / "t.glb", dem, texture="hillshade")
    scene = trimesh.load(tmp_path / "t.glb", process=False)
    (mesh,) = scene.geometry.values()
    assert mesh.vertices.shape == (33 * 33, 3) and mesh.faces.shape == (2 * 32 * 32, 3)
    assert mesh.visual.uv.shape == (33 * 33, 2)
    assert mesh.visual.material.baseColorTexture.size == (33, 33)
    # The stored normals equal trimesh's own area-weighted vertex normals away from the edges
    # (both approximate the surface normal; within a few degrees on a smooth-ish terrain).
    gltf = _load(tmp_path / "t.glb")
    stored = _accessor(gltf, gltf.meshes[0].primitives[0].attributes.NORMAL)
    interior = np.ones((33, 33), bool)
    interior[[0, -1], :] = interior[:, [0, -1]] = False
    fresh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).vertex_normals
    cosine = np.sum(stored * fresh, axis=1)[interior.ravel()]
    assert np.median(cosine) > np.cos(np.radians(5))


def test_a_splat_map_image_is_embedded_as_given(tmp_path):
    from PIL import Image

    splat = tmp_path / "splat.png"
    Image.fromarray(np.arange(48, dtype=np.uint8).reshape(4, 4, 3) * 5).save(splat)
    write_dem(tmp_path / "s.glb", _plane(tmp_path), texture=splat)
    gltf = _load(tmp_path / "s.glb")
    view = gltf.bufferViews[gltf.images[0].bufferView]
    blob = gltf.binary_blob()
    assert blob[view.byteOffset : view.byteOffset + view.byteLength] == splat.read_bytes()
    assert gltf.images[0].mimeType == "image/png"
    (tmp_path / "bad.txt").write_text("not an image")
    with pytest.raises(AnisoterrainError, match="texture must be 'hillshade' or a PNG or JPEG file"):
        write_dem(tmp_path / "b.glb", _plane(tmp_path), texture=tmp_path / "bad.txt")
    assert not (tmp_path / "b.glb").exists()


@pytest.fixture(scope="session")
def gltf_validator(tmp_path_factory):
    """The Khronos glTF validator, installed by npm into a temporary folder (skipped without npm)."""
    if shutil.which("npm") is None or shutil.which("node") is None:
        pytest.skip("the Khronos glTF validator needs node and npm")
    folder = tmp_path_factory.mktemp("gltf-validator")
    done = subprocess.run(
        ["npm", "install", "--silent", "--no-audit", "--no-fund", "--prefix", str(folder), GLTF_VALIDATOR],
        capture_output=True,
        text=True,
        timeout=300,
    )
    if done.returncode != 0:
        pytest.skip(f"npm could not install {GLTF_VALIDATOR}: {done.stderr.strip()[:200]}")
    script = folder / "validate.mjs"
    shutil.copy(Path(__file__).with_name("gltf_validate.mjs"), script)
    return script


@pytest.mark.slow
@pytest.mark.parametrize("texture", [None, "hillshade"])
def test_the_khronos_validator_finds_no_error_or_warning(tmp_path, gltf_validator, texture):
    dem = at.generate(at.FBS(0.5, sigma=5.0), 33, seed=2, pixel_size=10.0)
    dem[5, 7] = np.nan  # a hole: vertices and triangles left out
    write_dem(tmp_path / "t.glb", dem, texture=texture)
    out = subprocess.run(["node", str(gltf_validator), str(tmp_path / "t.glb")], capture_output=True, text=True)
    report = json.loads(out.stdout)
    assert report["errors"] == 0 and report["warnings"] == 0, report["messages"]


def test_the_hillshade_texture_is_north_up(tmp_path):
    import io

    from PIL import Image

    # Flat in the south half, a bump in the north half (y large): only the image's top half is
    # shaded unevenly.
    dem = _plane(tmp_path, slope=(0.0, 0.0), shape=(32, 32))
    y = dem["y"].values
    dem.values[:] = np.where(y[:, None] > y.mean(), 5.0 * np.sin(dem["x"].values[None, :] / 3.0), 0.0)
    write_dem(tmp_path / "h.glb", dem, texture="hillshade")
    gltf = _load(tmp_path / "h.glb")
    view = gltf.bufferViews[gltf.images[0].bufferView]
    image = np.asarray(Image.open(io.BytesIO(gltf.binary_blob()[view.byteOffset : view.byteOffset + view.byteLength])))
    assert image.shape == (32, 32)
    assert image[:14].std() > 10 and image[18:].std() == 0
