"""Georeferenced outputs read by readers the project did not write.

GDAL (through rasterio) reads the GeoTIFF, the COG, ENVI, NetCDF and Zarr; rioxarray reads
NetCDF and Zarr through xarray; rio-cogeo validates the COGs; the IOOS compliance checker checks
the NetCDF against CF-1.8. Every reader must find the CRS, the affine transform and the heights
that the terrain was written with. The expected transform is derived from the grid's definition
(node (row, col) at ``(x0 + col dx, y0 + row dy)``, each pixel centred on its node), not read
from any file: north-up it is ``(dx, 0, x0 - dx/2, 0, -dy, y0 + (rows - 1/2) dy)``; rows in the
order of increasing y, as NetCDF and Zarr store them, ``(dx, 0, x0 - dx/2, 0, dy, y0 - dy/2)``.
"""

from __future__ import annotations

import json
import logging
import os
import warnings

import numpy as np
import pytest
import xarray as xr

import anisoterrain as at
from anisoterrain.io import open_raster_writer, read_dem, write_dem

pytest.importorskip("rioxarray")

ROWS, COLS = 48, 40
#: Projected (meters) and geographic (degrees) grids, non-square pixels, origin away from 0.
GRIDS = {
    "EPSG:32650": dict(x0=500_123.0, y0=4_400_321.0, dx=2.0, dy=3.0),
    "EPSG:4326": dict(x0=116.25, y0=39.5, dx=0.001, dy=0.0008),
}


def _dem(crs):
    g = GRIDS[crs]
    heights = at.generate(at.CFBS(0.3, 0.6), (ROWS, COLS), seed=7, relief=120.0)
    return xr.DataArray(
        heights.values,
        dims=("y", "x"),
        coords={"y": g["y0"] + g["dy"] * np.arange(ROWS), "x": g["x0"] + g["dx"] * np.arange(COLS)},
        attrs={**heights.attrs, "crs": crs},
    )


def _north_up(crs):
    from rasterio.transform import Affine

    g = GRIDS[crs]
    return Affine(g["dx"], 0.0, g["x0"] - g["dx"] / 2, 0.0, -g["dy"], g["y0"] + (ROWS - 0.5) * g["dy"])


def _y_up(crs):
    from rasterio.transform import Affine

    g = GRIDS[crs]
    return Affine(g["dx"], 0.0, g["x0"] - g["dx"] / 2, 0.0, g["dy"], g["y0"] - g["dy"] / 2)


def _same_transform(got, want):
    """Equal to a tenth of a millionth of a pixel (GDAL derives NetCDF's from the coordinates)."""
    got, want = np.asarray(tuple(got)[:6]), np.asarray(tuple(want)[:6])
    scale = np.array([abs(want[0])] * 3 + [abs(want[4])] * 3)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-7 * scale.max())


@pytest.fixture(scope="module", params=sorted(GRIDS))
def written(request, tmp_path_factory):
    """The same terrain as GeoTIFF, COG, ENVI, NetCDF, Zarr and streamed Zarr."""
    crs = request.param
    folder = tmp_path_factory.mktemp(crs.replace(":", "_"))
    dem = _dem(crs)
    paths = {
        "tif": write_dem(folder / "dem.tif", dem),
        "cog": write_dem(folder / "cog.tif", dem, cog=True),
        "envi": write_dem(folder / "dem.hdr", dem).with_suffix(".dat"),
        "nc": write_dem(folder / "dem.nc", dem),
        "zarr": write_dem(folder / "dem.zarr", dem, chunks=(16, 16)),
    }
    g = GRIDS[crs]
    if g["dx"] == g["dy"]:
        raise AssertionError("the grids must have non-square pixels")
    return crs, dem, paths


def _pyproj_crs(crs):
    import pyproj

    return pyproj.CRS.from_wkt(crs.to_wkt())


def _gdal_open(path):
    """Open with GDAL, failing on any "not georeferenced" warning."""
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning

    with warnings.catch_warnings():
        warnings.simplefilter("error", NotGeoreferencedWarning)
        return rasterio.open(path)


def test_geotiff_is_the_reference(written):
    from rasterio.crs import CRS

    crs, dem, paths = written
    with _gdal_open(paths["tif"]) as src:
        assert src.crs == CRS.from_user_input(crs)
        _same_transform(src.transform, _north_up(crs))
        np.testing.assert_array_equal(src.read(1), dem.values[::-1])


@pytest.mark.parametrize("kind", ["cog", "envi", "nc", "nc-subdataset"])
def test_gdal_reads_the_crs_transform_and_heights_of_the_geotiff(written, kind, caplog):
    crs, dem, paths = written
    path = paths[kind.split("-")[0]]
    if kind == "nc-subdataset":
        path = f"netcdf:{path}:height"
    with caplog.at_level(logging.DEBUG, logger="rasterio"), _gdal_open(paths["tif"]) as ref, _gdal_open(path) as src:
        if kind == "envi":  # an ENVI header has no EPSG code: GDAL gives WGS 84 in (lon, lat) order
            assert _pyproj_crs(src.crs).equals(_pyproj_crs(ref.crs), ignore_axis_order=True)
        else:
            assert src.crs == ref.crs
        assert src.shape == ref.shape
        _same_transform(src.transform, ref.transform)
        np.testing.assert_array_equal(src.read(1), ref.read(1))
    assert not [r for r in caplog.records if "geotransform" in r.getMessage().lower()]


def test_gdal_reads_zarr_in_its_stored_row_order(written):
    crs, dem, paths = written
    with _gdal_open(paths["zarr"]) as src:
        assert src.crs.to_epsg() == int(crs.split(":")[1])
        _same_transform(src.transform, _y_up(crs))  # GDAL's Zarr driver does not flip rows
        np.testing.assert_array_equal(src.read(1), dem.values)


def _check_rioxarray(da, crs, dem):
    """rioxarray's CRS and transform of a y-increasing DataArray, and of it flipped north-up."""
    from rasterio.crs import CRS

    assert CRS.from_user_input(da.rio.crs) == CRS.from_user_input(crs)
    _same_transform(da.rio.transform(), _y_up(crs))
    north_up = da.isel(y=slice(None, None, -1))
    _same_transform(north_up.rio.transform(recalc=True), _north_up(crs))
    np.testing.assert_array_equal(north_up.values, dem.values[::-1])


def test_rioxarray_reads_netcdf(written):
    crs, dem, paths = written
    with xr.open_dataset(paths["nc"], decode_coords="all") as ds:
        _check_rioxarray(ds["height"], crs, dem)
    with xr.open_dataset(paths["nc"]) as ds:  # the default decoding finds it too
        _check_rioxarray(ds["height"], crs, dem)


def test_rioxarray_reads_zarr(written):
    crs, dem, paths = written
    _check_rioxarray(xr.open_zarr(paths["zarr"])["height"], crs, dem)


def test_zarr_format_3_has_the_same_layout(written, tmp_path):
    crs, dem, paths = written
    path = write_dem(tmp_path / "v3.zarr", dem, zarr_format=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no fallback from consolidated metadata either
        back = read_dem(path)
    _check_rioxarray(xr.open_zarr(path, consolidated=False)["height"], crs, dem)
    np.testing.assert_array_equal(back.values, dem.values)
    assert back.attrs["crs"] == crs


def test_rioxarray_reads_the_geotiff_the_same(written):
    import rioxarray
    from rasterio.crs import CRS

    crs, dem, paths = written
    tif = rioxarray.open_rasterio(paths["tif"]).squeeze("band", drop=True)
    assert CRS.from_user_input(tif.rio.crs) == CRS.from_user_input(crs)
    _same_transform(tif.rio.transform(), _north_up(crs))
    np.testing.assert_array_equal(tif.values, dem.values[::-1])


def test_cf_attributes(written):
    crs, dem, paths = written
    geographic = crs == "EPSG:4326"
    for ds in (xr.open_dataset(paths["nc"]), xr.open_zarr(paths["zarr"])):
        with ds:
            assert ds.attrs["Conventions"] == "CF-1.8"
            height = ds["height"]
            assert height.attrs["grid_mapping"] == "spatial_ref"
            assert (height.attrs["units"], height.attrs["standard_name"]) == ("m", "surface_altitude")
            assert height.attrs["long_name"]
            mapping = ds["spatial_ref"].attrs
            assert mapping["grid_mapping_name"] == ("latitude_longitude" if geographic else "transverse_mercator")
            if not geographic:  # UTM zone 50N: central meridian 117 E, scale 0.9996, false easting 500 km
                assert mapping["longitude_of_central_meridian"] == 117.0
                assert mapping["scale_factor_at_central_meridian"] == 0.9996
                assert mapping["false_easting"] == 500000.0
            assert mapping["crs_wkt"] == mapping["spatial_ref"]
            x, y = ds["x"].attrs, ds["y"].attrs
            assert (x["axis"], y["axis"]) == ("X", "Y")
            if geographic:
                assert (x["standard_name"], x["units"]) == ("longitude", "degrees_east")
                assert (y["standard_name"], y["units"]) == ("latitude", "degrees_north")
            else:
                assert (x["standard_name"], x["units"]) == ("projection_x_coordinate", "m")
                assert (y["standard_name"], y["units"]) == ("projection_y_coordinate", "m")
            assert "_FillValue" not in ds["x"].encoding or ds["x"].encoding["_FillValue"] is None


def test_read_dem_gives_back_what_was_written(written):
    crs, dem, paths = written
    for key in ("nc", "zarr"):
        back = read_dem(paths[key])
        # the spacing is that of the coordinates (which carry float64 rounding in degrees)
        spacing = {"pixel_size": pytest.approx(GRIDS[crs]["dx"]), "pixel_size_y": pytest.approx(GRIDS[crs]["dy"])}
        assert back.attrs == {**dem.attrs, **spacing}
        np.testing.assert_array_equal(back.values, dem.values)
        np.testing.assert_allclose(back.x, dem.x, rtol=0, atol=1e-9 * GRIDS[crs]["dx"])
        np.testing.assert_allclose(back.y, dem.y, rtol=0, atol=1e-9 * GRIDS[crs]["dy"])


def test_cogs_are_valid(written, tmp_path):
    from rio_cogeo.cogeo import cog_validate

    crs, dem, paths = written
    valid, errors, notes = cog_validate(str(paths["cog"]), strict=True)
    assert valid and not errors and not notes
    with open_raster_writer(
        tmp_path / "streamed.tif", (300, 260), pixel_size=2.0, crs=crs, cog=True, blocksize=64
    ) as writer:
        writer.write_window(0, 0, np.ones((300, 260), np.float32))
    valid, errors, notes = cog_validate(str(tmp_path / "streamed.tif"), strict=True)
    assert valid and not errors and not notes


def test_compliance_checker_finds_no_cf_error(written, tmp_path):
    if os.environ.get("CI"):  # make test installs the checker and its UDUNITS library: it must run in CI
        import compliance_checker.runner as runner
    else:
        runner = pytest.importorskip("compliance_checker.runner")
    runner.CheckSuite.load_all_available_checkers()
    crs, dem, paths = written
    report = tmp_path / "report.json"
    passed, _ = runner.ComplianceChecker.run_checker(
        str(paths["nc"]), ["cf:1.8"], 0, "lenient", output_filename=str(report), output_format="json"
    )
    results = json.loads(report.read_text())["cf:1.8"]
    failed = [
        msg
        for priority in ("high_priorities", "medium_priorities", "low_priorities")
        for check in results[priority]
        if check["value"][0] < check["value"][1]
        for msg in check["msgs"]
    ]
    assert failed == [] and passed


# ---------------------------------------------------------------- streaming, older files, other writers


def test_coordinate_units_follow_the_crs_and_a_bad_crs_is_named(tmp_path):
    heights = np.zeros((3, 4), np.float32)
    path = write_dem(tmp_path / "ft.nc", heights, pixel_size=10.0, crs="EPSG:2263")  # NY Long Island, US feet
    with xr.open_dataset(path) as ds:
        assert ds["x"].attrs["units"] == ds["y"].attrs["units"] == "US_survey_foot"
        assert ds["spatial_ref"].attrs["grid_mapping_name"] == "lambert_conformal_conic"
    with pytest.raises(ValueError, match="crs must be a CRS .*, got 'EPSG:0'"):
        write_dem(tmp_path / "bad.nc", heights, pixel_size=1.0, crs="EPSG:0")
    assert not (tmp_path / "bad.nc").exists()


def test_streamed_zarr_has_the_same_cf_layout(tmp_path):
    from rasterio.crs import CRS

    crs = "EPSG:32650"
    dem = _dem(crs)
    g = GRIDS[crs]
    # open_raster_writer takes square pixels: use dx for both and compare with that grid
    with open_raster_writer(
        tmp_path / "big.zarr",
        dem.shape,
        pixel_size=g["dx"],
        crs=crs,
        origin=(g["x0"], g["y0"]),
        attrs=dem.attrs,
        chunks=(16, 16),
    ) as writer:
        for row0 in range(0, ROWS, 16):
            for col0 in range(0, COLS, 16):
                writer.write_window(row0, col0, dem.values[row0 : row0 + 16, col0 : col0 + 16])
    da = xr.open_zarr(tmp_path / "big.zarr")["height"]
    assert CRS.from_user_input(da.rio.crs) == CRS.from_user_input(crs)
    _same_transform(da.rio.transform(), (g["dx"], 0, g["x0"] - g["dx"] / 2, 0, g["dx"], g["y0"] - g["dx"] / 2))
    np.testing.assert_array_equal(da.values, dem.values)
    assert da.attrs["standard_name"] == "surface_altitude"


def test_cli_outputs_as_a_user_sees_them(tmp_path):
    """`generate ... --crs EPSG:32650 -o c.nc`, and the chunked `-o big.zarr`, as GDAL and rioxarray see them."""
    from rasterio.crs import CRS
    from rasterio.transform import Affine

    from anisoterrain.cli import main

    def run(args):
        with pytest.raises(SystemExit) as done:
            main(args)
        assert done.value.code == 0

    base = ["generate", "fbs", "--hurst", "0.7", "--size", "129", "--crs", "EPSG:32650", "-q", "-o"]
    run([*base, str(tmp_path / "c.tif")])
    run([*base, str(tmp_path / "c.nc")])
    run([*base, str(tmp_path / "big.zarr"), "--chunk", "64"])
    north_up = Affine(2.0, 0.0, -1.0, 0.0, -2.0, 257.0)  # 129 nodes 2 m apart from 0, pixel-centred
    with _gdal_open(tmp_path / "c.tif") as ref, _gdal_open(tmp_path / "c.nc") as src:
        assert src.crs == ref.crs == CRS.from_epsg(32650)
        _same_transform(ref.transform, north_up)
        _same_transform(src.transform, north_up)
        np.testing.assert_array_equal(src.read(1), ref.read(1))
        heights = ref.read(1)[::-1]
    da = xr.open_zarr(tmp_path / "big.zarr")["height"]
    assert CRS.from_user_input(da.rio.crs) == CRS.from_epsg(32650)
    _same_transform(da.rio.transform(), Affine(2.0, 0.0, -1.0, 0.0, 2.0, -1.0))
    np.testing.assert_array_equal(da.values, heights)
    np.testing.assert_array_equal(at.regenerate(read_dem(tmp_path / "c.nc").attrs).values, heights)


def _old_layout(dem, crs, netcdf):
    """A Dataset as the project wrote it before CF: bare coordinates (``units`` only), the attributes
    (lists of numbers as arrays in NetCDF) and a ``crs`` attribute on the variable, no global ones."""
    attrs = {**dem.attrs, "pixel_size": 2.0, "pixel_size_y": 3.0, "crs": crs}
    if netcdf:
        attrs = {key: np.asarray(value) if isinstance(value, list) else value for key, value in attrs.items()}
    coords = {"y": ("y", dem.y.values, {"units": "m"}), "x": ("x", dem.x.values, {"units": "m"})}
    return xr.Dataset({"height": (("y", "x"), dem.values, attrs)}, coords=coords)


@pytest.mark.parametrize("ext", [".nc", ".zarr"])
def test_older_files_read_the_same_as_new_ones(tmp_path, ext):
    crs = "EPSG:32650"
    dem = _dem(crs)
    old = _old_layout(dem, crs, netcdf=ext == ".nc")
    if ext == ".nc":
        old.to_netcdf(tmp_path / "old.nc", engine="h5netcdf")
    else:
        old.to_zarr(tmp_path / "old.zarr", zarr_format=2, consolidated=True)
    before = read_dem(tmp_path / f"old{ext}")
    after = read_dem(write_dem(tmp_path / f"new{ext}", dem))
    xr.testing.assert_identical(before.load(), after.load())
    assert before.attrs["crs"] == crs
    np.testing.assert_array_equal(at.regenerate(before.attrs).values, at.regenerate(dem.attrs).values)


def test_read_dem_takes_the_crs_of_a_gdal_netcdf(tmp_path):
    """A NetCDF that GDAL wrote (grid mapping, no `crs` attribute) reads with its CRS and grid."""
    import rasterio.shutil
    from rasterio.crs import CRS

    crs = "EPSG:32650"
    dem = _dem(crs)
    path = tmp_path / "gdal.nc"
    rasterio.shutil.copy(write_dem(tmp_path / "dem.tif", dem), path, driver="netCDF", FORMAT="NC4")
    back = read_dem(path)
    assert CRS.from_user_input(back.attrs["crs"]) == CRS.from_user_input(crs)
    np.testing.assert_allclose(back.x, dem.x, rtol=1e-12)
    np.testing.assert_allclose(back.y, dem.y, rtol=1e-12)
    np.testing.assert_array_equal(back.values, dem.values)
