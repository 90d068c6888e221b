"""``anisoterrain fit DEM``: fit a terrain model (CFBS, FBS, ...) to a DEM's increments."""

from __future__ import annotations

import click

from .options import OutputPath, dem_argument, figure_suffixes, force_option, threads_option


def _model_names():
    from ..models.registry import fittable_models

    return sorted(fittable_models())


def check_model_name(name):
    """Refuse a --model that is neither "auto" nor a fittable model's name."""
    names = ["auto", *_model_names()]
    if name.lower() not in names:
        raise click.BadParameter(f"must be one of {', '.join(names)}, got {name!r}", param_hint="--model")


def format_report(result, dem_name=""):
    """The report printed on stdout: the fitted parameters, then H(theta) measured and fitted."""
    unit = "m" if result.units == "m" else "px"
    lo, hi = result.lag_window
    model = result.model
    rows = []
    for name, value in model.params().items():
        if name == "model":
            continue
        if isinstance(value, (tuple, list)):  # per-band values: one row each, as hurst[0], ...
            rows += [(f"{name}[{k}]", item) for k, item in enumerate(value)]
        elif isinstance(value, dict):  # a named shape (AFBF): one row per number, as hurst.mean
            rows += [(f"{name}.{k}", item) for k, item in value.items() if isinstance(item, (int, float))]
        else:
            rows.append((name, value))
    flat = _flat_values(model)
    names = {name for name, _ in rows}
    rows += [(name, value) for name, value in flat.items() if name not in names and name in result.stderr]
    width = max([10] + [len(name) for name, _ in rows])
    lines = [f"{model.name} fitted to {dem_name}".rstrip(), f"{'parameter':>{width}} {'value':>11} {'stderr':>9}"]
    for name, value in rows:
        value = flat.get(name, value)
        err = result.stderr.get(name)
        # a bounded field the fit takes through other flat parameters is derived (break_length from log_break)
        held = not (flat and name in type(model).bounds and name not in flat)
        shown = (
            f"{err:9.3g}"
            if err is not None and err == err
            else ("    fixed" if held else "")
            if err is None
            else "      nan"
        )
        lines.append(f"{name:>{width}} {value:11.4g} {shown}")
    afbf = _afbf_lines(result)
    lines += afbf
    if not any(line.startswith("center undefined") for line in afbf):  # no ridges without a direction
        lines.append(_ridge_line(model, lo / result.reference_length, f"{lo:.4g} {unit}"))
    meaning = "the topothesy is tau at L" if model.name == "AFBF" else "sigmas are increment deviations at L"
    source = {
        "fitted": "fitted: the L of the smallest cost, as the model's family changes with L",
        "given": "given",
        "lag window": "the lag window's geometric middle",
    }.get(result.reference_length_source, result.reference_length_source)
    lines.append(f"reference length L = {result.reference_length:.4g} {unit} ({source}; {meaning})")
    lines.append(f"lags {lo:.4g} to {hi:.4g} {unit}; stderr: {result.stderr_method}")
    lines.append(f"note: {result.note}" if result.note else "")
    lines.append(f"{'azimuth':>8} {'H measured':>11} {'H fitted':>9} {'rms resid':>10}")
    for az, hm, hp, rr in zip(result.azimuth, result.measured_hurst, result.predicted_hurst, result.rms_residual):
        lines.append(f"{az:8.1f} {hm:11.3f} {hp:9.3f} {rr:10.4f}")
    lines.append(f"rms residual of log E|df| over all lags: {result.rms:.4f}")
    lines += choice_lines(result.choice)
    return "\n".join(line for line in lines if line)


def choice_lines(choice):
    """The ranking of the candidate models (best first), or [] when the model was forced."""
    if choice is None:
        return []
    lines = [f"model chosen by {choice.criterion} (lowest wins; docs/fit.md#model-choice), the runners-up below it:"]
    lines.append(f"{'model':>12} {'k':>3} {'n':>5} {'n_eff':>6} {'RSS':>10} {'AIC':>8} {'BIC':>8}")
    for c in choice.candidates:
        lines.append(f"{c.model:>12} {c.k:3d} {c.n:5d} {c.n_eff:6.1f} {c.rss:10.4g} {c.aic:8.2f} {c.bic:8.2f}")
    return lines


def _flat_values(model):
    """The fitted model's flat parameters as its fit spec reads them (an AFBF's center in [0, 180)), or {}."""
    from ..models.registry import fit_spec

    try:
        spec = fit_spec(type(model))
    except ValueError:
        return {}
    return spec.flat(model).values(model) if spec.flat is not None else {}


def _afbf_lines(result):
    """For an AFBF fit: beta(theta) both ways (math azimuth, compass bearing) and the
    significance of its amplitude (:func:`anisoterrain.band_models.afbf_anisotropy`)."""
    from ..models.bands import AFBF, afbf_anisotropy

    if not isinstance(result.model, AFBF):
        return []
    a = afbf_anisotropy(result)
    h = result.model.hurst
    lines = [f"beta(theta) = {a['mean']:.3f} + {a['amplitude']:.3f} cos 2(theta - {h['center'] % 180.0:.1f})"]
    if a["significant"] is None:
        test = "amplitude not tested (fewer than 3 blocks)"
    else:
        test = f"amplitude {'significant' if a['significant'] else 'NOT significant'} (p = {a['p_value']:.2g}, "
        test += f"Hotelling T^2 of the cosine components over {a['blocks']} blocks)"
    lines.append(test)
    if a["significant"] is False:
        lines.append("center undefined: no meaningful direction of the Hurst function")
    else:
        lines.append(
            f"largest beta (smoothest spectrum, ridges run along it) at azimuth {a['center_azimuth']:.1f} = "
            f"bearing {a['center_bearing']:.1f}; smallest beta (roughest) at azimuth {a['roughest_azimuth']:.1f} "
            f"= bearing {a['roughest_bearing']:.1f}"
        )
    return lines


def _ridge_line(model, shortest_lag, shortest_text):
    """The fitted model's smooth direction both ways (math azimuth and compass bearing), or "".

    For a CFBS the smooth axis; for bands the azimuth of the model's smallest increments at the
    shortest lag fitted (:meth:`anisoterrain.models.Model.smoothest_azimuth`), so that a band
    too weak to show at that lag does not decide it."""
    from .._shared.directions import axis_bearing, azimuth_to_bearing
    from ..models.ridges import ridge_bearing

    if not hasattr(model, "azimuth") or isinstance(model.azimuth, tuple):  # FBS (none: ""), bands, AFBF
        azimuth = model.smoothest_azimuth(shortest_lag)
        if azimuth != azimuth:
            return ""
        bearing = axis_bearing(azimuth_to_bearing(azimuth))
        whose = "bands'" if hasattr(model, "azimuth") else "model's"
        source = f"the fitted {whose} smallest increments at {shortest_text}, the shortest lag fitted"
    else:
        bearing = ridge_bearing(model)
        if bearing is None:
            return ""
        azimuth = (90.0 - bearing) % 180.0
        x_bearing = azimuth_to_bearing(model.azimuth) % 180.0
        source = f"model x axis: azimuth {model.azimuth % 180.0:.1f}, bearing {x_bearing:.1f}"
    return (
        f"ridges (smooth axis): bearing {bearing:.1f} deg clockwise from north = azimuth {azimuth:.1f} deg "
        f"counter-clockwise from east ({source})"
    )


@click.command()
@dem_argument(no_spacing="meter", geographic_ok=True)
@click.option(
    "--model",
    "model_name",
    default="auto",
    show_default=True,
    help="Model to fit: auto (fbs, cfbs, bands, scale-break, aniso-break and cfbs-break fitted, the best by BIC), "
    "cfbs, fbs, scale-break (two Hurst exponents and a break length), aniso-break (the same with the lag stretched "
    "along an azimuth), cfbs-break (a CFBS whose two processes break at one length), bands (hurst and sigma of 4 bands at 0/45/90/135 degrees), afbf "
    "(cosine Hurst function, constant topothesy at L), or any model that declares how it is fitted.",
)
@click.option(
    "--lags",
    default=None,
    help="Lag lengths 'L1,L2,...' or 'MIN:MAX:N' (log-spaced), as for analyze. Default: analyze's window.",
)
@click.option(
    "--directions",
    type=click.IntRange(min=3, max=720),
    default=36,
    show_default=True,
    help="Number of azimuths k * 180 / N (theta and theta + 180 share their pairs).",
)
@click.option(
    "--blocks",
    type=click.IntRange(min=0, max=16),
    default=3,
    show_default=True,
    help="Standard errors from the spread of fits over BLOCKS x BLOCKS tiles (0: none).",
)
@click.option(
    "--reference-length",
    type=click.FloatRange(min=0, min_open=True),
    default=None,
    help="L at which the sigmas are given, in the DEM's unit. Default: the middle of the lag window "
    "(afbf: the L of the smallest cost).",
)
@click.option(
    "--plot",
    "plot_path",
    type=OutputPath(figure_suffixes, "image format", dir_okay=False),
    default=None,
    help="Write the polar plot of measured and fitted H (PNG, PDF, SVG, ... by extension).",
)
@click.option(
    "--json",
    "json_path",
    type=OutputPath((".json",), "JSON extension", dir_okay=False),
    default=None,
    help="Write the fit as JSON.",
)
@force_option
@threads_option
def fit(dem, **opts):
    """Fit a terrain model to DEM: its increment variance against the mean absolute increments
    at every lag of every direction (docs/fit.md).

    Prints the fitted parameters with standard errors (from the spread over blocks of the DEM),
    the lag window, and H(theta) measured beside the fitted model's prediction. --band picks the
    band of a multi-band DEM.

    \b
    Examples:
      anisoterrain fit dem3.tif
      anisoterrain fit dem3.tif --model scale-break
      anisoterrain fit dem3.tif --model fbs --json fit.json --plot fit.png
      anisoterrain fit dem3.tif --model bands
      anisoterrain fit dem3.tif --model afbf --reference-length 1000
      anisoterrain generate like dem3.tif -o new.tif
    """
    import json
    from pathlib import Path

    from ..fit.engine import fit as fit_model
    from ..io import write_together

    model_name, options = fit_options(opts)
    outputs, plot_format = _checked_outputs(opts)
    if model_name.lower() == "auto":
        from ..fit.choice import fit_best

        result = fit_best(dem, options=options, threads=opts["threads"])  # dem: the Grid, read once
    else:
        result = fit_model(dem, model_name, options=options, threads=opts["threads"])
    click.echo(format_report(result, Path(dem.source).name))

    writers = {}
    if "--json" in outputs:
        text = json.dumps({"dem": dem.source, **result.to_dict()}, indent=1, allow_nan=False) + "\n"
        writers[outputs["--json"]] = lambda tmp: tmp.write_text(text)
    if plot_format is not None:
        from ..viz.plot import polar_fit

        figure = polar_fit(result)
        writers[outputs["--plot"]] = lambda tmp: figure.savefig(tmp, format=plot_format, dpi=120)
    if writers:
        write_together(writers, force=opts["force"])


def fit_options(opts):
    """The model's name and the command's options as a :class:`~anisoterrain.fit.FitOptions`
    (``--lags``, ``--directions``, ``--blocks``, ``--reference-length``)."""
    from ..fit.engine import FitOptions
    from .analyze import parse_lags

    check_model_name(opts["model_name"])
    lags = parse_lags(opts["lags"])
    fields = {key: opts[key] for key in ("directions", "blocks", "reference_length")}
    return opts["model_name"], FitOptions(lags=lags, **fields)


def _checked_outputs(opts):
    """({option: path} of --plot and --json, each writable and different; the plot's format or None)."""
    from pathlib import Path

    from ..io import check_writable
    from .analyze import _plot_format

    outputs = {}
    for hint, key in (("--plot", "plot_path"), ("--json", "json_path")):
        if opts[key] is not None:
            try:
                check_writable([Path(opts[key])], opts["force"])
            except (FileExistsError, FileNotFoundError) as err:
                raise click.BadParameter(str(err), param_hint=hint) from None
            outputs[hint] = Path(opts[key])
    if len(outputs) == 2 and outputs["--plot"].resolve() == outputs["--json"].resolve():
        raise click.BadParameter("--plot and --json name the same file", param_hint="--json")
    return outputs, _plot_format(outputs["--plot"]) if "--plot" in outputs else None
