//! K-band fields: sums of one-dimensional processes along integer lattice directions.
//!
//! ```text
//!   f(col, row) = sum_k X_k(t_k),    t_k = p_k col + q_k row
//! ```
//!
//! Band k runs along the integer vector (p_k, q_k), so every pixel projects onto an integer
//! `t_k`; no interpolation between pixels is ever needed. Sampled at every integer `t`, a
//! process would carry frequencies up to 1/2 cycle per unit of `t`, i.e. up to (p/2, q/2)
//! cycles per pixel, and those beyond the grid's Nyquist frequency (1/2 along each axis)
//! would fold into other directions once |p| or |q| > 1. So each band's process is given on
//! a coarser lattice, node J at `t = m J` with `m = max(|p|, |q|)`, whose frequencies stop at
//! 1/(2m) cycles per unit of `t`, i.e. exactly at the grid's Nyquist frequency along the
//! band; the values at the other integers `t` are interpolated by a Kaiser-windowed sinc of
//! [`HALF_WIDTH`] nodes each side (an interpolator that passes through the nodes and
//! band-limits to the coarse lattice's Nyquist frequency). Bands with m = 1 (the axes and
//! the diagonals) are sampled at every integer `t` and not interpolated.
//!
//! Windows: [`coarse_span`] gives the nodes a window reads, so a window of a field equals
//! the same window cut from the whole whenever the processes are window-addressable (1D
//! MPD). The sum runs over the bands in their given order at every pixel: one fixed
//! sequence of floating-point operations, whatever the thread count.

use rayon::prelude::*;

use crate::compose::{Axis, Span};
use crate::error::{CoreError, Result};
use crate::height::Height;
use crate::region::Region;

/// Nodes of the interpolating sinc on each side of a point.
pub const HALF_WIDTH: i64 = 8;
/// Kaiser window shape of the interpolating sinc (stopband about -70 dB).
pub const KAISER_BETA: f64 = 7.0;
/// Largest |p| or |q| of a band direction.
pub const MAX_COMPONENT: i64 = 1 << 12;

/// An integer lattice direction (p, q): the band's coordinate is t = p col + q row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Direction {
    /// Steps of t per column.
    pub p: i64,
    /// Steps of t per row.
    pub q: i64,
}

impl Direction {
    /// The direction (p, q), or an error when it is zero or a component exceeds
    /// [`MAX_COMPONENT`].
    pub fn new(p: i64, q: i64) -> Result<Self> {
        if (p == 0 && q == 0) || p.abs() > MAX_COMPONENT || q.abs() > MAX_COMPONENT {
            return Err(CoreError::invalid(
                "band direction",
                "a nonzero integer vector with components within +-4096",
                format!("({p}, {q})"),
            ));
        }
        Ok(Direction { p, q })
    }

    /// The coarse lattice's step in units of t: max(|p|, |q|).
    pub fn step(&self) -> i64 {
        self.p.abs().max(self.q.abs())
    }

    /// Coarse nodes read before and after the node at or below a point.
    fn halo(&self) -> (i64, i64) {
        if self.step() == 1 {
            (0, 0)
        } else {
            (HALF_WIDTH - 1, HALF_WIDTH)
        }
    }

    /// Smallest and largest t over `window`.
    pub fn t_range(&self, window: Region) -> (i64, i64) {
        let (cl, ch) = (window.col0(), window.col_last());
        let (rl, rh) = (window.row0(), window.row_last());
        let xs = [self.p * cl, self.p * ch];
        let ys = [self.q * rl, self.q * rh];
        (
            xs[0].min(xs[1]) + ys[0].min(ys[1]),
            xs[0].max(xs[1]) + ys[0].max(ys[1]),
        )
    }
}

/// The coarse nodes J (at t = m J) that `window` reads along `direction`.
pub fn coarse_span(direction: Direction, window: Region) -> Span {
    let m = direction.step();
    let (lo, hi) = direction.t_range(window);
    let (before, after) = direction.halo();
    let start = lo.div_euclid(m) - before;
    let end = hi.div_euclid(m) + after;
    Span {
        start,
        count: (end - start + 1) as usize,
    }
}

/// Modified Bessel function I0 by its power series (converges for every argument used here).
fn bessel_i0(x: f64) -> f64 {
    let quarter = 0.25 * x * x;
    let (mut term, mut sum) = (1.0f64, 1.0f64);
    for k in 1..60 {
        term *= quarter / ((k * k) as f64);
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    sum
}

/// Interpolation weights for the point a fraction `s` (0 < s < 1) past a node, on the nodes
/// j = -(HALF_WIDTH - 1) ..= HALF_WIDTH relative to it: h(j - s) with
/// h(x) = sinc(x) I0(beta sqrt(1 - (x/W)^2)) / I0(beta), normalised to sum 1 (so that a
/// constant passes exactly).
pub fn sinc_taps(s: f64) -> Vec<f64> {
    let w = HALF_WIDTH as f64;
    let norm = bessel_i0(KAISER_BETA);
    let mut taps: Vec<f64> = (-(HALF_WIDTH - 1)..=HALF_WIDTH)
        .map(|j| {
            let x = j as f64 - s;
            let sinc = libm::sin(std::f64::consts::PI * x) / (std::f64::consts::PI * x);
            let r = x / w;
            let window = bessel_i0(KAISER_BETA * (1.0 - r * r).max(0.0).sqrt()) / norm;
            sinc * window
        })
        .collect();
    let total: f64 = taps.iter().sum();
    for t in taps.iter_mut() {
        *t /= total;
    }
    taps
}

/// The band's process at every integer t in `lo ..= hi`, from its coarse nodes.
pub fn upsample(direction: Direction, coarse: Axis, lo: i64, hi: i64) -> Result<Vec<f64>> {
    let m = direction.step();
    let (before, after) = direction.halo();
    let need_start = lo.div_euclid(m) - before;
    let need_end = hi.div_euclid(m) + after;
    let have_end = coarse.start + coarse.values.len() as i64 - 1;
    if coarse.start > need_start || have_end < need_end {
        return Err(CoreError::Shape(format!(
            "band ({}, {}) has coarse nodes {}..={have_end}, the window needs {need_start}..={need_end}",
            direction.p, direction.q, coarse.start
        )));
    }
    if m == 1 {
        let offset = (lo - coarse.start) as usize;
        return Ok(coarse.values[offset..offset + (hi - lo + 1) as usize].to_vec());
    }
    // Phase by phase: t = m J + r is a fixed 2W-tap convolution of the nodes (the same
    // products in the same order as the direct sum over the taps).
    const TAPS: usize = 2 * HALF_WIDTH as usize;
    let len = (hi - lo + 1) as usize;
    let mut out = vec![0.0f64; len];
    for r in 0..m {
        let first_t = lo + (r - lo).rem_euclid(m);
        if first_t > hi {
            continue;
        }
        let first_node = first_t.div_euclid(m);
        let count = ((hi - first_t) / m + 1) as usize;
        let base = (first_t - lo) as usize;
        if r == 0 {
            let at = (first_node - coarse.start) as usize;
            for (i, v) in coarse.values[at..at + count].iter().enumerate() {
                out[base + i * m as usize] = *v;
            }
            continue;
        }
        let taps: [f64; TAPS] = sinc_taps(r as f64 / m as f64).try_into().expect("2W taps");
        let at = (first_node - coarse.start) as usize - (HALF_WIDTH - 1) as usize;
        let nodes = &coarse.values[at..at + count + TAPS - 1];
        for (i, window) in nodes.windows(TAPS).enumerate() {
            let mut sum = 0.0;
            for k in 0..TAPS {
                sum += window[k] * taps[k];
            }
            out[base + i * m as usize] = sum;
        }
    }
    Ok(out)
}

/// Heights of `window`: the sum over `bands` of each band's process at t = p col + q row,
/// the processes given by their coarse nodes.
pub fn compose<T: Height>(window: Region, bands: &[(Direction, Axis)]) -> Result<Vec<T>> {
    let fine: Vec<(Direction, i64, Vec<Vec<f64>>)> = bands
        .par_iter()
        .map(|&(direction, coarse)| {
            let (lo, hi) = direction.t_range(window);
            upsample(direction, coarse, lo, hi)
                .map(|values| (direction, lo, deal(values, direction.p)))
        })
        .collect::<Result<_>>()?;
    // Blocks of rows, each band added to the whole block before the next band: a band's
    // values that one row reads are read again by the next rows (shifted by q), so they stay
    // in cache. Every pixel still sums the bands in their given order.
    let block_rows = (16384 / window.cols()).clamp(1, 64);
    let cols = window.cols();
    let mut out = vec![T::default(); window.len()];
    out.par_chunks_mut(cols * block_rows)
        .enumerate()
        .for_each_init(
            || vec![0.0f64; cols * block_rows],
            |acc, (b, block)| {
                let rows = block.len() / cols;
                let y0 = window.row0() + (b * block_rows) as i64;
                acc.iter_mut().for_each(|a| *a = 0.0);
                for (direction, lo, phases) in &fine {
                    for r in 0..rows {
                        let first =
                            direction.p * window.col0() + direction.q * (y0 + r as i64) - lo;
                        add_band(
                            &mut acc[r * cols..(r + 1) * cols],
                            phases,
                            direction.p,
                            first,
                        );
                    }
                }
                for (value, a) in block.iter_mut().zip(acc.iter()) {
                    *value = T::from_f64(*a);
                }
            },
        );
    Ok(out)
}

/// `values` dealt into max(|p|, 1) phases, phase f holding values[f], values[f + |p|], ...:
/// a row reads values[first + p c], which is one contiguous run of one phase.
fn deal(values: Vec<f64>, p: i64) -> Vec<Vec<f64>> {
    let step = p.unsigned_abs().max(1) as usize;
    if step == 1 {
        return vec![values];
    }
    (0..step)
        .map(|f| values.iter().skip(f).step_by(step).copied().collect())
        .collect()
}

/// acc[c] += values[first + p c] for every column c, `values` dealt by [`deal`].
#[inline]
fn add_band(acc: &mut [f64], phases: &[Vec<f64>], p: i64, first: i64) {
    let cols = acc.len();
    let step = p.abs().max(1);
    let phase = &phases[first.rem_euclid(step) as usize];
    let j0 = first.div_euclid(step) as usize;
    if p == 0 {
        let v = phase[j0];
        acc.iter_mut().for_each(|a| *a += v);
    } else if p > 0 {
        for (a, v) in acc.iter_mut().zip(&phase[j0..j0 + cols]) {
            *a += v;
        }
    } else {
        for (a, v) in acc.iter_mut().zip(phase[j0 + 1 - cols..=j0].iter().rev()) {
            *a += v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(window: Region, bands: &[(Direction, Vec<f64>, i64)]) -> Vec<f64> {
        // Direct evaluation: each pixel's t, the sinc by its definition.
        let mut out = vec![0.0; window.len()];
        for r in 0..window.rows() {
            for c in 0..window.cols() {
                let (y, x) = (window.row0() + r as i64, window.col0() + c as i64);
                let mut sum = 0.0;
                for (d, values, start) in bands {
                    let t = d.p * x + d.q * y;
                    let m = d.step();
                    let node = t.div_euclid(m);
                    let frac = t.rem_euclid(m);
                    let at = |j: i64| values[(j - start) as usize];
                    sum += if frac == 0 {
                        at(node)
                    } else {
                        let taps = sinc_taps(frac as f64 / m as f64);
                        (0..taps.len())
                            .map(|i| taps[i] * at(node - (HALF_WIDTH - 1) + i as i64))
                            .sum()
                    };
                }
                out[r * window.cols() + c] = sum;
            }
        }
        out
    }

    #[test]
    fn compose_matches_direct_evaluation_and_crops() {
        let whole = Region::new(-3, -5, 13, 17).unwrap();
        let dirs = [(1, 0), (0, 1), (1, -1), (2, 1), (-1, 3), (3, -2)];
        let bands: Vec<(Direction, Vec<f64>, i64)> = dirs
            .iter()
            .enumerate()
            .map(|(k, &(p, q))| {
                let d = Direction::new(p, q).unwrap();
                let span = coarse_span(d, whole);
                let values = (0..span.count)
                    .map(|i| ((i * 7 + k * 13) % 11) as f64 - 5.0)
                    .collect();
                (d, values, span.start)
            })
            .collect();
        let axes: Vec<(Direction, Axis)> = bands
            .iter()
            .map(|(d, v, s)| {
                (
                    *d,
                    Axis {
                        start: *s,
                        values: v,
                    },
                )
            })
            .collect();
        let out: Vec<f64> = compose(whole, &axes).unwrap();
        let expect = brute(whole, &bands);
        for (a, b) in out.iter().zip(&expect) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
        let part = Region::new(2, 1, 4, 6).unwrap();
        let crop: Vec<f64> = compose(part, &axes).unwrap();
        for r in 0..4 {
            for c in 0..6 {
                assert_eq!(crop[r * 6 + c], out[(r + 5) * 17 + c + 6]);
            }
        }
    }

    #[test]
    fn taps_pass_nodes_constants_and_lines() {
        for s in [0.25, 0.5, 1.0 / 3.0] {
            let taps = sinc_taps(s);
            assert!((taps.iter().sum::<f64>() - 1.0).abs() < 1e-15);
            // A line through the nodes comes out within the window's truncation error.
            let line: f64 = taps
                .iter()
                .enumerate()
                .map(|(i, h)| h * (i as f64 - (HALF_WIDTH - 1) as f64))
                .sum();
            assert!((line - s).abs() < 1e-3, "s = {s}: {line}");
        }
    }

    #[test]
    fn short_coarse_axis_is_an_error() {
        let d = Direction::new(2, 1).unwrap();
        let w = Region::new(0, 0, 4, 4).unwrap();
        let v = vec![0.0; 3];
        let err = compose::<f64>(
            w,
            &[(
                d,
                Axis {
                    start: 0,
                    values: &v,
                },
            )],
        );
        assert!(matches!(err, Err(CoreError::Shape(_))));
        assert!(Direction::new(0, 0).is_err());
    }
}
