"""Refine a real DEM and compare with the original, beside bilinear and bicubic upsampling.

matplotlib ships a 3 arc-second DEM of the Jacksboro fault (344 x 403, about 74.6 m x 92.5 m
pixels). Its 344 x 400 part is aggregated by F (block means), refined back by F with
:func:`anisoterrain.refine`, and compared with the original: coherence error (the largest
|block mean - coarse cell|), RMSE, slope statistics and the variogram at sub-cell lags. The
figure shows the four DEMs hillshaded and the slope histograms.

Run: python examples/refine_real_dem.py [OUT.png] [FACTOR ...]
"""

import json
import sys

import numpy as np
import xarray as xr
from matplotlib import cbook
from matplotlib.colors import LightSource
from matplotlib.figure import Figure
from scipy import ndimage

import anisoterrain as at
from anisoterrain.grid import as_grid
from anisoterrain.refine import block_mean
from anisoterrain.viz import plot

data = cbook.get_sample_data("jacksboro_fault_dem.npz")
heights = data["elevation"].astype(float)[:344, :400]
step = float(data["dx"])
rows, cols = heights.shape
original = xr.DataArray(
    heights,
    dims=("y", "x"),
    coords={
        "y": float(data["ymin"]) - (np.arange(rows) + 0.5) * step,  # north-up, pixel centres
        "x": float(data["xmin"]) + (np.arange(cols) + 0.5) * step,
    },
    attrs={"crs": "EPSG:4326"},
)
px, py = as_grid(original).pixel_size


def slopes(h):
    gy, gx = np.gradient(h, py, px)
    return np.degrees(np.arctan(np.hypot(gx, gy)))


def semivariogram(h, lag):
    """Mean over x and y of half the mean squared increment at ``lag`` pixels."""
    return 0.25 * (np.mean((h[:, lag:] - h[:, :-lag]) ** 2) + np.mean((h[lag:] - h[:-lag]) ** 2))


def statistics(h, lags):
    """Slope mean, median and p90 (degrees) and the semivariogram at ``lags`` of heights ``h``."""
    s = slopes(h)
    return {
        "slope_mean": s.mean(),
        "slope_median": np.median(s),
        "slope_p90": np.percentile(s, 90),
        "g": [semivariogram(h, lag) for lag in lags],
    }


def comparison(factor):
    """Jacksboro aggregated by ``factor`` and brought back by bilinear, bicubic and anisoterrain.refine (seed 1).

    Returns the coarse DEM, the three candidates, the lags and ``rows``: per DEM (the original first) its
    statistics, and for the candidates the coherence error (the largest |block mean - coarse cell|, m) and the
    RMSE against the original (m); plus the detail's H and the coarse H it came from."""
    coarse = original.coarsen(y=factor, x=factor).mean()
    fine = at.refine(coarse, factor, seed=1, dtype="float64")
    candidates = {
        "bilinear": ndimage.zoom(coarse.values, factor, order=1, grid_mode=True, mode="nearest"),
        "bicubic": ndimage.zoom(coarse.values, factor, order=3, grid_mode=True, mode="nearest"),
        "refined": fine.values,
    }
    lags = sorted({1, 2, factor // 2})
    table = {"original": statistics(heights, lags)}
    for name, h in candidates.items():
        table[name] = statistics(h, lags)
        table[name]["coherence"] = np.abs(block_mean(h, factor) - coarse.values).max()
        table[name]["rmse"] = np.sqrt(np.mean((h - heights) ** 2))
    detail = at.model_from_dict(json.loads(fine.attrs["model_params"])).hurst
    return {"coarse": coarse, "candidates": candidates, "lags": lags, "rows": table, "detail_hurst": detail,
            "coarse_hurst": fine.attrs["coarse_hurst"], "source": fine.attrs["refine_model_source"]}  # fmt: skip


def print_comparison(factor, result):
    coarse, lags = result["coarse"], result["lags"]
    print(
        f"\nF = {factor}: coarse {coarse.shape[0]} x {coarse.shape[1]}; detail FBS(H = {result['detail_hurst']:.3f}) "
        f"from {result['source']} (coarse H at 1-4 px {result['coarse_hurst']:.3f})"
    )
    print(
        f"{'':9s} {'coherence':>10s} {'RMSE m':>7s} {'slope mean':>10s} {'median':>7s} {'p90':>6s}   "
        + " ".join(f"{'g(' + str(l) + ')':>7s}" for l in lags)
    )
    for name, r in result["rows"].items():
        errors = f"{r['coherence']:10.2e} {r['rmse']:7.2f}" if "rmse" in r else f"{'':>10s} {'':>7s}"
        print(
            f"{name:9s} {errors} {r['slope_mean']:10.2f} {r['slope_median']:7.2f} {r['slope_p90']:6.2f}   "
            + " ".join(f"{g:7.1f}" for g in r["g"])
        )


def figure(out, factor, coarse, candidates):
    light = LightSource(azdeg=315, altdeg=45)
    fig = Figure(figsize=(12, 7.2), layout="constrained")
    axes = fig.subplots(2, 3)
    panels = [
        (f"coarse (block means of {factor} x {factor})", np.kron(coarse.values, np.ones((factor, factor)))),
        ("bicubic", candidates["bicubic"]),
        ("refined (anisoterrain.refine)", candidates["refined"]),
        ("original", heights),
    ]
    for ax, (title, h) in zip([axes[0, 0], axes[0, 1], axes[0, 2], axes[1, 0]], panels):
        ax.imshow(light.hillshade(h, vert_exag=3, dx=px, dy=py), cmap="gray", interpolation="nearest")
        ax.set_title(title)
        ax.set_axis_off()
        plot.north_arrow(ax)  # the rows run north to south, as in the file
    hist = fig.add_subplot(2, 3, (5, 6))
    axes[1, 1].remove()
    axes[1, 2].remove()
    bins = np.linspace(0, 50, 51)
    for (name, h), color in zip(
        [
            ("original", heights),
            ("bicubic", candidates["bicubic"]),
            ("bilinear", candidates["bilinear"]),
            ("refined", candidates["refined"]),
        ],
        ["k", "tab:blue", "tab:cyan", "tab:red"],
    ):
        hist.hist(slopes(h).ravel(), bins=bins, histtype="step", density=True, color=color, lw=1.6, label=name)
    hist.set_xlabel("slope (degrees)")
    hist.set_ylabel("density")
    hist.set_title(f"slope distribution, Jacksboro DEM aggregated by {factor} and refined back")
    hist.legend()
    fig.savefig(out, dpi=72)
    print(f"\nwrote {out}")


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "docs/images/refine_real_dem.png"
    factors = [int(f) for f in sys.argv[2:]] or [4, 8]
    truth = statistics(heights, [])
    print(
        f"original: {rows} x {cols}, pixel {px:.1f} m x {py:.1f} m; slope mean / median / p90 = "
        f"{truth['slope_mean']:.2f} / {truth['slope_median']:.2f} / {truth['slope_p90']:.2f} deg"
    )
    results = {factor: comparison(factor) for factor in factors}
    for factor, result in results.items():
        print_comparison(factor, result)
    last = results[max(results)]
    figure(out, max(results), last["coarse"], last["candidates"])
