"""The conventions in pictures: a radar's heading and look side, and a raster's corners and tiles.

Run: python examples/conventions.py [OUT_DIR]

Writes two pictures to OUT_DIR (default: docs/images):

- ``sar_conventions.png`` (docs/sar.md): a cone seen by a Sentinel-1-like ascending pass
  (heading 350 degrees, right-looking: it looks east) and by a descending one (heading 190,
  right-looking: it looks west). The flank facing the radar is in layover (red), the far
  flank in shadow (blue); every panel is north-up, with the flight and look drawn as arrows
  from the products' own ``heading_deg`` and ``look_azimuth_deg``.
- ``raster_conventions.png`` (docs/formats.md): a 2 x 3 mosaic written by
  :func:`anisoterrain.tiles.write_tiles`, north-up, each tile named as on disk (``tile_R_C``,
  rows from the south) and as Unreal imports it (``_x{col}_y{row from the north}``), with the
  upper-left corner that ``--origin X,Y`` places (GDAL's convention) and the south-west node
  the index calls ``origin_m``; every label is read from the index the mosaic was written with.
"""

import math
import sys
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

import anisoterrain as at
from anisoterrain._shared.directions import look_azimuth_from_heading
from anisoterrain.generation.tiles import write_tiles
from anisoterrain.io import read_dem
from anisoterrain.sar import simulate
from anisoterrain.viz import plot

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent / "docs" / "images"
out.mkdir(parents=True, exist_ok=True)


def cone(n=121, pixel=10.0, radius=250.0, flank_deg=60.0):
    """A cone with 60-degree flanks on a north-up grid of ``n`` x ``n`` nodes, in meters."""
    y, x = (np.mgrid[0:n, 0:n] - (n - 1) / 2) * pixel
    heights = np.clip(radius - np.hypot(x, y), 0.0, None) * math.tan(math.radians(flank_deg))
    axis = np.arange(n) * pixel
    return xr.DataArray(heights, dims=("y", "x"), coords={"y": axis, "x": axis}, attrs={"pixel_size": pixel})


def draw_sensor(ax, ds):
    """The flight (from the heading) and the look (from the look azimuth) as arrows on a map panel."""
    heading, look = math.radians(ds.attrs["heading_deg"]), math.radians(ds.attrs["look_azimuth_deg"])
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    cx, cy, arm = (x0 + x1) / 2, (y0 + y1) / 2, 0.32 * (x1 - x0)
    flight = (math.sin(heading), math.cos(heading))  # (east, north) of a bearing
    ahead = (math.cos(look), math.sin(look))  # (east, north) of an azimuth
    base = (cx - ahead[0] * arm * 1.25, cy - ahead[1] * arm * 1.25)  # the track, on the sensor's side
    style = dict(arrowstyle="-|>", lw=2.0, mutation_scale=16)
    tail = (base[0] - flight[0] * arm, base[1] - flight[1] * arm)
    head = (base[0] + flight[0] * arm, base[1] + flight[1] * arm)
    ax.annotate("", xy=head, xytext=tail, arrowprops=dict(color="yellow", **style))
    ax.text(*head, " flight", color="yellow", fontsize=9, ha="left", va="center", fontweight="bold")
    ax.annotate(
        "",
        xy=(cx - ahead[0] * arm * 0.55, cy - ahead[1] * arm * 0.55),
        xytext=base,
        arrowprops=dict(color="orange", **style),
    )
    ax.text(base[0], base[1] - 0.06 * (y1 - y0), "look", color="orange", fontsize=9, ha="center", fontweight="bold")


def sar_conventions(target):
    dem = cone()
    passes = [("ascending", 350.0), ("descending", 190.0)]
    fig = Figure(figsize=(13.5, 4.6), layout="constrained")
    axes = fig.subplots(1, 3)
    plot.heightmap(dem, ax=axes[0], title="cone, 60-degree flanks", cmap="gray")
    plot.north_arrow(axes[0])
    for ax, (name, heading) in zip(axes[1:], passes):
        ds = simulate(dem, incidence=35.0, heading=heading, look_side="right")
        assert ds.attrs["look_azimuth_deg"] == look_azimuth_from_heading(heading, "right")
        title = f"{name}: heading {heading:.0f}, right-looking\nlayover red (near flank), shadow blue (far flank)"
        plot.sar_panel(ds, ax, overlay=True, title=title)
        draw_sensor(ax, ds)
    fig.savefig(target, dpi=72)


def raster_conventions(target):
    with tempfile.TemporaryDirectory() as folder:
        index = write_tiles(
            at.FBS(0.6, sigma=40.0), folder, tile=65, grid=(2, 3), seed=3, pixel_size=10.0, origin=(500000, 4100000)
        )
        tiles = [(entry, read_dem(Path(folder) / entry["file"])) for entry in index["tiles"]]
    fig = Figure(figsize=(10.5, 6.2), layout="constrained")
    ax = fig.add_subplot()
    low = min(float(dem.min()) for _, dem in tiles)
    high = max(float(dem.max()) for _, dem in tiles)
    step = index["pixel_size"]
    for entry, dem in tiles:
        x, y = dem.x.values, dem.y.values  # y increases with the row in memory
        extent = [x[0] - step / 2, x[-1] + step / 2, y[0] - step / 2, y[-1] + step / 2]
        ax.imshow(dem.values, origin="lower", extent=extent, cmap="terrain", vmin=low, vmax=high)
        ax.add_patch(
            plot_rectangle(extent, edgecolor="black", linewidth=1.5),
        )
        label = f"{entry['file']}\nUnreal {entry['unreal_name']}\nrow {entry['row']} (from the south)"
        ax.text(np.mean(extent[:2]), np.mean(extent[2:]), label, ha="center", va="center", fontsize=9, bbox=BOX)
    left, top = index["upper_left_m"]
    ax.plot([left], [top], "o", color="red", ms=9, clip_on=False)
    ax.annotate(
        f"upper-left corner ({left:.0f}, {top:.0f}): GDAL's, upper_left_m",
        xy=(left, top),
        xytext=(10, -12),
        textcoords="offset points",
        color="red",
        fontsize=9,
        va="top",
        bbox=BOX,
    )
    sw_x, sw_y = index["origin_m"]
    ax.plot([sw_x], [sw_y], "s", color="blue", ms=7)
    ax.annotate(
        f"south-west node ({sw_x:.0f}, {sw_y:.0f}): origin=, --origin X,Y, origin_m",
        xy=(sw_x, sw_y),
        xytext=(8, 8),
        textcoords="offset points",
        color="blue",
        fontsize=9,
        bbox=BOX,
    )
    ax.set_aspect("equal")
    ax.ticklabel_format(useOffset=False, style="plain")
    ax.set(xlabel="x, east (m)", ylabel="y, north (m)")
    ax.set_title(
        f"{index['grid'][0]} x {index['grid'][1]} tiles of {index['tile']} points, {step:g} m pixels; each file north-up "
        "(its row 0 is its north edge)",
        fontsize=10,
    )
    plot.north_arrow(ax)
    fig.savefig(target, dpi=72)


def plot_rectangle(extent, **style):
    from matplotlib.patches import Rectangle

    return Rectangle((extent[0], extent[2]), extent[1] - extent[0], extent[3] - extent[2], fill=False, **style)


BOX = dict(facecolor="white", alpha=0.75, linewidth=0, pad=2)

sar_conventions(out / "sar_conventions.png")
raster_conventions(out / "raster_conventions.png")
print(f"wrote {out / 'sar_conventions.png'} and {out / 'raster_conventions.png'}")
