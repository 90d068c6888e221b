"""``anisoterrain generate bands|afbf``: K-band fields and anisotropic fractional Brownian fields.

``bands`` takes one comma-separated list per parameter (``--hurst 0.3,0.5,0.7``); an azimuth is
degrees or an integer direction ``P:Q`` (the band along t = P col + Q row). ``afbf`` takes the
Hurst function and the topothesy as a number, a named shape ``NAME:KEY=VALUE,...`` (table lists
separated by ``/``) or the same shape as JSON (:data:`anisoterrain.band_models.SHAPES`).
"""

from __future__ import annotations

import json
import math

import click

from ..models.bands import MAX_BANDS, MAX_COMPONENT, SHAPES, lattice_azimuth, lattice_direction
from ._generation import output_options, run_generation
from .options import (
    _model,
    as_click_error,
    check_azimuth_or_ridge,
    periodic_method,
    ridge_bearing_option,
    terrain_options,
)

_METHOD = click.option(
    "--method",
    type=click.Choice(["mpd", "exact"]),
    default="mpd",
    show_default=True,
    help="mpd: window-addressable 1D MPD per band; exact: Davies-Harte fBm per band.",
)


def _numbers(text, option):
    """A comma-separated list of finite numbers."""
    items = [item.strip() for item in str(text).split(",")]
    try:
        values = [float(item) for item in items]
    except ValueError:
        raise click.BadParameter(
            f"must be a comma-separated list of numbers, got {text!r}", param_hint=option
        ) from None
    if not all(math.isfinite(x) for x in values):
        raise click.BadParameter(f"must be finite numbers, got {text!r}", param_hint=option)
    return values


def _azimuths(text):
    """Band directions: degrees, or P:Q integer directions, each checked to be a lattice direction."""
    out = []
    for item in (s.strip() for s in str(text).split(",")):
        if ":" in item:
            try:
                p, q = (int(s) for s in item.split(":"))
            except ValueError:
                raise click.BadParameter(
                    f"a direction must be degrees or P:Q integers, got {item!r}", param_hint="--azimuth"
                ) from None
            if (p, q) == (0, 0) or max(abs(p), abs(q)) > MAX_COMPONENT or math.gcd(p, q) != 1:
                raise click.BadParameter(
                    f"P:Q must be coprime integers with |P|, |Q| <= {MAX_COMPONENT}, got {item!r}",
                    param_hint="--azimuth",
                )
            out.append(lattice_azimuth(p, q))
            continue
        try:
            angle = float(item)
        except ValueError:
            raise click.BadParameter(
                f"a direction must be degrees or P:Q integers, got {item!r}", param_hint="--azimuth"
            ) from None
        try:
            lattice_direction(angle)
        except ValueError as err:
            raise click.BadParameter(f"{err}; give it as P:Q", param_hint="--azimuth") from None
        out.append(angle)
    return out


def _shape(text, option):
    """A number, ``NAME:KEY=VALUE,...`` or a JSON object -> a shape spec for AFBF."""
    text = str(text).strip()
    try:
        return float(text)
    except ValueError:
        pass
    if text.startswith("{"):
        try:
            spec = json.loads(text)
        except json.JSONDecodeError as err:
            raise click.BadParameter(f"is not valid JSON ({err.msg}), got {text!r}", param_hint=option) from None
        if not isinstance(spec, dict):
            raise click.BadParameter(f"must be a JSON object, got {text!r}", param_hint=option)
        return spec
    name, _, rest = text.partition(":")
    if name not in SHAPES or not rest:
        raise click.BadParameter(
            f"must be a number or NAME:KEY=VALUE,... with NAME one of {', '.join(SHAPES)}, got {text!r}",
            param_hint=option,
        )
    spec = {"shape": name}
    for item in rest.split(","):
        key, eq, value = (s.strip() for s in item.partition("="))
        if not eq or key not in SHAPES[name]:
            raise click.BadParameter(f"{name} takes {'=, '.join(SHAPES[name])}=, got {item!r}", param_hint=option)
        if key == "kind":
            spec[key] = value
            continue
        try:
            spec[key] = [float(x) for x in value.split("/")] if name == "table" else float(value)
        except ValueError:
            raise click.BadParameter(
                f"{key} must be a number{' list (a/b/c)' if name == 'table' else ''}, got {value!r}", param_hint=option
            ) from None
    return spec


def _report_default_directions(model):
    """A note on stderr when the default directions k 180 / K were snapped to lattice directions."""
    exact = [180.0 * k / len(model) for k in range(len(model))]
    moved = max(abs((a - b + 90.0) % 180.0 - 90.0) for a, b in zip(model.azimuth, exact))
    if moved > 1e-9:
        directions = ", ".join(f"{p}:{q} ({a:.3f})" for (p, q), a in zip(model.directions(), model.azimuth))
        click.echo(
            f"note: the default directions k 180 / {len(model)} degrees are snapped to the lattice directions "
            f"P:Q (azimuth, degrees CCW from east) {directions}, the largest move {moved:.3f} degrees",
            err=True,
        )


def _report_snapping(model, ridge):
    """On stderr, the realised ridge bearing and the band directions when snapping them to lattice
    directions moved any by more than 1e-9 degrees."""
    from ..models.bands import default_azimuths
    from ..models.ridges import bands_azimuth_for_ridge, ridge_bearing

    turned = bands_azimuth_for_ridge(ridge, model.hurst, model.sigma, default_azimuths(len(model)), snap=False)
    moved = max(abs((a - b + 90.0) % 180.0 - 90.0) for a, b in zip(model.azimuth, turned))
    if moved <= 1e-9:
        return
    directions = ", ".join(f"{p}:{q} ({a:.3f})" for (p, q), a in zip(model.directions(), model.azimuth))
    click.echo(
        f"ridge bearing {ridge:g} deg asked, {ridge_bearing(model):.3f} deg realised (clockwise from north): the band "
        f"directions snapped to lattice directions P:Q (azimuth, degrees CCW from east) {directions}, the largest "
        f"move {moved:.3f} deg",
        err=True,
    )


@click.command()
@click.option("--hurst", required=True, help="Hurst exponent of each band, in (0, 1): H1,H2,...")
@click.option("--sigma", default=None, help="Increment deviation of each band at lag L, meters (all 1 by default).")
@click.option(
    "--azimuth",
    default=None,
    help="Direction of each band: degrees CCW from +x, or P:Q (by default K equally spaced, lattice "
    "directions for K = 1, 2, 4 only).",
)
@ridge_bearing_option(
    ", across the roughest band (smallest H, then largest sigma): the default directions are turned together "
    "and snapped to lattice directions (at most 0.45 deg off)."
)
@_METHOD
@terrain_options
@output_options
def bands(**opts):
    """A K-band field: K independent 1D fBm along K lattice directions.

    \b
    Examples:
      anisoterrain generate bands --hurst 0.3,0.7 --azimuth 0,90 -o cfbs_like.tif
      anisoterrain generate bands --hurst 0.3,0.5,0.7,0.5 --azimuth 0,45,90,2:1 -o four.tif
      anisoterrain generate bands --hurst 0.3,0.7 --ridge-bearing 45 -o ridges_ne.tif
    """
    from ..models.bands import Bands

    hurst = _numbers(opts.pop("hurst"), "--hurst")
    if len(hurst) > MAX_BANDS:
        raise click.BadParameter(f"must list at most {MAX_BANDS} bands, got {len(hurst)}", param_hint="--hurst")
    sigma_text, azimuth_text, ridge = opts.pop("sigma"), opts.pop("azimuth"), opts.pop("ridge_bearing")
    check_azimuth_or_ridge(azimuth_text, ridge)
    sigma = None if sigma_text is None else _numbers(sigma_text, "--sigma")
    if sigma is not None and len(sigma) != len(hurst):
        raise click.BadParameter(
            f"must list one value per band ({len(hurst)}, as --hurst), got {len(sigma)}", param_hint="--sigma"
        )
    azimuth = None if azimuth_text is None else _azimuths(azimuth_text)
    if azimuth is not None and len(azimuth) != len(hurst):
        raise click.BadParameter(
            f"must list one direction per band ({len(hurst)}, as --hurst), got {len(azimuth)}", param_hint="--azimuth"
        )
    model = _model(
        Bands,
        hurst=("--hurst", hurst),
        sigma=("--sigma", sigma),
        azimuth=("--azimuth", azimuth),
        ridge_bearing=("--ridge-bearing", ridge),
    )
    if ridge is not None:
        _report_snapping(model, ridge)
    elif azimuth is None:
        _report_default_directions(model)
    try:
        model.directions()
    except ValueError as err:
        raise click.BadParameter(f"{err}; give the directions explicitly", param_hint="--azimuth") from None
    run_generation(model, method=periodic_method(opts, opts.pop("method")), net="triangle", opts=opts)


@click.command()
@click.option(
    "--hurst",
    default="0.5",
    show_default=True,
    help="Hurst function beta(theta) in (0, 1): a number, step:inside=,outside=,center=,width=, "
    "cosine:mean=,amplitude=,center=, table:azimuth=a/b/..,value=x/y/..,kind=constant|linear, or JSON.",
)
@click.option("--topothesy", default="1", show_default=True, help="Topothesy tau(theta) >= 0, same forms as --hurst.")
@click.option(
    "--bands",
    "band_count",
    type=click.IntRange(1, MAX_BANDS),
    default=64,
    show_default=True,
    help=f"K, the bands of the approximation (1 to {MAX_BANDS}).",
)
@_METHOD
@terrain_options
@output_options
def afbf(**opts):
    """An anisotropic fractional Brownian field (Bonami & Estrade), as a K-band sum.

    \b
    Examples:
      anisoterrain generate afbf --hurst step:inside=0.2,outside=0.7,center=0,width=45 -o afbf.tif
      anisoterrain generate afbf --hurst cosine:mean=0.5,amplitude=0.2,center=30 --bands 128 -o c.tif
    """
    from ..models.bands import AFBF

    hurst = _shape(opts.pop("hurst"), "--hurst")
    topothesy = _shape(opts.pop("topothesy"), "--topothesy")
    count = opts.pop("band_count")
    model = as_click_error(
        lambda: AFBF(hurst=hurst, topothesy=topothesy, bands=count),
        {"hurst": "--hurst", "topothesy": "--topothesy", "bands": "--bands"},
    )
    run_generation(model, method=periodic_method(opts, opts.pop("method")), net="triangle", opts=opts)


__all__ = ["afbf", "bands"]
