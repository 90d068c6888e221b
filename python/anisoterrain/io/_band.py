"""The band of a multi-band input: a 1-based index (as in GDAL and rasterio) or a band's name.

:func:`band_index` is the one check of a ``band`` value, shared by every reader
(:func:`anisoterrain.io.read_dem`) and by :func:`anisoterrain.grid.as_grid`;
:func:`band_names` lists the bands of a file without reading its samples.

- GeoTIFF and ENVI: the raster bands; a band's name is its description (GDAL's, the ENVI
  ``band names``), ``band_K`` when it has none (the names :func:`read_geotiff_bands` gives);
- NetCDF and Zarr: the 2D data variables, in the file's order, by their names;
- ``.npy``, ``.png`` and ``.r16``: one band, without a name.
"""

from __future__ import annotations

from .._shared.errors import AnisoterrainError

__all__ = ["band_index", "raster_band_names"]


def raster_band_names(src):
    """The names of the bands of an open rasterio dataset: descriptions, ``band_K`` without one."""
    return tuple(d or f"band_{k}" for k, d in enumerate(src.descriptions, start=1))


def band_index(band, names, source):
    """The 0-based index of ``band`` among ``names`` (the bands of the input ``source``).

    Parameters
    ----------
    band : int, str or None
        A 1-based index, or one of ``names``; None is band 1.
    names : sequence of str or None
        The bands' names, in order (``(None,)`` for a format of one band without a name).
    source : str
        The input, for the message.

    Raises
    ------
    ValueError
        ``band`` out of range or not a name, naming the input and its bands, e.g. ``input
        scene.tif has 3 bands (sigma0_db, layover, shadow): band must be 1 to 3 or one of those
        names, got 4``.

    Examples
    --------
    >>> band_index("layover", ("sigma0_db", "layover", "shadow"), "scene.tif")
    1
    >>> band_index(3, ("sigma0_db", "layover", "shadow"), "scene.tif")
    2
    """
    from .._shared.validate import check_choice, check_int

    names = tuple(names)
    count = len(names)
    if band is None:
        return 0
    try:
        if isinstance(band, str):
            return names.index(check_choice("band", band, [n for n in names if n is not None]))
        return check_int("band", band, minimum=1, maximum=count) - 1
    except ValueError:
        listed = f" ({', '.join(names)})" if any(n is not None for n in names) else ""
        if count == 1:
            what = f"has one band{listed}: band must be 1{' or its name' if listed else ''}"
        else:
            what = f"has {count} bands{listed}: band must be 1 to {count} or one of those names"
        raise AnisoterrainError(f"input {source} {what}, got {band!r}") from None
