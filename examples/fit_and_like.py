"""Fit a CFBS to a DEM, read the fit report, and make a new terrain like the DEM.

Run: python examples/fit_and_like.py [OUTDIR] [SIZE]
"""

import sys
from pathlib import Path

import anisoterrain as at
from anisoterrain.io import write_dem
from anisoterrain.viz.plot import polar_fit

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
size = int(sys.argv[2]) if len(sys.argv) > 2 else 513
out.mkdir(parents=True, exist_ok=True)

# A DEM to imitate: an exact CFBS, rough (H 0.3) along 30 degrees, smooth (H 0.7) across.
dem = at.generate(at.CFBS(0.3, 0.7, azimuth=30.0), size, seed=1, method="exact", relief=250.0)
write_dem(out / "dem.tif", dem, crs="EPSG:32633")

result = at.fit(out / "dem.tif", "cfbs")
m = result.model
print(
    f"hx {m.hx:.3f} +- {result.stderr['hx']:.3f}, hy {m.hy:.3f} +- {result.stderr['hy']:.3f}, "
    f"azimuth {m.azimuth:.1f} +- {result.stderr['azimuth']:.1f} deg ({result.stderr_method})"
)
print(f"lags {result.lag_window[0]:g} to {result.lag_window[1]:g} m, rms residual {result.rms:.3f}")
polar_fit(result).savefig(out / "fit.png", dpi=100)

# A new terrain of the fitted model on the DEM's grid and CRS, at the fitted amplitude, on its trend and heights.
new = at.generate_like(out / "dem.tif", result, seed=2)
write_dem(out / "like.tif", new)
print(f"like.tif: {new.shape}, heights {float(new.min()):.1f} to {float(new.max()):.1f} m, crs {new.attrs['crs']}")
