//! Two-dimensional random midpoint displacement (MPD) on an unbounded, world-anchored lattice.
//!
//! # The algorithm
//!
//! The coarsest lattice has spacing `world_scale` (S, a power of two, in pixels); its node
//! (i, j) sits at pixel (i S, j S) and gets an independent value `coarse_sd * g`. Level k
//! halves the spacing to `s = S >> k`; a new node at pixel (a s, b s) (fine indices a, b)
//! is the mean of its parents plus `sd * g`, where `g` is the node's own standard normal
//! ([`crate::rng`], counter = (pixel col, pixel row, PROCESS_MPD2D)) and `sd` is that
//! level's deviation for the node's kind. With (a, b) = (row, col) fine indices:
//!
//! | parity (a, b) | kind       | triangle net            | quad net        | diamond-square            |
//! |---------------|------------|-------------------------|-----------------|---------------------------|
//! | (even, even)  | old node   | copied                  | copied          | copied                    |
//! | (even, odd)   | horizontal | 2 ends of the edge      | 2 ends          | 2 ends + 2 centres        |
//! | (odd, even)   | vertical   | 2 ends of the edge      | 2 ends          | 2 ends + 2 centres        |
//! | (odd, odd)    | centre     | 2 ends of the diagonal  | 4 corners       | 4 corners                 |
//!
//! The triangle net (Xia et al. 2009, Fig 1) splits every square by the diagonal from
//! (row, col) to (row + 1, col + 1); its midpoints subdivide every triangle into four of
//! the same orientation. The diamond-square centres ("diamond step") are computed first and
//! feed the edge midpoints of the same level ("square step").
//!
//! The deviations come from the caller (the Python models compute them from a model's
//! increment variance v: `v(h/2) - v(h)/4` for an edge h, docs/theory.md#displacement-variance), so this module
//! knows nothing of Hurst exponents.
//!
//! # Invariants
//!
//! * A node's value depends only on the seed, the spacing table and its own coordinates:
//!   any window, computed alone, equals the same window cut from a bigger one, and the
//!   result does not depend on the number of threads (each node is computed by one fixed
//!   sequence of f64 operations, and stored as `T`).
//! * Memory: besides the output, one coarser level (a quarter of the output plus a margin),
//!   for diamond-square a band-local table of centres, and per worker one row of first
//!   words, normals and flags ([`crate::rng::RowNormals`]: a row's shared blocks are
//!   computed in one loop, the ziggurat's fast test runs over all its words, the few nodes
//!   that fail it take the slow path); a row's two kinds of columns are then written in one
//!   pass, each node by the same f64 operations as ever.

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::height::Height;
use crate::region::Region;
use crate::rng::{key_for_seed, Normal, RowNormals, Stream, PROCESS_MPD2D};

/// The mesh of the subdivision.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Net {
    /// Squares split by the diagonal from (row, col) to (row + 1, col + 1) (Xia et al. 2009).
    Triangle,
    /// Squares: centres from their 4 corners, edge midpoints from their 2 ends.
    Quad,
    /// Diamond-square: centres from 4 corners, then edge midpoints from 2 ends + 2 centres.
    DiamondSquare,
}

/// The kind of a node new at some level, by the parity of its fine (row, col) indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeKind {
    /// (even, odd): the midpoint of a horizontal edge.
    Horizontal,
    /// (odd, even): the midpoint of a vertical edge.
    Vertical,
    /// (odd, odd): the centre of a square (the diagonal's midpoint on the triangle net).
    Centre,
}

impl NodeKind {
    /// The kinds in the column order of a displacement table row.
    pub const ALL: [NodeKind; 3] = [NodeKind::Horizontal, NodeKind::Vertical, NodeKind::Centre];

    /// Lower-case name, as error messages use it.
    pub fn name(self) -> &'static str {
        match self {
            NodeKind::Horizontal => "horizontal edge",
            NodeKind::Vertical => "vertical edge",
            NodeKind::Centre => "centre",
        }
    }
}

/// Displacement deviations of one level, by kind of new node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelSd {
    /// Deviation of the horizontal edges' midpoints.
    pub horizontal: f64,
    /// Deviation of the vertical edges' midpoints.
    pub vertical: f64,
    /// Deviation of the centres.
    pub centre: f64,
}

impl LevelSd {
    /// The deviation of nodes of `kind`.
    pub fn get(&self, kind: NodeKind) -> f64 {
        match kind {
            NodeKind::Horizontal => self.horizontal,
            NodeKind::Vertical => self.vertical,
            NodeKind::Centre => self.centre,
        }
    }
}

/// Everything that defines a 2D MPD world, checked once by [`Mpd2d::new`].
#[derive(Debug, Clone)]
pub struct Mpd2d {
    net: Net,
    seed: u64,
    world_scale: u64,
    coarse_sd: f64,
    levels: Vec<LevelSd>,
    stream: Stream,
}

/// Rows per parallel task. Small enough to balance two to many cores, big enough that the
/// diamond-square centre table's overlap between bands stays near 3 %.
const BAND_ROWS: usize = 64;

/// Check that `world_scale` is a power of two and return log2 of it.
pub fn levels_for_world_scale(world_scale: u64) -> Result<usize> {
    if world_scale == 0 || !world_scale.is_power_of_two() || world_scale > (1 << 40) {
        return Err(CoreError::invalid(
            "world_scale",
            "a power of two from 1 to 2^40",
            world_scale,
        ));
    }
    Ok(world_scale.trailing_zeros() as usize)
}

/// Check that a displacement table has one entry per level of `world_scale`; return log2 of it.
pub fn check_levels(table_len: usize, world_scale: u64) -> Result<usize> {
    let n = levels_for_world_scale(world_scale)?;
    if table_len != n {
        return Err(CoreError::Shape(format!(
            "the displacement table has {table_len} levels; world_scale {world_scale} needs {n}"
        )));
    }
    Ok(n)
}

/// `value` if it is a valid deviation (finite and >= 0).
fn check_sd(value: f64) -> std::result::Result<(), (&'static str, String)> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(("finite and >= 0", value.to_string()))
    }
}

/// Check the deviations of a displacement table, coarse to fine: the error names the level
/// and, for 2D tables, the kind of node.
pub(crate) fn check_level_sds(
    levels: impl IntoIterator<Item = (Option<NodeKind>, f64)>,
    per_level: usize,
) -> Result<()> {
    for (i, (kind, sd)) in levels.into_iter().enumerate() {
        check_sd(sd).map_err(|(expected, got)| CoreError::InvalidLevel {
            level: i / per_level,
            kind,
            expected: expected.to_string(),
            got,
        })?;
    }
    Ok(())
}

impl Mpd2d {
    /// A 2D MPD world: the `net`, the user's `seed`, the spacing of the coarsest lattice
    /// `world_scale` (pixels, a power of two), the deviation `coarse_sd` of the coarsest
    /// nodes' values, and one [`LevelSd`] per level, coarse to fine
    /// (`levels.len() == log2(world_scale)`).
    ///
    /// Errors name what failed: `world_scale`, the table's length, `coarse_sd`, or the level
    /// and node kind of a deviation that is negative or not finite.
    pub fn new(
        net: Net,
        seed: u64,
        world_scale: u64,
        coarse_sd: f64,
        levels: Vec<LevelSd>,
    ) -> Result<Self> {
        check_levels(levels.len(), world_scale)?;
        check_sd(coarse_sd)
            .map_err(|(expected, got)| CoreError::invalid("coarse_sd", expected, got))?;
        check_level_sds(
            levels
                .iter()
                .flat_map(|l| NodeKind::ALL.map(|k| (Some(k), l.get(k)))),
            NodeKind::ALL.len(),
        )?;
        Ok(Mpd2d {
            net,
            seed,
            world_scale,
            coarse_sd,
            levels,
            stream: Stream::V1,
        })
    }

    /// The same world drawn from stream version `stream` ([`Stream::V1`] unless set).
    pub fn with_stream(mut self, stream: Stream) -> Self {
        self.stream = stream;
        self
    }

    /// The stream version the world draws from.
    pub fn stream(&self) -> Stream {
        self.stream
    }

    /// The mesh of the subdivision.
    pub fn net(&self) -> Net {
        self.net
    }

    /// The user's seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Spacing of the coarsest lattice, in pixels: a power of two.
    pub fn world_scale(&self) -> u64 {
        self.world_scale
    }

    /// Deviation of the coarsest nodes' values.
    pub fn coarse_sd(&self) -> f64 {
        self.coarse_sd
    }

    /// One entry per level, coarse to fine.
    pub fn levels(&self) -> &[LevelSd] {
        &self.levels
    }

    /// Margin, in coarse nodes, that one level of refinement needs around its parents.
    fn margin(&self) -> i64 {
        match self.net {
            Net::DiamondSquare => 1,
            Net::Triangle | Net::Quad => 0,
        }
    }

    /// The heights of `window` (pixel coordinates), row-major.
    pub fn generate<T: Height>(&self, window: Region) -> Vec<T> {
        let n = self.levels.len();
        // Regions needed at each level, finest (the window) back to coarsest.
        let mut regions = vec![window; n + 1];
        for k in (0..n).rev() {
            regions[k] = regions[k + 1].parents(self.margin());
        }
        let normal = Normal::new();
        let key = key_for_seed(self.seed);
        let coarse = coarsest_level::<T>(self, regions[0], &normal, key);
        let mut level = coarse;
        for k in 1..=n {
            let refiner = Refiner {
                net: self.net,
                coarse: &level,
                coarse_region: regions[k - 1],
                fine_region: regions[k],
                spacing: (self.world_scale >> k) as i64,
                sd: self.levels[k - 1],
                normal: &normal,
                key,
                stream: self.stream,
            };
            level = refiner.refine();
        }
        level
    }
}

fn coarsest_level<T: Height>(
    spec: &Mpd2d,
    region: Region,
    normal: &Normal,
    key: [u64; 2],
) -> Vec<T> {
    let scale = spec.world_scale as i64;
    let mut values = vec![T::default(); region.len()];
    values
        .par_chunks_mut(region.cols())
        .enumerate()
        .for_each_init(
            || RowNormals::with_stream(spec.stream, key, PROCESS_MPD2D),
            |draws, (r, row)| {
                let i = region.row0() + r as i64;
                let (col0, row_px) = (region.col0() * scale, i * scale);
                let gs = draws.fill(normal, row_px, col0, scale, row.len());
                for (value, &g) in row.iter_mut().zip(gs) {
                    *value = T::from_f64(spec.coarse_sd * g);
                }
            },
        );
    values
}

/// One level of subdivision: coarse level -> fine level.
struct Refiner<'a, T> {
    net: Net,
    coarse: &'a [T],
    coarse_region: Region,
    fine_region: Region,
    /// Fine spacing in pixels (fine index * spacing = pixel coordinate).
    spacing: i64,
    sd: LevelSd,
    normal: &'a Normal,
    key: [u64; 2],
    stream: Stream,
}

/// Diamond-square centres of a band: odd fine rows `row0, row0 + 2, ...`, odd fine columns
/// `col0, col0 + 2, ...`.
struct Centres {
    row0: i64,
    col0: i64,
    cols: usize,
    values: Vec<f64>,
}

impl Centres {
    /// The centres of odd fine row `a` from odd fine column `b` on, one per odd column.
    #[inline(always)]
    fn row_from(&self, a: i64, b: i64) -> &[f64] {
        let r = ((a - self.row0) / 2) as usize;
        let c = ((b - self.col0) / 2) as usize;
        &self.values[r * self.cols + c..(r + 1) * self.cols]
    }
}

/// The first odd number >= `x`.
fn odd_at_or_above(x: i64) -> i64 {
    if x.rem_euclid(2) == 1 {
        x
    } else {
        x + 1
    }
}

/// The layout of one fine row's columns b = col0, col0 + 1, ...: `p0` is the parity of
/// col0 (so the output index of the first even column), `base` the index, in a coarse row
/// slice, of col0's coarse column floor(col0 / 2). Output index `p0 + 2m` is an even column,
/// a copy of (or the vertical edge below) coarse index `base + p0 + m`; output index
/// `1 - p0 + 2m` is an odd column, between coarse indices `base + m` and `base + m + 1`.
#[derive(Clone, Copy)]
struct RowLayout {
    p0: usize,
    base: usize,
}

impl<'a, T: Height> Refiner<'a, T> {
    /// Coarse row `i` (coarse index) as a slice indexed by `j - coarse_region.col0()`.
    #[inline(always)]
    fn coarse_row(&self, i: i64) -> &[T] {
        let cols = self.coarse_region.cols();
        let start = (i - self.coarse_region.row0()) as usize * cols;
        &self.coarse[start..start + cols]
    }

    /// The first normals of fine nodes (a, b0), (a, b0 + step), ... (`count` of them).
    #[inline]
    fn normals<'w>(
        &self,
        draws: &'w mut RowNormals,
        a: i64,
        b0: i64,
        step: i64,
        count: usize,
    ) -> &'w [f64] {
        let s = self.spacing;
        draws.fill(self.normal, a * s, b0 * s, step * s, count)
    }

    fn layout(&self) -> RowLayout {
        let col0 = self.fine_region.col0();
        RowLayout {
            p0: col0.rem_euclid(2) as usize,
            base: (col0.div_euclid(2) - self.coarse_region.col0()) as usize,
        }
    }

    fn refine(&self) -> Vec<T> {
        let region = self.fine_region;
        let mut fine = crate::buffer::zeroed(region.len());
        fine.par_chunks_mut(BAND_ROWS * region.cols())
            .enumerate()
            .for_each_init(
                || RowNormals::with_stream(self.stream, self.key, PROCESS_MPD2D),
                |draws, (band, chunk)| {
                    let first = region.row0() + (band * BAND_ROWS) as i64;
                    let rows = chunk.len() / region.cols();
                    let centres = match self.net {
                        Net::DiamondSquare => {
                            Some(self.band_centres(first, first + rows as i64 - 1, draws))
                        }
                        Net::Triangle | Net::Quad => None,
                    };
                    for (r, row) in chunk.chunks_mut(region.cols()).enumerate() {
                        let a = first + r as i64;
                        if a.rem_euclid(2) == 0 {
                            self.fill_even_row(a, row, centres.as_ref(), draws);
                        } else {
                            self.fill_odd_row(a, row, centres.as_ref(), draws);
                        }
                    }
                },
            );
        fine
    }

    /// Centres that rows `first ..= last` need: odd rows `first - 1 ..= last + 1`, odd
    /// columns one beyond the region on each side. Each is the mean of its 4 coarse corners
    /// plus its displacement.
    fn band_centres(&self, first: i64, last: i64, draws: &mut RowNormals) -> Centres {
        let row0 = odd_at_or_above(first - 1);
        let col0 = odd_at_or_above(self.fine_region.col0() - 1);
        let rows = ((last + 1 - row0) / 2 + 1) as usize;
        let cols = ((self.fine_region.col_last() + 1 - col0) / 2 + 1) as usize;
        let mut values = Vec::with_capacity(rows * cols);
        // Odd column b = col0 + 2c reads coarse columns (b - 1) / 2 + {0, 1}.
        let j0 = (col0.div_euclid(2) - self.coarse_region.col0()) as usize;
        for r in 0..rows as i64 {
            let a = row0 + 2 * r;
            let i = a.div_euclid(2);
            let (up, down) = (&self.coarse_row(i)[j0..], &self.coarse_row(i + 1)[j0..]);
            let gs = self.normals(draws, a, col0, 2, cols);
            for (c, &g) in gs.iter().enumerate() {
                let mean =
                    (up[c].to_f64() + up[c + 1].to_f64() + down[c].to_f64() + down[c + 1].to_f64())
                        * 0.25;
                values.push(mean + self.sd.centre * g);
            }
        }
        Centres {
            row0,
            col0,
            cols,
            values,
        }
    }

    /// An even fine row `a`: old nodes copied, horizontal edge midpoints displaced.
    fn fill_even_row(
        &self,
        a: i64,
        row: &mut [T],
        centres: Option<&Centres>,
        draws: &mut RowNormals,
    ) {
        let up = self.coarse_row(a.div_euclid(2));
        let RowLayout { p0, base } = self.layout();
        let n = row.len();
        // Odd columns b = b0 + 2m, m < count: coarse ends base + m and base + m + 1.
        let count = (n + p0) / 2;
        let b0 = self.fine_region.col0() + 1 - p0 as i64;
        let gs = self.normals(draws, a, b0, 2, count);
        // Even columns read coarse indices base + p0 + m, m < (n - p0).div_ceil(2).
        let up = &up[base..base + (p0 + (n - p0).div_ceil(2)).max(count + 1)];
        let copy = |m: usize| T::from_f64(up[p0 + m].to_f64());
        let sd = self.sd.horizontal;
        match centres {
            Some(cs) => {
                let (above, below) = if count > 0 {
                    (cs.row_from(a - 1, b0), cs.row_from(a + 1, b0))
                } else {
                    (&[][..], &[][..])
                };
                alternate(row, p0, copy, |m| {
                    let ends = up[m].to_f64() + up[m + 1].to_f64();
                    let mean = (ends + above[m] + below[m]) * 0.25;
                    T::from_f64(mean + sd * gs[m])
                });
            }
            None => alternate(row, p0, copy, |m| {
                let ends = up[m].to_f64() + up[m + 1].to_f64();
                T::from_f64(ends * 0.5 + sd * gs[m])
            }),
        }
    }

    /// An odd fine row `a`: vertical edge midpoints and centres, displaced (diamond-square
    /// centres come from the band's table).
    fn fill_odd_row(
        &self,
        a: i64,
        row: &mut [T],
        centres: Option<&Centres>,
        draws: &mut RowNormals,
    ) {
        let i = a.div_euclid(2);
        let RowLayout { p0, base } = self.layout();
        let n = row.len();
        let col0 = self.fine_region.col0();
        let (sd_v, sd_c) = (self.sd.vertical, self.sd.centre);
        // Even columns b = col0 + p0 + 2m read coarse column base + p0 + m.
        let evens = (n - p0).div_ceil(2);
        // Odd columns b = col0 + 1 - p0 + 2m read coarse columns base + m and base + m + 1.
        let b_odd = col0 + 1 - p0 as i64;
        let odds = (n + p0) / 2;
        let span = base..base + (p0 + evens).max(odds + 1);
        let (up, down) = (
            &self.coarse_row(i)[span.clone()],
            &self.coarse_row(i + 1)[span],
        );
        let (ev_up, ev_down) = (&up[p0..], &down[p0..]);
        match centres {
            Some(cs) => {
                let b_even = col0 + p0 as i64;
                let gs = self.normals(draws, a, b_even, 2, evens);
                // Centres at odd columns b - 1 and b + 1 of even column b.
                let around = if evens > 0 {
                    cs.row_from(a, b_even - 1)
                } else {
                    &[][..]
                };
                let odd = if odds > 0 {
                    cs.row_from(a, b_odd)
                } else {
                    &[][..]
                };
                alternate(
                    row,
                    p0,
                    |m| {
                        let ends = ev_up[m].to_f64() + ev_down[m].to_f64();
                        let mean = (ends + around[m] + around[m + 1]) * 0.25;
                        T::from_f64(mean + sd_v * gs[m])
                    },
                    |m| T::from_f64(odd[m]),
                );
            }
            None => {
                // Every column is drawn: normal c belongs to column col0 + c.
                let gs = self.normals(draws, a, col0, 1, n);
                let triangle = self.net == Net::Triangle;
                alternate(
                    row,
                    p0,
                    |m| {
                        let ends = ev_up[m].to_f64() + ev_down[m].to_f64();
                        T::from_f64(ends * 0.5 + sd_v * gs[p0 + 2 * m])
                    },
                    |m| {
                        let mean = if triangle {
                            (up[m].to_f64() + down[m + 1].to_f64()) * 0.5
                        } else {
                            (up[m].to_f64()
                                + up[m + 1].to_f64()
                                + down[m].to_f64()
                                + down[m + 1].to_f64())
                                * 0.25
                        };
                        T::from_f64(mean + sd_c * gs[1 - p0 + 2 * m])
                    },
                );
            }
        }
    }
}

/// Writes a fine row whose columns alternate between two kinds, in column order: output
/// index `p0 + 2m` gets `even(m)`, output index `1 - p0 + 2m` gets `odd(m)` (`p0` is 0 or 1).
#[inline(always)]
fn alternate<T>(
    row: &mut [T],
    p0: usize,
    mut even: impl FnMut(usize) -> T,
    mut odd: impl FnMut(usize) -> T,
) {
    let (head, rest) = row.split_at_mut(p0.min(row.len()));
    if let [first] = head {
        *first = odd(0);
    }
    let done = rest.len() / 2;
    let mut pairs = rest.chunks_exact_mut(2);
    for (m, pair) in (&mut pairs).enumerate() {
        pair[0] = even(m);
        pair[1] = odd(m + p0);
    }
    if let [last] = pairs.into_remainder() {
        *last = even(done);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(net: Net, world_scale: u64) -> Mpd2d {
        seeded(net, world_scale, 7)
    }

    fn seeded(net: Net, world_scale: u64, seed: u64) -> Mpd2d {
        Mpd2d::new(
            net,
            seed,
            world_scale,
            0.5f64.sqrt(),
            brownian_levels(world_scale),
        )
        .unwrap()
    }

    fn brownian_levels(world_scale: u64) -> Vec<LevelSd> {
        let n = world_scale.trailing_zeros() as usize;
        // fBm with H = 0.5, sigma = 1 at lag S: v(h) = |h| / S; edge sd^2 = v(h/2) - v(h)/4.
        (1..=n)
            .map(|k| {
                let s = (world_scale >> (k - 1)) as f64 / world_scale as f64;
                let axis = (s / 2.0 - s / 4.0).sqrt();
                let diag = (s * std::f64::consts::SQRT_2 / 4.0).sqrt();
                LevelSd {
                    horizontal: axis,
                    vertical: axis,
                    centre: diag,
                }
            })
            .collect()
    }

    const NETS: [Net; 3] = [Net::Triangle, Net::Quad, Net::DiamondSquare];

    #[test]
    fn window_equals_crop() {
        for net in NETS {
            let s = spec(net, 64);
            let whole: Vec<f64> = s.generate(Region::new(-5, -3, 80, 90).unwrap());
            let part: Vec<f64> = s.generate(Region::new(8, 11, 13, 17).unwrap());
            for r in 0..13 {
                for c in 0..17 {
                    assert_eq!(part[r * 17 + c], whole[(r + 13) * 90 + (c + 14)], "{net:?}");
                }
            }
        }
    }

    #[test]
    fn coarse_nodes_keep_their_values() {
        // A node of the coarsest lattice is copied through every level unchanged.
        let s = spec(Net::Triangle, 16);
        let grid: Vec<f64> = s.generate(Region::new(0, 0, 17, 17).unwrap());
        let normal = Normal::new();
        let g = normal.at(key_for_seed(7), PROCESS_MPD2D, 16, 0);
        assert_eq!(grid[16], s.coarse_sd() * g);
    }

    #[test]
    fn triangle_edge_midpoint_is_mean_plus_displacement() {
        let s = spec(Net::Triangle, 2);
        let grid: Vec<f64> = s.generate(Region::new(0, 0, 3, 3).unwrap());
        let normal = Normal::new();
        let g = normal.at(key_for_seed(7), PROCESS_MPD2D, 1, 0);
        let expect = (grid[0] + grid[2]) * 0.5 + s.levels()[0].horizontal * g;
        assert_eq!(grid[1], expect);
        // The diagonal midpoint uses (0,0) and (2,2), not the other diagonal.
        let g = normal.at(key_for_seed(7), PROCESS_MPD2D, 1, 1);
        assert_eq!(
            grid[4],
            (grid[0] + grid[8]) * 0.5 + s.levels()[0].centre * g
        );
    }

    #[test]
    fn float32_is_float64_rounded_per_level_and_deterministic() {
        let s = spec(Net::DiamondSquare, 32);
        let w = Region::new(0, 0, 33, 33).unwrap();
        let a: Vec<f32> = s.generate(w);
        let b: Vec<f32> = s.generate(w);
        assert_eq!(a, b);
        let c: Vec<f64> = s.generate(w);
        for (x, y) in a.iter().zip(&c) {
            assert!((*x as f64 - y).abs() < 1e-5);
        }
    }

    #[test]
    fn thread_count_does_not_change_bits() {
        let s = spec(Net::DiamondSquare, 256);
        let w = Region::new(3, -7, 200, 150).unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let three = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let a: Vec<f64> = one.install(|| s.generate(w));
        let b: Vec<f64> = three.install(|| s.generate(w));
        assert_eq!(a, b);
    }

    #[test]
    fn rejects_bad_tables_naming_what_failed() {
        let new = |world_scale, coarse_sd, levels| {
            Mpd2d::new(Net::Quad, 0, world_scale, coarse_sd, levels)
        };
        let mut short = brownian_levels(8);
        short.pop();
        assert!(matches!(new(8, 1.0, short), Err(CoreError::Shape(_))));
        let err = new(6, 1.0, brownian_levels(8)).unwrap_err().to_string();
        assert!(
            err.starts_with("world_scale must be a power of two"),
            "{err}"
        );
        let err = new(8, -1.0, brownian_levels(8)).unwrap_err().to_string();
        assert_eq!(err, "coarse_sd must be finite and >= 0, got -1");
        for kind in NodeKind::ALL {
            let mut levels = brownian_levels(8);
            match kind {
                NodeKind::Horizontal => levels[1].horizontal = f64::NAN,
                NodeKind::Vertical => levels[1].vertical = f64::NAN,
                NodeKind::Centre => levels[1].centre = f64::NAN,
            }
            let err = new(8, 1.0, levels).unwrap_err();
            assert_eq!(
                err,
                CoreError::InvalidLevel {
                    level: 1,
                    kind: Some(kind),
                    expected: "finite and >= 0".into(),
                    got: "NaN".into()
                }
            );
            let text = err.to_string();
            assert!(
                text.contains("level 1") && text.contains(kind.name()),
                "{text}"
            );
        }
    }

    /// Brownian (H = 1/2) check on a 1D section: for the quad net with H = 1/2 the increment
    /// along a coarse edge's row is exactly a Brownian bridge sum, so the mean squared
    /// increment at lag S/2^k over many seeds equals v(lag) = lag / S within sampling error.
    #[test]
    fn edge_increments_have_model_variance() {
        let world = 64u64;
        let mut sum = [0.0; 4];
        let seeds = 400;
        for seed in 0..seeds {
            let s = seeded(Net::Quad, world, seed);
            let row: Vec<f64> = s.generate(Region::new(0, 0, 1, 65).unwrap());
            for (slot, lag) in [1usize, 4, 16, 32].iter().enumerate() {
                let n = 64 / lag;
                sum[slot] += (0..n)
                    .map(|k| (row[(k + 1) * lag] - row[k * lag]).powi(2))
                    .sum::<f64>()
                    / n as f64;
            }
        }
        for (slot, lag) in [1usize, 4, 16, 32].iter().enumerate() {
            let expect = *lag as f64 / world as f64;
            let mean = sum[slot] / seeds as f64;
            // Each per-seed average is of chi-square increments; 6 standard errors.
            let n = (64 / lag) as f64;
            let se = expect * (2.0 / (n * seeds as f64)).sqrt();
            assert!(
                (mean - expect).abs() < 6.0 * se,
                "lag {lag}: {mean} vs {expect}"
            );
        }
    }
}
