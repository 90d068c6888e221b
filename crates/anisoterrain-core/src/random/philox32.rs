//! Stream version 2: Philox4x32-10, computed sixteen blocks at a time in SIMD lanes, with one
//! 32-bit word per node and blocks shared by the nodes of one level.
//!
//! Version 1 ([`crate::rng`]) spends a quarter of a Philox4x64-10 block (five 64x64->128
//! multiplies, which no x86 SIMD unit does) on each node, and wastes the blocks' unused lanes
//! when a row draws every other column or a coarse level. Version 2 draws each node's first
//! normal from one 32-bit word of a Philox4x32-10 block (Salmon et al., SC'11; Random123's
//! `philox4x32_10`), whose 32x32->64 multiplies vectorise (`vpmuludq`), and lays the blocks out
//! so that every row the generators draw uses all four lanes of every block it computes.
//!
//! # State layout (the documented mapping; the tests below and the golden digests guard it)
//!
//! ```text
//!   key      = [lo32(seed) ^ lo32(KEY_TAG), hi32(seed) ^ hi32(KEY_TAG)]
//!   level    l = min(tz(col), tz(row), 47)      tz = trailing zeros, tz(0) = 64
//!   indices  (A, B) = (row >> l, col >> l)      arithmetic shifts
//!   shared   philox4x32(key, [lo32(G), lo32(A), hi16(G) | hi16(A) << 16,
//!                             process | l << 8 | (B & 1) << 14])      G = B >> 3
//!   first word = shared[(B >> 1) & 3]
//!   private  philox4x32(key, [lo32(col), lo32(row), hi16(col) | hi16(row) << 16,
//!                             process | attempt << 8 | 1 << 31])  attempt = 0, 1, ...
//!   private 64-bit words = (w0 | w1 << 32), (w2 | w3 << 32) of each private block
//! ```
//!
//! `hi16(v)` is bits 32..48 of the two's-complement coordinate: coordinates are distinct
//! modulo 2^48 (within +-2^47 pixels, 1.4e14, far beyond any world of `world_scale <= 2^40`).
//! `process` must be below 2^8 (the `PROCESS_*` constants are). A node's level is the level at
//! which midpoint displacement creates it (its spacing is `2^l` pixels), so the new nodes of a
//! refinement row are consecutive (odd rows) or every other (even rows) indices B of one level:
//! the eight indices `8G .. 8G + 7` share two blocks, the even ones one and the odd ones the
//! other, and either kind of row uses whole blocks.
//!
//! The first normal of a node is the ziggurat of [`crate::rng::Normal`] on its 32-bit word
//! (layer = the low 8 bits, a symmetric uniform in (-1, 1) from the top 24 bits); the draws
//! that fail the fast test (about 1 %) continue on the node's private stream of 64-bit words
//! with version 1's 64-bit ziggurat, as do a node's further normals. Every value is a pure
//! function of (seed, process, node), whatever the thread count or the order of computation.

use crate::random::dispatch::dispatch;
use crate::rng::KEY_TAG;

const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;

/// Blocks computed together in SIMD lanes.
pub const LANES: usize = 16;
/// Bit of the fourth counter word that marks a node's private stream.
pub const PRIVATE: u32 = 1 << 31;
/// The coarsest level a node's counter names (coordinates are distinct modulo 2^48).
const MAX_LEVEL: u32 = 47;

/// One Philox4x32 block with 10 rounds (Random123's `philox4x32_10`).
#[inline]
pub fn philox4x32_10(counter: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let mut c = counter;
    let mut k = key;
    for round in 0..10 {
        if round > 0 {
            k[0] = k[0].wrapping_add(W0);
            k[1] = k[1].wrapping_add(W1);
        }
        let p0 = M0 as u64 * c[0] as u64;
        let p1 = M1 as u64 * c[2] as u64;
        c = [
            (p1 >> 32) as u32 ^ c[1] ^ k[0],
            p1 as u32,
            (p0 >> 32) as u32 ^ c[3] ^ k[1],
            p0 as u32,
        ];
    }
    c
}

/// [`LANES`] blocks at once, structure of arrays: `c[w][b]` is word `w` of block `b`, in and
/// out. The same operations as [`philox4x32_10`] lane by lane, in loops the compiler
/// vectorises.
#[inline(always)]
fn philox_lanes(c: &mut [[u32; LANES]; 4], key: [u32; 2]) {
    let mut k = key;
    for round in 0..10 {
        if round > 0 {
            k[0] = k[0].wrapping_add(W0);
            k[1] = k[1].wrapping_add(W1);
        }
        let mut n = [[0u32; LANES]; 4];
        for b in 0..LANES {
            let p0 = M0 as u64 * c[0][b] as u64;
            let p1 = M1 as u64 * c[2][b] as u64;
            n[0][b] = (p1 >> 32) as u32 ^ c[1][b] ^ k[0];
            n[1][b] = p1 as u32;
            n[2][b] = (p0 >> 32) as u32 ^ c[3][b] ^ k[1];
            n[3][b] = p0 as u32;
        }
        *c = n;
    }
}

/// The stream-2 key of a version-1 key `[seed, KEY_TAG]`.
#[inline]
pub fn key32(key: [u64; 2]) -> [u32; 2] {
    let seed = key[0];
    [
        seed as u32 ^ KEY_TAG as u32,
        (seed >> 32) as u32 ^ (KEY_TAG >> 32) as u32,
    ]
}

/// Bits 32..48 of a coordinate.
#[inline(always)]
fn hi16(v: i64) -> u32 {
    ((v >> 32) as u32) & 0xffff
}

/// The level of node (`col`, `row`): the trailing zeros they share, at most 47.
#[inline(always)]
pub fn level(col: i64, row: i64) -> u32 {
    (col | row).trailing_zeros().min(MAX_LEVEL)
}

/// Counter of the shared block of the nodes with index group `g` and parity `parity` in row
/// `a` of level `l`.
#[inline(always)]
fn shared_counter(process: u32, l: u32, a: i64, g: i64, parity: u32) -> [u32; 4] {
    [
        g as u32,
        a as u32,
        hi16(g) | hi16(a) << 16,
        process | l << 8 | parity << 14,
    ]
}

/// The first word of node (`col`, `row`) of `process` (`process < 2^8`).
#[inline]
pub fn first_word(key: [u32; 2], process: u32, col: i64, row: i64) -> u32 {
    let l = level(col, row);
    let (a, b) = (row >> l, col >> l);
    let block = philox4x32_10(shared_counter(process, l, a, b >> 3, (b & 1) as u32), key);
    block[((b >> 1) & 3) as usize]
}

/// The first words of the nodes (`col0 + stride * k`, `row`), k = 0 .. `out.len()`, of
/// `process`: `out[k] = first_word(key, process, col_k, row)`, with `stride > 0`.
///
/// When the nodes are the consecutive or every-other indices of one level (every row that
/// midpoint displacement refines), the row's blocks are computed [`LANES`] at a time and each
/// is read for all its lanes; otherwise each node's block is computed on its own (still
/// [`LANES`] at a time).
pub fn first_words(key: [u32; 2], process: u32, row: i64, col0: i64, stride: i64, out: &mut [u32]) {
    assert!(stride > 0, "stride must be positive, got {stride}");
    first_words_fastest(key, process, row, col0, stride, out);
}

dispatch! {
    /// [`first_words_loop`], compiled with AVX2 where the CPU has it.
    fn first_words_fastest(key: [u32; 2], process: u32, row: i64, col0: i64, stride: i64, out: &mut [u32]) =
        first_words_loop ["avx2" if "avx2"]
}

/// The level and index step shared by all nodes (`col0 + stride * k`, `row`), if they have one.
#[inline(always)]
fn uniform_level(row: i64, col0: i64, stride: i64) -> Option<(u32, i64)> {
    let (tr, tc, ts) = (
        row.trailing_zeros().min(MAX_LEVEL),
        col0.trailing_zeros(),
        stride.trailing_zeros(),
    );
    // tz(col0 + k stride) >= min(tc, ts), with equality for every k when tc < ts.
    let l = if tr <= tc.min(ts) {
        tr
    } else if tc < ts && tc < tr {
        tc
    } else {
        return None;
    };
    Some((l, stride >> l))
}

/// The body of [`first_words`].
#[inline(always)]
fn first_words_loop(
    key: [u32; 2],
    process: u32,
    row: i64,
    col0: i64,
    stride: i64,
    out: &mut [u32],
) {
    if out.is_empty() {
        return;
    }
    match uniform_level(row, col0, stride) {
        Some((l, step @ (1 | 2))) => level_row(key, process, l, row >> l, col0 >> l, step, out),
        Some(_) => each_node(key, process, row, col0, stride, out),
        None => by_parity(key, process, row, col0, stride, out),
    }
}

/// Nodes of several levels (an even row of a window, every column): the nodes at even and at
/// odd positions k, each a sequence of twice the stride, computed apart and interleaved. The
/// stride's trailing zeros grow at each split, so every sequence ends at one level.
fn by_parity(key: [u32; 2], process: u32, row: i64, col0: i64, stride: i64, out: &mut [u32]) {
    let n = out.len();
    let mut even = vec![0u32; n.div_ceil(2)];
    let mut odd = vec![0u32; n / 2];
    first_words_loop(key, process, row, col0, 2 * stride, &mut even);
    first_words_loop(key, process, row, col0 + stride, 2 * stride, &mut odd);
    for (k, value) in out.iter_mut().enumerate() {
        *value = if k % 2 == 0 { even[k / 2] } else { odd[k / 2] };
    }
}

/// Nodes B = b0 + step * k (step 1 or 2) of row `a` of level `l`: whole shared blocks.
#[inline(always)]
fn level_row(key: [u32; 2], process: u32, l: u32, a: i64, b0: i64, step: i64, out: &mut [u32]) {
    let n = out.len();
    let mut c = [[0u32; LANES]; 4];
    if step == 1 {
        // Virtual row: index v = B - 8 g0 holds node B; a batch of LANES blocks covers
        // LANES / 2 groups (both parities): 4 * LANES indices.
        let g0 = b0 >> 3;
        let off = (b0 - 8 * g0) as usize;
        let mut k = 0usize;
        let mut g = g0;
        while k < n {
            for b in 0..LANES {
                let w = shared_counter(process, l, a, g + (b / 2) as i64, (b & 1) as u32);
                for (word, value) in c.iter_mut().zip(w) {
                    word[b] = value;
                }
            }
            philox_lanes(&mut c, key);
            let mut virt = [0u32; 4 * LANES];
            for b in 0..LANES {
                for (lane, word) in c.iter().enumerate() {
                    virt[8 * (b / 2) + (b & 1) + 2 * lane] = word[b];
                }
            }
            // This batch holds indices 8 (g - g0) .. + 4 LANES of the virtual row.
            let skip = if k == 0 { off } else { 0 };
            let take = (4 * LANES - skip).min(n - k);
            out[k..k + take].copy_from_slice(&virt[skip..skip + take]);
            k += take;
            g += (LANES / 2) as i64;
        }
    } else {
        // Every other index, parity p: block g holds B = 8 g + p + 2 lane, virtual index
        // (B - 8 g0 - p) / 2 = 4 (g - g0) + lane.
        let p = (b0 & 1) as u32;
        let g0 = b0 >> 3;
        let off = ((b0 - 8 * g0 - p as i64) / 2) as usize;
        let mut k = 0usize;
        let mut g = g0;
        while k < n {
            for b in 0..LANES {
                let w = shared_counter(process, l, a, g + b as i64, p);
                for (word, value) in c.iter_mut().zip(w) {
                    word[b] = value;
                }
            }
            philox_lanes(&mut c, key);
            let mut virt = [0u32; 4 * LANES];
            for b in 0..LANES {
                for (lane, word) in c.iter().enumerate() {
                    virt[4 * b + lane] = word[b];
                }
            }
            let skip = if k == 0 { off } else { 0 };
            let take = (4 * LANES - skip).min(n - k);
            out[k..k + take].copy_from_slice(&virt[skip..skip + take]);
            k += take;
            g += LANES as i64;
        }
    }
}

/// Any nodes: each node's own shared block, [`LANES`] nodes at a time.
#[inline(always)]
fn each_node(key: [u32; 2], process: u32, row: i64, col0: i64, stride: i64, out: &mut [u32]) {
    let mut c = [[0u32; LANES]; 4];
    let mut lanes = [0usize; LANES];
    for (chunk_index, chunk) in out.chunks_mut(LANES).enumerate() {
        for (b, lane) in lanes.iter_mut().enumerate().take(chunk.len()) {
            let col = col0 + stride * (chunk_index * LANES + b) as i64;
            let l = level(col, row);
            let (a, bi) = (row >> l, col >> l);
            let w = shared_counter(process, l, a, bi >> 3, (bi & 1) as u32);
            for (word, value) in c.iter_mut().zip(w) {
                word[b] = value;
            }
            *lane = ((bi >> 1) & 3) as usize;
        }
        philox_lanes(&mut c, key);
        for (b, value) in chunk.iter_mut().enumerate() {
            *value = c[lanes[b]][b];
        }
    }
}

/// The private stream of 64-bit words of node (`col`, `row`) of `process`.
pub struct PrivateStream {
    key: [u32; 2],
    counter: [u32; 4],
    words: [u64; 2],
    next: usize,
}

impl PrivateStream {
    /// The stream of node (`col`, `row`) of `process` (`process < 2^8`).
    #[inline]
    pub fn new(key: [u32; 2], process: u32, col: i64, row: i64) -> Self {
        PrivateStream {
            key,
            counter: [
                col as u32,
                row as u32,
                hi16(col) | hi16(row) << 16,
                process | PRIVATE,
            ],
            words: [0; 2],
            next: 2,
        }
    }

    /// The next 64 random bits: the words of block `attempt` = 0, 1, ... in pairs.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        if self.next == 2 {
            let w = philox4x32_10(self.counter, self.key);
            self.words = [
                w[0] as u64 | (w[1] as u64) << 32,
                w[2] as u64 | (w[3] as u64) << 32,
            ];
            self.counter[3] = self.counter[3].wrapping_add(1 << 8);
            self.next = 0;
        }
        let word = self.words[self.next];
        self.next += 1;
        word
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Known-answer vectors of Random123 (`kat_vectors`, philox4x32_10).
    #[test]
    fn philox_known_answers() {
        assert_eq!(
            philox4x32_10([0; 4], [0; 2]),
            [0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8]
        );
        assert_eq!(
            philox4x32_10([u32::MAX; 4], [u32::MAX; 2]),
            [0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd]
        );
        assert_eq!(
            philox4x32_10(
                [0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344],
                [0xa4093822, 0x299f31d0]
            ),
            [0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1]
        );
    }

    #[test]
    fn lanes_equal_single_blocks() {
        let key = [0x1234_5678, 0x9abc_def0];
        let mut c = [[0u32; LANES]; 4];
        let mut expect = Vec::new();
        for b in 0..LANES {
            let counter = [b as u32 * 7, u32::MAX - b as u32, 3, b as u32 * 1000];
            for w in 0..4 {
                c[w][b] = counter[w];
            }
            expect.push(philox4x32_10(counter, key));
        }
        philox_lanes(&mut c, key);
        for (b, block) in expect.iter().enumerate() {
            for w in 0..4 {
                assert_eq!(c[w][b], block[w]);
            }
        }
    }

    #[test]
    fn levels_are_the_shared_trailing_zeros() {
        assert_eq!(level(1, 0), 0);
        assert_eq!(level(2, 4), 1);
        assert_eq!(level(8, 0), 3);
        assert_eq!(level(-8, 16), 3);
        assert_eq!(level(0, 0), MAX_LEVEL);
    }

    /// `first_words` (and its portable loop) equals `first_word` node by node, for the rows
    /// the generators draw (consecutive and every-other indices at several levels) and for
    /// rows of no single level, odd and negative first columns, lengths inside and beyond a
    /// batch.
    #[test]
    fn first_words_are_first_word() {
        let key = key32([0x5eed, KEY_TAG]);
        let mut out = vec![0u32; 300];
        let mut portable = vec![0u32; 300];
        for (row, col0, stride) in [
            (1i64, -9i64, 1i64),
            (3, 0, 1),
            (2, 1, 2),
            (-6, -3, 2),
            (4, 2, 4),
            (12, 6, 4),
            (8, 4, 8),
            (5, 7, 2),
            (0, 0, 1),
            (0, 0, 16),
            (16, -32, 16),
            (6, 1 << 40, 3),
            (1 << 35, 5, 1),
        ] {
            for len in [0usize, 1, 2, 5, 63, 64, 65, 129, 300] {
                first_words(key, 9, row, col0, stride, &mut out[..len]);
                first_words_loop(key, 9, row, col0, stride, &mut portable[..len]);
                for k in 0..len {
                    let expect = first_word(key, 9, col0 + stride * k as i64, row);
                    assert_eq!(
                        out[k], expect,
                        "row {row} col0 {col0} stride {stride} k {k}"
                    );
                    assert_eq!(portable[k], expect);
                }
            }
        }
    }

    /// Distinct nodes of a refinement pattern never read the same word of the same block.
    #[test]
    fn nodes_have_distinct_words() {
        let mut seen = std::collections::HashSet::new();
        for row in -20i64..20 {
            for col in -20i64..20 {
                let l = level(col, row);
                let (a, b) = (row >> l, col >> l);
                let counter = shared_counter(1, l, a, b >> 3, (b & 1) as u32);
                assert!(seen.insert((counter, (b >> 1) & 3)), "({row}, {col})");
            }
        }
    }

    #[test]
    fn private_words_pair_the_blocks_words() {
        let key = key32([3, KEY_TAG]);
        let mut stream = PrivateStream::new(key, 2, -5, 7);
        let counter = [-5i64 as u32, 7, 0xffff, 2 | PRIVATE];
        let first = philox4x32_10(counter, key);
        let second = philox4x32_10([counter[0], 7, 0xffff, 2 | PRIVATE | 1 << 8], key);
        assert_eq!(stream.next_u64(), first[0] as u64 | (first[1] as u64) << 32);
        assert_eq!(stream.next_u64(), first[2] as u64 | (first[3] as u64) << 32);
        assert_eq!(
            stream.next_u64(),
            second[0] as u64 | (second[1] as u64) << 32
        );
    }
}
