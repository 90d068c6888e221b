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
//! * Memory: besides the output, one coarser level (a quarter of the output plus a margin)
//!   and, for diamond-square, a band-local table of centres.

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::height::Height;
use crate::region::Region;
use crate::rng::{key_for_seed, BlockCache, Normal, PROCESS_MPD2D};

/// The mesh of the subdivision.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Net {
    Triangle,
    Quad,
    DiamondSquare,
}

/// Displacement deviations of one level, by kind of new node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelSd {
    pub horizontal: f64,
    pub vertical: f64,
    pub centre: f64,
}

/// Everything that defines a 2D MPD world.
#[derive(Debug, Clone)]
pub struct Mpd2d {
    pub net: Net,
    pub seed: u64,
    /// Spacing of the coarsest lattice, in pixels: a power of two.
    pub world_scale: u64,
    /// Deviation of the coarsest nodes' values.
    pub coarse_sd: f64,
    /// One entry per level, coarse to fine; `levels.len() == log2(world_scale)`.
    pub levels: Vec<LevelSd>,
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

fn check_sd(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(CoreError::invalid(name, "finite and >= 0", value))
    }
}

impl Mpd2d {
    fn validate(&self) -> Result<usize> {
        let n = check_levels(self.levels.len(), self.world_scale)?;
        check_sd("coarse_sd", self.coarse_sd)?;
        for level in &self.levels {
            check_sd("level sd", level.horizontal)?;
            check_sd("level sd", level.vertical)?;
            check_sd("level sd", level.centre)?;
        }
        Ok(n)
    }

    /// Margin, in coarse nodes, that one level of refinement needs around its parents.
    fn margin(&self) -> i64 {
        match self.net {
            Net::DiamondSquare => 1,
            Net::Triangle | Net::Quad => 0,
        }
    }

    /// The heights of `window` (pixel coordinates), row-major.
    pub fn generate<T: Height>(&self, window: Region) -> Result<Vec<T>> {
        let n = self.validate()?;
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
            };
            level = refiner.refine();
        }
        Ok(level)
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
        .par_chunks_mut(region.cols)
        .enumerate()
        .for_each(|(r, row)| {
            let i = region.row0 + r as i64;
            let mut cache = BlockCache::new(key, PROCESS_MPD2D);
            for (c, value) in row.iter_mut().enumerate() {
                let j = region.col0 + c as i64;
                let g = normal.sample(&mut cache.stream(j * scale, i * scale));
                *value = T::from_f64(spec.coarse_sd * g);
            }
        });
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
    #[inline(always)]
    fn get(&self, a: i64, b: i64) -> f64 {
        let r = ((a - self.row0) / 2) as usize;
        let c = ((b - self.col0) / 2) as usize;
        self.values[r * self.cols + c]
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

impl<'a, T: Height> Refiner<'a, T> {
    /// Coarse value at coarse indices (i, j).
    #[inline(always)]
    fn parent(&self, i: i64, j: i64) -> f64 {
        self.coarse[self.coarse_region.index(i, j)].to_f64()
    }

    /// The standard normal of fine node (a, b); `cache` holds the row's last shared block.
    #[inline(always)]
    fn draw(&self, cache: &mut BlockCache, a: i64, b: i64) -> f64 {
        self.normal
            .sample(&mut cache.stream(b * self.spacing, a * self.spacing))
    }

    /// Mean of the 4 coarse corners around odd fine node (a, b), plus its displacement.
    #[inline(always)]
    fn square_centre(&self, cache: &mut BlockCache, a: i64, b: i64) -> f64 {
        let (i, j) = (a.div_euclid(2), b.div_euclid(2));
        let mean = (self.parent(i, j)
            + self.parent(i, j + 1)
            + self.parent(i + 1, j)
            + self.parent(i + 1, j + 1))
            * 0.25;
        mean + self.sd.centre * self.draw(cache, a, b)
    }

    fn refine(&self) -> Vec<T> {
        let region = self.fine_region;
        let mut fine = crate::buffer::zeroed(region.len());
        fine.par_chunks_mut(BAND_ROWS * region.cols)
            .enumerate()
            .for_each(|(band, chunk)| {
                let first = region.row0 + (band * BAND_ROWS) as i64;
                let rows = chunk.len() / region.cols;
                let centres = match self.net {
                    Net::DiamondSquare => Some(self.band_centres(first, first + rows as i64 - 1)),
                    Net::Triangle | Net::Quad => None,
                };
                for (r, row) in chunk.chunks_mut(region.cols).enumerate() {
                    self.fill_row(first + r as i64, row, centres.as_ref());
                }
            });
        fine
    }

    /// Centres that rows `first ..= last` need: odd rows `first - 1 ..= last + 1`, odd
    /// columns one beyond the region on each side.
    fn band_centres(&self, first: i64, last: i64) -> Centres {
        let row0 = odd_at_or_above(first - 1);
        let col0 = odd_at_or_above(self.fine_region.col0 - 1);
        let rows = ((last + 1 - row0) / 2 + 1) as usize;
        let cols = ((self.fine_region.col_last() + 1 - col0) / 2 + 1) as usize;
        let mut values = Vec::with_capacity(rows * cols);
        let mut cache = BlockCache::new(self.key, PROCESS_MPD2D);
        for r in 0..rows as i64 {
            for c in 0..cols as i64 {
                values.push(self.square_centre(&mut cache, row0 + 2 * r, col0 + 2 * c));
            }
        }
        Centres {
            row0,
            col0,
            cols,
            values,
        }
    }

    /// Coarse row `i` (coarse index) as a slice indexed by `j - coarse_region.col0`.
    #[inline(always)]
    fn coarse_row(&self, i: i64) -> &[T] {
        let cols = self.coarse_region.cols;
        let start = (i - self.coarse_region.row0) as usize * cols;
        &self.coarse[start..start + cols]
    }

    /// Fine row `a` (fine index), all columns of the fine region.
    fn fill_row(&self, a: i64, row: &mut [T], centres: Option<&Centres>) {
        let col0 = self.fine_region.col0;
        let ccol0 = self.coarse_region.col0;
        let sd = self.sd;
        let mut cache = BlockCache::new(self.key, PROCESS_MPD2D);
        let cache = &mut cache;
        let i = a.div_euclid(2);
        // Column b of the fine row reads coarse column j = floor(b / 2) (and j + 1).
        let coarse_col = |b: i64| (b.div_euclid(2) - ccol0) as usize;
        if a.rem_euclid(2) == 0 {
            let up = self.coarse_row(i);
            for (c, out) in row.iter_mut().enumerate() {
                let b = col0 + c as i64;
                let j = coarse_col(b);
                let value = if b.rem_euclid(2) == 0 {
                    up[j].to_f64()
                } else {
                    let ends = up[j].to_f64() + up[j + 1].to_f64();
                    let mean = match centres {
                        Some(cs) => (ends + cs.get(a - 1, b) + cs.get(a + 1, b)) * 0.25,
                        None => ends * 0.5,
                    };
                    mean + sd.horizontal * self.draw(cache, a, b)
                };
                *out = T::from_f64(value);
            }
        } else {
            let (up, down) = (self.coarse_row(i), self.coarse_row(i + 1));
            for (c, out) in row.iter_mut().enumerate() {
                let b = col0 + c as i64;
                let j = coarse_col(b);
                let value = if b.rem_euclid(2) == 0 {
                    let ends = up[j].to_f64() + down[j].to_f64();
                    let mean = match centres {
                        Some(cs) => (ends + cs.get(a, b - 1) + cs.get(a, b + 1)) * 0.25,
                        None => ends * 0.5,
                    };
                    mean + sd.vertical * self.draw(cache, a, b)
                } else {
                    match (self.net, centres) {
                        (_, Some(cs)) => cs.get(a, b),
                        (Net::Triangle, None) => {
                            let mean = (up[j].to_f64() + down[j + 1].to_f64()) * 0.5;
                            mean + sd.centre * self.draw(cache, a, b)
                        }
                        (_, None) => {
                            let mean = (up[j].to_f64()
                                + up[j + 1].to_f64()
                                + down[j].to_f64()
                                + down[j + 1].to_f64())
                                * 0.25;
                            mean + sd.centre * self.draw(cache, a, b)
                        }
                    }
                };
                *out = T::from_f64(value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(net: Net, world_scale: u64) -> Mpd2d {
        let n = world_scale.trailing_zeros() as usize;
        // fBm with H = 0.5, sigma = 1 at lag S: v(h) = |h| / S; edge sd^2 = v(h/2) - v(h)/4.
        let levels = (1..=n)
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
            .collect();
        Mpd2d {
            net,
            seed: 7,
            world_scale,
            coarse_sd: 0.5f64.sqrt(),
            levels,
        }
    }

    const NETS: [Net; 3] = [Net::Triangle, Net::Quad, Net::DiamondSquare];

    #[test]
    fn window_equals_crop() {
        for net in NETS {
            let s = spec(net, 64);
            let whole: Vec<f64> = s.generate(Region::new(-5, -3, 80, 90).unwrap()).unwrap();
            let part: Vec<f64> = s.generate(Region::new(8, 11, 13, 17).unwrap()).unwrap();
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
        let grid: Vec<f64> = s.generate(Region::new(0, 0, 17, 17).unwrap()).unwrap();
        let normal = Normal::new();
        let g = normal.at(key_for_seed(7), PROCESS_MPD2D, 16, 0);
        assert_eq!(grid[16], s.coarse_sd * g);
    }

    #[test]
    fn triangle_edge_midpoint_is_mean_plus_displacement() {
        let s = spec(Net::Triangle, 2);
        let grid: Vec<f64> = s.generate(Region::new(0, 0, 3, 3).unwrap()).unwrap();
        let normal = Normal::new();
        let g = normal.at(key_for_seed(7), PROCESS_MPD2D, 1, 0);
        let expect = (grid[0] + grid[2]) * 0.5 + s.levels[0].horizontal * g;
        assert_eq!(grid[1], expect);
        // The diagonal midpoint uses (0,0) and (2,2), not the other diagonal.
        let g = normal.at(key_for_seed(7), PROCESS_MPD2D, 1, 1);
        assert_eq!(grid[4], (grid[0] + grid[8]) * 0.5 + s.levels[0].centre * g);
    }

    #[test]
    fn float32_is_float64_rounded_per_level_and_deterministic() {
        let s = spec(Net::DiamondSquare, 32);
        let w = Region::new(0, 0, 33, 33).unwrap();
        let a: Vec<f32> = s.generate(w).unwrap();
        let b: Vec<f32> = s.generate(w).unwrap();
        assert_eq!(a, b);
        let c: Vec<f64> = s.generate(w).unwrap();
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
        let a: Vec<f64> = one.install(|| s.generate(w)).unwrap();
        let b: Vec<f64> = three.install(|| s.generate(w)).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn rejects_bad_tables() {
        let mut s = spec(Net::Quad, 8);
        s.levels.pop();
        assert!(s.generate::<f64>(Region::new(0, 0, 4, 4).unwrap()).is_err());
        let mut s = spec(Net::Quad, 8);
        s.world_scale = 6;
        assert!(s.generate::<f64>(Region::new(0, 0, 4, 4).unwrap()).is_err());
        let mut s = spec(Net::Quad, 8);
        s.levels[1].centre = f64::NAN;
        assert!(s.generate::<f64>(Region::new(0, 0, 4, 4).unwrap()).is_err());
    }

    /// Brownian (H = 1/2) check on a 1D section: for the quad net with H = 1/2 the increment
    /// along a coarse edge's row is exactly a Brownian bridge sum, so the mean squared
    /// increment at lag S/2^k over many seeds equals v(lag) = lag / S within sampling error.
    #[test]
    fn edge_increments_have_model_variance() {
        let world = 64u64;
        let mut sum = vec![0.0; 4];
        let seeds = 400;
        for seed in 0..seeds {
            let mut s = spec(Net::Quad, world);
            s.seed = seed;
            let row: Vec<f64> = s.generate(Region::new(0, 0, 1, 65).unwrap()).unwrap();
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
