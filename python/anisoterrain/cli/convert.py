"""``anisoterrain convert IN OUT``: a DEM rewritten in another format, optionally resampled.

The output keeps the input's georeferencing (CRS, first node, spacing: as far as the output
format stores them) and its attributes (the generation parameters that make it reproducible).
``--crs`` reprojects first (:func:`anisoterrain.io.reproject`: a geographic tile to meters, GDAL's
resampling). ``--size`` resamples bilinearly to ``N x N`` (or an Unreal landscape size, ``unreal-2017``) over
the same extent: the first and last nodes stay where they are (an Unreal landscape of N vertices
spans ``N - 1`` quads), so the spacing becomes ``dx * (cols - 1) / (N - 1)``; the attrs record it
in ``resampled_from``.
"""

from __future__ import annotations

from pathlib import Path

import click

from .._shared.errors import AnisoterrainError
from .._shared.validate import check_memory
from .options import SIZE, OutputPath, as_click_error, dem_argument, dem_suffixes, force_option


def resample(dem, shape):
    """``dem`` (a DataArray, dims ``("y", "x")``) resampled bilinearly to ``shape`` over the same nodes' span.

    Node ``(i, j)`` of the output lies at fractional input position ``(i (rows - 1) / (R - 1),
    j (cols - 1) / (C - 1))`` and takes the bilinear interpolation of its four neighbours
    (:func:`scipy.ndimage.map_coordinates`, ``order=1``), so the corner nodes keep their heights
    and coordinates and the spacing scales by ``(n - 1) / (N - 1)`` on each axis. A missing (NaN)
    height spreads to the output nodes that use it.

    Returns
    -------
    xarray.DataArray
        The resampled DEM; attrs updated (``pixel_size``, ``pixel_size_y`` when not square) and
        ``resampled_from`` describing the input grid.
    """
    import numpy as np
    import xarray as xr
    from scipy import ndimage

    rows, cols = (int(n) for n in dem.shape)
    new_rows, new_cols = (int(n) for n in shape)
    for have, axis in ((rows, "rows"), (cols, "columns")):
        if have < 2:
            raise AnisoterrainError(f"input must have at least 2 {axis} to be resampled, got {have}")
    # The float64 input, the two coordinate grids and the output.
    check_memory(
        8.0 * (rows * cols + 3.0 * new_rows * new_cols),
        f"resampling to {new_rows} x {new_cols}",
        "give a smaller --size",
    )
    values = np.asarray(dem.values, dtype=np.float64)
    ri = np.linspace(0.0, rows - 1, new_rows)
    ci = np.linspace(0.0, cols - 1, new_cols)
    grid = np.meshgrid(ri, ci, indexing="ij")
    out = ndimage.map_coordinates(values, grid, order=1, mode="nearest", prefilter=False)
    x, y = np.asarray(dem.x, dtype=np.float64), np.asarray(dem.y, dtype=np.float64)
    dx_old, dy_old = abs(x[-1] - x[0]) / (cols - 1), abs(y[-1] - y[0]) / (rows - 1)
    dx, dy = dx_old * (cols - 1) / (new_cols - 1), dy_old * (rows - 1) / (new_rows - 1)
    new_x = x[0] + np.arange(new_cols) * dx
    new_y = y[0] + np.arange(new_rows) * (dy if y[-1] > y[0] else -dy)
    attrs = dict(dem.attrs)
    attrs["resampled_from"] = (
        f"{rows}x{cols} nodes at {dx_old:g} x {dy_old:g} m, bilinear (scipy.ndimage.map_coordinates, order=1), "
        f"same first and last nodes"
    )
    attrs["pixel_size"] = float(dx)
    if np.isclose(dx, dy, rtol=1e-12):
        attrs.pop("pixel_size_y", None)
    else:
        attrs["pixel_size_y"] = float(dy)
    return xr.DataArray(
        out.astype(values.dtype), dims=("y", "x"), coords={"y": new_y, "x": new_x}, attrs=attrs, name=dem.name
    )


@click.command()
@dem_argument(
    "input_path",
    metavar="IN",
    height_scale=True,
    geographic_ok=lambda params: params["crs"] is not None,  # reprojected to meters
    pixel_size_help="Pixel size in meters, D or DX,DY, of an input without georeferencing (a sidecar-less 16-bit "
    "file or .npy); a georeferenced input has its own.",
)
@click.argument("output_path", metavar="OUT", type=OutputPath(dem_suffixes, "DEM format", writable=True))
@click.option(
    "--size",
    type=SIZE,
    default=None,
    help="Resample to N x N points (or ROWSxCOLS, or an Unreal size: unreal-1009, unreal-2017, ...) over the "
    "same extent, bilinearly.",
)
@click.option(
    "--crs",
    default=None,
    help="Reproject to this CRS (EPSG:32633, WKT, PROJ), or 'utm' for the UTM zone of the DEM's centre: "
    "a geographic SRTM or Copernicus tile to meters.",
)
@click.option(
    "--resolution",
    type=float,
    default=None,
    help="With --crs: the target pixel size in its units (default: the source pixel's ground size).",
)
@click.option(
    "--resampling",
    type=click.Choice(["bilinear", "cubic", "nearest", "lanczos"]),
    default="bilinear",
    show_default=True,
    help="With --crs: GDAL's resampling kernel.",
)
@force_option
def convert(input_path, output_path, size, crs, resolution, resampling, force):
    """Rewrite the DEM IN as OUT, in the format of OUT's extension, keeping its georeferencing and attributes.

    --band picks the band of a multi-band IN (a GeoTIFF band, a NetCDF/Zarr variable).

    \b
    Examples:
      anisoterrain convert dem.tif dem.png                  # 16-bit PNG + sidecar for Unity / Unreal
      anisoterrain convert dem.tif dem.r16 --size unreal-2017
      anisoterrain convert height.png dem.tif --pixel-size 2 --height-scale 0.01
      anisoterrain convert scene.tif intensity.npy --band intensity
      anisoterrain convert srtm_n36w085.tif dem_utm.tif --crs utm --resolution 30
    """
    from ..io import SIDECAR_FORMATS, check_writable, format_for, sidecar_path

    fmt = format_for(output_path)
    targets = [output_path]
    if Path(output_path).suffix.lower() in SIDECAR_FORMATS:
        targets.append(sidecar_path(output_path))
    if crs is None:
        for value, name in (
            (resolution, "--resolution"),
            (None if resampling == "bilinear" else resampling, "--resampling"),
        ):
            if value is not None:
                raise click.BadParameter("applies with --crs only (the reprojection)", param_hint=name)
    check_writable(targets, force)
    dem = input_path.to_dataarray()  # the input's Grid, read once by dem_argument
    if crs is not None:
        from ..io.reproject import reproject

        dem = as_click_error(
            lambda: reproject(dem, crs, resolution=resolution, resampling=resampling),
            {"resolution": "--resolution", "crs": "--crs"},
        )
    if size is not None:
        dem = resample(dem, size)
    from ..io import write_dem

    write_dem(output_path, dem, force=force)
    rows, cols = dem.shape
    unit = "degree" if str(dem["x"].attrs.get("units", "m")).startswith("degree") else "m"
    click.echo(
        f"wrote {output_path} ({fmt.description}, {rows} x {cols}, {dem.attrs.get('pixel_size', 1.0):g} {unit} pixels)"
    )
