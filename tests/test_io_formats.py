"""Every format of anisoterrain.io round-trips: heights, coordinates, attributes, NaN.

Float formats must give the heights back bit for bit; 16-bit formats within half a
quantisation step, (max - min) / 65535 / 2; meshes are parsed here (OBJ text, GLB chunks) and
checked against the heights and the grid's vertex and triangle counts.
"""

from __future__ import annotations

import json
import math
import struct

import numpy as np
import pytest
import rasterio
import xarray as xr

import anisoterrain as at
from anisoterrain import AnisoterrainError
from anisoterrain.io import FORMATS, format_for, read_dem, write_dem

READABLE = [".tif", ".tiff", ".npy", ".png", ".r16", ".hdr", ".dat", ".nc", ".zarr"]
FLOAT = [".tif", ".tiff", ".npy", ".hdr", ".dat", ".nc", ".zarr"]
QUANTISED = [".png", ".r16"]


@pytest.fixture(scope="module")
def dem():
    """A CFBS window (coordinates not starting at 0, so offsets are exercised too)."""
    return at.generate(at.CFBS(0.3, 0.6), (64, 80), seed=11, window=(5, 7, 33, 40), relief=250.0)


def _files(folder):
    return sorted(p.name for p in folder.iterdir())


def test_registry_lists_every_promised_extension():
    assert set(FORMATS) == {".tif", ".tiff", ".npy", ".png", ".r16", ".hdr", ".dat", ".obj", ".glb", ".nc", ".zarr"}
    assert format_for("A/B/DEM.TIF") is FORMATS[".tif"]
    reader, writer = FORMATS[".tif"]  # an (reader, writer) pair, with two extra attributes
    assert (reader.__name__, writer.__name__) == ("read_geotiff", "write_geotiff")
    assert FORMATS[".obj"].reader is None and FORMATS[".zarr"].streaming is not None
    assert format_for("big.zarr/") is FORMATS[".zarr"]
    with pytest.raises(ValueError, match=r"unsupported output extension '\.xyz'.*\.glb.*\.zarr"):
        format_for("dem.xyz")
    with pytest.raises(ValueError, match="none"):
        format_for("dem")


@pytest.mark.parametrize("ext", READABLE)
def test_round_trip(tmp_path, dem, ext):
    path = write_dem(tmp_path / f"dem{ext}", dem)
    back = read_dem(path)
    assert back.dims == ("y", "x") and back.shape == dem.shape
    np.testing.assert_allclose(back.x, dem.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(back.y, dem.y, rtol=0, atol=1e-9)
    assert np.all(np.diff(back.y) > 0)
    if ext in FLOAT:
        assert back.dtype == np.float32
        np.testing.assert_array_equal(back.values, dem.values)
    else:
        step = (float(dem.max()) - float(dem.min())) / 65535
        error = np.abs(back.values - dem.values.astype(np.float64))
        assert error.max() <= step / 2 * (1 + 1e-9)
        assert error.max() > step / 10  # it really is quantised, not stored as floats
    for key, value in dem.attrs.items():
        assert back.attrs[key] == value, key
    assert back.attrs["pixel_size"] == 2.0
    # and the result regenerates the same terrain
    np.testing.assert_array_equal(at.regenerate(back.attrs).values, dem.values)


@pytest.mark.parametrize("ext", READABLE)
def test_nan_reads_back_as_nan(tmp_path, dem, ext):
    holed = dem.copy()
    holed[3, 4] = np.nan
    holed[10:12, 20:25] = np.nan
    back = read_dem(write_dem(tmp_path / f"holes{ext}", holed))
    np.testing.assert_array_equal(np.isnan(back.values), np.isnan(holed.values))
    finite = np.isfinite(holed.values)
    if ext in QUANTISED:  # count 0 is reserved for NaN: 65534 steps for the others
        step = float(np.nanmax(holed) - np.nanmin(holed)) / 65534
        assert np.abs(back.values[finite] - holed.values[finite]).max() <= step / 2 * (1 + 1e-9)
    else:
        np.testing.assert_array_equal(back.values[finite], holed.values[finite])


@pytest.mark.parametrize("ext", [".tif", ".npy", ".nc", ".zarr", ".png"])
def test_plain_array_needs_pixel_size_and_keeps_it(tmp_path, ext):
    heights = np.arange(35, dtype=np.float32).reshape(5, 7)
    with pytest.raises(ValueError, match="pixel_size is required"):
        write_dem(tmp_path / f"a{ext}", heights)
    back = read_dem(write_dem(tmp_path / f"a{ext}", heights, pixel_size=0.5, origin=(100.0, -20.0)))
    np.testing.assert_allclose(back.values, heights, atol=34 / 65535 / 2 * (1 + 1e-9))
    np.testing.assert_allclose(back.x, 100.0 + 0.5 * np.arange(7))
    np.testing.assert_allclose(back.y, -20.0 + 0.5 * np.arange(5))
    assert back.attrs["pixel_size"] == 0.5


def test_pixel_size_must_agree_with_coordinates(tmp_path, dem):
    with pytest.raises(ValueError, match=r"pixel_size=3\.0 disagrees with the DataArray's x spacing 2\.0"):
        write_dem(tmp_path / "a.npy", dem, pixel_size=3.0)
    with pytest.raises(ValueError, match=r"pixel_size must be a finite number in \[1e-09, 1e\+09\]"):
        write_dem(tmp_path / "a.npy", dem.values, pixel_size=-1)
    with pytest.raises(ValueError, match=r"dims \('y', 'x'\)"):
        write_dem(tmp_path / "a.npy", dem.T)
    assert _files(tmp_path) == []


def test_dataarray_with_y_decreasing_is_written_the_usual_way(tmp_path, dem):
    north_up = dem.isel(y=slice(None, None, -1))
    back = read_dem(write_dem(tmp_path / "flipped.tif", north_up))
    np.testing.assert_array_equal(back.values, dem.values)
    np.testing.assert_array_equal(back.y, dem.y)


def test_unknown_option_is_named_with_the_accepted_ones(tmp_path, dem):
    with pytest.raises(
        ValueError, match=r"option 'decimate' does not apply to GeoTIFF .*accepts: dtype, cog, overviews"
    ):
        write_dem(tmp_path / "a.tif", dem, decimate=2)
    with pytest.raises(ValueError, match=r"option 'cog' does not apply to Zarr store .*accepts: chunks, zarr_format"):
        write_dem(tmp_path / "a.zarr", dem, cog=True)
    with pytest.raises(ValueError, match=r"option 'crs_x' .*accepts: height_range"):
        write_dem(tmp_path / "a.png", dem, crs_x=1)
    assert _files(tmp_path) == []


@pytest.mark.parametrize("ext", [".obj", ".glb"])
def test_meshes_have_no_reader(tmp_path, dem, ext):
    with pytest.raises(ValueError, match=r"write-only; readable formats: .*\.tif"):
        read_dem(write_dem(tmp_path / f"m{ext}", dem))


def test_read_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such file"):
        read_dem(tmp_path / "nothing.tif")


# ---------------------------------------------------------------- 16-bit PNG and RAW


@pytest.mark.filterwarnings("ignore::rasterio.errors.NotGeoreferencedWarning")
def test_png_is_16_bit_grayscale_north_up_with_its_sidecar(tmp_path, dem):
    path = write_dem(tmp_path / "hm.png", dem)
    raw = path.read_bytes()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n" and raw[12:16] == b"IHDR"
    width, height, depth, colour = struct.unpack(">IIBB", raw[16:26])
    assert (width, height, depth, colour) == (40, 33, 16, 0)  # 16-bit greyscale
    meta = json.loads((tmp_path / "hm.png.json").read_text())
    with rasterio.open(path) as src:
        counts = src.read(1)
    assert counts.dtype == np.uint16 and counts.min() == 0 and counts.max() == 65535
    heights = counts * meta["height_scale"] + meta["height_offset"]
    # row 0 of the image is the northern (largest y) row of the DEM
    np.testing.assert_allclose(heights[::-1], dem.values, atol=meta["height_scale"] / 2 * (1 + 1e-9))
    assert meta["height_scale"] == pytest.approx((float(dem.max()) - float(dem.min())) / 65535, rel=1e-12)
    assert meta["height_offset"] == pytest.approx(float(dem.min()), abs=1e-12)
    assert (meta["rows"], meta["cols"], meta["row_order"], meta["nodata"]) == (33, 40, "north-up", None)
    assert (meta["x_min"], meta["y_min"], meta["pixel_size"]) == (14.0, 10.0, 2.0)
    assert meta["attrs"]["seed"] == 11
    assert _files(tmp_path) == ["hm.png", "hm.png.json"]  # no .aux.xml


def test_r16_is_little_endian_uint16_north_up(tmp_path, dem):
    path = write_dem(tmp_path / "hm.r16", dem)
    counts = np.frombuffer(path.read_bytes(), dtype="<u2").reshape(33, 40)
    meta = json.loads((tmp_path / "hm.r16.json").read_text())
    assert (meta["dtype"], meta["byte_order"]) == ("uint16", "little")
    heights = counts * meta["height_scale"] + meta["height_offset"]
    np.testing.assert_allclose(heights[::-1], dem.values, atol=meta["height_scale"] / 2 * (1 + 1e-9))


def test_square_r16_without_sidecar_reads_as_counts(tmp_path):
    counts = np.arange(16, dtype="<u2").reshape(4, 4)
    (tmp_path / "unity.r16").write_bytes(counts.tobytes())
    back = read_dem(tmp_path / "unity.r16")
    np.testing.assert_array_equal(back.values, counts[::-1])  # file rows are north-up
    assert back.attrs["pixel_size"] == 1.0
    (tmp_path / "odd.r16").write_bytes(np.zeros(12, "<u2").tobytes())
    with pytest.raises(ValueError, match="not a square and there is no sidecar"):
        read_dem(tmp_path / "odd.r16")


def test_flat_dem_quantises_without_dividing_by_zero(tmp_path):
    back = read_dem(write_dem(tmp_path / "flat.png", np.full((4, 5), 7.25), pixel_size=1.0))
    np.testing.assert_array_equal(back.values, 7.25)


# ---------------------------------------------------------------- ENVI


def _header(path):
    fields = {}
    for line in path.read_text().splitlines()[1:]:
        key, _, value = line.partition("=")
        fields[key.strip()] = value.strip()
    return fields


@pytest.mark.parametrize("given", ["scene.hdr", "scene.dat"])
def test_envi_writes_both_files(tmp_path, dem, given):
    placed = dem.assign_coords(x=dem.x + 500000.0, y=dem.y + 4_000_000.0)  # its coordinates start at (14, 10)
    write_dem(tmp_path / given, placed, crs="EPSG:32633")
    assert _files(tmp_path) == ["scene.dat", "scene.hdr"]
    fields = _header(tmp_path / "scene.hdr")
    assert (tmp_path / "scene.hdr").read_text().startswith("ENVI\n")
    assert (fields["samples"], fields["lines"], fields["bands"]) == ("40", "33", "1")
    assert (fields["data type"], fields["byte order"], fields["interleave"]) == ("4", "0", "bsq")
    info = [v.strip() for v in fields["map info"].strip("{}").split(",")]
    # pixel (1, 1) is the outer corner of the north-west pixel; pixels are centred on nodes
    assert info[0] == "UTM" and info[1:3] == ["1", "1"]
    assert float(info[3]) == 500000.0 + 14.0 - 1.0
    assert float(info[4]) == 4_000_000.0 + 10.0 + 32 * 2.0 + 1.0
    assert (float(info[5]), float(info[6]), info[7], info[8]) == (2.0, 2.0, "33", "North")
    assert "seed: 11" in fields["description"] and "{" not in fields["description"][1:-1]
    data = np.fromfile(tmp_path / "scene.dat", dtype="<f4").reshape(33, 40)
    np.testing.assert_array_equal(data[::-1], dem.values)  # line 1 is the northern row
    with rasterio.open(tmp_path / "scene.dat") as src:  # GDAL's reading of our header
        assert src.crs.to_epsg() == 32633
        assert src.transform.a == 2.0 and src.transform.e == -2.0
        assert src.xy(32, 0) == (500014.0, 4000010.0)  # the last line is the southern row


def test_envi_without_crs_is_arbitrary_and_reads_in_gdal(tmp_path, dem):
    write_dem(tmp_path / "plain.hdr", dem)
    assert _header(tmp_path / "plain.hdr")["map info"].startswith("{Arbitrary, 1, 1, ")
    back = read_dem(tmp_path / "plain.dat")
    assert "crs" not in back.attrs
    np.testing.assert_array_equal(back.values, dem.values)


def test_foreign_envi_with_data_ignore_value(tmp_path):
    np.array([[1, -9999], [3, 4]], dtype=">i2").tofile(tmp_path / "other.img")
    (tmp_path / "other.hdr").write_text(
        "ENVI\nsamples = 2\nlines = 2\nbands = 1\nheader offset = 0\nfile type = ENVI Standard\n"
        "data type = 2\ninterleave = bsq\nbyte order = 1\ndata ignore value = -9999\n"
        "map info = {Arbitrary, 1, 1, 0, 10, 5, 5}\n"
    )
    back = read_dem(tmp_path / "other.hdr")
    assert back.dtype == np.float64 and back.attrs["pixel_size"] == 5.0
    np.testing.assert_array_equal(back.values, [[3, 4], [1, np.nan]])  # y increasing
    np.testing.assert_allclose(back.y, [2.5, 7.5])


# ---------------------------------------------------------------- NetCDF and Zarr


def test_netcdf_is_cf_readable_by_plain_xarray(tmp_path, dem):
    path = write_dem(tmp_path / "dem.nc", dem, crs="EPSG:32633")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds["height"].dims == ("y", "x")
        assert ds["x"].attrs["units"] == "m"
        assert ds["height"].attrs["crs"] == "EPSG:32633"
        np.testing.assert_array_equal(ds["height"].values, dem.values)
        assert ds["height"].encoding["zlib"]


def test_zarr_is_read_lazily_and_by_open_zarr(tmp_path, dem):
    path = write_dem(tmp_path / "dem.zarr", dem, chunks=(16, 16))
    back = read_dem(path)
    assert type(back.data).__module__.startswith("dask")
    assert back.data.chunksize == (16, 16)
    opened = xr.open_zarr(path)  # no warning (consolidated format-2 metadata)
    np.testing.assert_array_equal(opened["height"].values, dem.values)


# ---------------------------------------------------------------- meshes


def _parse_obj(path):
    vertices, faces = [], []
    for line in path.read_text().splitlines():
        if line.startswith("v "):
            vertices.append([float(v) for v in line.split()[1:]])
        elif line.startswith("f "):
            faces.append([int(v) for v in line.split()[1:]])
    return np.array(vertices), np.array(faces) - 1


def _side(n, k):
    """Points kept along a side of n with decimate=k: every k-th and the last, ceil((n-1)/k) + 1."""
    return math.ceil((n - 1) / k) + 1


def _normals_up(points, faces, up_axis):
    a, b, c = (points[faces[:, i]] for i in range(3))
    return np.cross(b - a, c - a)[:, up_axis]


@pytest.mark.parametrize("decimate", [1, 4])
def test_obj_vertices_are_the_heights(tmp_path, dem, decimate):
    vertices, faces = _parse_obj(write_dem(tmp_path / "m.obj", dem, decimate=decimate))
    rows, cols = _side(33, decimate), _side(40, decimate)
    assert len(vertices) == rows * cols
    assert len(faces) == 2 * (rows - 1) * (cols - 1)
    keep_r = sorted(set(range(0, 33, decimate)) | {32})
    keep_c = sorted(set(range(0, 40, decimate)) | {39})
    kept = dem.isel(y=keep_r, x=keep_c)
    grid = vertices.reshape(rows, cols, 3)  # y-up: (x, height, -y)
    np.testing.assert_array_equal(grid[..., 1].astype(np.float32), kept.values)  # z exact
    np.testing.assert_allclose(grid[..., 0], np.broadcast_to(kept.x.values, (rows, cols)))
    np.testing.assert_allclose(-grid[..., 2], np.broadcast_to(kept.y.values[:, None], (rows, cols)))
    assert faces.min() == 0 and faces.max() == len(vertices) - 1
    assert (_normals_up(vertices, faces, 1) > 0).all()  # counter-clockwise seen from above


def test_obj_z_up_and_nan_holes(tmp_path, dem):
    holed = dem.copy()
    holed[5, 6] = np.nan
    vertices, faces = _parse_obj(write_dem(tmp_path / "m.obj", holed, up="z"))
    assert len(vertices) == 33 * 40 - 1
    # a node inside the grid touches 6 triangles of this net: 2 per cell for the cells of which
    # it is the (a) or (d) corner, 1 for the cells of which it is (b) or (c)
    assert len(faces) == 2 * 32 * 39 - 6
    np.testing.assert_array_equal(vertices[:, 2].astype(np.float32), holed.values[np.isfinite(holed.values)])
    assert (_normals_up(vertices, faces, 2) > 0).all()
    with pytest.raises(ValueError, match="up must be 'y' or 'z'"):
        write_dem(tmp_path / "n.obj", dem, up="x")
    with pytest.raises(ValueError, match="decimate must be an integer >= 1, got 0"):
        write_dem(tmp_path / "n.obj", dem, decimate=0)


def _parse_glb(path):
    """(JSON, BIN) of a GLB, checking the container against glTF 2.0 section 4.4."""
    raw = path.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", raw, 0)
    assert (magic, version, length) == (b"glTF", 2, len(raw))
    json_length, json_type = struct.unpack_from("<II", raw, 12)
    assert json_type == 0x4E4F534A and json_length % 4 == 0  # "JSON", 4-byte aligned
    document = json.loads(raw[20 : 20 + json_length].decode("utf-8"))
    offset = 20 + json_length
    bin_length, bin_type = struct.unpack_from("<II", raw, offset)
    assert bin_type == 0x004E4942 and bin_length % 4 == 0  # "BIN\0"
    assert offset + 8 + bin_length == len(raw)
    return document, raw[offset + 8 : offset + 8 + bin_length]


def _accessor(document, blob, index):
    accessor = document["accessors"][index]
    view = document["bufferViews"][accessor["bufferView"]]
    assert view["byteOffset"] % 4 == 0 and view["byteOffset"] + view["byteLength"] <= len(blob)
    dtype, width = {5126: "<f4", 5125: "<u4"}[accessor["componentType"]], {"VEC3": 3, "SCALAR": 1}[accessor["type"]]
    data = np.frombuffer(blob, dtype=dtype, count=accessor["count"] * width, offset=view["byteOffset"])
    data = data.reshape(accessor["count"], width)
    np.testing.assert_array_equal(data.min(axis=0), accessor["min"])
    np.testing.assert_array_equal(data.max(axis=0), accessor["max"])
    return data


@pytest.mark.parametrize("decimate", [1, 3])
def test_glb_container_accessors_and_vertices(tmp_path, dem, decimate):
    placed = dem.assign_coords(x=dem.x + 500000.0, y=dem.y + 4e6)  # its coordinates start at (14, 10)
    document, blob = _parse_glb(write_dem(tmp_path / "m.glb", placed, decimate=decimate))
    assert document["asset"]["version"] == "2.0"
    assert document["asset"]["extras"]["attrs"]["seed"] == 11
    primitive = document["meshes"][0]["primitives"][0]
    assert primitive.get("mode", 4) == 4  # triangles
    positions = _accessor(document, blob, primitive["attributes"]["POSITION"])
    indices = _accessor(document, blob, primitive["indices"]).ravel()
    rows, cols = _side(33, decimate), _side(40, decimate)
    assert len(positions) == rows * cols and len(indices) == 3 * 2 * (rows - 1) * (cols - 1)
    translation = np.array(document["nodes"][document["scenes"][0]["nodes"][0]]["translation"])
    np.testing.assert_array_equal(translation, [500000.0 + 14.0, 0.0, -(4e6 + 10.0)])
    world = positions.astype(np.float64) + translation
    keep_r = sorted(set(range(0, 33, decimate)) | {32})
    keep_c = sorted(set(range(0, 40, decimate)) | {39})
    kept = dem.isel(y=keep_r, x=keep_c)
    grid = world.reshape(rows, cols, 3)
    np.testing.assert_array_equal(positions.reshape(rows, cols, 3)[..., 1], kept.values)  # heights exact
    np.testing.assert_allclose(grid[..., 0], 500000.0 + np.broadcast_to(kept.x.values, (rows, cols)), atol=1e-6)
    np.testing.assert_allclose(-grid[..., 2], 4e6 + np.broadcast_to(kept.y.values[:, None], (rows, cols)), atol=1e-6)
    assert (_normals_up(positions.astype(np.float64), indices.reshape(-1, 3), 1) > 0).all()


# ---------------------------------------------------------------- geographic CRS


def test_geographic_geotiff_keeps_degrees(tmp_path):
    heights = np.arange(12, dtype=np.float32).reshape(3, 4)
    write_dem(tmp_path / "geo.tif", heights, pixel_size=0.25, crs="EPSG:4326", origin=(10.0, 45.0))
    back = read_dem(tmp_path / "geo.tif")
    assert back.attrs["crs"] == "EPSG:4326" and back.attrs["pixel_size"] == 0.25
    np.testing.assert_allclose(back.x, [10.0, 10.25, 10.5, 10.75])
    np.testing.assert_allclose(back.y, [45.0, 45.25, 45.5])
    assert back.x.attrs["units"] == "degrees_east" and back.y.attrs["units"] == "degrees_north"
    np.testing.assert_array_equal(back.values, heights)


def test_origin_places_the_south_west_node_and_refuses_a_shift_of_placed_coordinates(tmp_path):
    # origin is the south-west node: a DEM from 0 is placed there; a DataArray already placed
    # elsewhere keeps its coordinates, and an origin other than its own is an error (earlier
    # releases added it, which would now be a silent half-meaning).
    heights = np.arange(12.0).reshape(3, 4)
    dem = read_dem(write_dem(tmp_path / "a.tif", heights, pixel_size=2.0, origin=(10.0, 20.0)))
    assert (float(dem.x[0]), float(dem.y[0])) == (10.0, 20.0)
    placed = xr.DataArray(heights, dims=("y", "x"), coords={"y": [7.0, 9.0, 11.0], "x": [1.0, 3.0, 5.0, 7.0]})
    again = read_dem(write_dem(tmp_path / "b.tif", placed, origin=(1.0, 7.0)))
    assert (float(again.x[0]), float(again.y[0])) == (1.0, 7.0)
    with pytest.raises(AnisoterrainError, match=r"origin must be the DataArray's own south-west node \(1.0, 7.0\)"):
        write_dem(tmp_path / "c.tif", placed, origin=(10.0, 20.0))
    assert not (tmp_path / "c.tif").exists()
