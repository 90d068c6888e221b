"""SAR simulation speed against baselines run in the same process.

Image: a 2049^2 CFBS DEM to a speckled (4-look) sigma0 image on the DEM's grid, against
* the DEM's own generation (anisoterrain.generate, Rust);
* the bare per-node NumPy work every simulator does at least once: gradient, local incidence
  and Muhleman's law on the grid (no accumulation, no masks);
* one nearest-cell np.bincount of every node into the slant grid (the cheapest accumulation).

Echo: a 512-pulse stripmap echo of a point target (a radar whose whole aperture fits in 512
pulses: L_a = 14 m, ideal beam) by direct evaluation and by the fractional-delay method (and
of 64 targets, where the fractional delay pays off), and its range-Doppler focusing, against the forward and inverse 2D FFTs of an array of that size
(the floor of any frequency-domain focusing). The focused target's resolution and PSLR are
printed beside the theory, so that the timed work is a real focusing.

Goals on the 2-core machine: the 2049^2 speckled 4-look image in at most 1 s, and with an oblique
look (30 deg off broadside, look_azimuth 120) in at most 2 s; focusing within 3x the
two 2D FFTs (the range crop to the fully compressed samples makes the azimuth steps small).

Budget (--budget): the time the simulator estimates before it starts (anisoterrain.sar._budget,
which refuses jobs estimated above 10 minutes) beside the time it takes, on fBm DEMs from
ordinary relief to 16-bit counts read as meters; the estimate is meant to err long (its rates
are half the two-thread rates measured here).

    python benchmarks/bench_sar.py [--size 2049] [--pulses 512] [--repeat 3] [--budget]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.fft

import anisoterrain as at
from anisoterrain.sar import Radar, impulse_response, muhleman, point_echo, range_doppler, simulate
from anisoterrain.sar.echo import SPEED_OF_LIGHT


def best_time(fn, repeat):
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def per_node_brightness(z, pixel, incidence=35.0, altitude=700e3):
    """Gradient, local incidence and sigma0 per node: the floor of per-node NumPy work."""
    zy, zx = np.gradient(z, pixel)
    rows = z.shape[0]
    g = altitude * np.tan(np.radians(incidence)) + (np.arange(rows) - rows / 2)[:, None] * pixel
    phi = np.arctan2(g, altitude - z)
    cos_local = (zy * np.sin(phi) + np.cos(phi)) / np.sqrt(1 + zx * zx + zy * zy)
    return muhleman(np.arccos(np.clip(cos_local, -1, 1)))


def nearest_cell_splat(z, pixel, incidence=35.0, altitude=700e3):
    rows, cols = z.shape
    g = altitude * np.tan(np.radians(incidence)) + (np.arange(rows) - rows / 2)[:, None] * pixel
    slant = np.hypot(g, altitude - z)
    spacing = pixel * np.sin(np.radians(incidence))
    k = np.rint((slant - slant.min()) / spacing).astype(np.int64)
    n_r = int(k.max()) + 1
    index = np.arange(cols)[None, :] * n_r + k
    return np.bincount(index.ravel(), weights=np.ones(z.size), minlength=cols * n_r)


def bench_image(size, repeat):
    pixel = 2.0
    t_generate, dem = best_time(
        lambda: at.generate(
            at.CFBS(0.4, 0.8, rho=0.8, p=0.25, azimuth=20.0),
            size,
            seed=1,
            pixel_size=pixel,
            relief=0.035 * size * pixel,
        ),
        repeat,
    )
    z = dem.values.astype(np.float64)
    t_sim, image = best_time(lambda: simulate(dem, looks=4, seed=1), repeat)
    t_node, _ = best_time(lambda: per_node_brightness(z, pixel), repeat)
    t_splat, _ = best_time(lambda: nearest_cell_splat(z, pixel), repeat)
    nodes = size * size
    print(f"image {size}x{size} ({nodes / 1e6:.1f} M nodes), speckled 4-look sigma0 on the DEM grid")
    print(f"  simulate                    {t_sim:8.2f} s   ({t_sim / nodes * 1e9:.0f} ns per node)")
    print(f"  generate the DEM (Rust)     {t_generate:8.2f} s   simulate / generate      = {t_sim / t_generate:6.1f}x")
    print(f"  per-node NumPy brightness   {t_node:8.2f} s   simulate / per-node      = {t_sim / t_node:6.1f}x")
    print(f"  one nearest-cell bincount   {t_splat:8.2f} s   simulate / one bincount  = {t_sim / t_splat:6.1f}x")
    mask = image.mask.values
    print(
        f"  layover {100 * np.mean(mask & 1 > 0):.1f} %, shadow {100 * np.mean(mask & 2 > 0):.1f} %; goal <= 1 s: {'met' if t_sim <= 1 else 'MISSED'}"
    )
    t_oblique, oblique = best_time(lambda: simulate(dem, looks=4, seed=1, look_azimuth=120.0), repeat)
    mask = oblique.mask.values
    print(
        f"  oblique look (30 deg off broadside) {t_oblique:8.2f} s   oblique / generate = {t_oblique / t_generate:6.1f}x; "
        f"layover {100 * np.mean(mask & 1 > 0):.1f} %, shadow {100 * np.mean(mask & 2 > 0):.1f} %; goal <= 2 s: {'met' if t_oblique <= 2 else 'MISSED'}"
    )


def bench_echo(pulses, repeat):
    radar = Radar(antenna_length=14.0, prf=1200.0, beam="rect")
    target = [(0.0, radar.scene_range)]
    start = -pulses / 2 / radar.prf
    t_direct, echo = best_time(
        lambda: point_echo(target, radar, pulses=pulses, start_time=start, method="direct"), repeat
    )
    t_sinc, _ = best_time(lambda: point_echo(target, radar, pulses=pulses, start_time=start, method="sinc"), repeat)
    t_focus, image = best_time(lambda: range_doppler(echo), repeat)
    data = echo.values
    shape = (
        scipy.fft.next_fast_len(2 * data.shape[0]),
        scipy.fft.next_fast_len(data.shape[1] + int(radar.pulse_length * radar.sampling_rate)),
    )
    t_fft, _ = best_time(lambda: scipy.fft.ifft2(scipy.fft.fft2(data, s=shape)), repeat)
    irf = impulse_response(image)
    print(
        f"echo: {pulses} pulses x {data.shape[1]} samples, one point target (aperture {2 * radar.half_aperture(radar.scene_range) / radar.speed * radar.prf:.0f} pulses)"
    )
    print(f"  echo, direct evaluation     {t_direct:8.3f} s")
    print(f"  echo, fractional delay      {t_sinc:8.3f} s   direct / fractional = {t_direct / t_sinc:6.1f}x")
    print(f"  range-Doppler focusing      {t_focus:8.3f} s")
    print(
        f"  2D FFT + inverse {shape[0]}x{shape[1]} {t_fft:6.3f} s   focus / FFTs         = {t_focus / t_fft:6.1f}x; goal < 3x: {'met' if t_focus < 3 * t_fft else 'NOT met'}"
    )
    many = [(x, radar.scene_range + r) for x, r in zip(np.linspace(-60, 60, 64), np.linspace(-80, 80, 64))]
    t_many_direct, _ = best_time(lambda: point_echo(many, radar, pulses=pulses, start_time=start, method="direct"), 1)
    t_many_sinc, _ = best_time(lambda: point_echo(many, radar, pulses=pulses, start_time=start, method="sinc"), repeat)
    print(f"  64 targets, direct          {t_many_direct:8.3f} s")
    print(
        f"  64 targets, fractional      {t_many_sinc:8.3f} s   direct / fractional = {t_many_direct / t_many_sinc:6.1f}x"
    )
    range_theory = 0.886 * SPEED_OF_LIGHT / (2 * radar.bandwidth)
    print(
        f"  range   resolution {irf.range.resolution:.3f} m (theory {range_theory:.3f}), PSLR {irf.range.pslr:.2f} dB, ISLR {irf.range.islr:.2f} dB"
    )
    print(
        f"  azimuth resolution {irf.azimuth.resolution:.3f} m (theory L_a/2 = {radar.antenna_length / 2:.3f}), PSLR {irf.azimuth.pslr:.2f} dB, ISLR {irf.azimuth.islr:.2f} dB"
    )


def bench_budget():
    """Estimated against measured seconds of the image, for ordinary and absurd relief."""
    from anisoterrain.sar import _budget
    from anisoterrain.sar.geometry import Sensor
    from anisoterrain.sar.image import _cell_spacings

    print("budget: estimated / measured seconds of simulate (look azimuth 90 and 30)")
    for size, pixel, relief in ((1025, 2.0, 100.0), (2049, 2.0, 300.0), (513, 1.0, 5000.0), (257, 1.0, 65535.0)):
        dem = at.generate(at.FBS(0.5), size, seed=1, pixel_size=pixel, relief=relief)
        for look in (90.0, 30.0):
            sensor = Sensor(look_azimuth=look)
            spacing = dict(zip(("azimuth_spacing", "range_spacing"), _cell_spacings(sensor, pixel, pixel, None, None)))
            heights = dem.values  # float32, as simulate reads it; its image takes the fused passes
            estimated, nbytes, _ = _budget.estimate(heights, pixel, pixel, sensor, **spacing, fused=True)
            measured, _ = best_time(lambda dem=dem, look=look: simulate(dem, look_azimuth=look), 1)
            print(
                f"  {size:5d}^2 at {pixel:g} m, relief {relief:7.0f} m, look {look:3.0f}: estimated {estimated:7.2f} s, "
                f"measured {measured:7.2f} s ({estimated / measured:5.2f}x), {nbytes / 1e9:6.2f} GB estimated"
            )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=2049)
    parser.add_argument("--pulses", type=int, default=512)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--budget", action="store_true", help="only the estimate against the measured time")
    args = parser.parse_args()
    if args.budget:
        bench_budget()
        return
    bench_image(args.size, args.repeat)
    bench_echo(args.pulses, args.repeat)


if __name__ == "__main__":
    main()
