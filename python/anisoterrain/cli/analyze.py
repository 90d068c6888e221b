"""``anisoterrain analyze DEM``: H in every direction, the anisotropy index V and the verdict."""

from __future__ import annotations

import click

from .options import force_option, pixel_size_option


def parse_lags(value):
    """``"2,4,8,16"`` (lengths) or ``"MIN:MAX:N"`` (N log-spaced lengths) -> list of floats."""
    if value is None:
        return None
    text = str(value).strip()
    try:
        if ":" in text:
            lo, hi, n = text.split(":")
            lo, hi, n = float(lo), float(hi), int(n)
            if not (0 < lo < hi and n >= 3):
                raise ValueError
            import numpy as np

            return np.geomspace(lo, hi, n).tolist()
        lags = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter(
            f"expected lengths 'L1,L2,...' or 'MIN:MAX:N' (0 < MIN < MAX, N >= 3), got {value!r}", param_hint="--lags"
        ) from None
    if len(lags) < 3 or not all(v > 0 for v in lags):
        raise click.BadParameter(f"need at least 3 lengths > 0, got {value!r}", param_hint="--lags")
    return lags


def _spacing_known(path, pixel_size):
    """``path``, or the bare heights of a .npy/.png/.r16 without its sidecar and without
    ``--pixel-size``: such a file has no spacing, so its lags and C are in pixels."""
    from pathlib import Path

    path = Path(path)
    if pixel_size is None and path.suffix.lower() in (".npy", ".png", ".r16") and not Path(f"{path}.json").exists():
        from ..io import read_dem

        return read_dem(path).values
    return path


def _plot_format(path):
    from matplotlib.figure import Figure

    suffix = path.suffix.lower().lstrip(".")
    supported = Figure().canvas.get_supported_filetypes()
    if suffix not in supported:
        raise click.BadParameter(
            f"{path.name}: unknown image format {suffix!r}; use one of {', '.join(sorted(supported))}",
            param_hint="--plot",
        )
    return suffix


def format_table(result, threshold):
    """The report printed on stdout: one row per azimuth, then V and the verdict."""
    from ..analysis import is_anisotropic

    unit = "m" if result.units == "m" else "px"
    lines = [f"{'azimuth':>8} {'H':>7} {'C':>11} {'D':>7} {'r^2':>7} {'lags':>4}"]
    for k, az in enumerate(result.azimuth):
        lines.append(
            f"{az:8.1f} {result.hurst[k]:7.3f} {result.C[k]:11.4g} {result.D[k]:7.3f} {result.r2[k]:7.4f} "
            f"{len(result.lags[k]):4d}"
        )
    lo, hi = result.lag_window
    verdict = "anisotropic" if is_anisotropic(result.V, threshold) else "isotropic"
    lines.append(f"lags {lo:.4g} to {hi:.4g} {unit} ({result.mode} mode); C is E|df| at a lag of 1 {unit}")
    lines.append(f"V = {result.V:.3f} (threshold {threshold:g}): {verdict}")
    return "\n".join(lines)


@click.command()
@click.argument("dem", type=click.Path(exists=True, dir_okay=True))
@click.option("--directions", type=click.IntRange(min=1), default=24, show_default=True,
              help="Number of azimuths k * 360 / N.")
@click.option("--lags", default=None,
              help="Lag lengths 'L1,L2,...' or 'MIN:MAX:N' (log-spaced), in meters for a DEM with a pixel size, "
                   "in pixels otherwise. Default: 1 pixel to 1/16 of the smaller side (at least 32 pixels).")
@click.option("--mode", type=click.Choice(["lattice", "interpolate"]), default="lattice", show_default=True,
              help="Integer lag vectors near each azimuth, or lags exactly on it by bilinear interpolation.")
@click.option("--threshold", type=click.FloatRange(min=0), default=0.5, show_default=True,
              help="Anisotropic when V > THRESHOLD (the paper's T).")
@pixel_size_option(help="Pixel size in meters, for an array without georeferencing (.npy without sidecar).")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Write the polar plot of H (PNG, PDF, SVG, ... by extension).")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None,
              help="Write the results as JSON.")
@force_option
@click.option("--threads", type=click.IntRange(min=1), default=None, help="Worker threads (all cores by default).")
def analyze(dem, directions, lags, mode, threshold, pixel_size, plot_path, json_path, force, threads):
    """Measure the fractal exponent H in every direction of DEM (eq 6-9) and its anisotropy
    index V (eq 18) of Xia et al. (2009).

    DEM is any format anisoterrain reads (.tif with nodata, .npy, 16-bit .png with its sidecar,
    .nc, .zarr, ...). Azimuths are counter-clockwise from the x (east) axis in the DEM's world
    coordinates. Prints one row per azimuth (H, C, D = 3 - H, r^2 of the log-log fit), V and
    the verdict.

    \b
    Examples:
      anisoterrain analyze dem3.tif
      anisoterrain analyze dem3.tif --plot polar.png --json dem3.json
      anisoterrain analyze dem.npy --pixel-size 2 --lags 2:128:12 --mode interpolate
    """
    import json
    from pathlib import Path

    from ..analysis import directional_hurst, is_anisotropic
    from ..io import atomic_outputs, check_writable

    lag_list = parse_lags(lags)
    outputs = {}
    for hint, path in (("--plot", plot_path), ("--json", json_path)):
        if path is not None:
            path = Path(path)
            try:
                check_writable([path], force)
            except (FileExistsError, FileNotFoundError) as err:
                raise click.BadParameter(str(err), param_hint=hint) from None
            outputs[hint] = path
    if plot_path is not None and json_path is not None and outputs["--plot"].resolve() == outputs["--json"].resolve():
        raise click.BadParameter("--plot and --json name the same file", param_hint="--json")
    plot_format = _plot_format(outputs["--plot"]) if "--plot" in outputs else None

    result = directional_hurst(_spacing_known(dem, pixel_size), directions=directions, lags=lag_list,
                               pixel_size=pixel_size, mode=mode, threads=threads)
    click.echo(format_table(result, threshold))

    # Render everything first, then commit the outputs together: both land or neither.
    writers = {}
    if "--json" in outputs:
        record = {"dem": str(dem), **result.to_dict(), "threshold": threshold,
                  "anisotropic": bool(is_anisotropic(result.V, threshold))}
        text = json.dumps(record, indent=1, allow_nan=False) + "\n"
        writers[outputs["--json"]] = lambda tmp: tmp.write_text(text)
    if plot_format is not None:
        from ..plot import polar_hurst

        fig = polar_hurst(result, title=f"{Path(dem).name}: V = {result.V:.3f}")
        writers[outputs["--plot"]] = lambda tmp: fig.savefig(tmp, format=plot_format, dpi=120)
    if writers:
        with atomic_outputs(list(writers), force=force) as temps:
            for write, tmp in zip(writers.values(), temps):
                write(tmp)
