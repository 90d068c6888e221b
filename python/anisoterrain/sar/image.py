"""SAR image simulation from a DEM: facet accumulation in (azimuth, slant range) cells.

Every node of the DEM is the centre of a facet of dx x dy on the ground, with the normal of the
surface there (central differences). A facet that is neither shadowed nor turned away from the
sensor returns the power sigma0(theta_loc) * A, with A its true surface area and sigma0 from a
backscatter model (times an optional per-node strength, for land cover). The power goes into
the (azimuth, slant range) cells the facet covers: the facet's footprint in each coordinate,
[min, max] over its four corners, is spread with bilinear (tent) weights, i.e. the bilinear
weights w(t) = max(0, 1 - |t - k|) of cell k integrated over the footprint and divided by its
width. A footprint that shrinks to a point gets plain bilinear weights; footprints that tile
flat ground give every cell exactly its share, so a flat DEM gives a uniform image even where
one facet covers several cells (slopes facing away) or several facets one cell (foreshortening).
The DEM is extended by an odd reflection as far as the edge cells need to be fully covered;
those border facets only complete the edge cells and share the masks of the nearest DEM node.

Per cell (Small 2011, with the slant-range reference area A_beta = delta_azimuth * delta_range):

* beta0 = sum(sigma0 A) / A_beta (radar brightness);
* sigma0 = beta0 sin(phi_ref), phi_ref the look angle of the cell on the reference plane
  (the flat-earth, "ellipsoid" normalization; equal to the backscatter model on flat ground);
* gamma0 = beta0 A_beta / sum(A_gamma) = sum(sigma0 A) / sum(A_gamma), A_gamma the facets' area
  projected onto the plane perpendicular to the look direction (terrain flattening); on flat
  ground sum(A_gamma) / A_beta = cot(phi).

``geometry="slant"`` returns the cells; ``geometry="ground"`` samples them (bilinearly) at every
DEM node's own azimuth and slant range, the way terrain-geocoded products are made, so layover
shows on every node that shares a cell and shadow holds what its cells received.

References
----------
Small, D. (2011). Flattening gamma: radiometric terrain correction for SAR imagery. IEEE
Trans. Geosci. Remote Sens. 49(8), 3081-3093.
Holecz, F., Meier, E., Piesbergen, J., Nuesch, D. & Moreira, J. (1994). Rigorous derivation of
backscattering coefficients. CEOS SAR Calibration Workshop (area normalization by facets).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.options import (
    COORDINATE,
    LENGTH,
    Choice,
    Integer,
    Options,
    Real,
    Rule,
    Seed,
    refuse_unknown,
    take,
)
from .._shared.validate import check_array, check_positive
from ._checks import dem_array
from ._fused import _grid_from_extents, border_width
from .backscatter import Surface, resolve_model
from .geometry import (
    LAYOVER,
    SHADOW,
    Placement,
    RangeLines,
    Sensor,
    _lattice_spacing,
    _sensor_attrs,
    horizontal_coordinates,
    node_geometry,
    radar_masks,
    sensor_and_pixel_size,
)
from .speckle import apply_speckle

__all__ = ["GEOMETRIES", "RADIOMETRY", "ImageSpec", "SlantImage", "simulate", "slant_image", "to_db"]

#: The radiometric normalizations.
RADIOMETRY = ("beta0", "sigma0", "gamma0")
#: The output geometries.
GEOMETRIES = ("ground", "slant")

#: The fields of :class:`ImageSpec` that :func:`slant_image` takes (the cells, not the product).
_CELL_FIELDS = ("range_spacing", "azimuth_spacing", "reference_height")


@dataclasses.dataclass(frozen=True)
class ImageSpec(Options):
    """The image :func:`simulate` makes of a DEM: its normalization, speckle, geometry and cells.

    Parameters
    ----------
    radiometry : {"sigma0", "beta0", "gamma0"}
        Normalization of ``intensity`` (the module docstring; Small 2011).
    looks : int, optional
        Number of looks L (>= 1) of multiplicative Gamma(L, 1/L) speckle; None for none.
    seed : int
        Seed of the speckle, in [0, 2^64) (process 7; reproducible, windows of a DEM share it).
    geometry : {"ground", "slant"}
        "ground": on the DEM's grid; "slant": on the (azimuth, slant range) cells.
    range_spacing, azimuth_spacing : float, optional
        Size of the slant cells, meters (> 0); by default ``range_spacing`` is the node spacing
        along the look direction times sin(incidence) and ``azimuth_spacing`` the node spacing
        along the flight direction.
    reference_height : float, optional
        Height of the reference plane, meters (the DEM's mean height by default).

    Examples
    --------
    >>> ImageSpec(radiometry="gamma0", looks=4).looks
    4
    >>> ImageSpec(looks=0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: looks must be an integer >= 1, got 0
    """

    radiometry: str = "sigma0"
    looks: int | None = None
    seed: int = 0
    geometry: str = "ground"
    range_spacing: float | None = None
    azimuth_spacing: float | None = None
    reference_height: float | None = None

    rules: ClassVar[Mapping[str, Rule]] = {
        "radiometry": Choice(RADIOMETRY),
        "geometry": Choice(GEOMETRIES),
        "looks": Integer(minimum=1, optional=True),
        "seed": Seed(),
        "range_spacing": Real(LENGTH, " (meters)", optional=True),
        "azimuth_spacing": Real(LENGTH, " (meters)", optional=True),
        "reference_height": Real(COORDINATE, " (meters)", optional=True),
    }


_POINT = 1e-6  # footprints narrower than this (in cells) get point bilinear weights


def _tent_cdf(x):
    """Integral of the tent max(0, 1 - |t|) from -inf to x."""
    x = np.clip(x, -1.0, 1.0)
    return np.where(x < 0.0, 0.5 * (1.0 + x) ** 2, 1.0 - 0.5 * (1.0 - x) ** 2)


def footprint_weights(lo, hi, k):
    """Weight of cell ``k`` for a uniform footprint [lo, hi] (in cells): the mean of the tent
    max(0, 1 - |t - k|) over the footprint; the tent at its centre for a point footprint.

    For any footprint the weights of all cells sum to 1.

    Examples
    --------
    >>> [float(footprint_weights(np.array([2.5]), np.array([3.5]), k)[0]) for k in (2, 3, 4)]
    [0.125, 0.75, 0.125]
    """
    width = hi - lo
    point = width < _POINT
    spread = (_tent_cdf(hi - k) - _tent_cdf(lo - k)) / np.where(point, 1.0, width)
    tent = np.maximum(0.0, 1.0 - np.abs(0.5 * (lo + hi) - k))
    return np.where(point, tent, spread)


@dataclasses.dataclass
class SlantImage:
    """Sums over the (azimuth, slant range) cells and the grid that holds them.

    ``power`` = sum(sigma0 A), ``projected`` = sum(A_gamma), ``cover`` = sum of the facets'
    ground areas (all valid facets, lit or not), ``incidence`` = sum(theta_loc * ground area),
    ``layover``/``shadow`` = ground area of the facets with that mask bit (these three None
    unless asked for); each facet weighted by its footprint weights. Cell (i, k) is at azimuth ``azimuth0 + i * azimuth_spacing`` and
    slant range ``range0 + k * range_spacing``.
    """

    power: np.ndarray
    projected: np.ndarray
    cover: np.ndarray
    incidence: np.ndarray
    layover: np.ndarray
    shadow: np.ndarray
    azimuth0: float
    range0: float
    azimuth_spacing: float
    range_spacing: float
    sensor: Sensor
    geometry: object  # NodeGeometry of the DEM's own nodes

    @property
    def reference_area(self):
        """A_beta = azimuth spacing x slant-range spacing."""
        return self.azimuth_spacing * self.range_spacing

    @property
    def slant_ranges(self):
        return self.range0 + np.arange(self.power.shape[1]) * self.range_spacing

    @property
    def azimuths(self):
        return self.azimuth0 + np.arange(self.power.shape[0]) * self.azimuth_spacing

    @property
    def reference_look_angle(self):
        """Look angle of every range cell on the reference plane: arccos((H - z_ref) / R)."""
        depth = self.sensor.altitude - self.geometry.reference_height
        return np.arccos(np.clip(depth / self.slant_ranges, -1.0, 1.0))

    @property
    def reference_ground_range(self):
        """Flat-earth ground range of every range cell on the reference plane."""
        depth = self.sensor.altitude - self.geometry.reference_height
        return np.sqrt(np.maximum(self.slant_ranges**2 - depth**2, 0.0))

    def radiometry(self, kind):
        """beta0, sigma0 or gamma0 of every cell (NaN where no facet falls)."""
        empty = self.cover <= 0
        with np.errstate(invalid="ignore", divide="ignore"):
            beta0 = self.power / self.reference_area
            if kind == "beta0":
                out = beta0
            elif kind == "sigma0":
                out = beta0 * np.sin(self.reference_look_angle)[None, :]
            else:
                out = np.where(self.projected > 0, self.power / self.projected, 0.0)
        return np.where(empty, np.nan, out)

    def illuminated_area(self):
        """sum(A_gamma) / A_beta of every cell (cot(phi) on flat ground; NaN where empty)."""
        return np.where(self.cover > 0, self.projected / self.reference_area, np.nan)


def check_strength(strength, shape):
    """A land-cover multiplier of sigma0 as float64 of the DEM's ``shape``, finite and >= 0
    (None stays None); a DataArray has its rows put in the order of increasing y, as the DEM's."""
    if strength is None:
        return None
    if hasattr(strength, "dims"):
        strength = dem_array(strength, pixel_size=1.0)[0]
    strength = np.asarray(strength, dtype=np.float64)
    if strength.shape != shape:
        raise AnisoterrainError(f"strength must have the DEM's shape {shape}, got {strength.shape}")
    return check_array("strength", strength, lo=0.0)


def slant_image(heights, dx, dy, sensor, *, surface=None, image=None, cell_details=True, **keywords):
    """Accumulate the facets of ``heights`` into (azimuth, slant range) cells.

    ``heights`` is a bare array with spacings dx, dy, seen by a :class:`Sensor`; ``surface`` a
    :class:`~anisoterrain.sar.backscatter.Surface` (or its keywords ``backscatter``,
    ``backscatter_params``, ``strength``), ``image`` an :class:`ImageSpec` whose cells are used
    (or the keywords ``range_spacing``, ``azimuth_spacing``, ``reference_height``), as in
    :func:`simulate`; an object and its keywords are not taken together. ``cell_details`` False
    skips the cells' incidence and masks (``incidence``, ``layover`` and ``shadow`` are then
    None). Returns a :class:`SlantImage`.
    """
    surface = take(Surface, surface, keywords, name="surface", function="slant_image")
    image = take(ImageSpec, image, keywords, name="image", function="slant_image", only=_CELL_FIELDS)
    refuse_unknown("slant_image", keywords)
    model = resolve_model(surface.backscatter, surface.backscatter_params)
    strength = check_strength(surface.strength, heights.shape)
    azimuth_spacing, range_spacing = _cell_spacings(sensor, dx, dy, image.azimuth_spacing, image.range_spacing)
    reference_height = image.reference_height
    if reference_height is None:
        reference_height = float(heights[np.isfinite(heights)].mean())
    rows, cols = heights.shape
    centre = ((cols - 1) / 2 * dx, (rows - 1) / 2 * dy)
    nadir = (sensor.altitude - reference_height) * math.tan(math.radians(sensor.incidence))
    pad = border_width(heights, dx, dy, sensor, nadir, centre, range_spacing, azimuth_spacing)
    padded = np.pad(heights, pad + 1, mode="reflect", reflect_type="odd")
    placement = Placement(reference_height, offset=(-pad - 1, -pad - 1), centre=centre)
    geo = node_geometry(padded, dx, dy, sensor, placement=placement, masks=False)
    facets, own = _facets_and_nodes(geo, heights, dx, dy, sensor, pad)
    corners = _corner_coordinates(padded, dx, dy, sensor, centre, geo.nadir_distance, pad)
    grid = _slant_grid(own, azimuth_spacing, range_spacing)
    values = _facet_values(facets, model, strength, pad, dx * dy, cell_details)
    totals = [np.zeros((grid.n_azimuth, grid.n_range)) for _ in values]
    _accumulate_bands(totals, values, facets.valid, corners, grid, sensor)
    power, projected, cover_sum, incidence, layover, shadow = totals + [None] * (6 - len(totals))
    return SlantImage(
        power=power,
        projected=projected,
        cover=cover_sum,
        incidence=incidence,
        layover=layover,
        shadow=shadow,
        azimuth0=grid.azimuth0,
        range0=grid.range0,
        azimuth_spacing=azimuth_spacing,
        range_spacing=range_spacing,
        sensor=sensor,
        geometry=own,
    )


def _cell_spacings(sensor, dx, dy, azimuth_spacing, range_spacing):
    """The slant cells' (azimuth, range) size in meters, checked; by default the node spacing
    along the flight and the node spacing along the look times sin(incidence)."""
    if azimuth_spacing is None:
        azimuth_spacing = _lattice_spacing(sensor.flight, dx, dy)
    if range_spacing is None:
        range_spacing = _lattice_spacing(sensor.look, dx, dy) * math.sin(math.radians(sensor.incidence))
    return (
        check_positive("azimuth_spacing", azimuth_spacing, " (meters)"),
        check_positive("range_spacing", range_spacing, " (meters)"),
    )


def _facets_and_nodes(geo, heights, dx, dy, sensor, pad):
    """The facets (the padded grid less its outer ring) and the DEM's own nodes, with masks.

    The masks come from the DEM alone (terrain beyond it hides nothing); the border facets,
    there only to complete the edge cells, take the mask of their nearest DEM node.
    """
    facets = geo.crop(1)
    own = geo.crop(pad + 1)
    lines = RangeLines(heights, (dx, dy))
    own.mask[...] = radar_masks(
        own.azimuth, own.ground_range, own.look_angle, own.slant_range, sensor, valid=own.valid, lines=lines
    )
    facets.mask[...] = np.pad(own.mask, pad, mode="edge")
    return facets, own


def _corner_coordinates(padded, dx, dy, sensor, centre, nadir_distance, pad):
    """(azimuth, slant range) of the corners between the nodes of the padded grid: the corners
    of the facets, their heights the mean of the four nodes around them."""
    corner_heights = 0.25 * (padded[:-1, :-1] + padded[1:, :-1] + padded[:-1, 1:] + padded[1:, 1:])
    corner_az, corner_ground = horizontal_coordinates(
        corner_heights.shape,
        dx,
        dy,
        sensor,
        centre=centre,
        nadir_distance=nadir_distance,
        offset=(-pad - 0.5, -pad - 0.5),
    )
    return corner_az, np.hypot(corner_ground, sensor.altitude - corner_heights)


def _slant_grid(own, azimuth_spacing, range_spacing):
    """The cells that span the DEM's own nodes, from the nearest and first node on."""
    azimuth = own.azimuth[own.valid]
    extents = (azimuth.min(), azimuth.max(), 0.0, 0.0, np.nanmin(own.slant_range), np.nanmax(own.slant_range))
    return _grid_from_extents(extents, azimuth_spacing, range_spacing)


def _facet_values(facets, model, strength, pad, ground_area, cell_details):
    """What every facet adds to its cells: sigma0 A and A_gamma where lit, its ground area, and
    with ``cell_details`` its incidence times area and its layover and shadow areas."""
    lit = facets.valid & ((facets.mask & SHADOW) == 0) & (facets.cos_local > 0)
    sigma0 = model(np.where(lit, facets.local_incidence, 0.0))
    if strength is not None:
        sigma0 = sigma0 * np.pad(strength, pad, mode="edge")
    cover = np.where(facets.valid, ground_area, 0.0)
    values = [np.where(lit, sigma0 * facets.area, 0.0), np.where(lit, facets.projected_area, 0.0), cover]
    if cell_details:
        values += [
            np.where(facets.valid, facets.local_incidence, 0.0) * cover,
            np.where((facets.mask & LAYOVER) > 0, cover, 0.0),
            np.where((facets.mask & SHADOW) > 0, cover, 0.0),
        ]
    return values


def _accumulate_bands(totals, values, valid, corners, grid, sensor):
    """Splat the facets into ``totals`` with their footprint weights (:func:`footprint_weights`
    in both coordinates), in the Rust core: every azimuth row of cells is summed by one task,
    its facets in facet order, so the sums are the same for any number of threads.

    The facets of one azimuth row lie along the look direction; when that runs more along y
    than along x the arrays are handed over transposed, so that those facets are close in memory;
    for an axis-aligned look each row of facets is then one azimuth line, summed in range first.
    """
    from .._shared import _core

    corner_az, corner_range = corners
    ux, uy = sensor.look
    arrange = (lambda a: a.T) if abs(uy) > abs(ux) else (lambda a: a)
    spec = (grid.azimuth0, grid.range0, grid.azimuth_spacing, grid.range_spacing, grid.n_azimuth, grid.n_range)
    sums = _core.sar_accumulate(
        np.ascontiguousarray(arrange(corner_az), dtype=np.float64),
        np.ascontiguousarray(arrange(corner_range), dtype=np.float64),
        np.ascontiguousarray(arrange(valid), dtype=bool),
        [np.ascontiguousarray(arrange(v), dtype=np.float64) for v in values],
        spec,
        sensor.axis_aligned,  # then each arranged row is one azimuth line: sum lines first
    )
    for k, total in enumerate(totals):
        total += sums[:, k, :]


def to_db(intensity):
    """10 log10(intensity); NaN where the intensity is 0 (nothing received) or missing."""
    intensity = np.asarray(intensity, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(intensity > 0, 10.0 * np.log10(np.where(intensity > 0, intensity, 1.0)), np.nan)


class _CellSampler:
    """Bilinear sampling of cell arrays at every DEM node's own (azimuth, slant range), in the
    Rust core.

    Empty cells (NaN) take no part: the weights of the others are renormalized, and a node
    with no filled cell around it gets NaN.
    """

    def __init__(self, image, geo):
        n_a, n_r = image.power.shape
        self.grid = (image.azimuth0, image.range0, image.azimuth_spacing, image.range_spacing, n_a, n_r)
        self.azimuth = np.ascontiguousarray(geo.azimuth, dtype=np.float64)
        self.slant = np.ascontiguousarray(geo.slant_range, dtype=np.float64)
        self.valid = np.ascontiguousarray(geo.valid, dtype=bool)

    def __call__(self, cells):
        from .._shared import _core

        return _core.sar_sample_cells(
            self.azimuth, self.slant, self.valid, self.grid, np.ascontiguousarray(cells, dtype=np.float64)
        )


def simulate(dem, sensor=None, *, image=None, surface=None, pixel_size=None, **keywords):
    """Simulate the SAR image of a DEM seen by a side-looking radar over flat earth.

    The sensor, the image and the surface are option objects; each may be given instead as its
    fields, as keywords (``simulate(dem, altitude=..., looks=4, backscatter="cosine")``, as in
    earlier releases), but not both for the same object.

    Parameters
    ----------
    dem : Grid, ndarray or xarray.DataArray (rows, cols)
        Heights in meters; rows along ground range (y, the sensor on the side of row 0),
        columns along azimuth (x). NaN marks missing nodes.
    sensor : Sensor, optional
        The radar (:class:`~anisoterrain.sar.geometry.Sensor`: ``altitude`` 700 km,
        ``incidence`` 35 degrees, ``look_azimuth`` or ``heading`` with ``look_side``; looking
        north by default). A number or pair here is read as ``pixel_size``, the second
        positional argument of earlier releases.
    image : ImageSpec, optional
        What image to make: ``radiometry`` ("sigma0", "beta0", "gamma0"), speckle ``looks`` and
        ``seed``, ``geometry`` ("ground" or "slant"), the slant cells' ``range_spacing`` and
        ``azimuth_spacing``, and the ``reference_height`` (:class:`ImageSpec`).
    surface : Surface, optional
        What the ground returns: ``backscatter`` ("muhleman", "cosine" or a callable of the
        local incidence in radians), ``backscatter_params`` and a land-cover ``strength`` on
        the DEM's grid (:class:`~anisoterrain.sar.backscatter.Surface`).
    pixel_size : float or (dx, dy), optional
        Node spacing in meters; read from a DataArray's coordinates when omitted.
    **keywords
        The fields of ``sensor``, ``image`` and ``surface``, for a call without those objects.

    Returns
    -------
    xarray.Dataset
        ``intensity`` (linear, the chosen radiometry, speckled if ``looks``), ``intensity_db``,
        ``local_incidence`` (degrees, signed: negative in layover of the facet itself),
        ``mask`` (0 none, 1 layover, 2 shadow, 3 both), ``slant_range`` (m),
        ``illuminated_area`` (sum(A_gamma) / A_beta), and for "ground" ``foreshortening``;
        dims ("y", "x") for "ground", ("azimuth", "range") for "slant" (with the flat-earth
        ``ground_range`` of every range cell as a coordinate).

    Raises
    ------
    AnisoterrainError
        A bad value of any field, or an option object given together with its keywords.

    Examples
    --------
    >>> import numpy as np
    >>> ds = simulate(np.zeros((32, 32)), Sensor(incidence=30.0), image=ImageSpec(radiometry="gamma0"), pixel_size=2.0)
    >>> from anisoterrain.sar.backscatter import muhleman
    >>> expected = muhleman(np.radians(30.0)) / np.cos(np.radians(30.0))
    >>> bool(np.allclose(ds.intensity[16, 16], expected, rtol=1e-3))
    True
    >>> bool((simulate(np.zeros((32, 32)), 2.0, incidence=30.0, radiometry="gamma0") == ds).all())
    True
    """
    sensor, pixel_size = sensor_and_pixel_size(sensor, pixel_size, keywords, function="simulate")
    image = take(ImageSpec, image, keywords, name="image", function="simulate")
    surface = take(Surface, surface, keywords, name="surface", function="simulate")
    refuse_unknown("simulate", keywords)
    heights, (dx, dy), origin, grid = dem_array(dem, pixel_size, dtype=None)
    from ._budget import check_budget
    from ._fused import fused_ground_image, law_of

    azimuth_spacing, range_spacing = _cell_spacings(sensor, dx, dy, image.azimuth_spacing, image.range_spacing)
    law = law_of(surface)
    fused = image.geometry == "ground" and law is not None
    spacings = {"azimuth_spacing": azimuth_spacing, "range_spacing": range_spacing}
    check_budget(heights, dx, dy, sensor, **spacings, fused=fused)
    if fused:
        strength = check_strength(surface.strength, heights.shape)
        cell_size = (azimuth_spacing, range_spacing)
        layers, placed, cells = fused_ground_image(heights, (dx, dy), sensor, image, law, strength, cell_size, origin)
        attrs = _image_attrs(sensor, placed, cells, image, surface, spacing=(dx, dy))
        return _dataset(("y", "x"), layers, grid, attrs, image.radiometry)
    heights = np.asarray(heights, dtype=np.float64)
    slant = slant_image(heights, dx, dy, sensor, surface=surface, image=image, cell_details=image.geometry == "slant")
    cells = slant.radiometry(image.radiometry)
    attrs = _image_attrs(slant.sensor, slant.geometry, slant, image, surface, spacing=(dx, dy))
    if image.geometry == "slant":
        dims, layers, coords = _slant_layers(slant, cells, image.looks, image.seed)
    else:
        dims, layers, coords = _ground_layers(slant, cells, image.looks, image.seed, origin, grid)
    return _dataset(dims, layers, coords, attrs, image.radiometry)


def _image_attrs(sensor, placed, cells, image, surface, *, spacing):
    """The sensor's and the simulation's attributes of the output (``placed`` has the
    ``reference_height`` and ``nadir_distance``, ``cells`` the ``range_spacing`` and
    ``azimuth_spacing``, ``image`` is the :class:`ImageSpec`, ``surface`` the :class:`Surface`)."""
    attrs = _sensor_attrs(sensor, placed)
    attrs.update(
        radiometry=image.radiometry,
        backscatter=surface.name,
        looks=image.looks if image.looks is not None else "none",
        seed=int(image.seed),
        geometry=image.geometry,
        range_spacing_m=cells.range_spacing,
        azimuth_spacing_m=cells.azimuth_spacing,
        pixel_size_m=list(spacing),
    )
    return attrs


def _slant_layers(image, cells, looks, seed):
    """Dims, layers and coordinates of the image on its (azimuth, slant range) cells.

    A cell's local incidence is the area-weighted mean of its facets'; it is in layover or
    shadow when at least half of its facets' ground area is.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        incidence_cells = np.where(image.cover > 0, image.incidence / image.cover, np.nan)
        layover = np.where(image.layover >= 0.5 * image.cover, LAYOVER, 0)
        mask = layover | np.where(image.shadow >= 0.5 * image.cover, SHADOW, 0)
    dims = ("azimuth", "range")
    layers = {
        "intensity": cells if looks is None else apply_speckle(cells, looks, seed),
        "local_incidence": np.degrees(incidence_cells),
        "mask": np.where(image.cover > 0, mask, 0).astype(np.uint8),
        "slant_range": np.broadcast_to(image.slant_ranges, cells.shape).copy(),
        "illuminated_area": image.illuminated_area(),
    }
    coords = {
        "azimuth": (
            "azimuth",
            image.azimuths,
            {"units": "m", "long_name": "along-track position from the scene centre"},
        ),
        "range": ("range", image.slant_ranges, {"units": "m", "long_name": "slant range"}),
        "ground_range": (
            "range",
            image.reference_ground_range,
            {"units": "m", "long_name": "flat-earth ground range on the reference plane"},
        ),
    }
    return dims, layers, coords


def _ground_layers(image, cells, looks, seed, origin, grid):
    """Dims, layers and coordinates of the image sampled at every DEM node (the DEM's grid)."""
    geo = image.geometry
    sample = _CellSampler(image, geo)
    intensity = sample(cells)
    if looks is not None:
        intensity = apply_speckle(intensity, looks, seed, origin)
    layers = {
        "intensity": intensity,
        "local_incidence": np.degrees(geo.local_incidence),
        "mask": geo.mask,
        "slant_range": geo.slant_range,
        "illuminated_area": sample(image.illuminated_area()),
        "foreshortening": geo.foreshortening,
    }
    return ("y", "x"), layers, grid


_LAYER_ATTRS = {
    "local_incidence": {"units": "degrees", "long_name": "signed local incidence angle"},
    "mask": {
        "units": "1",
        "long_name": "layover and shadow mask",
        "flag_values": [0, 1, 2, 3],
        "flag_meanings": "none layover shadow layover_and_shadow",
    },
    "slant_range": {"units": "m", "long_name": "slant range"},
    "illuminated_area": {"units": "1", "long_name": "sum of gamma areas over the beta area of the cell"},
    "foreshortening": {"units": "1", "long_name": "(dR/dg) / (dR/dg on flat ground)"},
}


def _dataset(dims, layers, coords, attrs, radiometry):
    """The output Dataset: intensity (linear and dB), local incidence, mask, then the rest."""
    import xarray as xr

    intensity = layers["intensity"]
    data_vars = {
        "intensity": (dims, intensity, {"units": "1", "long_name": f"{radiometry} (linear)"}),
        "intensity_db": (
            dims,
            layers["intensity_db"] if "intensity_db" in layers else to_db(intensity),
            {"units": "dB", "long_name": f"{radiometry} (dB)"},
        ),
    }
    for name in ("local_incidence", "mask", "slant_range", "illuminated_area", "foreshortening"):
        if name in layers:
            data_vars[name] = (dims, layers[name], _LAYER_ATTRS.get(name, {}))
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)
