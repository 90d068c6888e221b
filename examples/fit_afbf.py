"""Fit an AFBF to a DEM: the cosine Hurst function beta(theta) of a generated field, recovered.

Run: python examples/fit_afbf.py [OUT_DIR] [SIZE]

Generates an exact AFBF field (beta = 0.5 + 0.2 cos 2(theta - 30), constant topothesy, 2 m
pixels), fits ``fit(dem, "afbf")`` at the generator's reference length (the topothesy is
constant at that length, docs/fit.md#fitting-an-afbf), prints the report, and writes
``afbf_fit_polar_beta.png`` to OUT_DIR (default: docs/images): beta(theta) measured by sector
periodograms (``analysis.hurst_function``), the fitted cosine and the true one, with the radius
beta and the angle the azimuth, counter-clockwise from east (north up).
"""

import sys
from pathlib import Path

import numpy as np

import anisoterrain as at
from anisoterrain.analysis import directional as analysis
from anisoterrain.cli.fit import format_report
from anisoterrain.viz import plot

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent / "docs" / "images"
size = int(sys.argv[2]) if len(sys.argv) > 2 else 513
out.mkdir(parents=True, exist_ok=True)

truth = at.AFBF(hurst={"shape": "cosine", "mean": 0.5, "amplitude": 0.2, "center": 30.0}, topothesy=1.0)
dem = at.generate(truth, size, seed=4, method="exact")
result = at.fit(dem, "afbf", reference_length=float(dem.attrs["reference_length_m"]))
print(format_report(result, f"an exact AFBF field of {size}^2"))

measured = analysis.hurst_function(dem, directions=np.arange(0.0, 180.0, 7.5))
h = result.model.hurst
fig = plot.polar_beta(
    measured,
    predicted=result.model,
    label="measured beta (sector periodograms)",
    predicted_label=f"fitted: {h['mean']:.2f} + {h['amplitude']:.2f} cos 2(theta - {h['center'] % 180:.0f})",
    title=f"AFBF fit, {size}^2: beta(theta), azimuth counter-clockwise from east",
    figsize=(5.6, 6.4),
)
ax = fig.axes[0]
theta = np.arange(0.0, 360.5, 0.5)
ax.plot(
    np.deg2rad(theta),
    truth.hurst_function(theta),
    color="0.4",
    lw=1,
    ls=":",
    label="true 0.50 + 0.20 cos 2(theta - 30)",
)
ax.legend(loc="upper center", fontsize=7, bbox_to_anchor=(0.5, -0.06))
fig.savefig(out / "afbf_fit_polar_beta.png", dpi=80, bbox_inches="tight")
print(f"wrote {out}/afbf_fit_polar_beta.png")
