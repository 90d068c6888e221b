"""The public generation API: a model, a shape and a seed in; a georeferenced DataArray out."""

from __future__ import annotations

import json
import math
import operator

import numpy as np
import xarray as xr

from .generators import METHODS
from .generators.geometry import Geometry, resolve_geometry
from .generators.mpd import NETS
from .models import Model, model_from_dict

__all__ = ["generate", "generate_array", "regenerate", "check_seed"]

_DTYPES = ("float32", "float64")


def check_seed(seed) -> int:
    """An integer seed in [0, 2^64); anything else is a ValueError."""
    try:
        value = operator.index(seed)
    except TypeError:
        raise ValueError(f"seed must be an integer in [0, 2^64), got {seed!r}") from None
    if not 0 <= value < 1 << 64:
        raise ValueError(f"seed must be an integer in [0, 2^64), got {seed!r}")
    return value


def check_positive(name, value, unit=""):
    number = float(value)
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"{name} must be a finite number > 0{unit}, got {value!r}")
    return number


def generate_array(model, geometry: Geometry, *, seed, method="mpd", net="triangle", dtype="float32", threads=None):
    """Heights of ``geometry.window`` as a bare ndarray (no relief, no coordinates)."""
    if not isinstance(model, Model):
        raise ValueError(f"model must be an anisoterrain model (FBS, CFBS), got {type(model).__name__}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    if net not in NETS:
        raise ValueError(f"net must be one of {sorted(NETS)}, got {net!r}")
    if dtype not in _DTYPES:
        raise ValueError(f"dtype must be 'float32' or 'float64', got {dtype!r}")
    if threads is not None and (operator.index(threads) < 1):
        raise ValueError(f"threads must be >= 1, got {threads!r}")
    return METHODS[method](model, geometry, seed=check_seed(seed), net=net, dtype=dtype, threads=threads)


def generate(
    model,
    shape,
    *,
    seed,
    method="mpd",
    net="triangle",
    pixel_size=2.0,
    window=None,
    dtype="float32",
    relief=None,
    reference_length=None,
    world_scale=None,
    threads=None,
    progress=False,
):
    """Generate a fractal terrain.

    Parameters
    ----------
    model : FBS or CFBS
        The terrain model; its increment variance defines every displacement.
    shape : int or (rows, cols)
        Size of the terrain in points.
    seed : int
        Seed in [0, 2^64). Every random draw is a pure function of (seed, process, node
        coordinates), so the same arguments give the same bits on any machine and thread count.
    method : {"mpd", "exact", "stein", "spectral"}
        "mpd": random midpoint displacement (for a CFBS, eq 10 literally: the sum of two 1D MPD
        processes). "exact": a CFBS from two exact (Davies-Harte) fBm, rho = 0 only. "stein":
        Stein's (2002) exact isotropic fBm. "spectral": FFT spectral synthesis.
    net : {"triangle", "quad", "diamond-square"}
        The 2D MPD mesh (the paper uses the triangle net). Ignored by a CFBS and by the
        non-MPD methods.
    pixel_size : float
        Spacing of the points in meters (the paper's 2 m by default).
    window : (row, col, rows, cols), optional
        Compute only this part of the terrain of ``shape`` (anywhere in the world when
        ``world_scale`` is given); it equals the same part cut from the whole.
    dtype : {"float32", "float64"}
    relief : float, optional
        Rescale the output linearly to span ``[0, relief]`` meters. With ``window`` that is the
        window's own range, so the window then differs from the same part of a rescaled whole;
        use :func:`regenerate` with ``window=`` (which reuses the recorded scale) for that.
    reference_length : float, optional
        The models' reference length L in meters; by default the side of the coarsest MPD
        square (``world_scale * pixel_size``), the paper's unit-square normalization.
    world_scale : int, optional
        Spacing in pixels of the coarsest MPD lattice, a power of two. By default the smallest
        that covers ``shape`` (one MPD square, as in the paper). Given explicitly, each seed
        defines one unbounded world, of which every ``shape`` and ``window`` is a part.
    threads : int, optional
        Number of worker threads (all cores by default). Never changes the result.
    progress : bool
        Show a progress bar on stderr. The terrain is then computed in bands of rows, each a
        window of the whole, which gives the same bits.

    Returns
    -------
    xarray.DataArray
        Heights in meters, dims ``("y", "x")``, coordinates in meters (``x = col * pixel_size``,
        ``y = row * pixel_size``), and attributes that record everything needed to regenerate
        it (see :func:`regenerate`).

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.FBS(0.7), 65, seed=1)
    >>> dem.shape, str(dem.dtype)
    ((65, 65), 'float32')
    >>> bool((at.generate(at.FBS(0.7), 65, seed=1, window=(8, 8, 4, 4)) == dem[8:12, 8:12]).all())
    True
    """
    pixel_size = check_positive("pixel_size", pixel_size, " (meters)")
    geometry = resolve_geometry(
        shape, window=window, world_scale=world_scale, reference_length=reference_length, pixel_size=pixel_size
    )
    check_memory(geometry.window[2:], dtype)
    if progress:
        heights = _generate_in_bands(model, geometry, seed=seed, method=method, net=net, dtype=dtype, threads=threads)
    else:
        heights = generate_array(model, geometry, seed=seed, method=method, net=net, dtype=dtype, threads=threads)
    scale, offset = 1.0, 0.0
    if relief is not None:
        relief = check_positive("relief", relief, " (meters)")
        scale, offset = relief_transform(heights, relief)
        apply_relief(heights, scale, offset)
    return to_dataarray(
        heights,
        geometry,
        pixel_size=pixel_size,
        attrs=generation_attrs(
            model,
            geometry,
            seed=seed,
            method=method,
            net=net,
            pixel_size=pixel_size,
            dtype=dtype,
            relief=relief,
            height_scale=scale,
            height_offset=offset,
        ),
    )


#: Memory a generation needs, as a multiple of its output (one coarser level, margins).
MEMORY_FACTOR = 1.3


def available_memory() -> int:
    """Bytes of memory available now (MemAvailable on Linux, physical pages elsewhere)."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    import os

    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


#: Share of the available memory a job may plan to use (the rest is headroom for the
#: interpreter, the libraries and whatever else the machine runs).
MEMORY_HEADROOM = 0.85


def check_memory(shape, dtype, factor=MEMORY_FACTOR):
    """Refuse, before allocating anything, a job that would hold ``factor`` times a
    ``shape`` array of ``dtype`` and does not fit in the memory available now."""
    need = int(shape[0]) * int(shape[1]) * np.dtype(dtype).itemsize * float(factor)
    have = available_memory() * MEMORY_HEADROOM
    if need > have:
        raise MemoryError(
            f"a {shape[0]} x {shape[1]} {dtype} terrain needs about {need / 2**30:.1f} GiB in memory and "
            f"{have / 2**30:.1f} GiB can be used; generate it in chunks instead "
            "(anisoterrain.generate_dask, or --chunk on the command line)"
        )


def _generate_in_bands(model, geometry, *, seed, method, net, dtype, threads, band_points=1 << 22):
    """The window of ``geometry`` computed band by band under a progress bar."""
    import sys

    from tqdm.auto import tqdm

    rows, cols = geometry.window[2:]
    band = max(1, band_points // cols)
    out = np.empty((rows, cols), dtype=dtype)
    if method != "mpd":  # the exact methods compute their whole domain at once
        return generate_array(model, geometry, seed=seed, method=method, net=net, dtype=dtype, threads=threads)
    with tqdm(total=rows, desc="generate", unit="row", file=sys.stderr, leave=False) as bar:
        for start in range(0, rows, band):
            count = min(band, rows - start)
            part = geometry.part(start, 0, count, cols)
            out[start : start + count] = generate_array(
                model, part, seed=seed, method=method, net=net, dtype=dtype, threads=threads
            )
            bar.update(count)
    return out


def relief_transform(heights, relief):
    """(scale, offset) such that ``heights * scale + offset`` spans [0, relief]."""
    return relief_from_range(float(np.nanmin(heights)), float(np.nanmax(heights)), relief)


def relief_from_range(lo, hi, relief):
    """(scale, offset) that map [lo, hi] onto [0, relief] (also for chunked terrains)."""
    lo, hi = float(lo), float(hi)
    if not hi > lo:
        raise ValueError("relief cannot rescale a flat terrain (max == min)")
    scale = relief / (hi - lo)
    return scale, -lo * scale


def apply_relief(heights, scale, offset):
    """In place: ``heights = heights * scale + offset``, computed in float64 and stored back."""
    np.multiply(heights, scale, out=heights, casting="unsafe")
    np.add(heights, offset, out=heights, casting="unsafe")


def uses_net(model, method) -> bool:
    """Whether ``net`` matters: 2D MPD only (a CFBS's MPD is two 1D processes)."""
    return method == "mpd" and model.name not in ("CFBS", "Bands", "AFBF")


def generation_attrs(model, geometry, *, seed, method, net, pixel_size, dtype, relief, height_scale, height_offset):
    """The attributes that make a terrain reproducible (flat, so every format can keep them)."""
    from . import __version__

    return {
        "model": model.name,
        "model_params": json.dumps(model.params()),
        "seed": int(seed),
        "method": method,
        "net": net if uses_net(model, method) else "none",
        "shape": list(geometry.shape),
        "window": list(geometry.window),
        "world_scale": int(geometry.world_scale),
        "explicit_world": int(geometry.explicit_world),
        "reference_length_m": float(geometry.reference_length * pixel_size),
        "pixel_size": float(pixel_size),
        "dtype": dtype,
        "relief": float(relief) if relief is not None else "none",
        "height_scale": float(height_scale),
        "height_offset": float(height_offset),
        "units": "m",
        "anisoterrain_version": __version__,
    }


def to_dataarray(heights, geometry, *, pixel_size, attrs):
    row0, col0, rows, cols = geometry.window
    return xr.DataArray(
        heights,
        dims=("y", "x"),
        coords={
            "y": (row0 + np.arange(rows)) * pixel_size,
            "x": (col0 + np.arange(cols)) * pixel_size,
        },
        name="height",
        attrs=attrs,
    )


def regenerate(attrs, **overrides):
    """Generate again from the attributes of a terrain made by :func:`generate`.

    ``overrides`` replace keyword arguments (for example another ``window``). A terrain
    rescaled by ``relief`` is rescaled with its recorded height scale and offset, so any
    window of it matches the original (a fresh ``relief=`` override rescales anew).

    >>> import anisoterrain as at
    >>> dem = at.generate(at.CFBS(0.3, 0.6), (33, 40), seed=5, relief=100.0)
    >>> bool((at.regenerate(dem.attrs) == dem).all())
    True
    >>> bool((at.regenerate(dem.attrs, window=(3, 4, 5, 6)) == dem[3:8, 4:10]).all())
    True
    """
    attrs = dict(getattr(attrs, "attrs", attrs))
    try:
        model = model_from_dict(json.loads(attrs["model_params"]))
        kwargs = dict(
            seed=int(attrs["seed"]),
            method=attrs["method"],
            net=attrs["net"] if attrs["net"] != "none" else "triangle",
            pixel_size=float(attrs["pixel_size"]),
            window=tuple(int(v) for v in attrs["window"]),
            dtype=attrs["dtype"],
            reference_length=float(attrs["reference_length_m"]),
            # The default world of a shape is recomputed the same; only an explicit one is passed.
            world_scale=int(attrs["world_scale"]) if int(attrs["explicit_world"]) else None,
        )
        shape = tuple(int(v) for v in attrs["shape"])
        relief = None if attrs["relief"] == "none" else float(attrs["relief"])
        scale, offset = float(attrs["height_scale"]), float(attrs["height_offset"])
    except KeyError as missing:
        raise ValueError(f"these attributes were not written by anisoterrain.generate: no {missing}") from None
    kwargs.update(overrides)
    if "relief" in overrides or relief is None:
        return generate(model, shape, **kwargs)
    dem = generate(model, shape, **kwargs)
    apply_relief(dem.values, scale, offset)
    dem.attrs.update(relief=relief, height_scale=scale, height_offset=offset)
    return dem
