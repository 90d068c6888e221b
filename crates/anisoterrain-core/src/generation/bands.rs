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

/// Most rows of the tiles [`compose_into`] sums the bands over (fewer when the window has
/// too few rows to give every thread a strip of tiles; never fewer than [`MIN_TILE_ROWS`]).
/// A band's interpolation over a tile costs |p| w + |q| h convolutions for w h pixels, so
/// larger tiles convolve less per pixel (measured: 512 x 512 is faster than 256 x 256 for
/// 500 bands at 1024^2). The tiles change the speed, never the bits.
pub const TILE_ROWS: usize = 512;
/// Fewest rows of a tile (see [`TILE_ROWS`]).
pub const MIN_TILE_ROWS: usize = 64;
/// Columns of the tiles [`compose_into`] sums the bands over.
pub const TILE_COLS: usize = 512;

/// Rows of the tiles for a window of `rows` rows on `threads` threads: at most
/// [`TILE_ROWS`], few enough that each thread gets a strip, at least [`MIN_TILE_ROWS`].
fn tile_rows(rows: usize, threads: usize) -> usize {
    rows.div_ceil(threads.max(1))
        .clamp(MIN_TILE_ROWS, TILE_ROWS)
}

const TAPS: usize = 2 * HALF_WIDTH as usize;
/// Outputs of the interpolating convolution computed side by side (each still sums its taps
/// in order, so the lanes change the speed, not the bits).
const LANES: usize = 8;

/// An error unless `coarse` holds every node band `direction` reads for t in `lo ..= hi`.
fn check_coverage(direction: Direction, coarse: Axis, lo: i64, hi: i64) -> Result<()> {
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
    Ok(())
}

/// `dst[i * stride] = sum_k nodes[i + k] * taps[k]` for `i < count`, the taps summed in order.
#[inline(always)]
fn convolve(nodes: &[f64], taps: &[f64; TAPS], count: usize, dst: &mut [f64], stride: usize) {
    let mut i = 0;
    while i + LANES <= count {
        let mut s = [0.0f64; LANES];
        for (k, &t) in taps.iter().enumerate() {
            // a fixed-size window, so that the lanes compile to vector multiplies and adds
            let w: &[f64; LANES] = nodes[i + k..i + k + LANES].try_into().expect("LANES");
            for (sl, &wl) in s.iter_mut().zip(w) {
                *sl += wl * t;
            }
        }
        for (l, &sl) in s.iter().enumerate() {
            dst[(i + l) * stride] = sl;
        }
        i += LANES;
    }
    while i < count {
        let mut sum = 0.0;
        for (k, &t) in taps.iter().enumerate() {
            sum += nodes[i + k] * t;
        }
        dst[i * stride] = sum;
        i += 1;
    }
}

/// The interpolation taps of every phase r / m, r = 1 .. m - 1 (index r - 1).
fn phase_taps(m: i64) -> Vec<[f64; TAPS]> {
    (1..m)
        .map(|r| sinc_taps(r as f64 / m as f64).try_into().expect("2W taps"))
        .collect()
}

/// The band's values at t in `lo ..= hi` into `dst`, residue class by residue class of t mod
/// m: t = m J + r is a fixed 2W-tap convolution of the nodes (the same products in the same
/// order as the direct sum over the taps). `place(i0)` gives the (offset, stride) in `dst` of
/// the class whose first t is lo + i0.
#[inline(always)]
fn upsample_with(
    direction: Direction,
    coarse: Axis,
    taps: &[[f64; TAPS]],
    lo: i64,
    hi: i64,
    dst: &mut [f64],
    place: impl Fn(usize) -> (usize, usize),
) {
    let m = direction.step();
    for r in 0..m {
        let first_t = lo + (r - lo).rem_euclid(m);
        if first_t > hi {
            continue;
        }
        let first_node = first_t.div_euclid(m);
        let count = ((hi - first_t) / m + 1) as usize;
        let (offset, stride) = place((first_t - lo) as usize);
        let out = &mut dst[offset..];
        if r == 0 {
            let at = (first_node - coarse.start) as usize;
            for (i, v) in coarse.values[at..at + count].iter().enumerate() {
                out[i * stride] = *v;
            }
            continue;
        }
        let at = (first_node - coarse.start) as usize - (HALF_WIDTH - 1) as usize;
        let nodes = &coarse.values[at..at + count + TAPS - 1];
        convolve(nodes, &taps[(r - 1) as usize], count, out, stride);
    }
}

/// The band's process at every integer t in `lo ..= hi`, from its coarse nodes.
pub fn upsample(direction: Direction, coarse: Axis, lo: i64, hi: i64) -> Result<Vec<f64>> {
    check_coverage(direction, coarse, lo, hi)?;
    let len = (hi - lo + 1) as usize;
    if direction.step() == 1 {
        let offset = (lo - coarse.start) as usize;
        return Ok(coarse.values[offset..offset + len].to_vec());
    }
    let taps = phase_taps(direction.step());
    let mut out = vec![0.0f64; len];
    let m = direction.step() as usize;
    upsample_with(direction, coarse, &taps, lo, hi, &mut out, |i0| (i0, m));
    Ok(out)
}

/// A band ready for the tiles: its direction, coarse nodes and phase taps.
struct Prepared<'a> {
    direction: Direction,
    coarse: Axis<'a>,
    taps: Vec<[f64; TAPS]>,
}

/// Bands whose values over a tile are added to the tile's sums in one pass over its rows:
/// each row of sums stays in the L1 cache while these bands are added to it in their order,
/// instead of the whole tile of sums (up to 2 MiB of f64) going through the caches once per
/// band.
/// Each pixel still adds the bands one by one in the given order, so this changes the
/// speed, not the bits.
const BANDS_PER_PASS: usize = 8;

/// Buffers of one worker: the tile's sums, the values of the pass's bands over the tile, and
/// a band's values at every t before they are dealt into phases.
#[derive(Default)]
struct Scratch {
    acc: Vec<f64>,
    fine: Vec<f64>,
    dealt: Vec<Vec<f64>>,
}

/// Where a band's values over a tile are: |p| phases of `plen` values (phase f holds
/// t = lo + f + |p| j) in `Scratch::dealt[slot]`.
#[derive(Clone, Copy)]
struct Dealt {
    p: i64,
    q: i64,
    lo: i64,
    step: usize,
    plen: usize,
}

impl Scratch {
    /// Every band added to the tile's sums, in order. On x86-64 with AVX the same code is
    /// compiled for 4-lane vectors: separate multiplies and adds (Rust never fuses them), so
    /// the bits are those of the scalar code.
    fn add_bands(&mut self, bands: &[Prepared], y0: i64, x0: i64, rows: usize, w: usize) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the CPU has AVX, checked just above.
                unsafe { self.add_bands_avx(bands, y0, x0, rows, w) };
                return;
            }
        }
        self.add_bands_any(bands, y0, x0, rows, w);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn add_bands_avx(
        &mut self,
        bands: &[Prepared],
        y0: i64,
        x0: i64,
        rows: usize,
        w: usize,
    ) {
        self.add_bands_any(bands, y0, x0, rows, w);
    }

    /// [`BANDS_PER_PASS`] bands at a time: each band's values over the tile, then one pass
    /// over the rows adding them.
    #[inline(always)]
    fn add_bands_any(&mut self, bands: &[Prepared], y0: i64, x0: i64, rows: usize, w: usize) {
        if self.dealt.len() < BANDS_PER_PASS {
            self.dealt.resize_with(BANDS_PER_PASS, Vec::new);
        }
        for pass in bands.chunks(BANDS_PER_PASS) {
            let mut layout = [None; BANDS_PER_PASS];
            for (slot, band) in pass.iter().enumerate() {
                layout[slot] = Some(self.deal(band, slot, y0, x0, rows, w));
            }
            for r in 0..rows {
                let acc = &mut self.acc[r * w..(r + 1) * w];
                for (d, values) in layout.iter().flatten().zip(&self.dealt) {
                    add_run(acc, d, values, x0, y0 + r as i64);
                }
            }
        }
    }

    /// The band's values over the tile at (y0, x0) of `rows` x `w`, dealt into |p| phases in
    /// `self.dealt[slot]` so that each row reads one contiguous run.
    #[inline(always)]
    fn deal(
        &mut self,
        band: &Prepared,
        slot: usize,
        y0: i64,
        x0: i64,
        rows: usize,
        w: usize,
    ) -> Dealt {
        let (p, q) = (band.direction.p, band.direction.q);
        let tile = Region::new(y0, x0, rows, w).expect("a tile of the window");
        let (lo, hi) = band.direction.t_range(tile);
        let len = (hi - lo + 1) as usize;
        let m = band.direction.step();
        let step = p.unsigned_abs().max(1) as usize;
        let plen = len.div_ceil(step);
        let dealt = &mut self.dealt[slot];
        dealt.resize(step * plen, 0.0);
        if m == 1 {
            // every t is a node; |p| <= 1, so one phase
            let offset = (lo - band.coarse.start) as usize;
            dealt[..len].copy_from_slice(&band.coarse.values[offset..offset + len]);
        } else if m == p.abs() {
            // Residue classes of t mod m are the phases: write them in place.
            upsample_with(
                band.direction,
                band.coarse,
                &band.taps,
                lo,
                hi,
                dealt,
                |i0| (i0 * plen, 1),
            );
        } else {
            self.fine.resize(len, 0.0);
            upsample_with(
                band.direction,
                band.coarse,
                &band.taps,
                lo,
                hi,
                &mut self.fine,
                |i0| (i0, m as usize),
            );
            for f in 0..step {
                let phase = &mut dealt[f * plen..(f + 1) * plen];
                for (d, v) in phase.iter_mut().zip(self.fine.iter().skip(f).step_by(step)) {
                    *d = *v;
                }
            }
        }
        Dealt {
            p,
            q,
            lo,
            step,
            plen,
        }
    }
}

/// acc[c] += X(p (x0 + c) + q y) over one row of a tile, X's values dealt as `d` describes.
#[inline(always)]
fn add_run(acc: &mut [f64], d: &Dealt, values: &[f64], x0: i64, y: i64) {
    let w = acc.len();
    let first = d.p * x0 + d.q * y - d.lo;
    let phase = first.rem_euclid(d.step as i64) as usize;
    let j0 = first.div_euclid(d.step as i64) as usize;
    let run = &values[phase * d.plen..];
    if d.p == 0 {
        let v = run[j0];
        acc.iter_mut().for_each(|a| *a += v);
    } else if d.p > 0 {
        for (a, v) in acc.iter_mut().zip(&run[j0..j0 + w]) {
            *a += v;
        }
    } else {
        for (a, v) in acc.iter_mut().zip(run[j0 + 1 - w..=j0].iter().rev()) {
            *a += v;
        }
    }
}

/// Heights of `window`: the sum over `bands` of each band's process at t = p col + q row,
/// the processes given by their coarse nodes.
pub fn compose<T: Height>(window: Region, bands: &[(Direction, Axis)]) -> Result<Vec<T>> {
    let mut out = vec![T::default(); window.len()];
    compose_into(window, bands, &mut out, false)?;
    Ok(out)
}

/// [`compose`] into `out` (row-major, the window's shape); with `add`, the bands are added
/// to the heights already in `out`: each pixel is `out` widened to f64, plus the bands in
/// their given order, rounded once to `T`. Bands can so be streamed in groups: the result
/// then depends on the grouping (through one rounding per group in `f32`), never on the
/// window or the thread count.
///
/// The window is cut into tiles of up to [`TILE_ROWS`] x [`TILE_COLS`]; each tile takes each band's
/// values over its own projection range (|p| w + |q| rows + 1 values, interpolated there), so
/// no band is ever held over the whole window.
pub fn compose_into<T: Height>(
    window: Region,
    bands: &[(Direction, Axis)],
    out: &mut [T],
    add: bool,
) -> Result<()> {
    if out.len() != window.len() {
        return Err(CoreError::Shape(format!(
            "the output has {} values, the window {} x {} needs {}",
            out.len(),
            window.rows(),
            window.cols(),
            window.len()
        )));
    }
    let (lo_hi, prepared): (Vec<_>, Vec<Prepared>) = bands
        .iter()
        .map(|&(direction, coarse)| {
            let taps = if direction.step() == 1 {
                Vec::new()
            } else {
                phase_taps(direction.step())
            };
            (
                direction.t_range(window),
                Prepared {
                    direction,
                    coarse,
                    taps,
                },
            )
        })
        .unzip();
    for (&(lo, hi), band) in lo_hi.iter().zip(&prepared) {
        check_coverage(band.direction, band.coarse, lo, hi)?;
    }
    let cols = window.cols();
    let strip_rows = tile_rows(window.rows(), rayon::current_num_threads());
    out.par_chunks_mut(cols * strip_rows)
        .enumerate()
        .for_each_init(Scratch::default, |scratch, (b, strip)| {
            let rows = strip.len() / cols;
            let y0 = window.row0() + (b * strip_rows) as i64;
            for c0 in (0..cols).step_by(TILE_COLS) {
                let w = TILE_COLS.min(cols - c0);
                scratch.acc.clear();
                scratch.acc.resize(rows * w, 0.0);
                if add {
                    for r in 0..rows {
                        let src = &strip[r * cols + c0..r * cols + c0 + w];
                        for (a, v) in scratch.acc[r * w..(r + 1) * w].iter_mut().zip(src) {
                            *a = v.to_f64();
                        }
                    }
                }
                let x0 = window.col0() + c0 as i64;
                scratch.add_bands(&prepared, y0, x0, rows, w);
                for r in 0..rows {
                    let dst = &mut strip[r * cols + c0..r * cols + c0 + w];
                    for (v, a) in dst.iter_mut().zip(&scratch.acc[r * w..(r + 1) * w]) {
                        *v = T::from_f64(*a);
                    }
                }
            }
        });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The band processes as the composer takes them.
    fn as_axes(bands: &[(Direction, Vec<f64>, i64)]) -> Vec<(Direction, Axis<'_>)> {
        bands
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
            .collect()
    }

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
        let axes = as_axes(&bands);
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
    fn tiles_and_groups_match_direct_evaluation() {
        // A window of several tiles (not multiples of the tile sides), steep and shallow bands
        // with large components; the bands added in two groups in f64 are the one-group sum.
        // One row and one column past whole tiles: corner tiles of 1 x 1.
        let whole = Region::new(-7, 11, TILE_ROWS + 1, 2 * TILE_COLS + 1).unwrap();
        let dirs = [(29, 1), (-3, 17), (1, 0), (0, 1), (-1, 1), (5, -7), (2, 1)];
        let bands: Vec<(Direction, Vec<f64>, i64)> = dirs
            .iter()
            .enumerate()
            .map(|(k, &(p, q))| {
                let d = Direction::new(p, q).unwrap();
                let span = coarse_span(d, whole);
                let values = (0..span.count)
                    .map(|i| (((i * 7919 + k * 104729) % 1013) as f64) / 97.0 - 5.0)
                    .collect();
                (d, values, span.start)
            })
            .collect();
        let axes = as_axes(&bands);
        let out: Vec<f64> = compose(whole, &axes).unwrap();
        let expect = brute(whole, &bands);
        for (a, b) in out.iter().zip(&expect) {
            assert!((a - b).abs() < 1e-10, "{a} vs {b}");
        }
        let mut grouped = vec![0.0f64; whole.len()];
        compose_into(whole, &axes[..3], &mut grouped, false).unwrap();
        compose_into(whole, &axes[3..], &mut grouped, true).unwrap();
        assert_eq!(grouped, out);
        // A crop straddling tile corners is the same bits.
        let part = Region::new(-7 + 100, 11 + 200, 60, 100).unwrap();
        let crop: Vec<f64> = compose(part, &axes).unwrap();
        for r in 0..60 {
            for c in 0..100 {
                assert_eq!(crop[r * 100 + c], out[(r + 100) * whole.cols() + c + 200]);
            }
        }
    }

    #[test]
    fn tiles_give_every_thread_a_strip_within_bounds() {
        assert_eq!(tile_rows(1024, 2), 512);
        assert_eq!(tile_rows(1024, 4), 256);
        assert_eq!(tile_rows(5000, 1), TILE_ROWS);
        assert_eq!(tile_rows(100, 8), MIN_TILE_ROWS);
        assert_eq!(tile_rows(300, 0), 300);
    }

    #[test]
    fn passes_of_bands_are_the_bands_added_one_by_one() {
        // More bands than one pass holds (two passes and a partial one), of every kind: on
        // the nodes (m = 1), phases in place (m = |p|), dealt (m = |q| > |p|) and p = 0.
        let whole = Region::new(5, -9, TILE_ROWS + 3, TILE_COLS + 5).unwrap();
        let dirs = [
            (1, 0),
            (0, 1),
            (1, 1),
            (-1, 1),
            (3, 1),
            (-4, 3),
            (2, 5),
            (-1, 7),
            (0, 1),
            (11, -2),
            (5, 9),
            (-13, -6),
            (1, -3),
            (7, 4),
            (-2, 1),
            (6, -17),
            (1, 2),
            (9, 1),
            (-3, -3),
        ];
        assert!(dirs.len() > 2 * BANDS_PER_PASS);
        let bands: Vec<(Direction, Vec<f64>, i64)> = dirs
            .iter()
            .enumerate()
            .map(|(k, &(p, q))| {
                let d = Direction::new(p, q).unwrap();
                let span = coarse_span(d, whole);
                let values = (0..span.count)
                    .map(|i| ((i as f64 * 0.37 + k as f64).sin() * 1e3).fract() + 1e-7 * k as f64)
                    .collect();
                (d, values, span.start)
            })
            .collect();
        let axes = as_axes(&bands);
        let together: Vec<f64> = compose(whole, &axes).unwrap();
        let mut one_by_one = vec![0.0f64; whole.len()];
        for band in &axes {
            compose_into(whole, std::slice::from_ref(band), &mut one_by_one, true).unwrap();
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&together), bits(&one_by_one));
        let expect = brute(whole, &bands);
        for (a, b) in together.iter().zip(&expect) {
            assert!((a - b).abs() < 1e-10, "{a} vs {b}");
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
