"""``anisoterrain analyze DEM``: H in every direction, the anisotropy index V and the verdict."""

from __future__ import annotations

import click

from .options import OutputPath, dem_argument, figure_suffixes, force_option, moment_option, threads_option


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


def _band_stats(h):
    """(mean, min, max) of a band's H over the directions, NaN (no warning) when none is finite."""
    import numpy as np

    finite = h[np.isfinite(h)]
    if finite.size == 0:
        return (float("nan"),) * 3
    return float(finite.mean()), float(finite.min()), float(finite.max())


def _axes_lines(axes):
    """The fitted CFBS's axes: what the narrow smooth axis of a rotated terrain really is."""
    model = axes.model
    rough, smooth = model.azimuth % 180.0, (model.azimuth + 90.0) % 180.0
    return [
        f"axes of the fitted CFBS: rough axis azimuth {rough:.1f} deg (hx {model.hx:.3f}), smooth axis azimuth "
        f"{smooth:.1f} deg, bearing {(90.0 - smooth) % 180.0:.1f} deg (hy {model.hy:.3f})"
    ]


def _search_lines(result, dominant):
    """V over the azimuths and the fine search as one line, without a verdict (the summary gives it)."""
    lines = [f"V = {result.V:.3f} over the {len(result.azimuth)} azimuths above"]
    if dominant is not None:
        lines.append(
            f"fine search: largest H at azimuth {dominant.azimuth:.1f} deg, bearing {dominant.bearing:.1f} deg; H "
            f"{dominant.hurst_min:.3f} to {dominant.hurst_max:.3f} over {len(dominant.search.azimuth)} azimuths, "
            f"V = {dominant.V:.3f}; ridge direction azimuth {dominant.ridge_azimuth:.1f} deg"
        )
    return lines


def _window_line(result, unit):
    """The report's line on how H was measured: the lag window, the mode, the detrending, the increments'
    order and moment, and what C is."""
    lo, hi = result.lag_window
    extra = (
        ""
        if result.order == 1 and result.detrend == "none"
        else (f", detrend {result.detrend}, increments of order {result.order}")
    )
    extra += ", madogram (moment 1)" if result.moment == 1 else ""
    c_is = "E|df|" if result.moment == 1 else "sqrt(2 E[df^2] / pi) (the variogram's mean |df|)"
    return f"lags {lo:.4g} to {hi:.4g} {unit} ({result.mode} mode{extra}); C is {c_is} at a lag of 1 {unit}"


def format_table(result, threshold, dominant=None, scale=None, axes=None, summarised=False):
    """The report printed on stdout: one row per azimuth, V over them, the dominant direction and
    V over a fine search of azimuths, the verdict (on the fine search, unless ``summarised``: then
    :func:`format_summary` gives the one verdict), then H by octave band of lag and the one-break fit."""
    import numpy as np

    from ..analysis.directional import verdict

    unit = "m" if result.units == "m" else "px"
    lines = [f"{'azimuth':>8} {'H':>7} {'C':>11} {'D':>7} {'r^2':>7} {'lags':>4}"]
    for k, az in enumerate(result.azimuth):
        lines.append(
            f"{az:8.1f} {result.hurst[k]:7.3f} {result.C[k]:11.4g} {result.D[k]:7.3f} {result.r2[k]:7.4f} "
            f"{len(result.lags[k]):4d}"
        )
    lines.append(_window_line(result, unit))
    if summarised:
        lines += _search_lines(result, dominant)
    elif dominant is None:
        lines.append(f"V = {result.V:.3f} (threshold {threshold:g}): {verdict(result.V, threshold, result.hurst)}")
    else:
        lines.append(f"V = {result.V:.3f} over the {len(result.azimuth)} azimuths above")
        found = verdict(dominant.V, threshold, result.hurst)
        lines.append(
            f"ridge direction (smallest increments over the lags): azimuth {dominant.ridge_azimuth:.1f} deg, "
            f"bearing {dominant.ridge_bearing:.1f} deg (clockwise from north, north-up data)"
            + ("" if found == "anisotropic" else f"; indicative only (the verdict is {found})")
        )
        lines.append(
            f"largest H: azimuth {dominant.azimuth:.1f} deg, bearing {dominant.bearing:.1f} deg; H "
            f"{dominant.hurst_min:.3f} to {dominant.hurst_max:.3f} over {len(dominant.search.azimuth)} azimuths"
        )
        lines.append(f"V = {dominant.V:.3f} over the fine search (threshold {threshold:g}): {found}")
    if verdict(result.V, threshold, result.hurst) == "undetermined" and np.isfinite(result.V):
        lines.append(
            f"mean H {np.nanmean(result.hurst):.3f}: H is near 0 in every direction (white noise, a "
            "picture or a quantised surface?), so V is not meaningful"
        )
    if axes is not None:
        lines += _axes_lines(axes)
    if scale is not None:
        lines.append(f"H by octave band of lag ({len(scale.azimuth)} azimuths):")
        lines.append(f"{'band (' + unit + ')':>22} {'mean H':>7} {'min H':>7} {'max H':>7} {'V':>7}")
        for j, v in enumerate(scale.band_V):
            mean, low, high = _band_stats(scale.band_hurst[:, j])
            lines.append(
                f"{scale.band_edges[j]:10.4g} - {scale.band_edges[j + 1]:<9.4g} {mean:7.3f} "
                f"{low:7.3f} {high:7.3f} {v:7.3f}"
            )
        b = scale.scale_break
        if np.isfinite(b.lag):
            lines.append(
                f"scale break at {b.lag:.4g} {unit}: H {b.hurst_below:.3f} below, {b.hurst_above:.3f} above "
                f"(one line: {b.hurst_single:.3f}; F test p = {b.p_value:.2g}): "
                f"{'significant' if b.significant else 'not significant'}"
            )
        else:
            lines.append("scale break: too few lags to fit one")
    return "\n".join(lines)


def _hurst_function(grid):
    """beta(theta) of the grid (:func:`anisoterrain.analysis.hurst_function`) at world azimuths:
    its rows are turned to run along +y first (a north-up grid's row 0 is its northern edge)."""
    import numpy as np

    from ..analysis.directional import hurst_function

    heights = grid.heights[::-1] if grid.north_up else grid.heights
    if not np.all(np.isfinite(heights)):
        raise click.BadParameter(
            "needs a DEM without missing heights (the periodogram has no gaps)", "--hurst-function"
        )
    return hurst_function(heights, pixel_size=grid.pixel_size)


def _hurst_function_dict(beta):
    import numpy as np

    from .._shared.directions import axis_bearing, azimuth_to_bearing

    def plain(x):
        return float(x) if np.isfinite(x) else None

    return {
        "method": "sector periodogram slopes (analysis.hurst_function)",
        "azimuth_deg": [plain(a) for a in beta.azimuth],
        "bearing_deg": [plain(axis_bearing(azimuth_to_bearing(a))) for a in beta.azimuth],
        "beta": [plain(b) for b in beta.beta],
        "half_width_deg": plain(beta.half_width),
        "frequencies": [plain(f) for f in beta.frequencies],
    }


def format_hurst_function(beta, units="m"):
    """The table of beta(theta): azimuth, compass bearing of that axis, beta. The estimator gives
    one value per sector and no spread (the bias and spread on exact fields are in
    :mod:`anisoterrain.hurst_function`'s docstring)."""
    from .._shared.directions import axis_bearing, azimuth_to_bearing

    per = "m" if units == "m" else "px"
    lo, hi = beta.frequencies
    lines = [
        f"Hurst function beta(theta), sector periodogram slopes (+-{beta.half_width:g} deg sectors, "
        f"{lo:.3g} to {hi:.3g} cycles/{per}; no spread: one periodogram per sector):",
        f"{'azimuth':>8} {'bearing':>8} {'beta':>6}",
    ]
    for a, b in zip(beta.azimuth, beta.beta):
        lines.append(f"{a:8.1f} {axis_bearing(azimuth_to_bearing(a)):8.1f} {b:6.3f}")
    return "\n".join(lines)


def _fitted_axes(grid, threads):
    """The CFBS fitted to the DEM (no standard errors), or None when it cannot be fitted."""
    from ..fit.engine import FitOptions, fit

    try:
        return fit(grid, "cfbs", options=FitOptions(blocks=0), threads=threads)
    except ValueError:
        return None


def format_prediction(result, grid):
    """The model's predicted H at the measured lag vectors, when the DEM's attributes (its Grid's)
    record the model that generated it (``model_params``, as :func:`anisoterrain.generate` writes);
    "" otherwise."""
    import json

    import numpy as np

    from ..models.registry import model_from_dict

    attrs = grid.attrs
    try:
        model = model_from_dict(json.loads(attrs["model_params"]))
        length = float(attrs["reference_length_m"])
    except (KeyError, ValueError, TypeError):
        return ""
    if result.units != "m":
        length /= float(attrs.get("pixel_size", 1.0))
    unit = "m" if result.units == "m" else "px"
    vectors = [np.asarray(v, dtype=float) @ np.asarray(result.transform).T for v in result.lag_vectors]
    predicted = model.predicted_hurst(result.azimuth, vectors, reference_length=length)
    lines = [
        f"the file's model {model.name} (L = {length:.4g} {unit}) predicts at the same lag vectors:",
        f"{'azimuth':>8} {'H':>7} {'predicted':>9}",
    ]
    lines += [f"{az:8.1f} {h:7.3f} {p:9.3f}" for az, h, p in zip(result.azimuth, result.hurst, predicted)]
    from ..models.ridges import ridge_bearing

    bearing = ridge_bearing(model)
    if bearing is not None:
        lines.append(
            f"its ridges run along bearing {bearing:.1f} deg clockwise from north = azimuth "
            f"{(90.0 - bearing) % 180.0:.1f} deg counter-clockwise from east"
        )
    return "\n".join(lines)


@click.command()
@dem_argument(no_spacing="pixels", geographic_ok=True)
@click.option(
    "--directions",
    type=click.IntRange(min=1, max=3600),
    default=24,
    show_default=True,
    help="Number of azimuths k * 360 / N (at most 3600).",
)
@click.option(
    "--lags",
    default=None,
    help="Lag lengths 'L1,L2,...' or 'MIN:MAX:N' (log-spaced), in meters for a DEM with a pixel size, "
    "in pixels otherwise. Default: 1 pixel (on non-square pixels: the shortest length both axes share) to "
    "1/16 of the smaller side (at least 32 pixels).",
)
@click.option(
    "--mode",
    type=click.Choice(["lattice", "interpolate", "primitive"]),
    default="lattice",
    show_default=True,
    help="Integer lag vectors near each azimuth over one lag window for all, lags exactly on it by bilinear "
    "interpolation, or multiples of one primitive vector per azimuth.",
)
@click.option(
    "--detrend",
    type=click.Choice(["none", "plane", "quadratic"]),
    default="none",
    show_default=True,
    help="Subtract the least-squares plane or quadratic surface first.",
)
@click.option(
    "--order",
    type=click.Choice(["1", "2"]),
    default="1",
    show_default=True,
    help="Increment order: 2 uses f(x+2d) - 2f(x+d) + f(x), blind to planes.",
)
@moment_option
@click.option(
    "--search/--no-search",
    default=True,
    show_default=True,
    help="Search the azimuth of the largest H finely (lattice mode) and judge on V over that search.",
)
@click.option(
    "--axes/--no-axes",
    default=True,
    show_default=True,
    help="Also fit a CFBS and print its axes (the smooth axis of a rotated terrain is narrow in H(theta)).",
)
@click.option(
    "--scales/--no-scales", default=True, show_default=True, help="Print H by octave band of lag and the one-break fit."
)
@click.option(
    "--threshold",
    type=click.FloatRange(min=0),
    default=0.5,
    show_default=True,
    help="Anisotropic when V > THRESHOLD (the paper's T).",
)
@click.option(
    "--plot",
    "plot_path",
    type=OutputPath(figure_suffixes, "image format", dir_okay=False),
    default=None,
    help="Write the polar plot of H (PNG, PDF, SVG, ... by extension).",
)
@click.option(
    "--scale-plot",
    "scale_plot_path",
    type=OutputPath(figure_suffixes, "image format", dir_okay=False),
    default=None,
    help="Write H against lag for four directions and the polar H per band (by extension).",
)
@click.option(
    "--hurst-function",
    "hurst_function_flag",
    is_flag=True,
    default=False,
    help="Also print the Hurst function beta(theta) by sector periodogram slopes (every 15 degrees; stored in --json).",
)
@click.option(
    "--replicates",
    type=click.IntRange(min=0, max=10000),
    default=40,
    show_default=True,
    help="Bootstrap replicates of the intervals on H and V, the principal axis and the verdict (0: none; "
    "otherwise at least 20). An exact replicate costs one exact four-band field of the DEM's size and one estimate.",
)
@click.option(
    "--bootstrap",
    type=click.Choice(["exact", "block"]),
    default="exact",
    show_default=True,
    help="Replicates: exact fields of a four-band model fitted to the DEM's increments, on its grid, or resampled "
    "spatial blocks (faster, too narrow on fractal terrain).",
)
@click.option(
    "--level",
    type=click.FloatRange(0, 1, min_open=True, max_open=True),
    default=0.9,
    show_default=True,
    help="Confidence level of the intervals.",
)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the bootstrap.")
@click.option(
    "--json",
    "json_path",
    type=OutputPath((".json",), "JSON extension", dir_okay=False),
    default=None,
    help="Write the results as JSON.",
)
@force_option
@threads_option
def analyze(dem, **opts):
    """Measure the fractal exponent H in every direction of DEM (eq 6-9) and its anisotropy
    index V (eq 18) of Xia et al. (2009).

    DEM is any format anisoterrain reads (.tif with nodata, .npy, 16-bit .png with its sidecar,
    .nc, .zarr, ...); --band picks the band of a multi-band file. Azimuths are counter-clockwise
    from the x (east) axis in the DEM's world coordinates. Prints one row per azimuth (H, C, D = 3 - H, r^2 of the log-log fit), V over
    them, the dominant direction and V over a fine search of azimuths, H by octave band of lag and
    the one-break fit; then the bootstrap intervals on H and V, the principal axis, the slope by
    octave of lag, warnings (H outside (0, 1), a curved log-log plot) and one verdict, from V's
    interval against the threshold (--replicates 0: no intervals, the verdict on the fine search).

    \b
    Examples:
      anisoterrain analyze dem3.tif
      anisoterrain analyze dem3.tif --plot polar.png --json dem3.json
      anisoterrain analyze dem.npy --pixel-size 2 --lags 2:128:12 --mode interpolate
      anisoterrain analyze dem3.tif --detrend plane --scale-plot scales.png
      anisoterrain analyze dem3.tif --hurst-function
    """
    from pathlib import Path

    from ..io import write_together

    estimator = analyze_options(opts)
    outputs = _checked_outputs(opts)
    grid, name = dem, Path(dem.source).name  # the DEM's Grid, read once by dem_argument
    found = _measure(grid, estimator, opts)
    result, dominant, scale, fitted, summary = found
    table = format_table(result, opts["threshold"], dominant, scale, fitted, summary is not None).split("\n")
    if summary is not None:
        table += format_summary(summary, result.units)
    prediction = format_prediction(result, grid)  # after the rows of the table, before its summary
    rows = 1 + len(result.azimuth)
    click.echo("\n".join(table[:rows] + ([prediction] if prediction else []) + table[rows:]))
    beta = _hurst_function(grid) if opts["hurst_function_flag"] else None
    if beta is not None:
        click.echo(format_hurst_function(beta, grid.units))
    # Render everything first, then commit the outputs together: both land or neither.
    writers = _writers(outputs, grid, name, found, beta, opts["threshold"])
    if writers:
        write_together(writers, force=opts["force"])


def analyze_options(opts):
    """The estimator's options of the command, as an :class:`~anisoterrain.analysis.EstimatorSpec`
    (``--lags``, ``--mode``, ``--detrend``, ``--order``, ``--moment``)."""
    from ..analysis.directional import EstimatorSpec

    return EstimatorSpec(
        lags=parse_lags(opts["lags"]),
        mode=opts["mode"],
        detrend=opts["detrend"],
        order=int(opts["order"]),
        moment=int(opts["moment"]),
    )


def _checked_outputs(opts):
    """{option: (path, format)} of the outputs asked for (--plot, --scale-plot, --json; the
    format None for the JSON), each writable, all different, before any work."""
    from pathlib import Path

    from ..io import check_writable

    outputs = {}
    for hint, key in (("--plot", "plot_path"), ("--scale-plot", "scale_plot_path"), ("--json", "json_path")):
        if opts[key] is not None:
            path = Path(opts[key])
            try:
                check_writable([path], opts["force"])
            except (FileExistsError, FileNotFoundError) as err:
                raise click.BadParameter(str(err), param_hint=hint) from None
            outputs[hint] = path
    resolved = [p.resolve() for p in outputs.values()]
    if len(set(resolved)) < len(resolved):
        raise click.BadParameter("--plot, --scale-plot and --json must name different files", param_hint="--json")
    formats = {hint: _plot_format(path) if hint != "--json" else None for hint, path in outputs.items()}
    if opts["scale_plot_path"] is not None and not opts["scales"]:
        raise click.BadParameter("needs the scale analysis (drop --no-scales)", param_hint="--scale-plot")
    return {hint: (path, formats[hint]) for hint, path in outputs.items()}


def _measure(grid, estimator, opts):
    """(directional H, the dominant direction, H by scale, the fitted CFBS), each None when not
    asked for."""
    from ..analysis.directional import EstimatorSpec, directional_hurst, dominant_direction
    from ..analysis.scale import hurst_by_scale

    threads = opts["threads"]
    summary = _summary(grid, estimator, opts)
    result = (
        summary.result
        if summary is not None
        else directional_hurst(grid, directions=opts["directions"], estimator=estimator, threads=threads)
    )
    same = dict(detrend=estimator.detrend, order=estimator.order, moment=estimator.moment)
    search = EstimatorSpec(lags=estimator.lags, **same)  # lattice mode
    dominant = dominant_direction(grid, estimator=search, threads=threads) if opts["search"] else None
    scale = hurst_by_scale(grid, directions=12, threads=threads, **same) if opts["scales"] else None
    fitted = _fitted_axes(grid, threads) if opts["axes"] else None
    return result, dominant, scale, fitted, summary


def _summary(grid, estimator, opts):
    """The direction summary with its intervals (:func:`~anisoterrain.analysis.summary.direction_summary`),
    None with ``--replicates 0``."""
    import sys

    from ..analysis.summary import BootstrapSpec, direction_summary

    if opts["replicates"] == 0:
        return None
    if opts["replicates"] < 20:
        raise click.BadParameter(f"must be 0 or at least 20, got {opts['replicates']}", param_hint="--replicates")
    spec = BootstrapSpec(
        method=opts["bootstrap"], replicates=opts["replicates"], level=opts["level"], seed=opts["seed"]
    )
    return direction_summary(
        grid,
        directions=opts["directions"],
        estimator=estimator,
        bootstrap=spec,
        threshold=opts["threshold"],
        threads=opts["threads"],
        progress=sys.stderr.isatty(),
    )


def format_summary(summary, units):
    """The summary's lines: the principal axis, H's intervals, the slope by octave, the warnings and
    the one verdict (last)."""
    import numpy as np

    unit = "m" if units == "m" else "px"
    level = f"{100 * summary.level:g} %"
    how = (
        "exact replicates of a fitted four-band model"
        if summary.method == "exact"
        else f"spatial blocks of {summary.block} px"
    )
    lo, hi = np.nanmin(summary.hurst_ci[:, 0]), np.nanmax(summary.hurst_ci[:, 1])
    widths = summary.hurst_ci[:, 1] - summary.hurst_ci[:, 0]
    lines = [
        f"intervals ({level}, {summary.replicates} {how}): H(theta) +- {np.nanmean(widths) / 2:.3f} on average "
        f"(all within {lo:.3f} to {hi:.3f})",
        f"principal axis (ridge direction, smallest increments): azimuth {summary.axis_azimuth:.1f} deg "
        f"({summary.axis_ci[0]:.1f} to {summary.axis_ci[1]:.1f}), bearing {summary.axis_bearing:.1f} deg",
        "slope of the direction-mean log E|df| by octave of lag:",
    ]
    lines += [f"{a:10.4g} - {b:<9.4g} {unit} {slope:7.3f}" for a, b, slope in summary.octaves]
    lines += [f"warning: {w}" for w in summary.warnings]
    lines.append(
        f"verdict: {summary.verdict} (V = {summary.V:.3f}, {level} interval {summary.V_ci[0]:.3f} to "
        f"{summary.V_ci[1]:.3f}, threshold {summary.threshold:g})"
    )
    return lines


def _writers(outputs, grid, name, found, beta, threshold):
    """{path: write(temporary_path)} of the outputs asked for (``found`` what :func:`_measure`
    measured, ``beta`` the Hurst function or None)."""
    import json

    from ..analysis.directional import verdict

    result, dominant, scale, fitted, summary = found
    writers = {}
    if "--json" in outputs:
        judgement = (
            summary.verdict
            if summary is not None
            else verdict(result.V if dominant is None else dominant.V, threshold, result.hurst)
        )
        record = {
            "dem": grid.source,
            **result.to_dict(),
            "threshold": threshold,
            "verdict": judgement,
            "anisotropic": judgement == "anisotropic",
        }
        if fitted is not None:
            record["cfbs_fit"] = fitted.model.params()
        if dominant is not None:
            record["dominant_direction"] = dominant.to_dict()
        if scale is not None:
            record["scales"] = scale.to_dict()
        if summary is not None:
            record["summary"] = {k: v for k, v in summary.to_dict().items() if k not in ("azimuth_deg", "hurst")}
        if beta is not None:
            record["hurst_function"] = _hurst_function_dict(beta)
        text = json.dumps(record, indent=1, allow_nan=False) + "\n"
        writers[outputs["--json"][0]] = lambda tmp: tmp.write_text(text)
    if "--plot" in outputs:
        from ..viz.plot import PolarStyle, polar_hurst

        path, plot_format = outputs["--plot"]
        fig = polar_hurst(result, style=PolarStyle(title=f"{name}: V = {result.V:.3f}"))
        writers[path] = lambda tmp: fig.savefig(tmp, format=plot_format, dpi=120)
    if "--scale-plot" in outputs:
        from ..viz.plot import hurst_by_lag

        scale_path, scale_format = outputs["--scale-plot"]
        scale_fig = hurst_by_lag(scale, title=f"{name}: H by scale")
        writers[scale_path] = lambda tmp: scale_fig.savefig(tmp, format=scale_format, dpi=120)
    return writers
