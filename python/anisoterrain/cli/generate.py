"""``anisoterrain generate fbs|cfbs`` (and ``bands``, ``afbf``, ``scale-break``, ``like`` from their modules): make a terrain and write it in the format of -o's extension."""

from __future__ import annotations

import click

from ._generation import output_options, run_generation
from .generate_bands import afbf, bands
from .generate_like import like
from .generate_scale_break import scale_break
from .options import cfbs_model, cfbs_options, fbs_model, fbs_options, terrain_options


@click.group()
def generate():
    """Generate a fractal terrain (FBS or CFBS) and write it.

    \b
    The output format follows the extension of -o: .tif (GeoTIFF), .npy, .png (16-bit
    with a JSON sidecar), .r16 (RAW for game engines), .hdr/.dat (ENVI), .obj, .glb,
    .nc (NetCDF), .zarr.
    """


@generate.command()
@fbs_options
@terrain_options
@output_options
def fbs(**opts):
    """Isotropic fractional Brownian surface (FBS): random midpoint displacement on a net
    (--method mpd, --net), Stein's exact method (stein) or FFT spectral synthesis (spectral).

    \b
    Examples:
      anisoterrain generate fbs --hurst 0.35 --size 1025 --seed 1 -o dem1.tif
      anisoterrain generate fbs --hurst 0.7 --net diamond-square --relief 500 -o hills.png
      anisoterrain generate fbs --hurst 0.5 --size 65537 --chunk 4096 -o big.zarr
      anisoterrain generate fbs --hurst 0.7 --method stein -o exact_fbm.tif
    """
    model, method, net = fbs_model(opts)
    run_generation(model, method=method, net=net, opts=opts)


@generate.command()
@cfbs_options
@terrain_options
@output_options
def cfbs(**opts):
    """Combined fractal Brownian surface (eq 10-13), anisotropic: two 1D processes by midpoint
    displacement (--method mpd) or by Davies-Harte, exact (--method exact, rho = 0).

    \b
    Examples:
      anisoterrain generate cfbs --hx 0.3 --hy 0.6 --rho 0.8 --size 1025 -o dem3.tif
      anisoterrain generate cfbs --hx 0.4 --hy 0.8 --azimuth 30 --relief 800 -o ridges.glb
      anisoterrain generate cfbs --hx 0.3 --hy 0.6 --method exact -o exact.npy
    """
    model, method, net = cfbs_model(opts)
    run_generation(model, method=method, net=net, opts=opts)


__all__ = ["generate"]

generate.add_command(like)
generate.add_command(bands)
generate.add_command(afbf)
generate.add_command(scale_break)
