//! One-dimensional random midpoint displacement (eq 4-5) on an unbounded lattice: the
//! processes Bx and By of the combined fractal Brownian surface (eq 10).
//!
//! Node k of the finest lattice (spacing 1 in lattice units) first appears at the coarsest
//! level whose spacing divides k; coarsest nodes (multiples of `world_scale`) get
//! `coarse_sd * g`, later ones the mean of their two neighbours plus `levels[l] * g`.
//!
//! `g` is `mix.0 * n0 + mix.1 * n1`, with (n0, n1) the first two normals of node k of
//! [`PROCESS_CFBS_MPD`]. Bx uses `mix = (1, 0)` and By uses
//! `mix = (rho, sqrt(1 - rho^2))`: the two processes' draws at the same node and level then
//! have correlation rho, which is what the CFBS's rho means in this implementation.

use rayon::prelude::*;

use crate::compose::Axis;
use crate::error::{CoreError, Result};
use crate::mpd2d::{check_level_sds, check_levels};
use crate::rng::{key_for_seed, Normal, Stream, StreamCache, PROCESS_CFBS_MPD};

/// A 1D MPD process, checked once by [`Mpd1d::new`].
#[derive(Debug, Clone)]
pub struct Mpd1d {
    seed: u64,
    world_scale: u64,
    coarse_sd: f64,
    levels: Vec<f64>,
    mix: (f64, f64),
    stream: Stream,
}

impl Mpd1d {
    /// A 1D MPD process: the user's `seed`, the spacing of the coarsest lattice
    /// `world_scale` (lattice units, a power of two), the deviation `coarse_sd` of the
    /// coarsest nodes, one deviation per level coarse to fine
    /// (`levels.len() == log2(world_scale)`), and the weights `mix` of each node's two
    /// normals.
    ///
    /// Errors name what failed: `world_scale`, the table's length, `coarse_sd`, the level of
    /// a deviation that is negative or not finite, or `mix`.
    pub fn new(
        seed: u64,
        world_scale: u64,
        coarse_sd: f64,
        levels: Vec<f64>,
        mix: (f64, f64),
    ) -> Result<Self> {
        check_levels(levels.len(), world_scale)?;
        if !(coarse_sd.is_finite() && coarse_sd >= 0.0) {
            return Err(CoreError::invalid(
                "coarse_sd",
                "finite and >= 0",
                coarse_sd,
            ));
        }
        check_level_sds(levels.iter().map(|&sd| (None, sd)), 1)?;
        if !(mix.0.is_finite() && mix.1.is_finite()) {
            return Err(CoreError::invalid("mix", "finite", format!("{mix:?}")));
        }
        Ok(Mpd1d {
            seed,
            world_scale,
            coarse_sd,
            levels,
            mix,
            stream: Stream::V1,
        })
    }

    /// The same process drawn from stream version `stream` ([`Stream::V1`] unless set).
    pub fn with_stream(mut self, stream: Stream) -> Self {
        self.stream = stream;
        self
    }

    /// Values at lattice nodes `start .. start + count`.
    ///
    /// `count` must be from 1 to 2^48 and `start` within +-2^52.
    pub fn generate(&self, start: i64, count: usize) -> Result<Vec<f64>> {
        self.generate_stream(PROCESS_CFBS_MPD, 0, start, count)
    }

    /// [`generate`](Self::generate) with node k's normals drawn at (`k`, `row`) of `process`
    /// instead of (`k`, 0) of [`PROCESS_CFBS_MPD`]: one independent process per `row` (the
    /// bands of a K-band field).
    pub fn generate_stream(
        &self,
        process: u64,
        row: i64,
        start: i64,
        count: usize,
    ) -> Result<Vec<f64>> {
        if count == 0 || count as u64 > (1 << 48) || start.unsigned_abs() > (1 << 52) {
            return Err(CoreError::invalid(
                "count",
                "from 1 to 2^48 within +-2^52",
                count,
            ));
        }
        let ranges = level_ranges(start, count, self.levels.len());
        let normal = Normal::new();
        let key = key_for_seed(self.seed);
        self.stream.check_process(process)?;
        let new_cache = || StreamCache::new(self.stream, key, process);
        let scale = self.world_scale as i64;
        let (lo, hi) = ranges[0];
        let mut values: Vec<f64> = (lo..=hi)
            .into_par_iter()
            .map_init(new_cache, |cache, i| {
                self.coarse_sd * self.draw(&normal, cache, i * scale, row)
            })
            .collect();
        for l in 1..ranges.len() {
            let coarse = Axis {
                start: ranges[l - 1].0,
                values: &values,
            };
            values = (ranges[l].0..=ranges[l].1)
                .into_par_iter()
                .map_init(new_cache, |cache, a| {
                    self.refined(&normal, cache, coarse, l, a, row)
                })
                .collect();
        }
        Ok(values)
    }

    /// Many processes at once, in parallel over them: `lines[i]` = (process spec, `row`,
    /// `start`, `count`) gives `lines[i].0.generate_stream(process, row, start, count)`.
    /// Each process's values are the same as drawn alone (they depend on the seed, the row
    /// and the nodes only), so this changes the speed, not the bits: the many short lines of
    /// a K-band field keep every thread busy instead of splitting each line's levels.
    pub fn generate_streams(
        process: u64,
        lines: &[(&Mpd1d, i64, i64, usize)],
    ) -> Result<Vec<Vec<f64>>> {
        lines
            .par_iter()
            .map(|&(spec, row, start, count)| spec.generate_stream(process, row, start, count))
            .collect()
    }

    /// Node `k`'s draw (finest-lattice index) in stream `row`: its first normal, mixed with
    /// its second when `mix.1` is not zero (By).
    #[inline(always)]
    fn draw(&self, normal: &Normal, cache: &mut StreamCache, k: i64, row: i64) -> f64 {
        let mut draws = cache.node(k, row);
        let n0 = normal.next(&mut draws);
        if self.mix.1 == 0.0 {
            self.mix.0 * n0
        } else {
            self.mix.0 * n0 + self.mix.1 * normal.next(&mut draws)
        }
    }

    /// The value of node `a` of level `l` (1 = the first refinement) from the level above:
    /// a copy at even `a`, the mean of the two neighbours plus a displacement at odd `a`.
    #[inline(always)]
    fn refined(
        &self,
        normal: &Normal,
        cache: &mut StreamCache,
        coarse: Axis,
        l: usize,
        a: i64,
        row: i64,
    ) -> f64 {
        let i = a.div_euclid(2);
        let left = coarse.values[(i - coarse.start) as usize];
        if a.rem_euclid(2) == 0 {
            left
        } else {
            let right = coarse.values[(i + 1 - coarse.start) as usize];
            let spacing = (self.world_scale as i64) >> l;
            (left + right) * 0.5 + self.levels[l - 1] * self.draw(normal, cache, a * spacing, row)
        }
    }
}

/// The node ranges `[lo, hi]` that `count` nodes from `start` need at each of the `levels`
/// refinements, coarsest first, the requested range last.
fn level_ranges(start: i64, count: usize, levels: usize) -> Vec<(i64, i64)> {
    let mut ranges = vec![(start, start + count as i64 - 1); levels + 1];
    for l in (0..levels).rev() {
        let (lo, hi) = ranges[l + 1];
        ranges[l] = (lo.div_euclid(2), (hi + 1).div_euclid(2));
    }
    ranges
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brownian(seed: u64, world_scale: u64, mix: (f64, f64)) -> Mpd1d {
        // H = 1/2, v(h) = h / world_scale: midpoint sd^2 = v(s/2) - v(s)/4 = s / (4 S).
        let n = world_scale.trailing_zeros() as usize;
        let levels = (1..=n)
            .map(|l| (((world_scale >> (l - 1)) as f64) / (4.0 * world_scale as f64)).sqrt())
            .collect();
        Mpd1d::new(seed, world_scale, 0.5f64.sqrt(), levels, mix).unwrap()
    }

    #[test]
    fn many_lines_at_once_equal_each_alone() {
        let specs = [brownian(5, 16, (1.0, 0.0)), brownian(6, 32, (1.0, 0.0))];
        let lines: Vec<(&Mpd1d, i64, i64, usize)> = (0..9)
            .map(|k| (&specs[k % 2], k as i64, -40 + 7 * k as i64, 3 + 11 * k))
            .collect();
        let many = Mpd1d::generate_streams(9, &lines).unwrap();
        for (&(spec, row, start, count), got) in lines.iter().zip(&many) {
            let alone = spec.generate_stream(9, row, start, count).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(got), bits(&alone));
        }
        let bad = [(&specs[0], 0, 0, 0usize)];
        assert!(Mpd1d::generate_streams(9, &bad).is_err());
    }

    #[test]
    fn window_equals_crop_negative_offsets() {
        let p = brownian(3, 32, (1.0, 0.0));
        let whole = p.generate(-100, 300).unwrap();
        let part = p.generate(-37, 50).unwrap();
        assert_eq!(&whole[63..113], &part[..]);
    }

    /// MPD with H = 1/2 is exact Brownian motion: increments over disjoint intervals are
    /// independent N(0, lag / S). Mean squared increment within 6 standard errors.
    #[test]
    fn brownian_increments() {
        let world = 256u64;
        for lag in [1usize, 8, 64] {
            let mut total = 0.0;
            let mut n = 0usize;
            for seed in 0..50 {
                let x = brownian(seed, world, (1.0, 0.0)).generate(0, 257).unwrap();
                for k in 0..256 / lag {
                    total += (x[(k + 1) * lag] - x[k * lag]).powi(2);
                    n += 1;
                }
            }
            let expect = lag as f64 / world as f64;
            let se = expect * (2.0 / n as f64).sqrt();
            assert!((total / n as f64 - expect).abs() < 6.0 * se, "lag {lag}");
        }
    }

    /// With mix (rho, sqrt(1 - rho^2)) the two processes' unit increments correlate at rho.
    #[test]
    fn mixed_draws_correlate_at_rho() {
        let rho = 0.8;
        let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
        for seed in 0..40 {
            let x = brownian(seed, 64, (1.0, 0.0)).generate(0, 1025).unwrap();
            let y = brownian(seed, 64, (rho, (1.0f64 - rho * rho).sqrt()))
                .generate(0, 1025)
                .unwrap();
            for k in 0..1024 {
                let (dx, dy) = (x[k + 1] - x[k], y[k + 1] - y[k]);
                sxy += dx * dy;
                sxx += dx * dx;
                syy += dy * dy;
            }
        }
        let r = sxy / (sxx * syy).sqrt();
        // n = 40960 pairs: SE of r about (1 - rho^2) / sqrt(n) = 0.0018.
        assert!((r - rho).abs() < 0.012, "r = {r}");
    }

    #[test]
    fn rejects_bad_input_naming_what_failed() {
        let p = brownian(0, 16, (1.0, 0.0));
        assert!(p.generate(0, 0).is_err());
        let mut levels = p.levels.clone();
        levels.push(0.1);
        assert!(matches!(
            Mpd1d::new(0, 16, 1.0, levels, (1.0, 0.0)),
            Err(CoreError::Shape(_))
        ));
        let mut levels = p.levels.clone();
        levels[2] = -0.5;
        let err = Mpd1d::new(0, 16, 1.0, levels, (1.0, 0.0)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "the displacement deviation of level 2 (0 = coarsest) must be finite and >= 0, got -0.5"
        );
        let err = Mpd1d::new(0, 16, f64::INFINITY, p.levels.clone(), (1.0, 0.0)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "coarse_sd must be finite and >= 0, got inf"
        );
        assert!(Mpd1d::new(0, 16, 1.0, p.levels.clone(), (f64::NAN, 0.0)).is_err());
    }
}
