"""``anisoterrain sar DEM -o OUT``: the simulated SAR image of a DEM, as GeoTIFF, PNG or figure."""

from __future__ import annotations

from pathlib import Path

import click

from .options import force_option, output_option, quiet_option, seed_option

#: Bands of the GeoTIFF output, in this order (those the geometry has).
BAND_ORDER = ("intensity", "intensity_db", "local_incidence", "mask", "slant_range", "illuminated_area", "foreshortening")
#: Main-output extensions.
OUTPUTS = {".tif": "GeoTIFF", ".tiff": "GeoTIFF", ".png": "PNG", ".nc": "NetCDF"}
#: Colours (RGB in [0, 1]) of the mask overlay: layover, shadow, both.
MASK_COLOURS = {1: (1.0, 0.25, 0.2), 2: (0.2, 0.45, 1.0), 3: (0.85, 0.2, 0.9)}


def _extension(path):
    return Path(path).suffix.lower()


def _check_main_output(path):
    if _extension(path) not in OUTPUTS:
        raise click.BadParameter(
            f"unsupported extension {_extension(path) or '(none)'!r}; use one of {', '.join(sorted(OUTPUTS))}",
            param_hint="--output",
        )


def read_dem_file(path, pixel_size=None):
    """The DEM at ``path`` as a DataArray (y increasing with the row), spacing in meters."""
    import numpy as np
    import xarray as xr

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such DEM file: {path}")
    if path.is_dir() and path.suffix.lower() != ".zarr":
        raise IsADirectoryError(f"the DEM {path} is a folder, not a file")
    try:
        from ..io import read_dem
    except ImportError:  # pragma: no cover - the io package ships with anisoterrain
        read_dem = None
    if read_dem is not None:
        if path.suffix.lower() == ".npy" and pixel_size is None and not Path(f"{path}.json").exists():
            raise click.BadParameter(f"{path.name} has no sidecar {path.name}.json with its spacing: give --pixel-size", param_hint="--pixel-size")
        try:
            dem = read_dem(path)
        except (OSError, RuntimeError) as err:  # rasterio and NumPy errors on unreadable files
            raise ValueError(f"cannot read the DEM {path}: {err}") from None
    else:  # pragma: no cover
        dem = _read_plain(path)
    crs = dem.attrs.get("crs")
    if crs:
        from rasterio.crs import CRS

        if CRS.from_user_input(crs).is_geographic:
            raise ValueError(f"the DEM {path.name} is in a geographic CRS (degrees); reproject it to a projected CRS in meters")
    if pixel_size is not None:
        rows, cols = dem.shape
        dem = xr.DataArray(np.asarray(dem.values), dims=("y", "x"), coords={"y": np.arange(rows) * pixel_size, "x": np.arange(cols) * pixel_size}, attrs=dict(dem.attrs, pixel_size=pixel_size))
    return dem


def _read_plain(path):  # pragma: no cover - used only without anisoterrain.io
    import numpy as np
    import xarray as xr

    if path.suffix.lower() == ".npy":
        heights = np.load(path, allow_pickle=False)
        return xr.DataArray(heights, dims=("y", "x"))
    import rasterio

    with rasterio.open(path) as src:
        heights = src.read(1, masked=True).filled(np.nan).astype(np.float64)[::-1]
        t = src.transform
        rows, cols = heights.shape
        x = t.c + t.a * (np.arange(cols) + 0.5)
        y = t.f + t.e * (rows - 0.5) + abs(t.e) * np.arange(rows)
        return xr.DataArray(heights, dims=("y", "x"), coords={"y": y, "x": x}, attrs={"crs": str(src.crs) if src.crs else ""})


def db_limits(db, db_range=None):
    """Grey-scale limits: ``db_range``, or the 2nd and 98th percentiles of the finite values."""
    import numpy as np

    if db_range is not None:
        low, high = db_range
        if not low < high:
            raise click.BadParameter(f"expected LOW < HIGH, got {low:g} {high:g}", param_hint="--db-range")
        return float(low), float(high)
    finite = db[np.isfinite(db)]
    if finite.size == 0:
        return -30.0, 0.0
    low, high = np.percentile(finite, [2, 98])
    return float(low), float(max(high, low + 1e-6))


def display_arrays(ds):
    """(dB image, mask) oriented for display: range down the rows, azimuth across."""
    import numpy as np

    db, mask = np.asarray(ds.intensity_db.values), np.asarray(ds.mask.values)
    if ds.attrs.get("geometry") == "slant":
        return db.T, mask.T
    return db, mask


def rgb_image(ds, db_range=None, overlay=False):
    """The dB-scaled amplitude as an (rows, cols, 3) uint8 image, the mask blended in if asked."""
    import numpy as np

    db, mask = display_arrays(ds)
    low, high = db_limits(db, db_range)
    grey = np.clip((np.nan_to_num(db, nan=low) - low) / (high - low), 0.0, 1.0)
    rgb = np.repeat(grey[..., None], 3, axis=2)
    if overlay:
        for code, colour in MASK_COLOURS.items():
            hit = mask == code
            rgb[hit] = 0.5 * rgb[hit] + 0.5 * np.asarray(colour)
    return np.rint(rgb * 255).astype(np.uint8)


def write_png(path, ds, db_range=None, overlay=False):
    from PIL import Image
    from PIL.PngImagePlugin import PngInfo

    info = PngInfo()
    info.add_text("Description", f"anisoterrain sar: {ds.attrs.get('radiometry')} in dB, {ds.attrs.get('geometry')} geometry")
    Image.fromarray(rgb_image(ds, db_range, overlay), mode="RGB").save(path, format="PNG", pnginfo=info)


def write_geotiff(path, ds, crs=None):
    """One float32 band per variable of :data:`BAND_ORDER`, described by name; north-up."""
    import json

    import numpy as np
    import rasterio
    from rasterio.transform import Affine

    names = [name for name in BAND_ORDER if name in ds]
    if ds.attrs.get("geometry") == "slant":
        az, rng = ds.azimuth.values, ds["range"].values
        d_az, d_r = ds.attrs["azimuth_spacing_m"], ds.attrs["range_spacing_m"]
        transform = Affine(d_r, 0.0, rng[0] - d_r / 2, 0.0, d_az, az[0] - d_az / 2)
        bands = [np.asarray(ds[name].values) for name in names]
        crs = None
    else:
        y, x = ds.y.values, ds.x.values
        dy = float(y[1] - y[0]) if y.size > 1 else ds.attrs["pixel_size_m"][1]
        dx = float(x[1] - x[0]) if x.size > 1 else ds.attrs["pixel_size_m"][0]
        transform = Affine(dx, 0.0, x[0] - dx / 2, 0.0, -dy, y[-1] + dy / 2)
        bands = [np.asarray(ds[name].values)[::-1] for name in names]
    rows, cols = bands[0].shape
    profile = dict(driver="GTiff", height=rows, width=cols, count=len(bands), dtype="float32", transform=transform, nodata=np.nan, compress="deflate", tiled=rows >= 256 and cols >= 256)
    if crs:
        profile["crs"] = crs
    with rasterio.open(path, "w", **profile) as dst:
        for i, (name, band) in enumerate(zip(names, bands), start=1):
            dst.write(band.astype(np.float32), i)
            dst.set_band_description(i, name)
        dst.update_tags(**{k: json.dumps(v) if not isinstance(v, str) else v for k, v in ds.attrs.items()}, bands=",".join(names))


def write_netcdf(path, ds):
    ds.to_netcdf(path, engine="h5netcdf")


def write_figure(path, dem, ds, db_range=None, overlay=False):
    """Hillshaded DEM | SAR image, side by side (matplotlib's object API, no pyplot)."""
    import numpy as np
    from matplotlib.colors import LightSource
    from matplotlib.figure import Figure

    heights = np.asarray(dem.values, dtype=np.float64)
    y, x = np.asarray(dem.coords["y"].values), np.asarray(dem.coords["x"].values)
    if y.size > 1 and y[1] < y[0]:
        heights, y = heights[::-1], y[::-1]
    dy = abs(float(y[1] - y[0])) if y.size > 1 else 1.0
    dx = abs(float(x[1] - x[0])) if x.size > 1 else 1.0
    shade = LightSource(azdeg=315, altdeg=45).hillshade(np.nan_to_num(heights, nan=np.nanmean(heights)), vert_exag=1.0, dx=dx, dy=dy)
    fig = Figure(figsize=(11, 5), layout="constrained")
    left, right = fig.subplots(1, 2)
    extent = [x[0] - dx / 2, x[-1] + dx / 2, y[-1] + dy / 2, y[0] - dy / 2]
    left.imshow(shade, cmap="gray", extent=extent, interpolation="nearest")
    left.set(title="DEM (hillshade)", xlabel="x, azimuth (m)", ylabel="y, ground range (m)")
    rgb = rgb_image(ds, db_range, overlay)
    if ds.attrs.get("geometry") == "slant":
        az, rng = ds.azimuth.values, ds["range"].values
        right_extent = [az[0], az[-1], rng[-1], rng[0]]
        right.set(xlabel="azimuth (m)", ylabel="slant range (m)")
    else:
        right_extent = extent
        right.set(xlabel="x, azimuth (m)", ylabel="y, ground range (m)")
    right.imshow(rgb, extent=right_extent, interpolation="nearest", aspect="auto" if ds.attrs.get("geometry") == "slant" else "equal")
    low, high = db_limits(display_arrays(ds)[0], db_range)
    right.set_title(f"SAR {ds.attrs.get('radiometry')} ({low:.0f} to {high:.0f} dB), incidence {ds.attrs['incidence_deg']:g} deg")
    fig.savefig(path, dpi=100)


@click.command("sar")
@click.argument("dem", type=click.Path(dir_okay=True))
@output_option()
@click.option("--altitude", type=float, default=700e3, show_default=True, help="Sensor height above z = 0, meters.")
@click.option("--incidence", type=float, default=35.0, show_default=True, help="Look angle at the scene centre, degrees in (0, 90).")
@click.option("--look-azimuth", type=float, default=90.0, show_default=True, help="Look direction, degrees CCW from +x (90: toward +y).")
@click.option("--radiometry", type=click.Choice(["sigma0", "beta0", "gamma0"]), default="sigma0", show_default=True)
@click.option("--backscatter", type=click.Choice(["muhleman", "cosine"]), default="muhleman", show_default=True)
@click.option("--cosine-k", type=float, default=None, help="k of the cosine law k cos^n (1).")
@click.option("--cosine-n", type=float, default=None, help="n of the cosine law k cos^n (2).")
@click.option("--strength", type=click.Path(), default=None, help="Raster of linear sigma0 multipliers on the DEM's grid (land cover).")
@click.option("--looks", type=int, default=None, help="Speckle with L looks (none by default).")
@seed_option
@click.option("--geometry", type=click.Choice(["ground", "slant"]), default="ground", show_default=True, help="On the DEM's grid, or in (azimuth, slant range) cells.")
@click.option("--range-spacing", type=float, default=None, help="Slant-range cell size, meters.")
@click.option("--azimuth-spacing", type=float, default=None, help="Azimuth cell size, meters.")
@click.option("--pixel-size", type=float, default=None, help="DEM spacing in meters (for a .npy without sidecar).")
@click.option("--png", "png", type=click.Path(), default=None, help="Also write a PNG of the dB-scaled amplitude.")
@click.option("--figure", type=click.Path(), default=None, help="Also write a figure: hillshaded DEM | SAR image (.png, .pdf, .svg).")
@click.option("--overlay", is_flag=True, help="Blend the mask into the PNG and figure (red layover, blue shadow, magenta both).")
@click.option("--db-range", type=float, nargs=2, default=None, help="LOW HIGH: dB limits of the grey scale (2nd-98th percentile).")
@force_option
@quiet_option
def sar(dem, output, altitude, incidence, look_azimuth, radiometry, backscatter, cosine_k, cosine_n, strength, looks, seed, geometry, range_spacing, azimuth_spacing, pixel_size, png, figure, overlay, db_range, force, quiet):
    """Simulate the SAR image of DEM and write it to OUT (.tif, .png or .nc).

    The sensor flies along x (the DEM's columns) and looks toward +y from the side of the
    first row, at ALTITUDE over flat earth, with INCIDENCE at the scene centre. A GeoTIFF holds
    one float32 band per variable, in this order (ground geometry): 1 intensity (linear), 2
    intensity_db, 3 local_incidence (degrees, signed), 4 mask (0 none, 1 layover, 2 shadow, 3
    both), 5 slant_range (m), 6 illuminated_area (sum A_gamma / A_beta), 7 foreshortening;
    in slant geometry the same without 7, rows along azimuth and columns along slant range.
    PNG and figure show range down the rows and azimuth across.

    \b
    Examples:
      anisoterrain sar dem3.tif -o sar3.tif --figure sar3_side.png
      anisoterrain sar dem3.tif -o sar3.png --looks 4 --seed 7 --overlay
      anisoterrain sar dem.npy --pixel-size 2 -o sar.tif --incidence 45 --radiometry gamma0
      anisoterrain sar dem3.tif -o slant.tif --geometry slant --look-azimuth 270
    """
    from ..io._atomic import atomic_outputs
    from ..sar import simulate
    from ..sar._checks import positive, positive_int
    from ..sar.geometry import Sensor
    from .options import progress

    _check_main_output(output)
    Sensor(altitude, incidence, look_azimuth)  # bad angles and altitudes fail before any work
    if looks is not None:
        positive_int("looks", looks)
    if pixel_size is not None:
        pixel_size = positive("pixel_size", pixel_size, " (meters)")
    params = {key: value for key, value in (("k", cosine_k), ("n", cosine_n)) if value is not None}
    if params and backscatter != "cosine":
        raise click.BadParameter("--cosine-k and --cosine-n need --backscatter cosine", param_hint="--cosine-k")
    targets = [Path(output)] + [Path(p) for p in (png, figure) if p is not None]
    if len(set(t.resolve() for t in targets)) != len(targets):
        raise click.BadParameter("the outputs must be different files", param_hint="--output")
    with progress(4, "sar", quiet=quiet, unit="step") as bar:
        heights = read_dem_file(dem, pixel_size)
        strength_map = read_dem_file(strength).values if strength is not None else None
        bar.update(1)
        ds = simulate(
            heights,
            altitude=altitude,
            incidence=incidence,
            look_azimuth=look_azimuth,
            backscatter=backscatter,
            backscatter_params=params or None,
            strength=strength_map,
            radiometry=radiometry,
            looks=looks,
            seed=seed,
            geometry=geometry,
            range_spacing=range_spacing,
            azimuth_spacing=azimuth_spacing,
        )
        bar.update(2)
        with atomic_outputs(targets, force=force) as temps:
            kind = OUTPUTS[_extension(output)]
            if kind == "GeoTIFF":
                write_geotiff(temps[0], ds, crs=heights.attrs.get("crs") or None)
            elif kind == "PNG":
                write_png(temps[0], ds, db_range, overlay)
            else:
                write_netcdf(temps[0], ds)
            rest = iter(temps[1:])
            if png is not None:
                write_png(next(rest), ds, db_range, overlay)
            if figure is not None:
                write_figure(next(rest), heights, ds, db_range, overlay)
        bar.update(1)
