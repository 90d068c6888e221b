"""ENVI raster for SAR simulators: ``NAME.dat`` (raw float32 or float64) plus ``NAME.hdr`` (text header).

``write_envi("dem.hdr" or "dem.dat", ...)`` writes both files, atomically together. The data
file is band-sequential float32 (``data type = 4``, the default) or float64 (``dtype="float64"``,
``data type = 5``; the integer types of :data:`DATA_TYPES` for labels and codes), little-endian (``byte order = 0``), rows north-up (line 1 is the largest y).
The header holds

- ``map info = {name, 1, 1, x, y, dx, dy, ..., units=Meters}``: pixel (1, 1), ENVI's outer
  corner of the top-left pixel, is at (x, y) = (x0 - dx/2, y_max + dy/2), so each pixel is
  centred on its DEM node; ``name`` is ``Arbitrary`` without a CRS, ``UTM`` with zone and
  hemisphere for WGS 84 / UTM, ``Geographic Lat/Lon`` for WGS 84 and otherwise the CRS's name,
  with ``coordinate system string`` (ESRI WKT) whenever there is a CRS;
- ``description``: the generation parameters as readable ``key: value`` pairs;
- ``anisoterrain attrs``: the same parameters as base64url JSON (no padding, no braces or
  commas, so every ENVI parser passes it through), from which :func:`read_envi` restores them.

The reader uses GDAL's ENVI driver, so headers written by other tools (other data types, byte
orders, ``data ignore value``) read as well.

Reference: "ENVI Header Files", ENVI documentation (NV5 Geospatial / L3Harris).
"""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import numpy as np

from .._shared.errors import AnisoterrainError
from ._atomic import atomic_outputs
from ._raster import attrs_to_json

__all__ = ["envi_header", "envi_paths", "read_envi", "write_envi"]

_DATA_EXTENSIONS = (".dat", ".img", ".bin", ".raw", "")


def envi_paths(path):
    """(data file, header) for ``NAME.hdr`` or ``NAME.dat``."""
    path = Path(path)
    return path.with_suffix(".dat"), path.with_suffix(".hdr")


def _map_info(raster):
    """The ``map info`` (and ``coordinate system string``) lines of the header."""
    from rasterio.crs import CRS
    from rasterio.enums import WktVersion

    rows = raster.shape[0]
    corner = (
        f"1, 1, {raster.x0 - raster.dx / 2!r}, {raster.y0 + (rows - 0.5) * raster.dy!r}, {raster.dx!r}, {raster.dy!r}"
    )
    if not raster.crs:
        return [f"map info = {{Arbitrary, {corner}, units=Meters}}"]
    crs = CRS.from_user_input(raster.crs)
    wkt = crs.to_wkt(version=WktVersion.WKT1_ESRI)
    epsg = crs.to_epsg()
    if epsg is not None and (32601 <= epsg <= 32660 or 32701 <= epsg <= 32760):
        hemisphere = "North" if epsg < 32700 else "South"
        info = f"UTM, {corner}, {epsg % 100}, {hemisphere}, WGS-84, units=Meters"
    elif epsg == 4326:
        info = f"Geographic Lat/Lon, {corner}, WGS-84, units=Degrees"
    else:
        match = re.match(r'\s*\w+\["([^"]*)"', wkt)
        name = re.sub(r"[{},=]", " ", match.group(1) if match else "Custom").strip() or "Custom"
        info = f"{name}, {corner}, units=Meters"
    return [f"map info = {{{info}}}", f"coordinate system string = {{{wkt}}}"]


def _description(attrs):
    """Readable ``key: value`` pairs without the characters ENVI headers reserve."""
    pairs = "; ".join(f"{k}: {v if isinstance(v, str) else json.dumps(v)}" for k, v in sorted(attrs.items()))
    what = f"{attrs['long_name']} ({attrs.get('units', 'm')})" if "long_name" in attrs else "DEM, heights in meters"
    return re.sub(r"[{}=]", lambda m: {"{": "(", "}": ")", "=": ":"}[m.group(0)], f"anisoterrain {what}. {pairs}")


#: Sample type -> ENVI ``data type`` code (ENVI documentation, "ENVI Header Files"): the floats of a
#: DEM, and the integers of labels and codes (flow layers).
DATA_TYPES = {"float32": 4, "float64": 5, "uint8": 1, "int16": 2, "int32": 3, "uint16": 12, "uint32": 13}


def _sample_type(dtype):
    """The name of ``dtype`` when it is one of :data:`DATA_TYPES`; a ValueError otherwise."""
    from .._shared.validate import check_choice

    try:
        name = np.dtype(dtype).name
    except TypeError:
        name = dtype
    return check_choice("dtype", name, tuple(DATA_TYPES))


def envi_header(raster, dtype="float32"):
    """The text of the ``.hdr`` of ``raster`` (``dtype`` samples, little-endian, band-sequential, north-up)."""
    code = DATA_TYPES[_sample_type(dtype)]
    rows, cols = raster.shape
    encoded = base64.urlsafe_b64encode(attrs_to_json(raster.attrs).encode()).decode().rstrip("=")
    lines = [
        "ENVI",
        f"description = {{{_description(raster.attrs)}}}",
        f"samples = {cols}",
        f"lines = {rows}",
        "bands = 1",
        "header offset = 0",
        "file type = ENVI Standard",
        f"data type = {code}",
        "interleave = bsq",
        "byte order = 0",
        *_map_info(raster),
        f"band names = {{{raster.name}}}",
        f"anisoterrain attrs = {encoded}",
    ]
    return "\n".join(lines) + "\n"


def write_envi(path, raster, *, force=False, dtype="float32"):
    """Write ``NAME.dat`` and ``NAME.hdr`` for ``path`` = ``NAME.hdr`` or ``NAME.dat``.

    ``dtype``: the samples' type in the data file, "float32" (default, as GeoTIFF), "float64", or an
    integer type of :data:`DATA_TYPES` (labels and codes).
    """
    header = envi_header(raster, dtype)  # checks dtype before any file is opened
    with atomic_outputs(envi_paths(path), force=force) as (data_tmp, header_tmp):
        np.asarray(raster.heights, dtype=np.dtype(_sample_type(dtype)).newbyteorder("<"))[::-1].tofile(data_tmp)
        header_tmp.write_text(header)


def _data_file(path):
    """The data file next to a header (or the path itself when it is not a header)."""
    path = Path(path)
    if path.suffix.lower() != ".hdr":
        return path
    for ext in _DATA_EXTENSIONS:
        candidate = path.with_suffix(ext)
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(
        f"no ENVI data file for {path} (looked for {', '.join(e or 'no extension' for e in _DATA_EXTENSIONS)})"
    )


def _check_size(data, src):
    """Refuse a data file shorter (or longer) than its header says: GDAL reads the missing samples
    of a truncated file as zeros, which would be analysed as terrain."""
    offset = int(float(src.tags(ns="ENVI").get("header_offset", 0) or 0))
    expected = offset + src.width * src.height * src.count * np.dtype(src.dtypes[0]).itemsize
    size = Path(data).stat().st_size
    if size != expected:
        raise AnisoterrainError(
            f"{data} holds {size} bytes but its header says {src.height} lines x {src.width} samples x {src.count} "
            f"bands of {src.dtypes[0]} ({expected} bytes with the header offset): the file is "
            + ("truncated" if size < expected else "longer than its header")
        )


def read_envi(path, band=None):
    """Read an ENVI raster (given its ``.hdr`` or its data file) into a :class:`Raster`; ``band``
    (band 1 by default, a 1-based index or one of its ``band names``) as :func:`raster_from_dataset`."""
    import rasterio

    from .geotiff import raster_from_dataset

    data = _data_file(path)
    with rasterio.open(data, driver="ENVI") as src:
        _check_size(data, src)
        encoded = src.tags(ns="ENVI").get("anisoterrain_attrs")
        attrs = None
        if encoded:
            attrs = json.loads(base64.urlsafe_b64decode(encoded + "=" * (-len(encoded) % 4)))
        raster = raster_from_dataset(src, attrs=attrs, band=band)
    if attrs is None:
        raster.attrs = {}
    return raster
