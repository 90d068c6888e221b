//! Composition of the combined fractal Brownian surface (eq 10) from its two 1D processes:
//!
//! ```text
//!   f(col, row) = p Bx(u) + (1 - p) By(w),
//!   u = (col cos a + row sin a) / delta,   w = (-col sin a + row cos a) / delta
//! ```
//!
//! with `a` the model's azimuth, `delta` the 1D lattice spacing in pixels, and Bx, By given
//! at integer lattice nodes and interpolated linearly in between (at an azimuth that is a
//! multiple of 90 degrees with delta = 1 every pixel falls on a node and nothing is
//! interpolated). Every path (axis-aligned, rotated, and the checked fallback) computes each
//! pixel with the same f64 operations in the same order, so the bits do not depend on the
//! path taken or on the CPU's instruction set.

use rayon::prelude::*;

#[cfg(target_arch = "x86_64")]
mod avx2;

use crate::error::{CoreError, Result};
use crate::height::Height;
use crate::region::Region;

/// Values of a 1D process at lattice nodes `start, start + 1, ...`.
#[derive(Debug, Clone, Copy)]
pub struct Axis<'a> {
    /// The lattice node of `values[0]`.
    pub start: i64,
    /// The process's values at nodes `start, start + 1, ...`.
    pub values: &'a [f64],
}

/// The rotation and weight of a CFBS, checked once by [`Combination::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Combination {
    p: f64,
    cos: f64,
    sin: f64,
    /// Lattice spacing of the 1D processes, in pixels.
    delta: f64,
}

/// cos and sin of an angle in degrees, exact at multiples of 90 degrees, computed with the
/// pure-Rust `libm` so that every machine gets the same bits.
pub fn cos_sin_deg(degrees: f64) -> (f64, f64) {
    let reduced = degrees.rem_euclid(360.0);
    if reduced == 0.0 {
        (1.0, 0.0)
    } else if reduced == 90.0 {
        (0.0, 1.0)
    } else if reduced == 180.0 {
        (-1.0, 0.0)
    } else if reduced == 270.0 {
        (0.0, -1.0)
    } else {
        let (sin, cos) = libm::sincos(degrees.to_radians());
        (cos, sin)
    }
}

impl Combination {
    /// A CFBS combination with weight `p` (in [0, 1]), model azimuth `azimuth_deg`
    /// (degrees, finite) and lattice spacing `delta` pixels (finite and > 0).
    pub fn new(p: f64, azimuth_deg: f64, delta: f64) -> Result<Self> {
        if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
            return Err(CoreError::invalid("p", "in [0, 1]", p));
        }
        if !azimuth_deg.is_finite() {
            return Err(CoreError::invalid("azimuth", "finite", azimuth_deg));
        }
        if !(delta.is_finite() && delta > 0.0) {
            return Err(CoreError::invalid("delta", "finite and > 0", delta));
        }
        let (cos, sin) = cos_sin_deg(azimuth_deg);
        Ok(Combination { p, cos, sin, delta })
    }

    /// The weight p of Bx.
    pub fn p(&self) -> f64 {
        self.p
    }

    /// cos and sin of the model azimuth.
    pub fn cos_sin(&self) -> (f64, f64) {
        (self.cos, self.sin)
    }

    /// Lattice spacing of the 1D processes, in pixels.
    pub fn delta(&self) -> f64 {
        self.delta
    }
}

/// Lattice nodes `start .. start + count` of one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Span {
    /// First node.
    pub start: i64,
    /// Number of nodes.
    pub count: usize,
}

impl Combination {
    #[inline(always)]
    fn uw(&self, row: i64, col: i64) -> (f64, f64) {
        let (x, y) = (col as f64, row as f64);
        (
            (x * self.cos + y * self.sin) / self.delta,
            (y * self.cos - x * self.sin) / self.delta,
        )
    }

    /// The lattice nodes of Bx and By that `window` (pixel coordinates) reads.
    pub fn spans(&self, window: Region) -> (Span, Span) {
        let corners = [
            (window.row0(), window.col0()),
            (window.row0(), window.col_last()),
            (window.row_last(), window.col0()),
            (window.row_last(), window.col_last()),
        ];
        let (mut ulo, mut uhi, mut wlo, mut whi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (r, c) in corners {
            let (u, w) = self.uw(r, c);
            ulo = ulo.min(u);
            uhi = uhi.max(u);
            wlo = wlo.min(w);
            whi = whi.max(w);
        }
        let span = |lo: f64, hi: f64| {
            let start = lo.floor() as i64;
            Span {
                start,
                count: (hi.floor() as i64 - start + 2) as usize,
            }
        };
        (span(ulo, uhi), span(wlo, whi))
    }

    /// The CFBS heights of `window`, row-major.
    ///
    /// Errors when `bx` or `by` does not cover the nodes [`Combination::spans`] gives.
    pub fn compose<T: Height>(&self, window: Region, bx: Axis, by: Axis) -> Result<Vec<T>> {
        let (need_u, need_w) = self.spans(window);
        for (name, axis, need) in [("Bx", bx, need_u), ("By", by, need_w)] {
            let have_end = axis.start + axis.values.len() as i64;
            if axis.start > need.start || have_end < need.start + need.count as i64 {
                return Err(CoreError::Shape(format!(
                    "{name} covers nodes {}..{have_end}, the window needs {}..{}",
                    axis.start,
                    need.start,
                    need.start + need.count as i64
                )));
            }
        }
        let (p, q) = (self.p, 1.0 - self.p);
        let mut out = crate::buffer::zeroed(window.len());
        if self.sin == 0.0 || self.cos == 0.0 {
            self.compose_axis_aligned(window, bx, by, &mut out);
            return Ok(out);
        }
        if self.fast_path_is_safe(window, bx, by) {
            self.compose_rotated(window, bx, by, &mut out);
        } else {
            out.par_chunks_mut(window.cols())
                .enumerate()
                .for_each(|(r, row)| {
                    let y = window.row0() + r as i64;
                    for (c, value) in row.iter_mut().enumerate() {
                        let (u, w) = self.uw(y, window.col0() + c as i64);
                        *value = T::from_f64(p * interpolate(bx, u) + q * interpolate(by, w));
                    }
                });
        }
        Ok(out)
    }
}

/// Bounds of the coordinates the rotated kernel trusts: far inside the range where node
/// indices, their differences and their conversions to `i32` are exact.
const FAST_COORD_LIMIT: f64 = (1u64 << 30) as f64;

impl Combination {
    /// Whether [`Combination::compose_rotated`] may read `bx` and `by` without bounds checks
    /// for `window` (after `compose` checked that they cover [`Combination::spans`]): every
    /// corner's (u, w) is finite and within 2^30 and each axis has fewer than 2^30 values, so
    /// that every node index fits an `i32`. Each pixel's u (and w) is the same rounded
    /// products, sum and quotient as at the corners, each monotone in the column and the row,
    /// so every pixel's u lies between the corners' and its nodes `floor(u)` and
    /// `floor(u) + 1` are inside the span.
    fn fast_path_is_safe(&self, window: Region, bx: Axis, by: Axis) -> bool {
        let corners = [
            (window.row0(), window.col0()),
            (window.row0(), window.col_last()),
            (window.row_last(), window.col0()),
            (window.row_last(), window.col_last()),
        ];
        let small = |t: f64| t.is_finite() && t.abs() < FAST_COORD_LIMIT;
        let short =
            |a: Axis| (a.values.len() as u64) < (1 << 30) && a.start.unsigned_abs() < (1 << 30);
        short(bx)
            && short(by)
            && corners.iter().all(|&(r, c)| {
                let (u, w) = self.uw(r, c);
                small(u) && small(w)
            })
    }

    /// `compose` at a rotated azimuth: the same f64 operations per pixel as
    /// [`Combination::uw`] and [`interpolate`] (products `x cos`, `x sin` per column and
    /// `y cos`, `y sin` per row, computed once and reused, then the same sum, quotient,
    /// floor and interpolation), in a loop without bounds checks or branches. Where the CPU
    /// has AVX-512 the compiler vectorises it, 8 pixels at a time with the reads of Bx and By
    /// as gathers; with AVX2 the explicit 4-lane kernel of [`avx2`] runs it (the remainder of
    /// a row, and CPUs without either, run it scalar). The threads take blocks of
    /// [`BLOCK_ROWS`] rows, each walked in tiles [`BLOCK_COLS`] wide, so that the nodes a
    /// tile reads stay in cache however wide the window (the whole of a row's nodes is about
    /// 11 bytes a pixel at a quarter pixel).
    /// When `delta` is a power of two (the generator's quarter pixel) the quotient `t / delta`
    /// is computed as `t * (1 / delta)`: both are the correctly rounded value of the same
    /// exact number, so the bits are the same.
    ///
    /// Only called when [`Combination::fast_path_is_safe`] holds.
    fn compose_rotated<T: Height>(&self, window: Region, bx: Axis, by: Axis, out: &mut [T]) {
        let col0 = window.col0();
        let xcos: Vec<f64> = (0..window.cols() as i64)
            .map(|c| (col0 + c) as f64 * self.cos)
            .collect();
        let xsin: Vec<f64> = (0..window.cols() as i64)
            .map(|c| (col0 + c) as f64 * self.sin)
            .collect();
        let recip = exact_reciprocal(self.delta);
        let cols = window.cols();
        out.par_chunks_mut(cols * BLOCK_ROWS)
            .enumerate()
            .for_each(|(b, block)| {
                let rows = block.len() / cols;
                let kernels: Vec<RowKernel> = (0..rows)
                    .map(|r| {
                        let y = (window.row0() + (b * BLOCK_ROWS + r) as i64) as f64;
                        RowKernel {
                            p: self.p,
                            q: 1.0 - self.p,
                            ysin: y * self.sin,
                            ycos: y * self.cos,
                            delta: self.delta,
                            bx,
                            by,
                        }
                    })
                    .collect();
                for c0 in (0..cols).step_by(BLOCK_COLS) {
                    let c1 = cols.min(c0 + BLOCK_COLS);
                    let (xc, xs) = (&xcos[c0..c1], &xsin[c0..c1]);
                    for (r, kernel) in kernels.iter().enumerate() {
                        kernel.run(xc, xs, recip, &mut block[r * cols + c0..r * cols + c1]);
                    }
                }
            });
    }
}

/// Rows of the blocks [`Combination::compose_rotated`] hands to the threads.
const BLOCK_ROWS: usize = 64;
/// Columns of the tiles a block is walked in: over a tile of [`BLOCK_ROWS`] x `BLOCK_COLS`
/// pixels the nodes read span about `BLOCK_COLS (|cos| + |sin|) / delta + BLOCK_ROWS
/// (|cos| + |sin|) / delta` values of each axis (about 15 KiB of Bx and 10 KiB of By at 30
/// degrees and a quarter pixel), so they stay in the L1 cache from one row of the tile to
/// the next instead of being streamed from L2 or L3 once per row.
const BLOCK_COLS: usize = 512;

/// `1 / delta` when it is exact (`delta` a power of two whose reciprocal is a normal
/// number), so that `t / delta == t * (1 / delta)` for every `t`.
fn exact_reciprocal(delta: f64) -> Option<f64> {
    let recip = 1.0 / delta;
    let mantissa = (1u64 << 52) - 1;
    let power_of_two = |v: f64| v.is_normal() && v.to_bits() & mantissa == 0;
    (power_of_two(delta) && power_of_two(recip)).then_some(recip)
}

/// One row of [`Combination::compose_rotated`].
#[derive(Clone, Copy)]
struct RowKernel<'a> {
    p: f64,
    q: f64,
    ysin: f64,
    ycos: f64,
    delta: f64,
    bx: Axis<'a>,
    by: Axis<'a>,
}

impl RowKernel<'_> {
    /// Writes the row (`xcos`, `xsin` are the columns' products, as long as the row).
    fn run<T: Height>(&self, xcos: &[f64], xsin: &[f64], recip: Option<f64>, row: &mut [T]) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F, checked just above.
                unsafe { self.run_avx512(xcos, xsin, recip, row) };
                return;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, checked just above.
                unsafe { self.run_avx2(xcos, xsin, recip, row) };
                return;
            }
        }
        self.run_any(xcos, xsin, recip, row);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn run_avx512<T: Height>(
        &self,
        xcos: &[f64],
        xsin: &[f64],
        recip: Option<f64>,
        row: &mut [T],
    ) {
        self.run_any(xcos, xsin, recip, row);
    }

    /// Four pixels at a time by [`avx2`], the last `len % 4` by the scalar kernel.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2<T: Height>(
        &self,
        xcos: &[f64],
        xsin: &[f64],
        recip: Option<f64>,
        row: &mut [T],
    ) {
        let done = self.pixels_avx2(xcos, xsin, recip, row);
        self.run_any(&xcos[done..], &xsin[done..], recip, &mut row[done..]);
    }

    #[inline(always)]
    fn run_any<T: Height>(&self, xcos: &[f64], xsin: &[f64], recip: Option<f64>, row: &mut [T]) {
        match recip {
            Some(recip) => self.pixels(xcos, xsin, row, |t| t * recip),
            None => self.pixels(xcos, xsin, row, |t| t / self.delta),
        }
    }

    #[inline(always)]
    fn pixels<T: Height>(
        &self,
        xcos: &[f64],
        xsin: &[f64],
        row: &mut [T],
        scale: impl Fn(f64) -> f64,
    ) {
        let (bx0, by0) = (self.bx.start as f64, self.by.start as f64);
        let (bxv, byv) = (self.bx.values.as_ptr(), self.by.values.as_ptr());
        for ((value, &xc), &xs) in row.iter_mut().zip(xcos).zip(xsin) {
            let u = scale(xc + self.ysin);
            let w = scale(self.ycos - xs);
            // SAFETY: compose_rotated runs only when fast_path_is_safe holds, so both nodes
            // of u and of w are inside the axes' values.
            let (a, b) = unsafe { (lerp_unchecked(bxv, bx0, u), lerp_unchecked(byv, by0, w)) };
            *value = T::from_f64(self.p * a + self.q * b);
        }
    }
}

/// [`interpolate`] without bounds checks or branch: `values` holds the nodes from `start`.
///
/// # Safety
/// `floor(t) - start` and that plus one must be indices of `values`, below 2^30.
#[inline(always)]
unsafe fn lerp_unchecked(values: *const f64, start: f64, t: f64) -> f64 {
    let node = t.floor();
    // node and start are integers below 2^30 in magnitude: the difference is exact
    let i = (node - start).to_int_unchecked::<i32>() as isize;
    let frac = t - node;
    let left = *values.offset(i);
    let right = *values.offset(i + 1);
    let between = left + frac * (right - left);
    if frac == 0.0 {
        left
    } else {
        between
    }
}

impl Combination {
    /// `compose` at an azimuth that is a multiple of 90 degrees: u depends on the column
    /// alone and w on the row alone (or the other way round at 90 and 270 degrees), so each
    /// term is computed once per column or row and every pixel is one addition, written once
    /// row by row. The terms are the same f64 operations as the general path's (the zero
    /// product `y sin` or `x cos` can only flip the sign of a zero), so the bits are the same.
    fn compose_axis_aligned<T: Height>(&self, window: Region, bx: Axis, by: Axis, out: &mut [T]) {
        let (p, q) = (self.p, 1.0 - self.p);
        let (row0, col0) = (window.row0(), window.col0());
        let cols_u = self.sin == 0.0;
        // per column: p Bx(u) (u along the columns) or q By(w) (w along the columns)
        let by_col: Vec<f64> = (0..window.cols() as i64)
            .map(|c| {
                let (u, w) = self.uw(row0, col0 + c);
                if cols_u {
                    p * interpolate(bx, u)
                } else {
                    q * interpolate(by, w)
                }
            })
            .collect();
        out.par_chunks_mut(window.cols())
            .enumerate()
            .for_each(|(r, row)| {
                let (u, w) = self.uw(row0 + r as i64, col0);
                if cols_u {
                    let by_row = q * interpolate(by, w);
                    for (value, &a) in row.iter_mut().zip(&by_col) {
                        *value = T::from_f64(a + by_row);
                    }
                } else {
                    let by_row = p * interpolate(bx, u);
                    for (value, &b) in row.iter_mut().zip(&by_col) {
                        *value = T::from_f64(by_row + b);
                    }
                }
            });
    }
}

#[inline(always)]
fn interpolate(axis: Axis, t: f64) -> f64 {
    let node = t.floor();
    let i = (node as i64 - axis.start) as usize;
    let frac = t - node;
    let left = axis.values[i];
    if frac == 0.0 {
        left
    } else {
        left + frac * (axis.values[i + 1] - left)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_aligned_is_separable_sum() {
        let bx: Vec<f64> = (0..12).map(|k| k as f64).collect();
        let by: Vec<f64> = (0..12).map(|k| 100.0 * k as f64).collect();
        let comb = Combination::new(0.25, 0.0, 1.0).unwrap();
        let w = Region::new(2, 3, 4, 5).unwrap();
        let (su, sw) = comb.spans(w);
        assert!(su.start <= 3 && sw.start <= 2);
        let out: Vec<f64> = comb
            .compose(
                w,
                Axis {
                    start: 0,
                    values: &bx,
                },
                Axis {
                    start: 0,
                    values: &by,
                },
            )
            .unwrap();
        for r in 0..4 {
            for c in 0..5 {
                let expect = 0.25 * (3 + c) as f64 + 0.75 * 100.0 * (2 + r) as f64;
                assert_eq!(out[r * 5 + c], expect);
            }
        }
    }

    #[test]
    fn rotated_linear_processes_give_a_plane() {
        // Bx(u) = u, By(w) = 0 => f = p (x cos a + y sin a), exactly linear in x and y.
        let (s, c) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
        let comb = Combination::new(1.0, 30.0, 0.25).unwrap();
        let w = Region::new(-4, -6, 9, 11).unwrap();
        let (su, sw) = comb.spans(w);
        let bx: Vec<f64> = (0..su.count)
            .map(|k| (su.start + k as i64) as f64 * 0.25)
            .collect();
        let by = vec![0.0; sw.count];
        let out: Vec<f64> = comb
            .compose(
                w,
                Axis {
                    start: su.start,
                    values: &bx,
                },
                Axis {
                    start: sw.start,
                    values: &by,
                },
            )
            .unwrap();
        for r in 0..9 {
            for col in 0..11 {
                let (x, y) = ((col as i64 - 6) as f64, (r as i64 - 4) as f64);
                assert!((out[r * 11 + col] - (x * c + y * s)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn quarter_turns_match_the_per_pixel_formula_bit_for_bit() {
        for azimuth in [0.0, 90.0, 180.0, 270.0, -90.0] {
            for delta in [1.0, 0.37] {
                let comb = Combination::new(0.3, azimuth, delta).unwrap();
                let w = Region::new(-7, 5, 13, 17).unwrap();
                let (su, sw) = comb.spans(w);
                let bx: Vec<f64> = (0..su.count)
                    .map(|k| (k as f64 * 0.7).sin() * 3.1)
                    .collect();
                let by: Vec<f64> = (0..sw.count)
                    .map(|k| (k as f64 * 1.3).cos() * 0.9)
                    .collect();
                let (ax, ay) = (
                    Axis {
                        start: su.start,
                        values: &bx,
                    },
                    Axis {
                        start: sw.start,
                        values: &by,
                    },
                );
                let out: Vec<f32> = comb.compose(w, ax, ay).unwrap();
                for r in 0..w.rows() {
                    for c in 0..w.cols() {
                        let (u, v) = comb.uw(w.row0() + r as i64, w.col0() + c as i64);
                        let expect = 0.3 * interpolate(ax, u) + 0.7 * interpolate(ay, v);
                        assert_eq!(out[r * w.cols() + c].to_bits(), (expect as f32).to_bits());
                    }
                }
            }
        }
    }

    /// The per-pixel formula: `uw` and the bounds-checked `interpolate`, p Bx + (1 - p) By.
    fn per_pixel(comb: &Combination, w: Region, ax: Axis, ay: Axis) -> Vec<f64> {
        let (p, q) = (comb.p(), 1.0 - comb.p());
        let mut out = Vec::with_capacity(w.len());
        for r in 0..w.rows() as i64 {
            for c in 0..w.cols() as i64 {
                let (u, v) = comb.uw(w.row0() + r, w.col0() + c);
                out.push(p * interpolate(ax, u) + q * interpolate(ay, v));
            }
        }
        out
    }

    #[test]
    fn rotated_kernel_matches_the_per_pixel_formula_bit_for_bit() {
        let windows = [
            Region::new(-7, 5, 13, 17).unwrap(),
            Region::new(3, -40, 1, 67).unwrap(),
            Region::new(-1000, -999, 9, 3).unwrap(),
            Region::new(100_000, -250_000, 5, 131).unwrap(),
            // odd sizes over several blocks of rows and tiles of columns
            Region::new(-33, 17, 2 * BLOCK_ROWS + 3, 2 * BLOCK_COLS + 7).unwrap(),
        ];
        let azimuths = [
            0.0, 30.0, 45.0, 90.0, 135.0, -60.0, 17.3, -123.0, 200.5, 359.9,
        ];
        for azimuth in azimuths.into_iter().chain([90.0 + 1e-9]) {
            for delta in [0.25, 0.5, 0.37, 1.0, 1.0 / 3.0] {
                let comb = Combination::new(0.3, azimuth, delta).unwrap();
                for w in windows {
                    let (su, sw) = comb.spans(w);
                    // a spare node either side: the kernel must index from the axis's start
                    let mut bx: Vec<f64> = (0..su.count + 2)
                        .map(|k| (k as f64 * 0.7).sin() * 3.1)
                        .collect();
                    let mut by: Vec<f64> = (0..sw.count + 2)
                        .map(|k| (k as f64 * 1.3).cos() * 0.9 + 1e-300 * k as f64)
                        .collect();
                    // signed zeros and a huge step, where a branch-free lerp would differ
                    bx[1] = -0.0;
                    by[2] = -0.0;
                    by[3] = 1e308;
                    let (ax, ay) = (
                        Axis {
                            start: su.start - 1,
                            values: &bx,
                        },
                        Axis {
                            start: sw.start - 1,
                            values: &by,
                        },
                    );
                    assert!(comb.fast_path_is_safe(w, ax, ay));
                    let expect = per_pixel(&comb, w, ax, ay);
                    let out64: Vec<f64> = comb.compose(w, ax, ay).unwrap();
                    let out32: Vec<f32> = comb.compose(w, ax, ay).unwrap();
                    for k in 0..w.len() {
                        assert_eq!(
                            out64[k].to_bits(),
                            expect[k].to_bits(),
                            "{azimuth} {delta} {w:?} {k}"
                        );
                        assert_eq!(out32[k].to_bits(), (expect[k] as f32).to_bits());
                    }
                }
            }
        }
    }

    #[test]
    fn every_instruction_set_variant_gives_the_same_bits() {
        let comb = Combination::new(0.6, -33.0, 0.25).unwrap();
        let w = Region::new(-20, 7, 6, 45).unwrap();
        let (su, sw) = comb.spans(w);
        let bx: Vec<f64> = (0..su.count).map(|k| (k as f64 * 0.9).sin()).collect();
        let by: Vec<f64> = (0..sw.count).map(|k| (k as f64 * 0.4).cos()).collect();
        let (ax, ay) = (
            Axis {
                start: su.start,
                values: &bx,
            },
            Axis {
                start: sw.start,
                values: &by,
            },
        );
        let expect = per_pixel(&comb, w, ax, ay);
        let xcos: Vec<f64> = (0..w.cols() as i64)
            .map(|c| (w.col0() + c) as f64 * comb.cos)
            .collect();
        let xsin: Vec<f64> = (0..w.cols() as i64)
            .map(|c| (w.col0() + c) as f64 * comb.sin)
            .collect();
        for recip in [exact_reciprocal(comb.delta), None] {
            for r in 0..w.rows() {
                let y = (w.row0() + r as i64) as f64;
                let kernel = RowKernel {
                    p: comb.p,
                    q: 1.0 - comb.p,
                    ysin: y * comb.sin,
                    ycos: y * comb.cos,
                    delta: comb.delta,
                    bx: ax,
                    by: ay,
                };
                let want: Vec<u64> = expect[r * w.cols()..(r + 1) * w.cols()]
                    .iter()
                    .map(|v| v.to_bits())
                    .collect();
                let bits = |row: &[f64]| row.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
                let mut row = vec![0.0f64; w.cols()];
                kernel.run_any(&xcos, &xsin, recip, &mut row);
                assert_eq!(bits(&row), want);
                #[cfg(target_arch = "x86_64")]
                {
                    if std::arch::is_x86_feature_detected!("avx2") {
                        row.fill(0.0);
                        // SAFETY: the CPU has AVX2.
                        unsafe { kernel.run_avx2(&xcos, &xsin, recip, &mut row) };
                        assert_eq!(bits(&row), want);
                    }
                    if std::arch::is_x86_feature_detected!("avx512f") {
                        row.fill(0.0);
                        // SAFETY: the CPU has AVX-512F.
                        unsafe { kernel.run_avx512(&xcos, &xsin, recip, &mut row) };
                        assert_eq!(bits(&row), want);
                    }
                }
            }
        }
    }

    #[test]
    fn reciprocal_is_used_only_when_exact() {
        assert_eq!(exact_reciprocal(0.25), Some(4.0));
        assert_eq!(exact_reciprocal(8.0), Some(0.125));
        assert_eq!(exact_reciprocal(0.37), None);
        assert_eq!(exact_reciprocal(3.0), None);
        // 2^-1070 is subnormal: 2^1070 overflows
        assert_eq!(exact_reciprocal(f64::from_bits(4)), None);
        for t in [1.0f64, -7.3, 1e-310, 3.0e300, 12345.678] {
            assert_eq!((t / 0.25).to_bits(), (t * 4.0).to_bits());
        }
    }

    #[test]
    fn huge_coordinates_take_the_checked_path() {
        let comb = Combination::new(0.5, 30.0, 0.25).unwrap();
        let w = Region::new(1 << 29, 0, 2, 2).unwrap();
        let (su, sw) = comb.spans(w);
        let bx = vec![1.0; su.count];
        let by = vec![2.0; sw.count];
        let (ax, ay) = (
            Axis {
                start: su.start,
                values: &bx,
            },
            Axis {
                start: sw.start,
                values: &by,
            },
        );
        assert!(!comb.fast_path_is_safe(w, ax, ay));
        let out: Vec<f64> = comb.compose(w, ax, ay).unwrap();
        assert_eq!(out, vec![1.5; 4]);
    }

    #[test]
    fn quarter_turns_are_exact() {
        assert_eq!(cos_sin_deg(90.0), (0.0, 1.0));
        assert_eq!(cos_sin_deg(-90.0), (0.0, -1.0));
        assert_eq!(cos_sin_deg(720.0), (1.0, 0.0));
        let (c, s) = cos_sin_deg(30.0);
        assert!((c - 3f64.sqrt() / 2.0).abs() < 1e-15 && (s - 0.5).abs() < 1e-15);
        assert!(Combination::new(0.5, f64::NAN, 1.0).is_err());
    }

    #[test]
    fn constructor_names_the_bad_parameter() {
        let name = |r: Result<Combination>| match r {
            Err(CoreError::InvalidParameter { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(Combination::new(1.5, 0.0, 1.0)), "p");
        assert_eq!(name(Combination::new(f64::NAN, 0.0, 1.0)), "p");
        assert_eq!(name(Combination::new(0.5, f64::INFINITY, 1.0)), "azimuth");
        assert_eq!(name(Combination::new(0.5, 0.0, 0.0)), "delta");
        assert_eq!(name(Combination::new(0.5, 0.0, f64::NAN)), "delta");
    }

    #[test]
    fn short_axis_is_an_error() {
        let comb = Combination::new(0.5, 360.0, 1.0).unwrap();
        assert_eq!(comb.cos_sin(), (1.0, 0.0));
        let v = vec![0.0; 3];
        let w = Region::new(0, 0, 5, 5).unwrap();
        let err = comb.compose::<f64>(
            w,
            Axis {
                start: 0,
                values: &v,
            },
            Axis {
                start: 0,
                values: &v,
            },
        );
        assert!(matches!(err, Err(CoreError::Shape(_))));
    }
}
