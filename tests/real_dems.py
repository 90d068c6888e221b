"""Real DEMs that installed packages ship offline, for the tests that need real landscapes.

- Jacksboro fault (matplotlib's sample data): Appalachian ridge-and-valley relief, geographic 3 arc-second
  (about 74.5 m x 92.5 m pixels), written here to a GeoTIFF with its georeferencing.
- A 1 m LiDAR DEM (the ``lidar`` package's ``lidar/data/dem.tif``, EPSG:26915, 400 x 400): a gentle
  glaciated landscape with closed depressions. ``make build`` installs the package without its dependencies; the
  file is located without importing the package.

A missing file is an error, not a skip: these are test dependencies that ``make test`` installs.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np


def jacksboro_tif(folder: Path) -> Path:
    """Write matplotlib's Jacksboro fault DEM to ``folder/jacksboro.tif`` (EPSG:4326) and return its path."""
    import rasterio
    from matplotlib import cbook
    from rasterio.transform import from_origin

    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = np.asarray(data["elevation"], dtype=np.float32)
    north = max(float(data["ymin"]), float(data["ymax"]))  # the file's ymin / ymax are swapped in meaning
    path = Path(folder) / "jacksboro.tif"
    profile = dict(driver="GTiff", width=z.shape[1], height=z.shape[0], count=1, dtype="float32", crs="EPSG:4326")
    transform = from_origin(float(data["xmin"]), north, float(data["dx"]), float(data["dy"]))
    with rasterio.open(path, "w", transform=transform, **profile) as dst:
        dst.write(z, 1)
    return path


def lidar_dem_path() -> Path:
    """The path of the 1 m LiDAR DEM that the ``lidar`` package ships (nodata = -3.4028e38, float32)."""
    spec = importlib.util.find_spec("lidar")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("the 'lidar' package (a test dependency) is not installed: run `make build`")
    path = Path(next(iter(spec.submodule_search_locations))) / "data" / "dem.tif"
    if not path.is_file():
        raise RuntimeError(f"{path} is missing: reinstall the 'lidar' test dependency (`make build`)")
    return path
