"""The public generation API: a model, a shape and a seed in; a georeferenced DataArray out."""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from collections.abc import Mapping
from typing import ClassVar

import numpy as np
import xarray as xr

from .._shared.dask import require
from .._shared.errors import AnisoterrainError
from .._shared.options import LENGTH, Bounds, Choice, Options, Real, Rule, refuse_unknown, take
from .._shared.validate import check_choice, check_finite_result, check_int, check_seed, check_threads
from .._shared.validate import check_memory as _check_fits
from ..models.base import Model
from ..models.registry import model_from_dict
from .geometry import Geometry, check_window, check_world_scale, resolve_geometry
from .methods import METHODS
from .mpd import NETS

__all__ = ["GenerationSpec", "check_seed", "generate", "generate_array", "generate_dask", "regenerate"]

_DTYPES = ("float32", "float64")
#: The versions of the counter-based normal stream (the core's ``rng`` and ``philox32``): 1 is
#: Philox4x64-10 (the stream of every earlier release), 2 Philox4x32-10 in SIMD lanes.
STREAMS = (1, 2)


@dataclasses.dataclass(frozen=True)
class GenerationSpec(Options):
    """How and where :func:`generate` makes a terrain of a model: method, grid, window, scale.

    Parameters
    ----------
    method : {"mpd", "exact", "stein", "spectral", "fourier"}
        "mpd": random midpoint displacement (for a CFBS, eq 10 literally: the sum of two 1D MPD
        processes). "exact": a CFBS from two exact (Davies-Harte) fBm, rho = 0 only. "stein":
        Stein's (2002) exact isotropic fBm. "spectral": FFT spectral synthesis. "fourier": Fourier
        filtering with a spectrum fitted to any model's increment variance
        (:mod:`anisoterrain.generation.fourier`; the two-regime model's generator).
    net : {"triangle", "quad", "diamond-square"}
        The 2D MPD mesh (the paper uses the triangle net). Ignored by a CFBS and by the
        non-MPD methods.
    pixel_size : float
        Spacing of the points, meters (> 0; the paper's 2 m by default).
    window : (row, col, rows, cols), optional
        Compute only this part of the terrain, in points (rows, cols >= 1): anywhere in the
        world when ``world_scale`` is given, else inside the terrain's shape.
    dtype : {"float32", "float64"}
        Sample type of the heights.
    relief : float, optional
        Rescale the output linearly to span ``[0, relief]`` meters (> 0).
    reference_length : float, optional
        The models' reference length L, meters (> 0); by default the side of the coarsest MPD
        square (``world_scale * pixel_size``), the paper's unit-square normalization.
    world_scale : int, optional
        Spacing in points of the coarsest MPD lattice, a power of two from 1 to 2^40; by
        default the smallest that covers the shape.
    median_slope : float, optional
        Instead of ``relief``: rescale the heights so that the median slope is this many
        degrees, in (0, 90).
    stream : {1, 2}
        Version of the counter-based normal stream every draw comes from: 1, Philox4x64-10 (the
        stream of every earlier release, so old seeds give the same terrain), or 2,
        Philox4x32-10 computed in SIMD lanes with one 32-bit word per node (Salmon et al.
        2011), cheaper per node. The two give different terrains of the same statistics; the
        version is recorded in the attributes (``stream``) and :func:`regenerate` uses it.

    Examples
    --------
    >>> GenerationSpec(method="stein", pixel_size=10).pixel_size
    10.0
    >>> GenerationSpec(relief=-5)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: relief must be a finite number in [1e-09, 1e+09] (meters), got -5
    """

    method: str = "mpd"
    net: str = "triangle"
    pixel_size: float = 2.0
    window: tuple[int, int, int, int] | None = None
    dtype: str = "float32"
    relief: float | None = None
    reference_length: float | None = None
    world_scale: int | None = None
    median_slope: float | None = None
    stream: int = 1

    rules: ClassVar[Mapping[str, Rule]] = {
        "method": Choice(tuple(METHODS)),
        "net": Choice(tuple(NETS)),
        "pixel_size": Real(LENGTH, " (meters)"),
        "dtype": Choice(_DTYPES),
        "relief": Real(LENGTH, " (meters)", optional=True),
        "reference_length": Real(LENGTH, " (meters)", optional=True),
        "median_slope": Real(Bounds(0.0, 90.0, lo_open=True, hi_open=True), " degrees", optional=True),
        "stream": Choice(STREAMS),
    }

    def _check_together(self):
        if self.window is not None:
            object.__setattr__(self, "window", check_window(self.window))
        if self.world_scale is not None:
            object.__setattr__(self, "world_scale", check_world_scale(self.world_scale))
        if self.relief is not None and self.median_slope is not None:
            raise AnisoterrainError("give relief or median_slope, not both, got both")

    def geometry(self, shape) -> Geometry:
        """The :class:`~anisoterrain.generation.geometry.Geometry` of a terrain of ``shape``."""
        return resolve_geometry(
            shape,
            window=self.window,
            world_scale=self.world_scale,
            reference_length=self.reference_length,
            pixel_size=self.pixel_size,
        )


def generate_array(
    model, geometry: Geometry, *, seed, method="mpd", net="triangle", dtype="float32", threads=None, stream=1
):
    """Heights of ``geometry.window`` as a bare ndarray (no relief, no coordinates), drawn from
    normal stream version ``stream``."""
    if not isinstance(model, Model):
        raise AnisoterrainError(f"model must be an anisoterrain model (FBS, CFBS), got {type(model).__name__}")
    check_choice("method", method, METHODS)
    check_choice("net", net, NETS)
    check_choice("dtype", dtype, _DTYPES)
    threads = check_threads(threads)
    check_choice("stream", stream, STREAMS)
    how = dict(net=net, dtype=dtype, threads=threads, stream=stream)
    heights = METHODS[method](model, geometry, seed=check_seed(seed), **how)
    return check_finite_result(
        "heights",
        heights,
        f"the model's deviation over the window's extent overflows {dtype}: lower sigma, or give a reference "
        "length closer to the pixel size",
    )


def generate(model=None, shape=None, *, seed, spec=None, threads=None, progress=False, **keywords):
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
    spec : GenerationSpec, optional
        How and where: ``method``, ``net``, ``pixel_size``, ``window``, ``dtype``, ``relief``,
        ``reference_length``, ``world_scale``, ``median_slope`` (:class:`GenerationSpec`; the
        defaults: MPD on the triangle net at 2 m, float32, the whole shape, no rescaling).
    **keywords
        The fields of ``spec``, for a call without it (``generate(model, 65, seed=1,
        method="stein")``, as in earlier releases); not together with ``spec``.

        With ``window``, ``relief`` rescales to the window's own range, so the window then
        differs from the same part of a rescaled whole; use :func:`regenerate` with
        ``window=`` (which reuses the recorded scale) for that. ``median_slope`` is applied by
        :func:`slope_transform` (lowest point at 0); :func:`slope_statistics` measures the
        slopes of any terrain (``anisoterrain generate`` stores them as ``slope_median_deg``
        and ``slope_p90_deg``, :func:`slope_attrs`). An explicit ``world_scale`` makes each
        seed one unbounded world, of which every ``shape`` and ``window`` is a part.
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
    >>> spec = at.GenerationSpec(method="stein", pixel_size=10.0)
    >>> float(at.generate(at.FBS(0.7), 65, seed=1, spec=spec).attrs["pixel_size"])
    10.0
    """
    spec = take(GenerationSpec, spec, keywords, name="spec", function="generate")
    refuse_unknown("generate", keywords)
    geometry = spec.geometry(shape)
    check_memory(geometry.window[2:], spec.dtype)
    how = dict(seed=seed, method=spec.method, net=spec.net, dtype=spec.dtype, threads=threads, stream=spec.stream)
    heights = _generate_in_bands(model, geometry, **how) if progress else generate_array(model, geometry, **how)
    scale, offset = 1.0, 0.0
    if spec.relief is not None:
        scale, offset = relief_transform(heights, spec.relief)
        apply_relief(heights, scale, offset)
    elif spec.median_slope is not None:
        scale, offset = slope_transform(heights, spec.pixel_size, spec.median_slope)
        apply_relief(heights, scale, offset)
    attrs = generation_attrs(model, geometry, seed=seed, spec=spec, height_scale=scale, height_offset=offset)
    dem = to_dataarray(heights, geometry, pixel_size=spec.pixel_size, attrs=attrs)
    if spec.median_slope is not None:
        dem.attrs["median_slope_deg"] = float(spec.median_slope)
    return dem


#: Median slope (degrees) above which a terrain is reported as unrealistically steep: steeper than
#: the median slope of the steepest mountain ranges on Earth (about 30 degrees; e.g. the Himalaya
#: at 90 m resolution), and where a SAR at a typical 30-40 degree incidence sees much of the scene
#: in layover or shadow.
STEEP_MEDIAN_SLOPE_DEG = 30.0
#: Points sampled (whole rows) for the slope statistics of a large terrain.
SLOPE_SAMPLE_POINTS = 4_000_000


def _gradient_rows(heights, pixel_size, max_points=SLOPE_SAMPLE_POINTS):
    """|grad z| by central differences at the interior nodes of every k-th interior row (float64,
    k >= 1 the smallest step keeping at most ``max_points`` nodes), as one 1-D array."""
    heights = np.asarray(heights)
    rows, cols = heights.shape
    if rows < 3 or cols < 3:
        raise AnisoterrainError(f"slopes need at least 3 x 3 heights, got shape {heights.shape}")
    dx, dy = (pixel_size, pixel_size) if np.ndim(pixel_size) == 0 else pixel_size
    step = max(1, -(-(rows - 2) * (cols - 2) // max_points))
    out = []
    for i in range(1, rows - 1, step):
        above, row, below = (np.asarray(heights[k], dtype=np.float64) for k in (i - 1, i, i + 1))
        gx = (row[2:] - row[:-2]) / (2 * dx)
        gy = (below[1:-1] - above[1:-1]) / (2 * dy)
        out.append(np.hypot(gx, gy))
    grad = np.concatenate(out)
    return grad[np.isfinite(grad)]


def slope_statistics(heights, pixel_size):
    r"""Median and 90th percentile of the terrain slope, in degrees.

    The slope at a node is :math:`\arctan |\nabla z|`, the gradient by central differences
    (``(z[i, j+1] - z[i, j-1]) / (2 dx)`` and likewise along y) at the interior nodes; a terrain
    of more than :data:`SLOPE_SAMPLE_POINTS` nodes is sampled by whole rows.

    Parameters
    ----------
    heights : array_like (rows, cols)
        Heights in meters, at least 3 x 3.
    pixel_size : float or (dx, dy)
        Spacing in meters.

    Returns
    -------
    (float, float)
        (median, 90th percentile) in degrees.

    Examples
    --------
    >>> x = np.arange(5) * 2.0
    >>> plane = np.broadcast_to(x, (5, 5))  # 1 m up per meter east: 45 degrees everywhere
    >>> [round(v, 6) for v in slope_statistics(plane, 2.0)]
    [45.0, 45.0]
    """
    grad = _gradient_rows(heights, pixel_size)
    median, p90 = np.degrees(np.arctan(np.percentile(grad, [50, 90])))
    return float(median), float(p90)


def slope_attrs(heights, pixel_size):
    """``slope_median_deg`` and ``slope_p90_deg`` ("none" for fewer than 3 x 3 heights)."""
    if min(np.shape(heights)) < 3:
        return {"slope_median_deg": "none", "slope_p90_deg": "none"}
    median, p90 = slope_statistics(heights, pixel_size)
    return {"slope_median_deg": median, "slope_p90_deg": p90}


def slope_transform(heights, pixel_size, median_slope):
    r"""(scale, offset) such that ``heights * scale + offset`` has the median slope ``median_slope``
    degrees and its lowest point at 0.

    The slope is monotone in the gradient, so the median slope of the scaled terrain is
    :math:`\arctan(s \cdot \operatorname{median}|\nabla z|)`: ``s = tan(median_slope) / median|grad z|``
    (the same sample as :func:`slope_statistics`).
    """
    from .._shared.validate import check_number

    median_slope = check_number("median_slope", median_slope, 0.0, 90.0, lo_open=True, hi_open=True, unit=" degrees")
    median = float(np.median(_gradient_rows(heights, pixel_size)))
    if not median > 0:
        raise AnisoterrainError("median_slope cannot rescale a terrain whose median gradient is 0")
    scale = math.tan(math.radians(median_slope)) / median
    return scale, -float(np.nanmin(heights)) * scale


#: Memory a generation needs, as a multiple of its output (one coarser level, margins).
MEMORY_FACTOR = 1.3


def check_memory(shape, dtype, factor=MEMORY_FACTOR):
    """Refuse, before allocating anything, a job that would hold ``factor`` times a
    ``shape`` array of ``dtype`` and does not fit in the memory available now.

    Raises
    ------
    MemoryError
        Through :func:`anisoterrain._validate.check_memory`, suggesting chunked generation.
    """
    need = int(shape[0]) * int(shape[1]) * np.dtype(dtype).itemsize * float(factor)
    _check_fits(
        need,
        f"a {shape[0]} x {shape[1]} {dtype} terrain",
        "generate it in chunks instead (anisoterrain.generate_dask, or --chunk on the command line)",
    )


def _generate_in_bands(model, geometry, *, band_points=1 << 22, **how):
    """The window of ``geometry`` computed band by band under a progress bar (``how``: the
    keywords of :func:`generate_array`)."""
    from .._shared.progress import progress_bar

    rows, cols = geometry.window[2:]
    band = max(1, band_points // cols)
    out = np.empty((rows, cols), dtype=how["dtype"])
    if how["method"] != "mpd":  # the exact methods compute their whole domain at once
        return generate_array(model, geometry, **how)
    with progress_bar(rows, desc="generate", unit="row") as bar:
        for start in range(0, rows, band):
            count = min(band, rows - start)
            out[start : start + count] = generate_array(model, geometry.part(start, 0, count, cols), **how)
            bar.update(count)
    return out


def relief_transform(heights, relief):
    """(scale, offset) such that ``heights * scale + offset`` spans [0, relief]."""
    return relief_from_range(float(np.nanmin(heights)), float(np.nanmax(heights)), relief)


def relief_from_range(lo, hi, relief):
    """(scale, offset) that map [lo, hi] onto [0, relief] (also for chunked terrains)."""
    lo, hi = float(lo), float(hi)
    if not hi > lo:
        raise AnisoterrainError("relief cannot rescale a flat terrain (max == min)")
    scale = relief / (hi - lo)
    return scale, -lo * scale


def apply_relief(heights, scale, offset):
    """In place: ``heights = heights * scale + offset``, computed in float64 and stored back."""
    np.multiply(heights, scale, out=heights, casting="unsafe")
    np.add(heights, offset, out=heights, casting="unsafe")


def uses_net(model, method) -> bool:
    """Whether ``net`` matters: 2D MPD only (a CFBS's MPD is two 1D processes)."""
    return method == "mpd" and model.name not in ("CFBS", "Bands", "AFBF")


#: The fields of :class:`GenerationSpec` that :func:`generation_attrs` records.
_RECORDED = ("method", "net", "pixel_size", "dtype", "relief", "stream")


def generation_attrs(model, geometry, *, seed, spec=None, height_scale, height_offset, **keywords):
    """The attributes that make a terrain reproducible (flat, so every format can keep them).

    ``spec`` is the :class:`GenerationSpec` of the terrain, or its fields ``method``, ``net``,
    ``pixel_size``, ``dtype``, ``relief`` and ``stream`` as keywords (not both).
    """
    from .._shared.version import __version__

    spec = take(GenerationSpec, spec, keywords, name="spec", function="generation_attrs", only=_RECORDED)
    refuse_unknown("generation_attrs", keywords)
    method, net, pixel_size, dtype, relief, stream = (getattr(spec, key) for key in _RECORDED)
    return {
        "model": model.name,
        "model_params": json.dumps(model.params()),
        "seed": int(seed),
        # The version of the normal stream the draws came from (files without it used 1).
        "stream": int(stream),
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
        # The relief transform applied to the generator's output (heights = raw * scale + offset);
        # not the meters per count of a 16-bit file's sidecar (its top-level ``height_scale``).
        "relief_scale": float(height_scale),
        "relief_offset": float(height_offset),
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

    ``overrides`` replace keyword arguments (for example another ``window``; a ``spec``, a
    :class:`GenerationSpec`, replaces every recorded field of it, and is not given with them). A terrain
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
        seed = int(attrs["seed"])
        fields = dict(
            method=attrs["method"],
            net=attrs["net"] if attrs["net"] != "none" else "triangle",
            pixel_size=float(attrs["pixel_size"]),
            window=tuple(int(v) for v in attrs["window"]),
            dtype=attrs["dtype"],
            reference_length=float(attrs["reference_length_m"]),
            # The default world of a shape is recomputed the same; only an explicit one is passed.
            world_scale=int(attrs["world_scale"]) if int(attrs["explicit_world"]) else None,
            stream=int(attrs.get("stream", 1)),
        )
        shape = tuple(int(v) for v in attrs["shape"])
        relief = None if attrs["relief"] == "none" else float(attrs["relief"])
        # Files written before the rename call the relief transform height_scale / height_offset.
        scale = float(attrs["relief_scale"] if "relief_scale" in attrs else attrs["height_scale"])
        offset = float(attrs["relief_offset"] if "relief_offset" in attrs else attrs["height_offset"])
    except KeyError as missing:
        raise AnisoterrainError(f"these attributes were not written by anisoterrain.generate: no {missing}") from None
    overrides = dict(overrides)
    given = overrides.pop("spec", None)
    rescaled_anew = "relief" in overrides or "median_slope" in overrides
    if given is None:
        fields.update({key: overrides.pop(key) for key in GenerationSpec.keywords() if key in overrides})
        spec = GenerationSpec(**fields)
    else:  # a whole spec replaces the recorded one
        spec = take(GenerationSpec, given, overrides, name="spec", function="regenerate")
        rescaled_anew = spec.relief is not None or spec.median_slope is not None
    seed = overrides.pop("seed", seed)
    if rescaled_anew or (scale, offset) == (1.0, 0.0):
        return generate(model, shape, seed=seed, spec=spec, **overrides)
    dem = generate(model, shape, seed=seed, spec=spec, **overrides)
    apply_relief(dem.values, scale, offset)
    dem.attrs.update(relief=relief if relief is not None else "none", relief_scale=scale, relief_offset=offset)
    if "median_slope_deg" in attrs:
        dem.attrs["median_slope_deg"] = float(attrs["median_slope_deg"])
    return dem


# --- lazily, on Dask ---------------------------------------------------------------------


def generate_dask(model, shape, *, chunks, seed, spec=None, scheduler=None, **keywords):
    """Like :func:`anisoterrain.generate`, lazily: an xarray.DataArray backed by Dask.

    Parameters
    ----------
    chunks : int or (rows, cols)
        Chunk size in points. Each chunk is generated by the core's window generation.
    spec : GenerationSpec, optional
        As in ``generate`` (or its fields as keywords, not both); its ``method`` must be "mpd"
        (the exact methods compute their whole domain at once) and it has no ``median_slope``.
        A ``relief`` needs the global minimum and maximum, so the terrain is then generated
        twice: once (chunk by chunk, on ``scheduler``) for those, once when the result is
        computed.
    scheduler : optional
        Dask scheduler used for the relief pass (the result itself computes wherever you
        compute it).

    Other parameters are those of :func:`anisoterrain.generate`.

    Returns
    -------
    xarray.DataArray
        Computed with any scheduler, bit-identical to ``generate`` with the same arguments.

    Examples
    --------
    >>> import anisoterrain as at
    >>> lazy = at.generate_dask(at.FBS(0.5), 300, chunks=128, seed=1)
    >>> bool((lazy.compute() == at.generate(at.FBS(0.5), 300, seed=1)).all())
    True
    """
    chunked = tuple(key for key in GenerationSpec.keywords() if key != "median_slope")
    spec = take(GenerationSpec, spec, keywords, name="spec", function="generate_dask", only=chunked)
    refuse_unknown("generate_dask", keywords)
    da = require("dask.array", "chunked generation")
    if spec.method != "mpd":
        raise AnisoterrainError(
            f"method must be 'mpd' for chunked generation, got {spec.method!r} (it computes its whole domain at once)"
        )
    if spec.median_slope is not None:
        raise AnisoterrainError(
            f"median_slope must be None for chunked generation (it needs the whole terrain; give relief), "
            f"got {spec.median_slope!r}"
        )
    geometry = spec.geometry(shape)
    seed = check_seed(seed)
    # Validate model, net and dtype now (on a 1 x 1 window) rather than inside a worker.
    how = dict(method=spec.method, net=spec.net, dtype=spec.dtype, stream=spec.stream)
    generate_array(model, geometry.part(0, 0, 1, 1), seed=seed, **how)
    lazy = functools.partial(
        _lazy_heights, da, _chunk_sizes(chunks, geometry), model=model, geometry=geometry, seed=seed, spec=spec
    )
    scale, offset = 1.0, 0.0
    if spec.relief is not None:
        raw = lazy(1.0, 0.0)
        # The same arithmetic as generate()'s relief, so the bits agree.
        scale, offset = relief_from_range(*da.compute(raw.min(), raw.max(), scheduler=scheduler), spec.relief)
    attrs = generation_attrs(model, geometry, seed=seed, spec=spec, height_scale=scale, height_offset=offset)
    return to_dataarray(lazy(scale, offset), geometry, pixel_size=spec.pixel_size, attrs=attrs)


def _lazy_heights(da, chunks, scale, offset, *, model, geometry, seed, spec):
    """The Dask array of the window's heights, ``heights * scale + offset``, one window per chunk
    (``spec`` the :class:`GenerationSpec`: its net, dtype and stream)."""
    return da.map_blocks(
        functools.partial(
            _chunk_heights, model=model, geometry=geometry, seed=seed, spec=spec, scale=scale, offset=offset
        ),
        chunks=chunks,
        dtype=spec.dtype,
        meta=np.empty((0, 0), dtype=spec.dtype),
    )


def _chunk_heights(block_info=None, *, model, geometry, seed, spec, scale, offset):
    """One chunk: the window of the world that ``block_info`` places it at (by MPD)."""
    (r0, r1), (c0, c1) = block_info[None]["array-location"]
    part = geometry.part(r0, c0, r1 - r0, c1 - c0)
    how = dict(method="mpd", net=spec.net, dtype=spec.dtype, stream=spec.stream, threads=1)
    heights = generate_array(model, part, seed=seed, **how)
    if scale != 1.0 or offset != 0.0:
        apply_relief(heights, scale, offset)
    return heights


def _chunk_sizes(chunks, geometry):
    """Dask's chunk sizes of the window from ``N`` or ``(rows, cols)``, each an integer >= 1."""
    if isinstance(chunks, (str, bytes)) or not hasattr(chunks, "__iter__"):
        chunks = (chunks, chunks)
    sizes = tuple(chunks)
    if len(sizes) != 2:
        raise AnisoterrainError(f"chunks must be N or (rows, cols), got {chunks!r}")
    rows, cols = geometry.window[2:]
    crow, ccol = (check_int("chunks", c, minimum=1) for c in sizes)
    return _split(rows, min(crow, rows)), _split(cols, min(ccol, cols))


def _split(total, size):
    """Dask chunk sizes along an axis of ``total`` points: full chunks of ``size``, then the rest."""
    full, rest = divmod(total, size)
    return (size,) * full + ((rest,) if rest else ())
