"""An independent, slow, pure-Python implementation of the documented generation algorithm.

It uses NumPy's Philox4x64 (not our Rust one) for the random bits of stream 1, randomgen's
Philox4x32 for those of stream 2, and re-derives the ziggurat, the node-to-counter mappings
and the triangle-net subdivision from the documentation in
crates/anisoterrain-core/src/random/rng.rs, random/philox32.rs and generation/mpd2d.rs. The
tests compare the core against it on small grids.
"""

from __future__ import annotations

import math

import numpy as np

KEY_TAG = int.from_bytes(b"anisoter", "little")
MASK = (1 << 64) - 1
PROCESS_MPD2D = 1


def philox_block(seed, counter):
    """Philox4x64-10 of ``counter`` (4 words) under key (seed, KEY_TAG), by NumPy."""
    value = sum((w & MASK) << (64 * i) for i, w in enumerate(counter))
    before = (value - 1) % (1 << 256)  # NumPy increments the counter before each block
    words = np.array([(before >> (64 * i)) & MASK for i in range(4)], dtype=np.uint64)
    gen = np.random.Philox(key=np.array([seed, KEY_TAG], dtype=np.uint64), counter=words)
    return [int(w) for w in gen.random_raw(4)]


EXTRA = 1 << 63
MASK32 = (1 << 32) - 1


def philox4x32_block(seed, counter):
    """Philox4x32-10 of ``counter`` (4 words of 32 bits) under stream 2's key, by randomgen: the
    key's two words are the halves of ``seed ^ KEY_TAG``."""
    from randomgen import Philox

    value = sum((w & MASK32) << (32 * i) for i, w in enumerate(counter))
    before = (value - 1) % (1 << 128)  # randomgen, like NumPy, increments before each block
    gen = Philox(key=(seed ^ KEY_TAG) & MASK, counter=before, number=4, width=32)
    return [int(w) for w in gen.random_raw(4)]


def _level(col, row):
    """The level of a node under stream 2: the trailing zeros col and row share, at most 47."""
    v = col | row
    return 47 if v == 0 else min((v & -v).bit_length() - 1, 47)


def _hi16(v):
    return (v >> 32) & 0xFFFF


def first_word2(seed, process, col, row):
    """A node's 32-bit first word under stream 2: lane (B >> 1) & 3 of the block of its level l,
    row index A = row >> l and group G = (col >> l) >> 3, parity B & 1."""
    lvl = _level(col, row)
    a, b = row >> lvl, col >> lvl
    g = b >> 3
    counter = [g & MASK32, a & MASK32, _hi16(g) | _hi16(a) << 16, process | lvl << 8 | (b & 1) << 14]
    return philox4x32_block(seed, counter)[(b >> 1) & 3]


def private_words2(seed, process, col, row):
    """A node's private 64-bit words under stream 2: the word pairs of blocks attempt = 0, 1, ..."""
    attempt = 0
    while True:
        counter = [col & MASK32, row & MASK32, _hi16(col) | _hi16(row) << 16, process | attempt << 8 | 1 << 31]
        w = philox4x32_block(seed, counter)
        yield w[0] | w[1] << 32
        yield w[2] | w[3] << 32
        attempt += 1


def node_words(seed, process, col, row):
    """The 64-bit words of a node's stream: its lane (col mod 4) of the block it shares with
    its neighbours (counter [col // 4, row, process, 0]), then its private stream (counter
    [col, row, process | EXTRA, attempt])."""
    yield philox_block(seed, [(col >> 2) & MASK, row & MASK, process, 0])[col & 3]
    attempt = 0
    while True:
        yield from philox_block(seed, [col & MASK, row & MASK, process | EXTRA, attempt])
        attempt += 1


def _open01(bits):
    return ((bits >> 11) + 0.5) * 2.0**-53


class Ziggurat:
    R = 3.654152885361009
    V = 0.00492867323399

    def __init__(self):
        f = self.density
        x = [0.0] * 257
        x[0] = self.V / f(self.R)
        x[1] = self.R
        for i in range(1, 255):
            x[i + 1] = math.sqrt(-2.0 * math.log(f(x[i]) + self.V / x[i]))
        x[256] = 0.0
        self.x = x
        self.f = [f(v) for v in x]

    @staticmethod
    def density(x):
        return math.exp(-0.5 * x * x)

    def sample(self, words):
        while True:
            bits = next(words)
            layer = bits & 0xFF
            u = 2.0 * _open01(bits) - 1.0
            value = self._test(layer, u, words)
            if value is not None:
                return value

    def _test(self, layer, u, words):
        """The fast test, then the tail or the wedge on further ``words``; None if rejected."""
        x = u * self.x[layer]
        if abs(x) < self.x[layer + 1]:
            return x
        if layer == 0:
            while True:
                t = -math.log(_open01(next(words))) / self.R
                y = -math.log(_open01(next(words)))
                if 2.0 * y >= t * t:
                    return -(self.R + t) if u < 0 else self.R + t
        y = self.f[layer + 1] + (self.f[layer] - self.f[layer + 1]) * _open01(next(words))
        return x if y < self.density(x) else None

    def first2(self, word, words):
        """Stream 2's first normal of a node from its 32-bit ``word`` (layer: low 8 bits; a
        symmetric uniform from the top 24), then ``sample`` on its private ``words`` if rejected."""
        u = ((word >> 8) + 0.5) * 2.0**-23 - 1.0
        value = self._test(word & 0xFF, u, words)
        return self.sample(words) if value is None else value

    def node2(self, seed, process, col, row, count):
        """The first ``count`` normals of a node under stream 2."""
        words = private_words2(seed, process, col, row)
        first = self.first2(first_word2(seed, process, col, row), words)
        return [first] + [self.sample(words) for _ in range(count - 1)]


def triangle_mpd(seed, world_scale, coarse_sd, table, stream=1):
    """The (S + 1) x (S + 1) triangle-net MPD of one world square, node by node."""
    zig = Ziggurat()

    def g(row, col):
        if stream == 2:
            return zig.node2(seed, PROCESS_MPD2D, col, row, 1)[0]
        return zig.sample(node_words(seed, PROCESS_MPD2D, col, row))

    n = world_scale
    z = np.full((n + 1, n + 1), np.nan)
    for r in (0, n):
        for c in (0, n):
            z[r, c] = coarse_sd * g(r, c)
    step = n
    for level in range(int(math.log2(n))):
        half = step // 2
        sd_h, sd_v, sd_c = table[level]
        for r in range(0, n + 1, step):
            for c in range(half, n + 1, step):
                z[r, c] = 0.5 * (z[r, c - half] + z[r, c + half]) + sd_h * g(r, c)
        for r in range(half, n + 1, step):
            for c in range(0, n + 1, step):
                z[r, c] = 0.5 * (z[r - half, c] + z[r + half, c]) + sd_v * g(r, c)
        for r in range(half, n + 1, step):
            for c in range(half, n + 1, step):
                z[r, c] = 0.5 * (z[r - half, c - half] + z[r + half, c + half]) + sd_c * g(r, c)
        step = half
    return z
