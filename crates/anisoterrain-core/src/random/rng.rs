//! Counter-based random numbers: Philox4x64-10 and a ziggurat normal sampler.
//!
//! This module's layout is **stream 1**, the stream of every release before versions had
//! numbers; [`crate::philox32`] is stream 2 (Philox4x32-10 in SIMD lanes). [`Stream`] names
//! the version, [`RowNormals`], [`StreamCache`] and [`Normal::next`] draw under either.
//!
//! Every random number in anisoterrain is a pure function of where it is used, never of the
//! order in which a program happens to ask for it. That is what makes a terrain bit-identical
//! across runs, thread counts and machines, and a window generated alone equal to the same
//! window cut from the whole.
//!
//! # State layout (the documented mapping; `tests::golden_*` guard it)
//!
//! ```text
//!   key            = [seed, KEY_TAG]                                   two 64-bit words
//!   shared block   = philox(key, [col >> 2, row, process, 0])          four nodes' first words
//!   first word     = shared block[col & 3]
//!   further words  = philox(key, [col, row, process | EXTRA, attempt])  attempt = 0, 1, ...
//! ```
//!
//! * `seed` is the user's seed (u64).
//! * `KEY_TAG` is the ASCII bytes `"anisoter"` read as a little-endian u64; it keeps our
//!   streams apart from any other Philox user that keys with the bare seed.
//! * `col`, `row` are the node's coordinates on the finest lattice, as two's-complement
//!   `i64` reinterpreted as `u64` (negative coordinates are valid: worlds are unbounded);
//!   `col >> 2` is the arithmetic shift (floor of col / 4) and `col & 3` is col mod 4.
//!   One-dimensional processes put their node index in `col` and 0 in `row`.
//! * `process` names the consumer (see the `PROCESS_*` constants), so two processes that
//!   visit the same node never share a draw. `EXTRA` (bit 63 of the process word) marks a
//!   node's private stream, used only by the rare draws that need more than one word (a
//!   ziggurat rejection, about 1 % of normals) and by callers that want several normals per
//!   node.
//!
//! Four horizontally adjacent nodes share one Philox block, one word each: a node's first
//! normal costs a quarter of a block, which is most of the generators' work. Every word is
//! still a pure function of (seed, process, node).
//!
//! Callers that walk a row ask for the first words of all its nodes at once
//! ([`first_words`]): the row's blocks are computed in one tight loop, where the CPU overlaps
//! the independent blocks' chains of multiplies, and [`Normal::sample_first`] then takes a
//! node's normal from its first word (and from its private stream in the rare case that needs
//! more). [`RowNormals`] does both for a whole row: the fast test on all its words in one
//! vectorised loop, then `sample_first` for the nodes (about 1 %) that failed it. The words,
//! and so the normals, are exactly those of [`NodeStream`] and [`Normal::sample`]; only the
//! order of computation changes.
//!
//! `numpy.random.Philox(key=[seed, KEY_TAG], counter=c - 1).random_raw(4)` returns
//! `philox4x64_10(c, key)` (NumPy increments the counter before each block), which lets the
//! Python tests check this implementation bit for bit against an independent one.

use crate::error::{CoreError, Result};
use crate::philox32::{self, PrivateStream};
use crate::random::dispatch::dispatch;

/// The version of the counter-based normal stream a generator draws from.
///
/// Version 1 is this module's Philox4x64-10 layout; version 2 is [`crate::philox32`]'s
/// Philox4x32-10 layout (one 32-bit word per node, blocks shared by the nodes of a level,
/// computed in SIMD lanes), several times cheaper per node. The same seed gives different
/// terrains under the two versions; each is reproducible forever under its number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Stream {
    /// Philox4x64-10, a quarter block per node (the stream of every release before).
    #[default]
    V1,
    /// Philox4x32-10, one 32-bit word per node.
    V2,
}

impl Stream {
    /// The stream of `version` (1 or 2).
    pub fn from_version(version: u32) -> Result<Self> {
        match version {
            1 => Ok(Stream::V1),
            2 => Ok(Stream::V2),
            _ => Err(CoreError::invalid("stream", "1 or 2", version)),
        }
    }

    /// The version number.
    pub fn version(self) -> u32 {
        match self {
            Stream::V1 => 1,
            Stream::V2 => 2,
        }
    }

    /// `process` as stream 2's 8-bit process field (stream 1 takes any process).
    pub fn check_process(self, process: u64) -> Result<u32> {
        if self == Stream::V2 && process >= 1 << 8 {
            return Err(CoreError::invalid(
                "process",
                "below 256 for stream 2",
                process,
            ));
        }
        Ok(process as u32)
    }
}

/// A source of 64-bit random words: a node's stream after its first word.
pub trait Words {
    /// The next 64 random bits.
    fn next_u64(&mut self) -> u64;

    /// A uniform number in the open interval (0, 1), from the top 53 bits.
    #[inline]
    fn next_open01(&mut self) -> f64 {
        open01(self.next_u64())
    }
}

impl Words for PrivateStream {
    #[inline]
    fn next_u64(&mut self) -> u64 {
        PrivateStream::next_u64(self)
    }
}

/// `"anisoter"` as a little-endian u64: the second key word.
pub const KEY_TAG: u64 = u64::from_le_bytes(*b"anisoter");

/// Two-dimensional random midpoint displacement (every net).
pub const PROCESS_MPD2D: u64 = 1;
/// The pair of one-dimensional MPD processes of the CFBS (eq 10).
pub const PROCESS_CFBS_MPD: u64 = 2;
/// Davies-Harte exact fBm along the CFBS's x axis.
pub const PROCESS_EXACT_X: u64 = 3;
/// Davies-Harte exact fBm along the CFBS's y axis.
pub const PROCESS_EXACT_Y: u64 = 4;
/// Stein's exact isotropic fBm (circulant embedding).
pub const PROCESS_STEIN: u64 = 5;
/// FFT spectral synthesis.
pub const PROCESS_SPECTRAL: u64 = 6;
/// SAR speckle.
pub const PROCESS_SPECKLE: u64 = 7;
/// SAR scatterer phases.
pub const PROCESS_SCATTERER_PHASE: u64 = 8;
/// One-dimensional MPD processes of a K-band field (band k at row k).
pub const PROCESS_BANDS_MPD: u64 = 9;
/// Davies-Harte exact fBm of a K-band field (band k at row k).
pub const PROCESS_BANDS_EXACT: u64 = 10;
/// Bit of the process word that marks a node's private stream of further words.
pub const EXTRA: u64 = 1 << 63;

const M0: u64 = 0xD2E7_470E_E14C_6C93;
const M1: u64 = 0xCA5A_8263_9512_1157;
const W0: u64 = 0x9E37_79B9_7F4A_7C15;
const W1: u64 = 0xBB67_AE85_84CA_A73B;

#[inline(always)]
fn mulhilo(a: u64, b: u64) -> (u64, u64) {
    let p = (a as u128) * (b as u128);
    ((p >> 64) as u64, p as u64)
}

/// One Philox4x64 block with 10 rounds (Salmon et al., SC'11; Random123's `philox4x64_10`).
#[inline]
pub fn philox4x64_10(counter: [u64; 4], key: [u64; 2]) -> [u64; 4] {
    philox_rounds(counter, key)
}

/// The body of [`philox4x64_10`], always inlined, so that [`first_words`]'s loops get it
/// compiled with the instruction set they are compiled for.
#[inline(always)]
fn philox_rounds(counter: [u64; 4], key: [u64; 2]) -> [u64; 4] {
    let mut c = counter;
    let mut k = key;
    for round in 0..10 {
        if round > 0 {
            k[0] = k[0].wrapping_add(W0);
            k[1] = k[1].wrapping_add(W1);
        }
        let (hi0, lo0) = mulhilo(M0, c[0]);
        let (hi1, lo1) = mulhilo(M1, c[2]);
        c = [hi1 ^ c[1] ^ k[0], lo1, hi0 ^ c[3] ^ k[1], lo0];
    }
    c
}

/// The key for a user seed.
#[inline]
pub fn key_for_seed(seed: u64) -> [u64; 2] {
    [seed, KEY_TAG]
}

/// The block that four adjacent nodes share: counter `[col >> 2, row, process, 0]`.
#[inline]
pub fn shared_block(key: [u64; 2], process: u64, col: i64, row: i64) -> [u64; 4] {
    philox4x64_10([(col >> 2) as u64, row as u64, process, 0], key)
}

/// The first words of the nodes (`col0 + stride * k`, `row`) of `process`, k = 0, 1, ...,
/// `out.len() - 1`: `out[k] = shared_block(key, process, col_k, row)[col_k & 3]`.
///
/// Each block is computed once (nodes that share a block read their own lanes of it), in a
/// tight loop of independent blocks that the CPU overlaps: one block's 10 rounds are a chain
/// of dependent multiplies, several blocks' chains are not. On x86-64 CPUs with BMI2 the loop
/// uses `mulx` (a 64x64->128 multiply free of the fixed registers of `mul`); the words are
/// the same on every CPU. `stride` must be positive.
pub fn first_words(key: [u64; 2], process: u64, row: i64, col0: i64, stride: i64, out: &mut [u64]) {
    assert!(stride > 0, "stride must be positive, got {stride}");
    first_words_fastest(key, process, row, col0, stride, out);
}

dispatch! {
    /// [`first_words_loop`], compiled with BMI2 where the CPU has it.
    fn first_words_fastest(key: [u64; 2], process: u64, row: i64, col0: i64, stride: i64, out: &mut [u64]) =
        first_words_loop ["bmi2" if "bmi2"]
}

/// Blocks computed per batch of [`first_words_loop`] at strides below 4.
const BATCH_BLOCKS: usize = 16;

/// The body of [`first_words`] (`stride > 0`).
#[inline(always)]
fn first_words_loop(
    key: [u64; 2],
    process: u64,
    row: i64,
    col0: i64,
    stride: i64,
    out: &mut [u64],
) {
    let counter = |quad: i64| [quad as u64, row as u64, process, 0];
    let n = out.len();
    if n == 0 {
        return;
    }
    if stride >= 4 {
        // Every node has its own block.
        for (k, word) in out.iter_mut().enumerate() {
            let col = col0 + stride * k as i64;
            *word = philox_rounds(counter(col >> 2), key)[(col & 3) as usize];
        }
        return;
    }
    // Strides 1 to 3 read every block from the first node's to the last one's: the blocks'
    // words, concatenated, are a "virtual" row in which node k is word off + stride * k.
    let step = stride as usize;
    let off = (col0 & 3) as usize;
    let needed = off + step * (n - 1) + 1;
    let mut batch = [0u64; 4 * BATCH_BLOCKS];
    let (mut k, mut start) = (0usize, 0usize);
    while k < n {
        let blocks = (needed - start).div_ceil(4).min(BATCH_BLOCKS);
        let quad0 = (col0 >> 2) + (start / 4) as i64;
        for (b, words) in batch.chunks_exact_mut(4).take(blocks).enumerate() {
            words.copy_from_slice(&philox_rounds(counter(quad0 + b as i64), key));
        }
        // Nodes whose word lies in this batch: off + step * k < start + 4 * blocks.
        let end = (start + 4 * blocks - off).div_ceil(step).min(n);
        if step == 1 {
            out[k..end].copy_from_slice(&batch[off + k - start..off + end - start]);
        } else {
            for (j, word) in out[k..end].iter_mut().enumerate() {
                *word = batch[off + step * (k + j) - start];
            }
        }
        k = end;
        start += 4 * blocks;
    }
}

/// The 64-bit words of one node: its lane of the shared block, then its private stream.
pub struct NodeStream {
    key: [u64; 2],
    /// Counter of the private stream; its `attempt` word is the next block to compute.
    counter: [u64; 4],
    first: Option<u64>,
    block: [u64; 4],
    next: usize,
}

impl NodeStream {
    /// The stream of node (`col`, `row`) of `process` (computes the shared block).
    #[inline]
    pub fn new(key: [u64; 2], process: u64, col: i64, row: i64) -> Self {
        Self::with_block(
            key,
            process,
            col,
            row,
            &shared_block(key, process, col, row),
        )
    }

    /// The stream of node (`col`, `row`), given its already computed shared block (the
    /// callers that walk a row compute each block once for its four nodes).
    #[inline]
    pub fn with_block(key: [u64; 2], process: u64, col: i64, row: i64, block: &[u64; 4]) -> Self {
        NodeStream {
            key,
            counter: [col as u64, row as u64, process | EXTRA, 0],
            first: Some(block[(col & 3) as usize]),
            block: [0; 4],
            next: 4,
        }
    }

    /// The stream of node (`col`, `row`) after its first word: its private stream (for the
    /// callers that took the first word from [`first_words`]).
    #[inline]
    pub fn after_first(key: [u64; 2], process: u64, col: i64, row: i64) -> Self {
        NodeStream {
            key,
            counter: [col as u64, row as u64, process | EXTRA, 0],
            first: None,
            block: [0; 4],
            next: 4,
        }
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        if let Some(word) = self.first.take() {
            return word;
        }
        if self.next == 4 {
            self.block = philox4x64_10(self.counter, self.key);
            self.counter[3] = self.counter[3].wrapping_add(1);
            self.next = 0;
        }
        let word = self.block[self.next];
        self.next += 1;
        word
    }

    /// A uniform number in the open interval (0, 1), from the top 53 bits.
    #[inline]
    pub fn next_open01(&mut self) -> f64 {
        open01(self.next_u64())
    }
}

impl Words for NodeStream {
    #[inline]
    fn next_u64(&mut self) -> u64 {
        NodeStream::next_u64(self)
    }
}

/// The normals of one node under either stream version: [`Normal::next`] draws them in order.
pub enum NodeDraws {
    /// Stream 1: the node's words.
    V1(NodeStream),
    /// Stream 2: the node's 32-bit first word (until it is used), then its private stream.
    V2(Option<u32>, PrivateStream),
}

/// The streams of the nodes of one process under one stream version, for callers that draw
/// node by node (stream 1 remembers the last shared block, stream 2 computes each node's).
pub enum StreamCache {
    /// Stream 1.
    V1(BlockCache),
    /// Stream 2: its key and process.
    V2([u32; 2], u32),
}

impl StreamCache {
    /// The streams of `process` under `key` in version `stream` (`process < 2^8` for stream 2).
    pub fn new(stream: Stream, key: [u64; 2], process: u64) -> Self {
        match stream {
            Stream::V1 => StreamCache::V1(BlockCache::new(key, process)),
            Stream::V2 => StreamCache::V2(philox32::key32(key), process as u32),
        }
    }

    /// The draws of node (`col`, `row`).
    #[inline]
    pub fn node(&mut self, col: i64, row: i64) -> NodeDraws {
        match self {
            StreamCache::V1(cache) => NodeDraws::V1(cache.stream(col, row)),
            StreamCache::V2(key, process) => NodeDraws::V2(
                Some(philox32::first_word(*key, *process, col, row)),
                PrivateStream::new(*key, *process, col, row),
            ),
        }
    }
}

/// Remembers the last shared block, so that a walk along a row computes each block once.
pub struct BlockCache {
    key: [u64; 2],
    process: u64,
    tag: Option<(i64, i64)>,
    block: [u64; 4],
}

impl BlockCache {
    /// An empty cache for the streams of `process` under `key`.
    pub fn new(key: [u64; 2], process: u64) -> Self {
        BlockCache {
            key,
            process,
            tag: None,
            block: [0; 4],
        }
    }

    /// The stream of node (`col`, `row`), reusing the cached block when it is the same.
    #[inline]
    pub fn stream(&mut self, col: i64, row: i64) -> NodeStream {
        let tag = (col >> 2, row);
        if self.tag != Some(tag) {
            self.block = shared_block(self.key, self.process, col, row);
            self.tag = Some(tag);
        }
        NodeStream::with_block(self.key, self.process, col, row, &self.block)
    }
}

/// Map 64 random bits to (0, 1): the top 53 bits plus one half, times 2^-53.
#[inline(always)]
pub fn open01(bits: u64) -> f64 {
    ((bits >> 11) as f64 + 0.5) * (1.0 / 9_007_199_254_740_992.0)
}

/// Number of ziggurat layers.
const LAYERS: usize = 256;
/// Right edge of the base layer for 256 layers (Marsaglia & Tsang 2000).
const ZIG_R: f64 = 3.654_152_885_361_009;
/// Area of each layer for 256 layers.
const ZIG_V: f64 = 0.004_928_673_233_99;

/// Standard normal sampler by the ziggurat method (Marsaglia & Tsang 2000, with Doornik's
/// (2005) use of independent bits for the layer index and the abscissa).
///
/// Invariant: `x[0] = V / f(R)`, `x[1] = R`, `x[i+1] = f^-1(f(x[i]) + V / x[i])`,
/// `x[256] = 0`, `f[i] = exp(-x[i]^2 / 2)`, with f the unnormalised normal density. The
/// tables are computed with the pure-Rust `libm`, so they are the same bits everywhere.
/// A value of this type is immutable and shared by all threads of a kernel call.
pub struct Normal {
    x: [f64; LAYERS + 1],
    f: [f64; LAYERS + 1],
}

impl Default for Normal {
    fn default() -> Self {
        Self::new()
    }
}

impl Normal {
    /// The sampler, with its tables computed (a few microseconds; share one per call).
    pub fn new() -> Self {
        let density = |x: f64| libm::exp(-0.5 * x * x);
        let mut x = [0.0; LAYERS + 1];
        let mut f = [0.0; LAYERS + 1];
        x[0] = ZIG_V / density(ZIG_R);
        x[1] = ZIG_R;
        for i in 1..LAYERS - 1 {
            x[i + 1] = libm::sqrt(-2.0 * libm::log(density(x[i]) + ZIG_V / x[i]));
        }
        x[LAYERS] = 0.0;
        for i in 0..=LAYERS {
            f[i] = density(x[i]);
        }
        Normal { x, f }
    }

    /// The next normal number of a node's draws, under its stream version.
    #[inline]
    pub fn next(&self, draws: &mut NodeDraws) -> f64 {
        match draws {
            NodeDraws::V1(stream) => self.sample(stream),
            NodeDraws::V2(first, stream) => match first.take() {
                Some(word) => self.first32(word, stream),
                None => self.sample(stream),
            },
        }
    }

    /// The first normal of a stream-2 node from its 32-bit first word `word`, continuing on
    /// its private `stream` in the rare case that needs more words.
    #[inline(always)]
    fn first32(&self, word: u32, stream: &mut PrivateStream) -> f64 {
        let layer = (word & 0xff) as usize;
        let u = symmetric24(word);
        let x = u * self.x[layer];
        if x.abs() < self.x[layer + 1] {
            return x;
        }
        self.slow_first(layer, u, x, stream)
    }

    /// The first normal of node (`col`, `row`) of `process` under stream 2, whose first word
    /// is `word` (from [`philox32::first_words`]): the stream-2 analogue of
    /// [`sample_first`](Self::sample_first).
    #[inline(always)]
    pub fn sample_first32(
        &self,
        word: u32,
        key: [u32; 2],
        process: u32,
        col: i64,
        row: i64,
    ) -> f64 {
        self.first32(word, &mut PrivateStream::new(key, process, col, row))
    }

    /// One standard normal number drawn from `stream`.
    #[inline]
    pub fn sample<W: Words>(&self, stream: &mut W) -> f64 {
        loop {
            let bits = stream.next_u64();
            let layer = (bits & 0xff) as usize;
            // Symmetric uniform in (-1, 1) from the top 53 bits (independent of `layer`).
            let u = 2.0 * open01(bits) - 1.0;
            let x = u * self.x[layer];
            if x.abs() < self.x[layer + 1] {
                return x;
            }
            if let Some(value) = self.wedge_or_tail(layer, u, x, stream) {
                return value;
            }
        }
    }

    /// The normal number of [`sample`](Self::sample) for the stream of node (`col`, `row`)
    /// of `process` whose first word is `first` (from [`first_words`]): the fast ziggurat
    /// test on `first`; the rare draws that need more words (about 1 %) take them from the
    /// node's private stream, exactly as `sample` does.
    #[inline(always)]
    pub fn sample_first(&self, first: u64, key: [u64; 2], process: u64, col: i64, row: i64) -> f64 {
        let layer = (first & 0xff) as usize;
        let u = 2.0 * open01(first) - 1.0;
        let x = u * self.x[layer];
        if x.abs() < self.x[layer + 1] {
            return x;
        }
        self.slow_first(
            layer,
            u,
            x,
            &mut NodeStream::after_first(key, process, col, row),
        )
    }

    /// The fast ziggurat test of [`sample_first`](Self::sample_first) on a row of first
    /// words: `out[k] = u * x[layer]` for word k, and `slow[k] = 1` where the fast test fails
    /// (the node needs [`sample_first`](Self::sample_first)'s slow path), else 0. The same
    /// floating-point operations per word as `sample_first`, in a loop of independent words
    /// that the compiler vectorises (table lookups as gathers where the CPU has them).
    fn fast_row(&self, words: &[u64], out: &mut [f64], slow: &mut [u8]) {
        fast_row_fastest(&self.x, words, out, slow);
    }

    /// The rest of [`sample_first`](Self::sample_first) after its fast test failed.
    #[cold]
    #[inline(never)]
    fn slow_first<W: Words>(&self, layer: usize, u: f64, x: f64, stream: &mut W) -> f64 {
        match self.wedge_or_tail(layer, u, x, stream) {
            Some(value) => value,
            None => self.sample(stream),
        }
    }

    /// After the fast test failed for `x = u * x[layer]`: the tail draw at the base layer,
    /// else the wedge test (`None` when it rejects and a new draw is needed).
    #[inline]
    fn wedge_or_tail<W: Words>(&self, layer: usize, u: f64, x: f64, stream: &mut W) -> Option<f64> {
        if layer == 0 {
            return Some(self.tail(stream, u < 0.0));
        }
        let y = self.f[layer + 1] + (self.f[layer] - self.f[layer + 1]) * stream.next_open01();
        if y < libm::exp(-0.5 * x * x) {
            Some(x)
        } else {
            None
        }
    }

    /// Marsaglia's (1964) tail method for |x| > R.
    #[cold]
    fn tail<W: Words>(&self, stream: &mut W, negative: bool) -> f64 {
        loop {
            let x = -libm::log(stream.next_open01()) / ZIG_R;
            let y = -libm::log(stream.next_open01());
            if 2.0 * y >= x * x {
                let value = ZIG_R + x;
                return if negative { -value } else { value };
            }
        }
    }

    /// The first normal number of node (`col`, `row`) of `process`.
    #[inline]
    pub fn at(&self, key: [u64; 2], process: u64, col: i64, row: i64) -> f64 {
        self.sample(&mut NodeStream::new(key, process, col, row))
    }

    /// The first two normal numbers of node (`col`, `row`) of `process`.
    #[inline]
    pub fn pair_at(&self, key: [u64; 2], process: u64, col: i64, row: i64) -> (f64, f64) {
        let mut stream = NodeStream::new(key, process, col, row);
        let first = self.sample(&mut stream);
        (first, self.sample(&mut stream))
    }
}

/// A symmetric uniform in (-1, 1) from the top 24 bits of a 32-bit word:
/// `(k + 1/2) / 2^23 - 1` for `k = word >> 8`.
#[inline(always)]
fn symmetric24(word: u32) -> f64 {
    ((word >> 8) as f64 + 0.5) * (1.0 / 8_388_608.0) - 1.0
}

impl Normal {
    /// [`fast_row`](Self::fast_row) on stream 2's 32-bit first words.
    fn fast_row32(&self, words: &[u32], out: &mut [f64], slow: &mut [u8]) {
        fast_row32_fastest(&self.x, words, out, slow);
    }
}

dispatch! {
    /// [`fast_row32_loop`], compiled with AVX2 where the CPU has it.
    fn fast_row32_fastest(table: &[f64; LAYERS + 1], words: &[u32], out: &mut [f64], slow: &mut [u8]) =
        fast_row32_loop ["avx2" if "avx2"]
}

/// The body of [`Normal::fast_row32`]: the fast test of [`Normal::sample_first32`] per word.
#[inline(always)]
fn fast_row32_loop(table: &[f64; LAYERS + 1], words: &[u32], out: &mut [f64], slow: &mut [u8]) {
    for ((&bits, value), flag) in words.iter().zip(out.iter_mut()).zip(slow.iter_mut()) {
        let layer = (bits & 0xff) as usize;
        let x = symmetric24(bits) * table[layer];
        *value = x;
        *flag = (x.abs() < table[layer + 1]) as u8 ^ 1;
    }
}

dispatch! {
    /// [`fast_row_loop`], compiled with AVX-512 (F and DQ: 64-bit integer to f64 conversions)
    /// or else AVX2, where the CPU has them.
    fn fast_row_fastest(table: &[f64; LAYERS + 1], words: &[u64], out: &mut [f64], slow: &mut [u8]) =
        fast_row_loop ["avx512f,avx512dq" if "avx512f" && "avx512dq"; "avx2" if "avx2"]
}

/// The body of [`Normal::fast_row`]: `table` is the ziggurat's `x`.
#[inline(always)]
fn fast_row_loop(table: &[f64; LAYERS + 1], words: &[u64], out: &mut [f64], slow: &mut [u8]) {
    for ((&bits, value), flag) in words.iter().zip(out.iter_mut()).zip(slow.iter_mut()) {
        let layer = (bits & 0xff) as usize;
        let u = 2.0 * open01(bits) - 1.0;
        let x = u * table[layer];
        *value = x;
        // 1 exactly where `sample_first`'s test `x.abs() < x[layer + 1]` fails.
        *flag = (x.abs() < table[layer + 1]) as u8 ^ 1;
    }
}

/// Per-worker buffers that turn a row of nodes into their first normals: the nodes' first
/// words ([`first_words`]), the ziggurat's fast test on all of them at once, then
/// [`Normal::sample_first`] for the few nodes (about 1 %) whose fast test failed. Every
/// normal is bit for bit the one [`Normal::sample_first`] (and so [`Normal::sample`]) gives.
pub struct RowNormals {
    key: [u64; 2],
    process: u64,
    stream: Stream,
    words32: Vec<u32>,
    words: Vec<u64>,
    values: Vec<f64>,
    slow: Vec<u8>,
}

impl RowNormals {
    /// Empty buffers for the nodes of `process` under `key` (they grow to the longest row
    /// asked for).
    pub fn new(key: [u64; 2], process: u64) -> Self {
        Self::with_stream(Stream::V1, key, process)
    }

    /// Empty buffers for the nodes of `process` under `key` in stream version `stream`
    /// (`process < 2^8` for stream 2).
    pub fn with_stream(stream: Stream, key: [u64; 2], process: u64) -> Self {
        RowNormals {
            key,
            process,
            stream,
            words32: Vec::new(),
            words: Vec::new(),
            values: Vec::new(),
            slow: Vec::new(),
        }
    }

    /// The first normals of the `count` nodes (`col0 + stride * k`, `row`) of `process`,
    /// k = 0, 1, ..., `count - 1` (`stride` positive).
    pub fn fill(
        &mut self,
        normal: &Normal,
        row: i64,
        col0: i64,
        stride: i64,
        count: usize,
    ) -> &[f64] {
        if self.values.len() < count {
            self.values.resize(count, 0.0);
            self.slow.resize(count, 0);
        }
        let (key, process) = (self.key, self.process);
        let values = &mut self.values[..count];
        let slow = &mut self.slow[..count];
        match self.stream {
            Stream::V1 => {
                if self.words.len() < count {
                    self.words.resize(count, 0);
                }
                let words = &mut self.words[..count];
                first_words(key, process, row, col0, stride, words);
                normal.fast_row(words, values, slow);
                fix_up(values, slow, |k| {
                    let col = col0 + stride * k as i64;
                    normal.sample_first(words[k], key, process, col, row)
                });
            }
            Stream::V2 => {
                if self.words32.len() < count {
                    self.words32.resize(count, 0);
                }
                let (key, process) = (philox32::key32(key), process as u32);
                let words = &mut self.words32[..count];
                philox32::first_words(key, process, row, col0, stride, words);
                normal.fast_row32(words, values, slow);
                fix_up(values, slow, |k| {
                    let col = col0 + stride * k as i64;
                    normal.sample_first32(words[k], key, process, col, row)
                });
            }
        }
        values
    }
}

/// `values[k] = fix(k)` where `slow[k]` is set: eight flags (0 or 1 each) read as one word,
/// most of them all clear.
#[inline(always)]
fn fix_up(values: &mut [f64], slow: &[u8], fix: impl Fn(usize) -> f64) {
    let count = values.len();
    {
        let mut chunks = slow.chunks_exact(8);
        for (c, flags) in (&mut chunks).enumerate() {
            let mut bits = u64::from_le_bytes(flags.try_into().expect("8 flags"));
            while bits != 0 {
                let k = 8 * c + bits.trailing_zeros() as usize / 8;
                values[k] = fix(k);
                bits &= bits - 1;
            }
        }
        let done = count - chunks.remainder().len();
        for (j, &flag) in chunks.remainder().iter().enumerate() {
            if flag != 0 {
                values[done + j] = fix(done + j);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Known-answer vectors of Random123 (`kat_vectors`, philox4x64_10).
    #[test]
    fn philox_known_answers() {
        assert_eq!(
            philox4x64_10([0; 4], [0; 2]),
            [
                0x16554d9eca36314c,
                0xdb20fe9d672d0fdc,
                0xd7e772cee186176b,
                0x7e68b68aec7ba23b
            ]
        );
        assert_eq!(
            philox4x64_10([u64::MAX; 4], [u64::MAX; 2]),
            [
                0x87b092c3013fe90b,
                0x438c3c67be8d0224,
                0x9cc7d7c69cd777b6,
                0xa09caebf594f0ba0
            ]
        );
        assert_eq!(
            philox4x64_10(
                [
                    0x243f6a8885a308d3,
                    0x13198a2e03707344,
                    0xa4093822299f31d0,
                    0x082efa98ec4e6c89
                ],
                [0x452821e638d01377, 0xbe5466cf34e90c6c]
            ),
            [
                0xa528f45403e61d95,
                0x38c72dbd566e9788,
                0xa5a1610e72fd18b5,
                0x57bd43b5e52b7fe6
            ]
        );
    }

    #[test]
    fn key_tag_is_ascii() {
        assert_eq!(KEY_TAG.to_le_bytes(), *b"anisoter");
    }

    #[test]
    fn ziggurat_tables_close_at_zero() {
        let normal = Normal::new();
        // The recurrence must land near zero at the top layer; otherwise the tables are wrong.
        assert!(normal.x[LAYERS - 1] > 0.0 && normal.x[LAYERS - 1] < 0.3);
        for i in 1..LAYERS {
            assert!(normal.x[i] > normal.x[i + 1]);
        }
    }

    /// Moments of a million draws against N(0, 1): mean 0 +- 5 SE, variance 1 +- 5 SE,
    /// fourth moment 3 +- 5 SE (SE of the 4th moment: sqrt(96 / n)), tail P(|x| > 3).
    #[test]
    fn normal_moments() {
        let normal = Normal::new();
        let key = key_for_seed(12345);
        let n = 1_000_000usize;
        let (mut s1, mut s2, mut s4, mut tail) = (0.0, 0.0, 0.0, 0usize);
        for i in 0..n {
            let g = normal.at(key, PROCESS_MPD2D, i as i64, -7);
            s1 += g;
            s2 += g * g;
            s4 += g * g * g * g;
            if g.abs() > 3.0 {
                tail += 1;
            }
        }
        let nf = n as f64;
        assert!((s1 / nf).abs() < 5.0 / nf.sqrt());
        assert!((s2 / nf - 1.0).abs() < 5.0 * (2.0 / nf).sqrt());
        assert!((s4 / nf - 3.0).abs() < 5.0 * (96.0 / nf).sqrt());
        // P(|x| > 3) = 0.0026998; binomial SE.
        let p = 0.002_699_796;
        assert!((tail as f64 / nf - p).abs() < 5.0 * (p * (1.0 - p) / nf).sqrt());
    }

    #[test]
    fn draws_depend_on_every_counter_word() {
        let normal = Normal::new();
        let key = key_for_seed(1);
        let base = normal.at(key, 1, 5, 6);
        assert_eq!(base, normal.at(key, 1, 5, 6));
        assert_ne!(base, normal.at(key, 1, 6, 5));
        assert_ne!(base, normal.at(key, 2, 5, 6));
        assert_ne!(base, normal.at(key_for_seed(2), 1, 5, 6));
    }

    #[test]
    fn stream_is_lane_word_then_private_blocks() {
        let key = key_for_seed(9);
        for col in [-5i64, -1, 0, 3, 4, 9] {
            let mut stream = NodeStream::new(key, 3, col, 2);
            let words: Vec<u64> = (0..9).map(|_| stream.next_u64()).collect();
            let shared = philox4x64_10([(col.div_euclid(4)) as u64, 2, 3, 0], key);
            assert_eq!(words[0], shared[col.rem_euclid(4) as usize]);
            let private = [col as u64, 2, 3 | EXTRA, 0];
            assert_eq!(&words[1..5], &philox4x64_10(private, key));
            assert_eq!(
                &words[5..],
                &philox4x64_10([private[0], 2, private[2], 1], key)
            );
        }
    }

    /// `first_words` (and its portable loop, whatever the CPU) equals the shared blocks'
    /// lanes, for strides below and above 4, odd and negative first columns, and lengths that
    /// end inside, at and beyond a batch of blocks.
    #[test]
    fn first_words_are_the_shared_blocks_lanes() {
        let key = key_for_seed(0x5eed);
        let mut out = vec![0u64; 300];
        let mut portable = vec![0u64; 300];
        for stride in [1i64, 2, 3, 4, 5, 8, 64, 1 << 20] {
            for col0 in [-9i64, -4, -1, 0, 1, 2, 3, 7, 1 << 40] {
                for len in [0usize, 1, 2, 3, 5, 63, 64, 65, 66, 129, 300] {
                    for (process, row) in [(PROCESS_MPD2D, -3i64), (PROCESS_BANDS_MPD, 1 << 33)] {
                        first_words(key, process, row, col0, stride, &mut out[..len]);
                        first_words_loop(key, process, row, col0, stride, &mut portable[..len]);
                        for k in 0..len {
                            let col = col0 + stride * k as i64;
                            let block = philox4x64_10(
                                [col.div_euclid(4) as u64, row as u64, process, 0],
                                key,
                            );
                            let expect = block[col.rem_euclid(4) as usize];
                            assert_eq!(
                                out[k], expect,
                                "stride {stride} col0 {col0} len {len} k {k}"
                            );
                            assert_eq!(portable[k], expect);
                        }
                    }
                }
            }
        }
    }

    /// `sample_first` on a node's first word gives `sample`'s normal, on enough nodes that
    /// the wedge, the rejection and the tail paths all occur.
    #[test]
    fn sample_first_equals_sample() {
        let key = key_for_seed(77);
        let normal = Normal::new();
        let (row, n) = (11i64, 200_000usize);
        let mut words = vec![0u64; n];
        first_words(key, PROCESS_MPD2D, row, -5, 1, &mut words);
        let mut slow = 0;
        for (k, &word) in words.iter().enumerate() {
            let col = -5 + k as i64;
            let expect = normal.sample(&mut NodeStream::new(key, PROCESS_MPD2D, col, row));
            let got = normal.sample_first(word, key, PROCESS_MPD2D, col, row);
            assert_eq!(got.to_bits(), expect.to_bits(), "col {col}");
            let layer = (word & 0xff) as usize;
            if (normal.x[layer] * (2.0 * open01(word) - 1.0)).abs() >= normal.x[layer + 1] {
                slow += 1;
            }
        }
        // About 1 % of first words fail the fast test (Marsaglia & Tsang 2000).
        assert!(slow > n / 200 && slow < n / 50, "{slow}");
    }

    /// `RowNormals::fill` (first words, the vectorised fast test, the fix-up) equals
    /// `sample_first` node for node, and so `sample`, on rows of every stride below and above
    /// 4, odd and negative first columns, lengths that end inside and beyond a chunk of eight
    /// flags, and rows long enough that the wedge, rejection and tail paths all occur; the
    /// buffers are reused from longer to shorter rows and back, as the generators do.
    #[test]
    fn row_normals_equal_sample_first() {
        let key = key_for_seed(0xfeed);
        let normal = Normal::new();
        let mut draws = RowNormals::new(key, PROCESS_MPD2D);
        let (mut slow, mut tails) = (0usize, 0usize);
        for (row, stride, col0, count) in [
            (3i64, 1i64, -13i64, 50_000usize),
            (-8, 2, 5, 7),
            (1 << 35, 3, -1, 30_001),
            (0, 4, 0, 9),
            (17, 8, -64, 20_003),
            (5, 1, 2, 0),
            (6, 1, 1, 1),
            (-2, 1 << 12, 7, 40_000),
        ] {
            let mut words = vec![0u64; count];
            first_words(key, PROCESS_MPD2D, row, col0, stride, &mut words);
            let got = draws.fill(&normal, row, col0, stride, count).to_vec();
            assert_eq!(got.len(), count);
            for (k, (&g, &word)) in got.iter().zip(&words).enumerate() {
                let col = col0 + stride * k as i64;
                let expect = normal.sample_first(word, key, PROCESS_MPD2D, col, row);
                assert_eq!(g.to_bits(), expect.to_bits(), "row {row} col {col}");
                let layer = (word & 0xff) as usize;
                if (normal.x[layer] * (2.0 * open01(word) - 1.0)).abs() >= normal.x[layer + 1] {
                    slow += 1;
                    tails += (layer == 0) as usize;
                }
            }
        }
        // About 1 % of first words fail the fast test; the tail layer is 1/256 of those
        // words' layers, so a few tails occur among ~1500 slow nodes.
        assert!(slow > 1000 && tails > 0, "{slow} slow, {tails} tails");
    }

    #[test]
    fn cache_gives_the_same_streams() {
        let key = key_for_seed(4);
        let normal = Normal::new();
        let mut cache = BlockCache::new(key, 1);
        // Enough nodes that some take the wedge and tail paths after the fast test fails.
        for col in -9..4000 {
            for row in [-1i64, 5] {
                let expect = normal.at(key, 1, col, row);
                assert_eq!(normal.sample(&mut cache.stream(col, row)), expect);
            }
        }
    }
}
