"""Flow routing of a real DEM: the landform metrics, the figure of docs/landforms.md, the layer files.

matplotlib ships a 3 arc-second DEM of the Jacksboro fault (Tennessee, 344 x 403 points). It is
reprojected to its UTM zone at 90 m (:func:`anisoterrain.io.reproject`), so that the map's axes are
meters east and north, routed (:func:`anisoterrain.landforms.route`: priority-flood filling, D8),
and measured (:func:`anisoterrain.landforms.landform_metrics`). The figure
(:func:`anisoterrain.viz.landforms.landforms_figure`) shows the slope-area plot with the fitted
concavity, the hypsometric curve of the largest basin and the rivers of more than 2 km^2 by Strahler
order with the lakes; with LAYERS_DIR the flow layers are written there as GeoTIFFs
(:func:`anisoterrain.landforms.write_layers`).

Run: python examples/landforms.py [OUT.png] [LAYERS_DIR]
"""

import sys

import numpy as np
import xarray as xr
from matplotlib import cbook

from anisoterrain.io import reproject
from anisoterrain.landforms import landform_metrics, route, write_layers
from anisoterrain.viz.landforms import landforms_figure

out = sys.argv[1] if len(sys.argv) > 1 else "docs/images/landforms.png"
layers_dir = sys.argv[2] if len(sys.argv) > 2 else None
RIVERS = 2e6  # m^2: the river network of the map and of the layers

data = cbook.get_sample_data("jacksboro_fault_dem.npz")
heights = data["elevation"].astype(float)
rows, cols = heights.shape
step = float(data["dx"])
north = max(float(data["ymin"]), float(data["ymax"]))  # the file's ymin / ymax are swapped in meaning
geographic = xr.DataArray(
    heights,
    dims=("y", "x"),
    coords={
        "y": north - (np.arange(rows) + 0.5) * step,  # north-up, pixel centres
        "x": float(data["xmin"]) + (np.arange(cols) + 0.5) * step,
    },
    attrs={"crs": "EPSG:4326"},
)
dem = reproject(geographic, "utm", resolution=90.0)
routes = route(dem)
metrics = landform_metrics(routes, drainage_threshold=RIVERS)
print(f"Jacksboro DEM in {dem.attrs['crs']}: {dem.shape[0]} x {dem.shape[1]} points of 90 m")
print(
    f"  concavity (slope-area)  {metrics.concavity:.3f}  (95% interval {metrics.concavity_ci[0]:.3f} to {metrics.concavity_ci[1]:.3f})"
)
print(f"  hypsometric integral    {metrics.hypsometric_integral:.3f}")
print(f"  drainage density        {metrics.drainage_density_km:.3f} km^-1 (rivers of >= {RIVERS / 1e6:g} km^2)")
print(f"  bifurcation ratio       {metrics.bifurcation_ratio:.2f}")
print(f"  largest drainage area   {np.nanmax(routes.area) / 1e6:.1f} km^2")

fig = landforms_figure(routes, river_threshold=RIVERS, title="Jacksboro fault DEM (UTM zone 16N, 90 m)")
fig.savefig(out, dpi=80)
print(f"wrote {out}")
if layers_dir is not None:
    files = write_layers(routes, layers_dir, river_threshold=RIVERS)
    print(f"wrote {len(files)} layers into {layers_dir}: {', '.join(p.name for p in files.values())}")
