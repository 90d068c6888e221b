//! Directional increment statistics: the kernel of the fractal-exponent estimator
//! (Xia, Zhou & Yao 2009, eq 6-9).
//!
//! For a grid `f` of heights (row-major, `rows x cols`, any non-finite value marks a missing
//! point) and a lag `(dx, dy)` (`dx` along the columns, `dy` along the rows) this computes
//!
//! ```text
//!   S_q(dx, dy) = sum |f(r + dy, c + dx) - f(r, c)|^q,   N(dx, dy) = number of terms,
//! ```
//!
//! over every node `(r, c)` for which both points lie in the grid and are finite, for the
//! [`Moment`] `q` = 1 (the madogram: the mean absolute increment E|f(x + d) - f(x)| is
//! `S_1 / N`) or `q` = 2 (the variogram: E[(f(x + d) - f(x))^2] = 2 gamma(d) is `S_2 / N`).
//!
//! Two variants:
//! - [`lattice_increments`]: integer lags, the points themselves;
//! - [`interpolated_increments`]: real-valued lags; `f(r + dy, c + dx)` is interpolated
//!   bilinearly from its four neighbours (fewer when an offset is an integer: a tap whose
//!   weight is zero is not read). A pair counts when every tap it reads is finite.
//!
//! Determinism: rows are grouped in blocks of a fixed size ([`ROWS_PER_BLOCK`]); each row's
//! sum is accumulated in [`LANES`] fixed lanes (so the inner loop vectorises without
//! reassociating anything) and combined in lane order, rows are added in row order within a
//! block and blocks in block order. The result is the same bits for any number of threads.
//! Sums are accumulated in `f64` whatever the input type, and the difference of two `f32`
//! heights is formed in `f64`, where it is exact.

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::height::Height;

/// Number of independent accumulators in a row's inner loop.
pub const LANES: usize = 8;
/// Rows per parallel task; fixed, so the order of additions never depends on the threads.
pub const ROWS_PER_BLOCK: usize = 8;

/// A read-only row-major grid of heights; non-finite values are missing points.
#[derive(Debug, Clone, Copy)]
pub struct Grid<'a, T> {
    values: &'a [T],
    rows: usize,
    cols: usize,
}

impl<'a, T: Height> Grid<'a, T> {
    /// View `values` as `rows x cols`, row-major.
    pub fn new(values: &'a [T], rows: usize, cols: usize) -> Result<Self> {
        if rows == 0 || cols == 0 {
            return Err(CoreError::invalid(
                "grid shape",
                "at least 1 x 1",
                format!("{rows} x {cols}"),
            ));
        }
        match rows.checked_mul(cols) {
            Some(n) if n == values.len() => Ok(Grid { values, rows, cols }),
            _ => Err(CoreError::Shape(format!(
                "a {rows} x {cols} grid needs {} values, got {}",
                rows.saturating_mul(cols),
                values.len()
            ))),
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    fn row(&self, r: usize) -> &'a [T] {
        &self.values[r * self.cols..(r + 1) * self.cols]
    }
}

/// Which power of the increments the kernels sum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Moment {
    /// q = 1: |df|, the madogram's sums.
    #[default]
    Abs,
    /// q = 2: df^2, the variogram's sums.
    Square,
}

impl Moment {
    /// The moment of order `q`, 1 or 2.
    pub fn from_order(q: u32) -> Result<Self> {
        match q {
            1 => Ok(Moment::Abs),
            2 => Ok(Moment::Square),
            _ => Err(CoreError::invalid("moment", "1 or 2", q.to_string())),
        }
    }
}

/// One increment's term: |d| for q = 1, d * d for q = 2 (one correctly rounded operation
/// either way, which the SIMD paths repeat bit for bit).
#[inline(always)]
fn term<const SQUARE: bool>(d: f64) -> f64 {
    if SQUARE {
        d * d
    } else {
        d.abs()
    }
}

/// The sum of the increments' terms (|df| or df^2, see [`Moment`]) at one lag and the number
/// of pairs in it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IncrementSum {
    /// Sum of the increments' terms.
    pub sum: f64,
    /// Number of pairs summed (both points finite and inside the grid).
    pub count: u64,
}

impl IncrementSum {
    /// The mean term (E|df| or E[df^2]), or `None` when no pair was valid.
    pub fn mean(&self) -> Option<f64> {
        (self.count > 0).then(|| self.sum / self.count as f64)
    }
}

/// Sums and counts of |f(r + dy, c + dx) - f(r, c)|^q for integer lags `(dx, dy)`.
///
/// Every lag must be non-zero with `|dx| < cols` and `|dy| < rows`.
pub fn lattice_increments<T: Sample>(
    grid: Grid<'_, T>,
    lags: &[(i64, i64)],
    moment: Moment,
) -> Result<Vec<IncrementSum>> {
    reduce_lags(grid, lags, moment, Stencil::lattice)
}

/// Sums and counts of |f~(r + dy, c + dx) - f(r, c)|^q for real-valued lags `(dx, dy)`, with
/// `f~` the bilinear interpolation of the grid.
///
/// With `ix = floor(dx)`, `fx = dx - ix` (likewise `iy`, `fy`):
///
/// ```text
///   f~ = (1-fy) [(1-fx) f(r+iy, c+ix) + fx f(r+iy, c+ix+1)]
///      +    fy  [(1-fx) f(r+iy+1, c+ix) + fx f(r+iy+1, c+ix+1)]
/// ```
///
/// Taps of weight zero are not read, so an integer lag gives exactly
/// [`lattice_increments`]. Every lag must be finite and non-zero, and the taps it reads must
/// fit in the grid: `ceil|dx| < cols`, `ceil|dy| < rows`.
pub fn interpolated_increments<T: Sample>(
    grid: Grid<'_, T>,
    lags: &[(f64, f64)],
    moment: Moment,
) -> Result<Vec<IncrementSum>> {
    reduce_lags(grid, lags, moment, Stencil::interpolated)
}

/// The sums of [`lattice_increments`] split by the spatial block of each pair's base point:
/// square blocks of `block` x `block` base points (the last row and column of blocks may be
/// smaller), `blocks_down x blocks_across` of them. What a spatial block bootstrap resamples.
pub fn blocked_lattice_increments<T: Sample>(
    grid: Grid<'_, T>,
    lags: &[(i64, i64)],
    block: usize,
    moment: Moment,
) -> Result<Blocked> {
    blocked(grid, lags, (block, moment), Stencil::lattice)
}

/// The sums of [`interpolated_increments`] split by the spatial block of each pair's base point
/// (as [`blocked_lattice_increments`]).
pub fn blocked_interpolated_increments<T: Sample>(
    grid: Grid<'_, T>,
    lags: &[(f64, f64)],
    block: usize,
    moment: Moment,
) -> Result<Blocked> {
    blocked(grid, lags, (block, moment), Stencil::interpolated)
}

/// Increment sums per spatial block of base points and per lag.
#[derive(Debug, Clone, PartialEq)]
pub struct Blocked {
    /// Rows of blocks.
    pub blocks_down: usize,
    /// Columns of blocks.
    pub blocks_across: usize,
    /// `blocks_down * blocks_across * lags` sums, block row first, then block column, then lag.
    pub sums: Vec<IncrementSum>,
}

fn blocked<'a, T: Sample, L: Copy>(
    grid: Grid<'a, T>,
    lags: &[(L, L)],
    (block, moment): (usize, Moment),
    stencil: fn(Grid<'a, T>, L, L) -> Result<Stencil>,
) -> Result<Blocked> {
    if block == 0 {
        return Err(CoreError::invalid("block", "at least 1 point", "0"));
    }
    let stencils = lags
        .iter()
        .map(|&(dx, dy)| stencil(grid, dx, dy))
        .collect::<Result<Vec<_>>>()?;
    let n = stencils.len();
    let finite = finite_rows(grid);
    let (down, across) = (grid.rows.div_ceil(block), grid.cols.div_ceil(block));
    let rows: Vec<Vec<IncrementSum>> = (0..down)
        .into_par_iter()
        .map(|b| {
            let mut acc = vec![IncrementSum::default(); across * n];
            for r in b * block..((b + 1) * block).min(grid.rows) {
                for s in 0..across {
                    let span = (s * block, ((s + 1) * block).min(grid.cols));
                    for (slot, st) in acc[s * n..(s + 1) * n].iter_mut().zip(&stencils) {
                        let (sum, count) = st.row_sum(grid, &finite, r, span, moment);
                        slot.sum += sum;
                        slot.count += count as u64;
                    }
                }
            }
            acc
        })
        .collect();
    Ok(Blocked {
        blocks_down: down,
        blocks_across: across,
        sums: rows.into_iter().flatten().collect(),
    })
}

/// Per row: whether it has no missing point.
fn finite_rows<T: Sample>(grid: Grid<'_, T>) -> Vec<bool> {
    (0..grid.rows)
        .into_par_iter()
        .map(|r| grid.row(r).iter().all(|v| v.to_f64().is_finite()))
        .collect()
}

/// Validate every lag into its stencil, then run them all.
fn reduce_lags<'a, T: Sample, L: Copy>(
    grid: Grid<'a, T>,
    lags: &[(L, L)],
    moment: Moment,
    stencil: fn(Grid<'a, T>, L, L) -> Result<Stencil>,
) -> Result<Vec<IncrementSum>> {
    let stencils = lags
        .iter()
        .map(|&(dx, dy)| stencil(grid, dx, dy))
        .collect::<Result<Vec<_>>>()?;
    Ok(reduce(grid, &stencils, moment))
}

/// The points a pair reads besides its base point `(r, c)`: up to four taps
/// `(row offset, column offset, weight)`, and the base rows and columns for which all of
/// them are in the grid.
#[derive(Debug, Clone, Copy)]
struct Stencil {
    /// (row offset, column offset, weight); unused taps repeat tap 0 with weight 0.
    taps: [(i64, i64, f64); 4],
    single: bool,
    rows: (usize, usize),
    cols: (usize, usize),
}

impl Stencil {
    fn lattice<T: Height>(grid: Grid<'_, T>, dx: i64, dy: i64) -> Result<Self> {
        let got = || format!("({dx}, {dy})");
        if dx == 0 && dy == 0 {
            return Err(CoreError::invalid("lag", "non-zero", got()));
        }
        if dx.unsigned_abs() >= grid.cols as u64 || dy.unsigned_abs() >= grid.rows as u64 {
            return Err(out_of_grid(grid, got()));
        }
        let tap = (dy, dx, 1.0);
        Self::build(grid, [tap; 4], true, got)
    }

    fn interpolated<T: Height>(grid: Grid<'_, T>, dx: f64, dy: f64) -> Result<Self> {
        let got = || format!("({dx}, {dy})");
        if !(dx.is_finite() && dy.is_finite()) {
            return Err(CoreError::invalid("lag", "finite", got()));
        }
        if dx == 0.0 && dy == 0.0 {
            return Err(CoreError::invalid("lag", "non-zero", got()));
        }
        if dx.abs() >= grid.cols as f64 || dy.abs() >= grid.rows as f64 {
            return Err(out_of_grid(grid, got()));
        }
        let (ix, iy) = (dx.floor(), dy.floor());
        let (fx, fy) = (dx - ix, dy - iy);
        let (ix, iy) = (ix as i64, iy as i64);
        // A zero fraction reads one column (row) only: the second tap repeats the first.
        let jx = if fx > 0.0 { ix + 1 } else { ix };
        let jy = if fy > 0.0 { iy + 1 } else { iy };
        let taps = [
            (iy, ix, (1.0 - fy) * (1.0 - fx)),
            (iy, jx, (1.0 - fy) * fx),
            (jy, ix, fy * (1.0 - fx)),
            (jy, jx, fy * fx),
        ];
        Self::build(grid, taps, fx == 0.0 && fy == 0.0, got)
    }

    fn build<T: Height>(
        grid: Grid<'_, T>,
        taps: [(i64, i64, f64); 4],
        single: bool,
        got: impl Fn() -> String,
    ) -> Result<Self> {
        let range = |n: usize, offsets: [i64; 4]| -> Option<(usize, usize)> {
            let lo = offsets.iter().copied().min().unwrap_or(0).min(0);
            let hi = offsets.iter().copied().max().unwrap_or(0).max(0);
            let (start, end) = (-lo, n as i64 - hi);
            (start < end).then_some((start as usize, end as usize))
        };
        let rows = range(grid.rows, taps.map(|t| t.0));
        let cols = range(grid.cols, taps.map(|t| t.1));
        match (rows, cols) {
            (Some(rows), Some(cols)) => Ok(Stencil {
                taps,
                single,
                rows,
                cols,
            }),
            _ => Err(out_of_grid(grid, got())),
        }
    }

    /// (sum, count) of base row `r` over the base columns `span` (clipped to the stencil's), or
    /// zeros when `r` is outside the stencil's rows. `finite[k]` tells whether row `k` has no
    /// missing point.
    fn row_sum<T: Sample>(
        &self,
        grid: Grid<'_, T>,
        finite: &[bool],
        r: usize,
        span: (usize, usize),
        moment: Moment,
    ) -> (f64, f64) {
        match moment {
            Moment::Abs => self.row_terms::<T, false>(grid, finite, r, span),
            Moment::Square => self.row_terms::<T, true>(grid, finite, r, span),
        }
    }

    /// [`Stencil::row_sum`] for one moment (`SQUARE`: q = 2).
    #[inline]
    fn row_terms<T: Sample, const SQUARE: bool>(
        &self,
        grid: Grid<'_, T>,
        finite: &[bool],
        r: usize,
        span: (usize, usize),
    ) -> (f64, f64) {
        let (c0, c1) = (self.cols.0.max(span.0), self.cols.1.min(span.1));
        if r < self.rows.0 || r >= self.rows.1 || c0 >= c1 {
            return (0.0, 0.0);
        }
        let base = &grid.row(r)[c0..c1];
        let tap_row = |k: usize| (r as i64 + self.taps[k].0) as usize;
        let tap = |k: usize| {
            let start = (c0 as i64 + self.taps[k].1) as usize;
            &grid.row(tap_row(k))[start..start + (c1 - c0)]
        };
        if self.single {
            if finite[r] && finite[tap_row(0)] {
                row_sum_single::<T, true, SQUARE>(base, tap(0))
            } else {
                row_sum_single::<T, false, SQUARE>(base, tap(0))
            }
        } else {
            let weights = self.taps.map(|t| t.2);
            let taps = [tap(0), tap(1), tap(2), tap(3)];
            if finite[r] && (0..4).all(|k| finite[tap_row(k)]) {
                row_sum_bilinear::<T, true, SQUARE>(base, taps, weights)
            } else {
                row_sum_bilinear::<T, false, SQUARE>(base, taps, weights)
            }
        }
    }
}

fn out_of_grid<T: Height>(grid: Grid<'_, T>, got: String) -> CoreError {
    CoreError::invalid(
        "lag",
        format!(
            "inside the {} x {} grid (|dx| < {} columns, |dy| < {} rows, interpolation taps included)",
            grid.rows, grid.cols, grid.cols, grid.rows
        ),
        got,
    )
}

/// One lattice tap: lane-wise sums of |b - a| (`SQUARE`: (b - a)^2) over pairs where both
/// are finite.
///
/// Element `i` of the row always goes to lane `i % LANES`, and each lane adds its terms in
/// column order, whichever code path (AVX, SSE2 or scalar) runs: the paths give the same
/// bits. `DENSE` (both rows known to be free of missing points) skips the finiteness test;
/// on such rows it adds exactly the same terms.
#[inline]
fn row_sum_single<T: Sample, const DENSE: bool, const SQUARE: bool>(
    base: &[T],
    other: &[T],
) -> (f64, f64) {
    let mut sum = [0.0f64; LANES];
    let mut count = [0.0f64; LANES];
    let n = base.len().min(other.len());
    let done = T::simd_lanes::<DENSE, SQUARE>(&base[..n], &other[..n], &mut sum, &mut count);
    for (i, (&a, &b)) in base[done..n].iter().zip(&other[done..n]).enumerate() {
        let (a, b) = (a.to_f64(), b.to_f64());
        let ok = DENSE || (a.abs() < f64::INFINITY && b.abs() < f64::INFINITY);
        sum[i % LANES] += if ok { term::<SQUARE>(b - a) } else { 0.0 };
        count[i % LANES] += if ok { 1.0 } else { 0.0 };
    }
    let count = if DENSE { n as f64 } else { count.iter().sum() };
    (sum.iter().sum(), count)
}

/// A height type the kernel reads: `f32` or `f64`.
pub trait Sample: Height {
    /// Add the terms of the longest prefix of whole `LANES`-chunks of `base`, `other` (equal
    /// lengths) to the lanes with SIMD instructions; return the prefix length (0 when no
    /// SIMD path applies). With `DENSE` the points are known to be finite and `count` is
    /// left alone; `SQUARE` adds (b - a)^2 instead of |b - a|.
    fn simd_lanes<const DENSE: bool, const SQUARE: bool>(
        base: &[Self],
        other: &[Self],
        sum: &mut [f64; LANES],
        count: &mut [f64; LANES],
    ) -> usize;
}

/// `Sample` for a type with AVX and SSE2 kernels on x86_64 (none elsewhere).
macro_rules! sample_impl {
    ($t:ty, $avx:ident, $sse2:ident) => {
        impl Sample for $t {
            #[inline]
            fn simd_lanes<const DENSE: bool, const SQUARE: bool>(
                a: &[$t],
                b: &[$t],
                sum: &mut [f64; LANES],
                count: &mut [f64; LANES],
            ) -> usize {
                #[cfg(target_arch = "x86_64")]
                {
                    if std::arch::is_x86_feature_detected!("avx") {
                        // SAFETY: the CPU has AVX, checked just above.
                        return unsafe { x86::$avx::<DENSE, SQUARE>(a, b, sum, count) };
                    }
                    x86::$sse2::<DENSE, SQUARE>(a, b, sum, count)
                }
                #[cfg(not(target_arch = "x86_64"))]
                {
                    let _ = (a, b, sum, count);
                    0
                }
            }
        }
    };
}

sample_impl!(f32, single_f32_avx, single_f32_sse2);
sample_impl!(f64, single_f64_avx, single_f64_sse2);

/// SIMD versions of the single-tap lane sums. Per element, in `f64`:
/// `ok = |a| < inf and |b| < inf`, `sum += ok & |b - a|` (or `ok & (b - a) * (b - a)`),
/// `count += ok & 1`: exactly the scalar code's operations (IEEE subtraction, multiplication
/// and addition are correctly rounded per element, and no fused multiply-add is involved), so
/// every path gives the same bits.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::LANES;
    use std::arch::x86_64::*;

    /// One step on one register of lanes, with the register width's `and`, `sub`, `mul`,
    /// `add` and ordered less-than.
    macro_rules! step {
        ($dense:ident, $square:ident, $s:expr, $c:expr, $a:expr, $b:expr, $abs:ident, $inf:ident,
         $one:ident, $and:ident, $sub:ident, $mul:ident, $add:ident, $lt:ident) => {{
            let (a, b) = ($a, $b);
            let e = $sub(b, a);
            let d = if $square { $mul(e, e) } else { $and(e, $abs) };
            if $dense {
                $s = $add($s, d);
            } else {
                let ok = $and($lt($and(a, $abs), $inf), $lt($and(b, $abs), $inf));
                $s = $add($s, $and(ok, d));
                $c = $add($c, $and(ok, $one));
            }
        }};
    }

    macro_rules! step256 {
        ($($arg:tt)*) => {
            step!($($arg)*, _mm256_and_pd, _mm256_sub_pd, _mm256_mul_pd, _mm256_add_pd, lt256)
        };
    }

    macro_rules! step128 {
        ($($arg:tt)*) => {
            step!($($arg)*, _mm_and_pd, _mm_sub_pd, _mm_mul_pd, _mm_add_pd, _mm_cmplt_pd)
        };
    }

    /// Ordered less-than on 4 lanes (all ones where a < b).
    #[target_feature(enable = "avx")]
    unsafe fn lt256(a: __m256d, b: __m256d) -> __m256d {
        _mm256_cmp_pd::<_CMP_LT_OQ>(a, b)
    }

    /// Runs `$load(pointer, element offset)` (-> `$width` f64 lanes in a register) over whole
    /// chunks of `LANES` elements, `LANES / $width` registers of sums and of counts.
    macro_rules! body {
        ($a:ident, $b:ident, $sum:ident, $count:ident, $load:expr,
         $width:literal, $loadu:ident, $storeu:ident, $splat:ident, $abs:expr, $step:ident) => {{
            const REGS: usize = LANES / $width;
            let n = $a.len().min($b.len()) / LANES * LANES;
            let abs = $abs;
            let inf = $splat(f64::INFINITY);
            let one = $splat(1.0);
            let (ps, pc) = ($sum.as_mut_ptr(), $count.as_mut_ptr());
            let mut s = [$splat(0.0); REGS];
            let mut c = [$splat(0.0); REGS];
            for k in 0..REGS {
                s[k] = $loadu(ps.add($width * k));
                c[k] = $loadu(pc.add($width * k));
            }
            let (pa, pb) = ($a.as_ptr(), $b.as_ptr());
            let mut i = 0;
            while i < n {
                for k in 0..REGS {
                    let at = i + $width * k;
                    $step!(
                        DENSE,
                        SQUARE,
                        s[k],
                        c[k],
                        $load(pa, at),
                        $load(pb, at),
                        abs,
                        inf,
                        one
                    );
                }
                i += LANES;
            }
            for k in 0..REGS {
                $storeu(ps.add($width * k), s[k]);
                $storeu(pc.add($width * k), c[k]);
            }
            n
        }};
    }

    /// A kernel function `$name<DENSE, SQUARE>(a, b, sum, count) -> elements done` over `$t`.
    macro_rules! kernel {
        ($(#[$attr:meta])* [$($unsafety:tt)*] $name:ident, $t:ty, $load:expr, $($regs:tt)*) => {
            $(#[$attr])*
            pub $($unsafety)* fn $name<const DENSE: bool, const SQUARE: bool>(
                a: &[$t],
                b: &[$t],
                sum: &mut [f64; LANES],
                count: &mut [f64; LANES],
            ) -> usize {
                // SAFETY: a load of w lanes reads elements i + w k .. i + w (k + 1) <= n <= len.
                unsafe { body!(a, b, sum, count, $load, $($regs)*) }
            }
        };
    }

    /// An AVX kernel, `unsafe`: the caller checks that the CPU has AVX.
    macro_rules! avx_kernel {
        ($name:ident, $t:ty, $load:expr) => {
            kernel!(
                /// # Safety
                /// The CPU must support AVX.
                #[target_feature(enable = "avx")]
                [unsafe] $name, $t, $load, 4, _mm256_loadu_pd, _mm256_storeu_pd, _mm256_set1_pd,
                _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX)), step256
            );
        };
    }

    /// An SSE2 kernel, safe: SSE2 is part of x86_64.
    macro_rules! sse2_kernel {
        ($name:ident, $t:ty, $load:expr) => {
            kernel!(
                [] $name, $t, $load, 2, _mm_loadu_pd, _mm_storeu_pd, _mm_set1_pd,
                _mm_castsi128_pd(_mm_set1_epi64x(i64::MAX)), step128
            );
        };
    }

    avx_kernel!(single_f32_avx, f32, |p: *const f32, i| {
        _mm256_cvtps_pd(_mm_loadu_ps(p.add(i)))
    });
    avx_kernel!(single_f64_avx, f64, |p: *const f64, i| _mm256_loadu_pd(
        p.add(i)
    ));
    // Two f32 -> two f64, from an 8-byte load.
    sse2_kernel!(single_f32_sse2, f32, |p: *const f32, i: usize| {
        _mm_cvtps_pd(_mm_castsi128_ps(
            _mm_loadl_epi64(p.add(i) as *const __m128i),
        ))
    });
    sse2_kernel!(
        single_f64_sse2,
        f64,
        |p: *const f64, i: usize| _mm_loadu_pd(p.add(i))
    );
}

/// Four bilinear taps: lane-wise sums of |sum_k w_k t_k - a| (`SQUARE`: its square) where a
/// and every tap are finite.
///
/// Element `i` goes to lane `i % LANES` in both variants; `DENSE` (every row read is free of
/// missing points) runs the same arithmetic in whole chunks without the finiteness test, which
/// the compiler vectorises, and gives the same bits on such rows.
#[inline]
fn row_sum_bilinear<T: Height, const DENSE: bool, const SQUARE: bool>(
    base: &[T],
    taps: [&[T]; 4],
    w: [f64; 4],
) -> (f64, f64) {
    let n = base.len();
    let [t0, t1, t2, t3] = taps.map(|t| &t[..n]);
    let interpolate = |i: usize| {
        w[0] * t0[i].to_f64()
            + w[1] * t1[i].to_f64()
            + w[2] * t2[i].to_f64()
            + w[3] * t3[i].to_f64()
    };
    let mut sum = [0.0f64; LANES];
    let mut count = [0.0f64; LANES];
    let mut done = 0;
    if DENSE {
        while done + LANES <= n {
            for (lane, total) in sum.iter_mut().enumerate() {
                let i = done + lane;
                *total += term::<SQUARE>(interpolate(i) - base[i].to_f64());
            }
            done += LANES;
        }
    }
    for i in done..n {
        let a = base[i].to_f64();
        let v = interpolate(i);
        // v is finite exactly when every tap read is finite (weights are in [0, 1], and a
        // zero-weight tap repeats a tap of positive weight).
        let ok = DENSE || (a.is_finite() & v.is_finite());
        sum[i % LANES] += if ok { term::<SQUARE>(v - a) } else { 0.0 };
        count[i % LANES] += if ok { 1.0 } else { 0.0 };
    }
    let count = if DENSE { n as f64 } else { count.iter().sum() };
    (sum.iter().sum(), count)
}

/// All stencils over all rows, in parallel over fixed blocks of rows, combined in row order.
fn reduce<T: Sample>(grid: Grid<'_, T>, stencils: &[Stencil], moment: Moment) -> Vec<IncrementSum> {
    let n = stencils.len();
    if n == 0 {
        return Vec::new();
    }
    let finite = finite_rows(grid);
    let blocks = grid.rows.div_ceil(ROWS_PER_BLOCK);
    let partial: Vec<Vec<(f64, u64)>> = (0..blocks)
        .into_par_iter()
        .map(|b| {
            let mut acc = vec![(0.0f64, 0u64); n];
            let end = ((b + 1) * ROWS_PER_BLOCK).min(grid.rows);
            for r in b * ROWS_PER_BLOCK..end {
                for (slot, stencil) in acc.iter_mut().zip(stencils) {
                    let (s, c) = stencil.row_sum(grid, &finite, r, (0, grid.cols), moment);
                    slot.0 += s;
                    slot.1 += c as u64;
                }
            }
            acc
        })
        .collect();
    let mut out = vec![IncrementSum::default(); n];
    for block in &partial {
        for (total, &(s, c)) in out.iter_mut().zip(block) {
            total.sum += s;
            total.count += c;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::threads::with_threads;

    /// A deterministic rough test surface with some missing points.
    fn surface(rows: usize, cols: usize, holes: bool) -> Vec<f64> {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        (0..rows * cols)
            .map(|i| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let noise = (state >> 11) as f64 / (1u64 << 53) as f64;
                let (r, c) = ((i / cols) as f64, (i % cols) as f64);
                if holes && state % 17 == 5 {
                    f64::NAN
                } else if holes && state % 101 == 3 {
                    f64::INFINITY
                } else {
                    (0.3 * r).sin() * 5.0 + 0.01 * c * c + noise
                }
            })
            .collect()
    }

    /// The plane f = 2 c + 3 r, row-major.
    fn plane(rows: usize, cols: usize) -> Vec<f64> {
        (0..rows * cols)
            .map(|i| 2.0 * (i % cols) as f64 + 3.0 * (i / cols) as f64)
            .collect()
    }

    fn naive_lattice(v: &[f64], rows: usize, cols: usize, dx: i64, dy: i64) -> (f64, u64) {
        naive_lattice_q(v, (rows, cols), (dx, dy), Moment::Abs)
    }

    /// The definition's power of an increment, written independently of the kernel's `term`.
    fn power(d: f64, moment: Moment) -> f64 {
        match moment {
            Moment::Abs => d.abs(),
            Moment::Square => d.abs().powi(2),
        }
    }

    fn naive_lattice_q(
        v: &[f64],
        (rows, cols): (usize, usize),
        (dx, dy): (i64, i64),
        moment: Moment,
    ) -> (f64, u64) {
        let (mut s, mut n) = (0.0, 0);
        for r in 0..rows as i64 {
            for c in 0..cols as i64 {
                let (r2, c2) = (r + dy, c + dx);
                if r2 < 0 || c2 < 0 || r2 >= rows as i64 || c2 >= cols as i64 {
                    continue;
                }
                let a = v[(r * cols as i64 + c) as usize];
                let b = v[(r2 * cols as i64 + c2) as usize];
                if a.is_finite() && b.is_finite() {
                    s += power(b - a, moment);
                    n += 1;
                }
            }
        }
        (s, n)
    }

    fn naive_bilinear(v: &[f64], rows: usize, cols: usize, dx: f64, dy: f64) -> (f64, u64) {
        naive_bilinear_q(v, (rows, cols), (dx, dy), Moment::Abs)
    }

    fn naive_bilinear_q(
        v: &[f64],
        (rows, cols): (usize, usize),
        (dx, dy): (f64, f64),
        moment: Moment,
    ) -> (f64, u64) {
        let at = |r: i64, c: i64| -> Option<f64> {
            if r < 0 || c < 0 || r >= rows as i64 || c >= cols as i64 {
                None
            } else {
                Some(v[(r * cols as i64 + c) as usize])
            }
        };
        let (ix, iy) = (dx.floor() as i64, dy.floor() as i64);
        let (fx, fy) = (dx - dx.floor(), dy - dy.floor());
        let (mut s, mut n) = (0.0, 0);
        for r in 0..rows as i64 {
            'pixel: for c in 0..cols as i64 {
                let a = at(r, c).unwrap();
                let mut value = 0.0;
                for (oy, wy) in [(0, 1.0 - fy), (1, fy)] {
                    for (ox, wx) in [(0, 1.0 - fx), (1, fx)] {
                        if wx * wy == 0.0 {
                            continue;
                        }
                        match at(r + iy + oy, c + ix + ox) {
                            Some(t) if t.is_finite() => value += wx * wy * t,
                            Some(_) => value = f64::NAN,
                            None => continue 'pixel,
                        }
                    }
                }
                if a.is_finite() && value.is_finite() {
                    s += power(value - a, moment);
                    n += 1;
                }
            }
        }
        (s, n)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-10 * (1.0 + a.abs().max(b.abs()))
    }

    const LATTICE_LAGS: [(i64, i64); 9] = [
        (1, 0),
        (0, 1),
        (3, 1),
        (-2, 5),
        (4, -3),
        (-7, -2),
        (24, 0),
        (0, -30),
        (36, 30),
    ];

    #[test]
    fn lattice_matches_naive_with_holes() {
        for (rows, cols) in [(37, 41), (31, 9), (40, 70)] {
            let v = surface(rows, cols, true);
            check_lattice_against_naive(&v, rows, cols);
        }
    }

    /// Every lag of LATTICE_LAGS that fits, kernel against the naive double loop.
    fn check_lattice_against_naive(v: &[f64], rows: usize, cols: usize) {
        let grid = Grid::new(v, rows, cols).unwrap();
        let lags: Vec<_> = LATTICE_LAGS
            .iter()
            .copied()
            .filter(|&(dx, dy)| dx.unsigned_abs() < cols as u64 && dy.unsigned_abs() < rows as u64)
            .collect();
        let got = lattice_increments(grid, &lags, Moment::Abs).unwrap();
        for (&(dx, dy), g) in lags.iter().zip(&got) {
            let (s, n) = naive_lattice(v, rows, cols, dx, dy);
            assert_eq!(g.count, n, "count at ({dx}, {dy})");
            assert!(close(g.sum, s), "sum at ({dx}, {dy}): {} vs {s}", g.sum);
        }
    }

    #[test]
    fn rows_with_and_without_missing_points_match_naive() {
        // Dense rows take the path without finiteness tests; mixing them must not matter.
        let (rows, cols) = (45, 53);
        let mut v = surface(rows, cols, false);
        for (r, c) in [(3, 7), (3, 8), (20, 0), (31, 52), (44, 17)] {
            v[r * cols + c] = f64::NAN;
        }
        v[10 * cols + 11] = f64::NEG_INFINITY;
        check_lattice_against_naive(&v, rows, cols);
        let grid = Grid::new(&v, rows, cols).unwrap();
        let lags = [(2.25, 1.75), (-3.6, 0.4), (0.5, -7.0)];
        let got = interpolated_increments(grid, &lags, Moment::Abs).unwrap();
        for (&(dx, dy), g) in lags.iter().zip(&got) {
            let (s, n) = naive_bilinear(&v, rows, cols, dx, dy);
            assert_eq!(g.count, n, "count at ({dx}, {dy})");
            assert!(close(g.sum, s), "sum at ({dx}, {dy}): {} vs {s}", g.sum);
        }
    }

    #[test]
    fn opposite_lags_agree_and_f32_matches_f64() {
        let (rows, cols) = (33, 29);
        let v = surface(rows, cols, true);
        let v32: Vec<f32> = v.iter().map(|&x| x as f32).collect();
        let v32_as64: Vec<f64> = v32.iter().map(|&x| x as f64).collect();
        let g64 = Grid::new(&v32_as64, rows, cols).unwrap();
        let g32 = Grid::new(&v32, rows, cols).unwrap();
        let lags = [(3, 2), (-3, -2), (5, -1), (-5, 1)];
        let a = lattice_increments(g64, &lags, Moment::Abs).unwrap();
        let b = lattice_increments(g32, &lags, Moment::Abs).unwrap();
        assert_eq!(a, b, "f32 heights are widened exactly");
        assert_eq!(a[0].count, a[1].count);
        assert!(close(a[0].sum, a[1].sum) && close(a[2].sum, a[3].sum));
    }

    #[test]
    fn bilinear_matches_naive_and_integer_lags_match_lattice() {
        let (rows, cols) = (35, 44);
        let v = surface(rows, cols, true);
        let grid = Grid::new(&v, rows, cols).unwrap();
        let lags = [
            (0.5, 0.0),
            (2.25, 1.75),
            (-3.6, 0.4),
            (1.0, -2.5),
            (-0.3, -6.9),
            (20.5, 0.0),
        ];
        let got = interpolated_increments(grid, &lags, Moment::Abs).unwrap();
        for (&(dx, dy), g) in lags.iter().zip(&got) {
            let (s, n) = naive_bilinear(&v, rows, cols, dx, dy);
            assert_eq!(g.count, n, "count at ({dx}, {dy})");
            assert!(close(g.sum, s), "sum at ({dx}, {dy}): {} vs {s}", g.sum);
        }
        let int_lags: Vec<(i64, i64)> = LATTICE_LAGS[..6].to_vec();
        let real: Vec<(f64, f64)> = int_lags
            .iter()
            .map(|&(x, y)| (x as f64, y as f64))
            .collect();
        assert_eq!(
            interpolated_increments(grid, &real, Moment::Abs).unwrap(),
            lattice_increments(grid, &int_lags, Moment::Abs).unwrap()
        );
    }

    #[test]
    fn linear_surface_is_interpolated_exactly() {
        // f = 2 c + 3 r: every increment at lag (dx, dy) is |2 dx + 3 dy|.
        let (rows, cols) = (20, 25);
        let v = plane(rows, cols);
        let grid = Grid::new(&v, rows, cols).unwrap();
        let got = interpolated_increments(grid, &[(1.5, 0.25), (-2.2, 3.1)], Moment::Abs).unwrap();
        assert!(close(got[0].mean().unwrap(), 3.75));
        assert!(close(got[1].mean().unwrap(), (-4.4f64 + 9.3).abs()));
        assert_eq!(got[0].count, (rows as u64 - 1) * (cols as u64 - 2));
    }

    /// The scalar definition of the lane sums, element i into lane i % LANES.
    fn scalar_lanes(a: &[f64], b: &[f64]) -> ([f64; LANES], [f64; LANES]) {
        let (mut sum, mut count) = ([0.0; LANES], [0.0; LANES]);
        for (i, (&a, &b)) in a.iter().zip(b).enumerate() {
            if a.is_finite() && b.is_finite() {
                sum[i % LANES] += (b - a).abs();
                count[i % LANES] += 1.0;
            }
        }
        (sum, count)
    }

    #[test]
    fn simd_paths_give_the_scalar_bits() {
        let v = surface(3, 203, true);
        let (a, b) = (&v[0..200], &v[203..403]);
        let a32: Vec<f32> = a.iter().map(|&x| x as f32).collect();
        let b32: Vec<f32> = b.iter().map(|&x| x as f32).collect();
        let w = |x: &[f32]| x.iter().map(|&y| y as f64).collect::<Vec<_>>();
        let expect64 = scalar_lanes(a, b);
        let expect32 = scalar_lanes(&w(&a32), &w(&b32));
        let run64 = |f: &dyn Fn(&mut [f64; LANES], &mut [f64; LANES]) -> usize| {
            let (mut s, mut c) = ([0.0; LANES], [0.0; LANES]);
            assert_eq!(f(&mut s, &mut c), 200);
            (s, c)
        };
        assert_eq!(
            run64(&|s, c| f64::simd_lanes::<false, false>(a, b, s, c)),
            expect64
        );
        assert_eq!(
            run64(&|s, c| f32::simd_lanes::<false, false>(&a32, &b32, s, c)),
            expect32
        );
        #[cfg(target_arch = "x86_64")]
        {
            assert_eq!(
                run64(&|s, c| x86::single_f64_sse2::<false, false>(a, b, s, c)),
                expect64
            );
            assert_eq!(
                run64(&|s, c| x86::single_f32_sse2::<false, false>(&a32, &b32, s, c)),
                expect32
            );
            if std::arch::is_x86_feature_detected!("avx") {
                let avx64 =
                    run64(&|s, c| unsafe { x86::single_f64_avx::<false, false>(a, b, s, c) });
                let avx32 =
                    run64(&|s, c| unsafe { x86::single_f32_avx::<false, false>(&a32, &b32, s, c) });
                assert_eq!((avx64, avx32), (expect64, expect32));
            }
        }
        let (s, c) = row_sum_single::<f64, false, false>(&a[..197], &b[..197]);
        let (es, ec) = scalar_lanes(&a[..197], &b[..197]);
        assert_eq!((s, c), (es.iter().sum(), ec.iter().sum()));
        // The dense paths add the same terms on rows without missing points.
        let clean = surface(5, 203, false);
        let rows: Vec<&[f64]> = clean.chunks(203).collect();
        let w = [0.12, 0.28, 0.18, 0.42];
        let taps = [rows[1], rows[2], rows[3], rows[4]];
        assert_eq!(
            row_sum_bilinear::<f64, true, false>(rows[0], taps, w),
            row_sum_bilinear::<f64, false, false>(rows[0], taps, w)
        );
        let clean = surface(2, 203, false);
        let (ca, cb) = (&clean[..203], &clean[203..]);
        assert_eq!(
            row_sum_single::<f64, true, false>(ca, cb),
            row_sum_single::<f64, false, false>(ca, cb)
        );
    }

    #[test]
    fn same_bits_for_any_thread_count() {
        let (rows, cols) = (101, 87);
        let v = surface(rows, cols, true);
        let grid = Grid::new(&v, rows, cols).unwrap();
        let one = with_threads(Some(1), || {
            lattice_increments(grid, &LATTICE_LAGS, Moment::Abs)
        })
        .unwrap();
        let three = with_threads(Some(3), || {
            lattice_increments(grid, &LATTICE_LAGS, Moment::Abs)
        })
        .unwrap();
        assert_eq!(one.unwrap(), three.unwrap());
        let real = [(2.5, 1.25), (-7.75, 3.0)];
        let one = with_threads(Some(1), || {
            interpolated_increments(grid, &real, Moment::Abs)
        })
        .unwrap();
        let three = with_threads(Some(3), || {
            interpolated_increments(grid, &real, Moment::Abs)
        })
        .unwrap();
        assert_eq!(one.unwrap(), three.unwrap());
    }

    #[test]
    fn blocks_add_up_to_the_whole_and_match_naive() {
        let (rows, cols) = (37, 41);
        let v = surface(rows, cols, true);
        let grid = Grid::new(&v, rows, cols).unwrap();
        let lags = [(1, 0), (3, 1), (-2, 5), (4, -3)];
        let whole = lattice_increments(grid, &lags, Moment::Abs).unwrap();
        let b = blocked_lattice_increments(grid, &lags, 10, Moment::Abs).unwrap();
        assert_eq!((b.blocks_down, b.blocks_across), (4, 5));
        for (k, &(dx, dy)) in lags.iter().enumerate() {
            let (mut s, mut n) = (0.0, 0);
            for i in 0..b.blocks_down * b.blocks_across {
                s += b.sums[i * lags.len() + k].sum;
                n += b.sums[i * lags.len() + k].count;
            }
            assert_eq!(n, whole[k].count);
            assert!(close(s, whole[k].sum));
            // One block by the naive loop over its base points.
            let (br, bc) = (1usize, 2usize);
            let (mut bs, mut bn) = (0.0, 0u64);
            for r in br * 10..(br + 1) * 10 {
                for c in bc * 10..(bc + 1) * 10 {
                    let (r2, c2) = (r as i64 + dy, c as i64 + dx);
                    if r2 < 0 || c2 < 0 || r2 >= rows as i64 || c2 >= cols as i64 {
                        continue;
                    }
                    let (a, z) = (v[r * cols + c], v[r2 as usize * cols + c2 as usize]);
                    if a.is_finite() && z.is_finite() {
                        bs += (z - a).abs();
                        bn += 1;
                    }
                }
            }
            let got = b.sums[(br * b.blocks_across + bc) * lags.len() + k];
            assert_eq!(got.count, bn);
            assert!(close(got.sum, bs));
        }
        assert!(blocked_lattice_increments(grid, &lags, 0, Moment::Abs).is_err());
    }

    #[test]
    fn all_missing_gives_zero_counts() {
        let v = vec![f64::NAN; 12];
        let grid = Grid::new(&v, 3, 4).unwrap();
        let got = lattice_increments(grid, &[(1, 0), (0, 2)], Moment::Abs).unwrap();
        assert!(got
            .iter()
            .all(|g| g.count == 0 && g.sum == 0.0 && g.mean().is_none()));
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let v = vec![0.0f64; 12];
        assert!(matches!(Grid::new(&v, 5, 3), Err(CoreError::Shape(_))));
        assert!(Grid::new(&v, 0, 12).is_err());
        assert!(Grid::new(&v, usize::MAX, 2).is_err());
        let grid = Grid::new(&v, 3, 4).unwrap();
        assert!(lattice_increments(grid, &[(0, 0)], Moment::Abs).is_err());
        assert!(lattice_increments(grid, &[(4, 0)], Moment::Abs).is_err());
        assert!(lattice_increments(grid, &[(0, -3)], Moment::Abs).is_err());
        assert!(lattice_increments(grid, &[(i64::MIN, 0)], Moment::Abs).is_err());
        assert!(lattice_increments(grid, &[(3, 2)], Moment::Abs).is_ok());
        assert!(interpolated_increments(grid, &[(f64::NAN, 0.0)], Moment::Abs).is_err());
        assert!(interpolated_increments(grid, &[(0.0, 0.0)], Moment::Abs).is_err());
        assert!(interpolated_increments(grid, &[(2.5, 0.0)], Moment::Abs).is_ok());
        assert!(interpolated_increments(grid, &[(3.5, 0.0)], Moment::Abs).is_err());
        assert!(interpolated_increments(grid, &[(1e300, 0.0)], Moment::Abs).is_err());
        let err = lattice_increments(grid, &[(9, 1)], Moment::Abs)
            .unwrap_err()
            .to_string();
        assert!(err.contains("lag") && err.contains("(9, 1)"), "{err}");
    }

    /// The lags of LATTICE_LAGS that fit a rows x cols grid.
    fn fitting_lags(rows: usize, cols: usize) -> Vec<(i64, i64)> {
        LATTICE_LAGS
            .iter()
            .copied()
            .filter(|&(dx, dy)| dx.unsigned_abs() < cols as u64 && dy.unsigned_abs() < rows as u64)
            .collect()
    }

    #[test]
    fn squares_match_naive_on_the_lattice_with_holes() {
        for (rows, cols, holes) in [(37, 41, true), (31, 9, true), (40, 70, false)] {
            let v = surface(rows, cols, holes);
            let grid = Grid::new(&v, rows, cols).unwrap();
            let lags = fitting_lags(rows, cols);
            let got = lattice_increments(grid, &lags, Moment::Square).unwrap();
            let abs = lattice_increments(grid, &lags, Moment::Abs).unwrap();
            for ((&lag, g), a) in lags.iter().zip(&got).zip(&abs) {
                let (s, n) = naive_lattice_q(&v, (rows, cols), lag, Moment::Square);
                assert_eq!((g.count, a.count), (n, n), "count at {lag:?}");
                assert!(close(g.sum, s), "sum at {lag:?}: {} vs {s}", g.sum);
            }
        }
    }

    #[test]
    fn squares_match_naive_when_interpolated() {
        let (rows, cols) = (35, 44);
        let lags = [
            (0.5, 0.0),
            (2.25, 1.75),
            (-3.6, 0.4),
            (1.0, -2.5),
            (-0.3, -6.9),
        ];
        for holes in [true, false] {
            let v = surface(rows, cols, holes);
            let grid = Grid::new(&v, rows, cols).unwrap();
            let got = interpolated_increments(grid, &lags, Moment::Square).unwrap();
            for (&lag, g) in lags.iter().zip(&got) {
                let (s, n) = naive_bilinear_q(&v, (rows, cols), lag, Moment::Square);
                assert_eq!(g.count, n, "count at {lag:?}");
                assert!(close(g.sum, s), "sum at {lag:?}: {} vs {s}", g.sum);
            }
            // Integer lags read one tap: the lattice's squares, bit for bit.
            let ints = fitting_lags(rows, cols);
            let real: Vec<(f64, f64)> = ints.iter().map(|&(x, y)| (x as f64, y as f64)).collect();
            assert_eq!(
                interpolated_increments(grid, &real, Moment::Square).unwrap(),
                lattice_increments(grid, &ints, Moment::Square).unwrap()
            );
        }
    }

    #[test]
    fn squares_of_a_plane_are_exact() {
        // f = 2 c + 3 r: every increment at lag (dx, dy) is 2 dx + 3 dy, its square exactly so.
        let (rows, cols) = (20, 25);
        let v = plane(rows, cols);
        let grid = Grid::new(&v, rows, cols).unwrap();
        let got = lattice_increments(grid, &[(2, -1), (-3, 4)], Moment::Square).unwrap();
        assert_eq!(got[0].mean(), Some(1.0));
        assert_eq!(got[1].mean(), Some(36.0));
        let got = interpolated_increments(grid, &[(1.5, 0.25)], Moment::Square).unwrap();
        assert!(close(got[0].mean().unwrap(), 3.75 * 3.75));
    }

    #[test]
    fn square_simd_paths_give_the_scalar_bits() {
        let v = surface(3, 203, true);
        let (a, b) = (&v[0..200], &v[203..403]);
        let a32: Vec<f32> = a.iter().map(|&x| x as f32).collect();
        let b32: Vec<f32> = b.iter().map(|&x| x as f32).collect();
        let w = |x: &[f32]| x.iter().map(|&y| y as f64).collect::<Vec<_>>();
        // The scalar definition, element i into lane i % LANES, squares.
        let lanes = |a: &[f64], b: &[f64]| {
            let (mut sum, mut count) = ([0.0; LANES], [0.0; LANES]);
            for (i, (&a, &b)) in a.iter().zip(b).enumerate() {
                if a.is_finite() && b.is_finite() {
                    sum[i % LANES] += (b - a) * (b - a);
                    count[i % LANES] += 1.0;
                }
            }
            (sum, count)
        };
        let (expect64, expect32) = (lanes(a, b), lanes(&w(&a32), &w(&b32)));
        let run = |f: &dyn Fn(&mut [f64; LANES], &mut [f64; LANES]) -> usize| {
            let (mut s, mut c) = ([0.0; LANES], [0.0; LANES]);
            assert_eq!(f(&mut s, &mut c), 200);
            (s, c)
        };
        assert_eq!(
            run(&|s, c| f64::simd_lanes::<false, true>(a, b, s, c)),
            expect64
        );
        assert_eq!(
            run(&|s, c| f32::simd_lanes::<false, true>(&a32, &b32, s, c)),
            expect32
        );
        #[cfg(target_arch = "x86_64")]
        {
            let sse64 = run(&|s, c| x86::single_f64_sse2::<false, true>(a, b, s, c));
            let sse32 = run(&|s, c| x86::single_f32_sse2::<false, true>(&a32, &b32, s, c));
            assert_eq!((sse64, sse32), (expect64, expect32));
            if std::arch::is_x86_feature_detected!("avx") {
                let avx64 = run(&|s, c| unsafe { x86::single_f64_avx::<false, true>(a, b, s, c) });
                let avx32 =
                    run(&|s, c| unsafe { x86::single_f32_avx::<false, true>(&a32, &b32, s, c) });
                assert_eq!((avx64, avx32), (expect64, expect32));
            }
        }
        // The dense paths add the same terms on rows without missing points.
        let clean = surface(5, 203, false);
        let rows: Vec<&[f64]> = clean.chunks(203).collect();
        let taps = [rows[1], rows[2], rows[3], rows[4]];
        let wts = [0.12, 0.28, 0.18, 0.42];
        assert_eq!(
            row_sum_bilinear::<f64, true, true>(rows[0], taps, wts),
            row_sum_bilinear::<f64, false, true>(rows[0], taps, wts)
        );
        assert_eq!(
            row_sum_single::<f64, true, true>(rows[0], rows[1]),
            row_sum_single::<f64, false, true>(rows[0], rows[1])
        );
    }

    #[test]
    fn square_blocks_add_up_and_threads_and_f32_do_not_matter() {
        let (rows, cols) = (37, 41);
        let v = surface(rows, cols, true);
        let grid = Grid::new(&v, rows, cols).unwrap();
        let lags = [(1, 0), (3, 1), (-2, 5), (4, -3)];
        let whole = lattice_increments(grid, &lags, Moment::Square).unwrap();
        let real: Vec<(f64, f64)> = vec![(2.5, 1.25), (-7.75, 3.0)];
        let whole_real = interpolated_increments(grid, &real, Moment::Square).unwrap();
        let b = blocked_lattice_increments(grid, &lags, 10, Moment::Square).unwrap();
        let bi = blocked_interpolated_increments(grid, &real, 10, Moment::Square).unwrap();
        let total = |b: &Blocked, k: usize, n: usize| {
            (0..b.blocks_down * b.blocks_across).fold((0.0, 0), |(s, c), i| {
                (s + b.sums[i * n + k].sum, c + b.sums[i * n + k].count)
            })
        };
        for (k, w) in whole.iter().enumerate() {
            let (s, n) = total(&b, k, lags.len());
            assert!(n == w.count && close(s, w.sum), "lag {k}");
        }
        for (k, w) in whole_real.iter().enumerate() {
            let (s, n) = total(&bi, k, real.len());
            assert!(n == w.count && close(s, w.sum), "real lag {k}");
        }
        // Any thread count, the same bits.
        let one = with_threads(Some(1), || {
            lattice_increments(grid, &LATTICE_LAGS[..6], Moment::Square)
        });
        let three = with_threads(Some(3), || {
            lattice_increments(grid, &LATTICE_LAGS[..6], Moment::Square)
        });
        assert_eq!(one.unwrap().unwrap(), three.unwrap().unwrap());
        let one = with_threads(Some(1), || {
            interpolated_increments(grid, &real, Moment::Square)
        });
        let three = with_threads(Some(3), || {
            interpolated_increments(grid, &real, Moment::Square)
        });
        assert_eq!(one.unwrap().unwrap(), three.unwrap().unwrap());
        // f32 heights are widened exactly: the same sums as their f64 values.
        let v32: Vec<f32> = v.iter().map(|&x| x as f32).collect();
        let v32_as64: Vec<f64> = v32.iter().map(|&x| x as f64).collect();
        let g32 = Grid::new(&v32, rows, cols).unwrap();
        let g64 = Grid::new(&v32_as64, rows, cols).unwrap();
        assert_eq!(
            lattice_increments(g32, &lags, Moment::Square).unwrap(),
            lattice_increments(g64, &lags, Moment::Square).unwrap()
        );
        assert_eq!(
            interpolated_increments(g32, &real, Moment::Square).unwrap(),
            interpolated_increments(g64, &real, Moment::Square).unwrap()
        );
    }

    #[test]
    fn moment_orders_are_one_and_two() {
        assert_eq!(Moment::from_order(1).unwrap(), Moment::Abs);
        assert_eq!(Moment::from_order(2).unwrap(), Moment::Square);
        let err = Moment::from_order(3).unwrap_err().to_string();
        assert!(err.contains("moment") && err.contains('3'), "{err}");
    }
}
