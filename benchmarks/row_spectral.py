"""Spectral synthesis of 8193^2 float32 (stream 2; stream 1 timed in the same rounds) against a
10-line float32 scipy.fft synthesis on the same padded grid. Goals: faster (ratio at most 1), and
peak memory at most 2x the output's."""

from __future__ import annotations

import numpy as np
import scipy.fft
from _rows import interleaved, peak_over_output, ratio_samples, row, threads, workers

import anisoterrain as at
from anisoterrain.generation.exact import _even_fast_len


def scipy_spectral(n, hurst, seed, workers):
    """The synthesis a user would write: float32 white noise times |k|^-(H+1), one irfft2."""
    m = _even_fast_len(n)
    ky = scipy.fft.fftfreq(m).astype(np.float32)[:, None]
    kx = scipy.fft.rfftfreq(m).astype(np.float32)[None, :]
    k2 = ky * ky + kx * kx
    k2[0, 0] = 1.0
    amplitude = k2 ** np.float32(-(hurst + 1) / 2)
    amplitude[0, 0] = 0.0
    rng = np.random.default_rng(seed)
    spectrum = rng.standard_normal((m, m // 2 + 1, 2), dtype=np.float32).view(np.complex64)[..., 0] * amplitude
    return np.ascontiguousarray(scipy.fft.irfft2(spectrum, s=(m, m), workers=workers)[:n, :n])


_OURS = """
import anisoterrain as at
def work(warm):
    return at.generate(at.FBS(0.7), 257 if warm else {n}, seed=1, method="spectral", stream=2).values
"""
_THEIRS = """
import sys
sys.path.insert(0, {folder!r})
from row_spectral import scipy_spectral
def work(warm):
    return scipy_spectral(257 if warm else {n}, 0.7, 1, {workers})
"""


def run(quick: bool) -> dict:
    from pathlib import Path

    n = 4097 if quick else 8193
    model = at.FBS(0.7)
    times = interleaved(
        {
            "ours": lambda: at.generate(model, n, seed=1, method="spectral", stream=2, threads=threads()),
            "baseline": lambda: scipy_spectral(n, 0.7, 1, workers()),
            "stream1": lambda: at.generate(model, n, seed=1, method="spectral", threads=threads()),
        },
        3 if quick else 5,
    )
    folder = str(Path(__file__).resolve().parent)
    memory = {
        "ours peak / output": peak_over_output(_OURS.format(n=n)),
        "scipy.fft peak / output": peak_over_output(_THEIRS.format(n=n, folder=folder, workers=workers())),
        "stream 1 x scipy.fft": ratio_samples(times["stream1"], times["baseline"]),
    }
    return row(
        f"spectral method {n}^2 float32, stream 2",
        "a 10-line float32 scipy.fft synthesis on the same padded grid",
        1.0,
        times,
        note="goal: faster, and peak memory at most 2x the output",
        extra=memory,
    )
