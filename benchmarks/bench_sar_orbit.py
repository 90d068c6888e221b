"""SAR from an orbit: geocoding and the InSAR pair against one image, and the flat-earth SAR image
against the per-node NumPy brightness, ratios in one process.

Rows (medians of interleaved runs, so that the shared machine's load falls on both sides alike):

* ``geocode / image``: sampling a radar-geometry image onto the DEM's grid
  (:func:`anisoterrain.sar.geocode`) over producing the image (:func:`anisoterrain.sar.orbit_image`
  on the same DEM); goal <= 2;
* ``insar / image``: :func:`anisoterrain.sar.interferogram` (both passes, flat-earth phase,
  coherence, 16-look noise) over one image; goal <= 3;
* ``flat broadside / numpy`` and ``flat look 120 / numpy``: the flat-earth image
  (:func:`anisoterrain.sar.simulate`, sigma0, no speckle) over the per-node NumPy brightness
  (gradient, local incidence, Muhleman's law); goal <= 2;
* ``peak traced memory / DEM``: the largest Python-side allocation (tracemalloc, NumPy arrays
  included; the Rust core's own buffers are not traced) of the orbit image over the DEM's float64 bytes.

The DEM is a CFBS terrain of ``size``^2 nodes at 10 m (relief 0.03 of its width) laid at 45 N, 10 E
(no CRS; ``place``), seen from a circular orbit (693 km, 38 deg, heading 350).

    python benchmarks/bench_sar_orbit.py [--quick]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
import tracemalloc

import numpy as np

import anisoterrain as at
from anisoterrain.sar import circular_orbit, geocode, interferogram, muhleman, orbit_image, simulate
from anisoterrain.sar.insar import baseline_orbit
from anisoterrain.sar.orbit import geodetic_to_ecef

PLACE = (10.0, 45.0)


def per_node_brightness(z, pixel, incidence=35.0, look=(0.0, 1.0)):
    """Gradient, local incidence and sigma0 per node: the floor of per-node NumPy work."""
    gy, gx = np.gradient(z, pixel)
    slope = gx * look[0] + gy * look[1]
    phi = math.radians(incidence)
    cos_local = (slope * math.sin(phi) + math.cos(phi)) / np.sqrt(1 + gx * gx + gy * gy)
    return muhleman(np.arccos(np.clip(cos_local, -1, 1)))


def interleaved(tasks, repeat):
    """{name: median seconds} of the callables ``tasks``, run one after another ``repeat`` times."""
    times = {name: [] for name in tasks}
    for _ in range(repeat):
        for name, task in tasks.items():
            start = time.perf_counter()
            task()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(values) for name, values in times.items()}


def run(quick: bool) -> dict:
    """The rows of the module notes: times (s), ratios and their goals."""
    size, repeat = (513, 2) if quick else (2049, 3)
    pixel = 10.0
    dem = at.generate(
        at.CFBS(0.4, 0.8, rho=0.8, p=0.25, azimuth=20.0), size, seed=4, pixel_size=pixel, relief=0.03 * size * pixel
    )
    orbit = circular_orbit((*PLACE, float(dem.mean())), altitude=693e3, incidence=38.0, heading=350.0)
    second = baseline_orbit(orbit, geodetic_to_ecef(*PLACE, float(dem.mean())), 150.0)
    ground, radar = orbit_image(dem, orbit, place=PLACE)
    z = dem.values
    times = interleaved(
        {
            "image": lambda: orbit_image(dem, orbit, place=PLACE),
            "geocode": lambda: geocode(radar.beta0, ground),
            "insar": lambda: interferogram(dem, orbit, second, place=PLACE),
            "flat_broadside": lambda: simulate(dem, incidence=35.0, look_azimuth=90.0),
            "flat_look_120": lambda: simulate(dem, incidence=35.0, look_azimuth=120.0),
            "numpy_brightness": lambda: per_node_brightness(z, pixel),
        },
        repeat,
    )
    tracemalloc.start()
    orbit_image(dem, orbit, place=PLACE)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    rows = {
        "geocode / image": (times["geocode"] / times["image"], 2.0),
        "insar / image": (times["insar"] / times["image"], 3.0),
        "flat broadside / numpy": (times["flat_broadside"] / times["numpy_brightness"], 2.0),
        "flat look 120 / numpy": (times["flat_look_120"] / times["numpy_brightness"], 2.0),
        "peak traced memory / DEM": (peak / z.astype(np.float64).nbytes, 8.0),
    }
    return {
        "size": size,
        "seconds": {name: round(value, 4) for name, value in times.items()},
        "rows": {name: {"ratio": round(r, 3), "goal": g, "met": r <= g} for name, (r, g) in rows.items()},
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="513^2 and 2 repeats instead of 2049^2 and 3")
    result = run(parser.parse_args().quick)
    print(f"{result['size']}^2 nodes; seconds (medians): {result['seconds']}")
    for name, row in result["rows"].items():
        print(f"{name:28s} {row['ratio']:8.2f}  goal <= {row['goal']:g}  {'met' if row['met'] else 'missed'}")
