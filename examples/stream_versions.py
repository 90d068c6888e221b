"""Normal stream versions: stream 2 (Philox4x32-10 in SIMD lanes) is faster per node; stream 1 (the
default) keeps every seed's terrain of earlier releases. The version is in the attributes, and
regenerate() reproduces either.

Run: python examples/stream_versions.py [SIZE]
"""

import sys
import time

import numpy as np

import anisoterrain as at

size = int(sys.argv[1]) if len(sys.argv) > 1 else 4097
model = at.FBS(0.7, sigma=50.0)
at.generate(model, 65, seed=0, stream=2)  # load the core before timing
seconds = {}
for stream in (1, 2):
    seconds[stream] = float("inf")
    for _ in range(3):  # the best of three: a shared machine's load varies
        start = time.perf_counter()
        dem = at.generate(model, size, seed=7, stream=stream)
        seconds[stream] = min(seconds[stream], time.perf_counter() - start)
    assert dem.attrs["stream"] == stream
    assert np.array_equal(at.regenerate(dem.attrs).values, dem.values)
    # Same model, same statistics: the mean squared increment at lags 1 and 16 along x (the two
    # streams' values agree within sampling error; MPD's own bias is the same for both).
    z = dem.values.astype(np.float64)
    lags = [float(np.mean((z[:, k:] - z[:, :-k]) ** 2)) for k in (1, 16)]
    print(
        f"stream {stream}: {seconds[stream]:.2f} s, mean squared increment at lag 1: {lags[0]:.4f}, 16: {lags[1]:.3f}"
    )
print(f"stream 2 took {seconds[2] / seconds[1]:.2f}x the time of stream 1 (best of three each)")
