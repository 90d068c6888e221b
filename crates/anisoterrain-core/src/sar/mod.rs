//! SAR simulation kernels: per-node radar geometry, layover and shadow scans, the facet
//! accumulation into (azimuth, slant range) cells, the bilinear sampling of the cells at the
//! nodes, and speckle factors, over flat earth; and, seen from an orbit on the ellipsoid,
//! [`orbit`] (state vectors and their Hermite interpolation, zero Doppler), [`ellipsoid`]
//! (per-node zero-Doppler time, slant range, incidence, gamma area), [`circle`] (the
//! range-Doppler circle: flat-earth points, phase to height), [`lines`] (layover and
//! shadow along lines of constant zero-Doppler time) and [`cells`] (between nodes and a
//! radar grid).
//!
//! The formulas are those documented in the Python package (`anisoterrain.sar.geometry` and
//! `anisoterrain.sar.image`); these functions only compute them without temporaries. Every
//! result is the same for any number of threads: each output element is computed by one task
//! from inputs in a fixed order (the accumulation gives every azimuth row of cells to one task,
//! which adds its facets in facet order).

use rayon::prelude::*;

pub mod cells;
pub mod circle;
pub mod ellipsoid;
pub mod fused;
pub mod lines;
pub mod orbit;

use crate::error::{CoreError, Result};
use crate::region::Region;
use crate::rng::{key_for_seed, BlockCache, Normal};

/// Mask bit of a node in layover.
pub const LAYOVER: u8 = 1;
/// Mask bit of a node in radar shadow.
pub const SHADOW: u8 = 2;

/// A side-looking sensor over flat earth, and where the grid sits under it.
#[derive(Debug, Clone, Copy)]
pub struct Viewing {
    /// Track height above the datum z = 0, meters.
    pub altitude: f64,
    /// Unit look direction (x, y) on the ground.
    pub look: (f64, f64),
    /// Unit flight direction (x, y).
    pub flight: (f64, f64),
    /// Scene centre (x, y), meters.
    pub centre: (f64, f64),
    /// Ground distance from the nadir track to the scene centre, meters.
    pub nadir_distance: f64,
}

impl Viewing {
    /// Azimuth s and ground range g of the point (x, y) (meters, grid frame).
    #[inline(always)]
    pub fn horizontal(&self, x: f64, y: f64) -> (f64, f64) {
        let (x, y) = (x - self.centre.0, y - self.centre.1);
        (
            x * self.flight.0 + y * self.flight.1,
            self.nadir_distance + (x * self.look.0 + y * self.look.1),
        )
    }
}

/// A grid of nodes: `rows` x `cols`, spacings (dy, dx) in meters, node (0, 0) at grid index
/// `offset` = (row, col) of the scene (fractional for the facets' corners).
#[derive(Debug, Clone, Copy)]
pub struct Grid {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Row spacing, meters.
    pub dy: f64,
    /// Column spacing, meters.
    pub dx: f64,
    /// Scene index (row, col) of node (0, 0).
    pub offset: (f64, f64),
}

impl Grid {
    fn check(&self, name: &'static str, len: usize) -> Result<()> {
        if self.rows * self.cols != len {
            return Err(CoreError::Shape(format!(
                "{name} has {len} values, the grid {} x {}",
                self.rows, self.cols
            )));
        }
        Ok(())
    }

    #[inline(always)]
    fn xy(&self, i: usize, j: usize) -> (f64, f64) {
        (
            (j as f64 + self.offset.1) * self.dx,
            (i as f64 + self.offset.0) * self.dy,
        )
    }
}

/// The radar geometry of one node at `xy` (grid frame, meters) with height `z` and slopes
/// `zx`, `zy` (see `anisoterrain.sar.geometry`); every field from `slant` on is NaN when the
/// height or a slope is not finite.
#[derive(Debug, Clone, Copy)]
pub struct Node {
    /// Azimuth s, meters from the scene centre.
    pub azimuth: f64,
    /// Ground range g from the nadir track, meters.
    pub ground: f64,
    /// Slant range sqrt(g^2 + (H - z)^2).
    pub slant: f64,
    /// tan(phi) = g / (H - z), phi the look angle.
    pub tan_phi: f64,
    /// Slope z_g along the look direction.
    pub zg: f64,
    /// Cosine of the local incidence angle.
    pub cos_local: f64,
    /// Foreshortening 1 - z_g / tan(phi).
    pub foreshortening: f64,
    /// sqrt(1 + |grad z|^2).
    pub norm: f64,
    /// z_g sin(phi) + cos(phi).
    pub projected: f64,
    /// Height and slopes finite.
    pub valid: bool,
}

// The angles are methods, not fields: most passes need only their cosines and tangents, and
// libm's acos and atan were a tenth of a simulated image's time.
impl Node {
    /// Look angle atan(g / (H - z)), radians (NaN where not valid).
    #[inline(always)]
    pub fn look_angle(&self) -> f64 {
        self.tan_phi.atan()
    }

    /// Signed local incidence angle, radians, with the sign of phi - atan(z_g): negative where
    /// the slope facing the sensor is steeper than the look angle (z_g > tan(phi), layover);
    /// NaN where not valid.
    #[inline(always)]
    pub fn local_incidence(&self) -> f64 {
        let unsigned = self.cos_local.clamp(-1.0, 1.0).acos();
        if self.zg > self.tan_phi {
            -unsigned
        } else {
            unsigned
        }
    }
}

/// [`Node`] of a node at `xy` with height `z` and slopes `zx`, `zy` seen by `view`; the slant
/// range by `hypot` when `EXACT`, else by the square root of the sum of squares (within an ulp).
#[inline(always)]
pub fn node_at<const EXACT: bool>(
    view: &Viewing,
    xy: (f64, f64),
    z: f64,
    zx: f64,
    zy: f64,
) -> Node {
    let (azimuth, ground) = view.horizontal(xy.0, xy.1);
    let valid = z.is_finite() && zx.is_finite() && zy.is_finite();
    if !valid {
        let nan = f64::NAN;
        return Node {
            azimuth,
            ground,
            slant: nan,
            tan_phi: nan,
            zg: nan,
            cos_local: nan,
            foreshortening: nan,
            norm: nan,
            projected: nan,
            valid,
        };
    }
    let (ux, uy) = view.look;
    let above = view.altitude - z;
    let tan_phi = ground / above;
    let slant = if EXACT {
        ground.hypot(above)
    } else {
        (ground * ground + above * above).sqrt()
    };
    let zg = if ux != 0.0 {
        zx * ux + zy * uy
    } else {
        zy * uy
    };
    let root = (1.0 + zx * zx + zy * zy).sqrt();
    let projected = (zg * ground + above) / slant;
    Node {
        azimuth,
        ground,
        slant,
        tan_phi,
        zg,
        cos_local: projected / root,
        foreshortening: 1.0 - zg / tan_phi,
        norm: root,
        projected,
        valid,
    }
}

/// The radar geometry of every node, row-major (see `anisoterrain.sar.geometry`); the fields
/// from `slant_range` on are NaN where the node is not valid.
#[derive(Debug, Clone, Default)]
pub struct NodeGeometry {
    /// Azimuth s, meters from the scene centre.
    pub azimuth: Vec<f64>,
    /// Ground range g from the nadir track, meters.
    pub ground_range: Vec<f64>,
    /// Slant range sqrt(g^2 + (H - z)^2).
    pub slant_range: Vec<f64>,
    /// Look angle atan(g / (H - z)), radians.
    pub look_angle: Vec<f64>,
    /// Cosine of the local incidence angle.
    pub cos_local: Vec<f64>,
    /// Signed local incidence angle, radians (negative where the facet lies over).
    pub local_incidence: Vec<f64>,
    /// Foreshortening 1 - z_g / tan(phi).
    pub foreshortening: Vec<f64>,
    /// sqrt(1 + |grad z|^2): true facet area over ground area.
    pub norm: Vec<f64>,
    /// z_g sin(phi) + cos(phi): projected facet area over ground area.
    pub projected: Vec<f64>,
    /// Height, x slope and y slope all finite.
    pub valid: Vec<bool>,
}

/// np.gradient's first-order differences: central inside, one-sided at the two ends.
#[inline(always)]
fn difference(at: impl Fn(usize) -> f64, k: usize, n: usize, spacing: f64) -> f64 {
    if k == 0 {
        (at(1) - at(0)) / spacing
    } else if k == n - 1 {
        (at(n - 1) - at(n - 2)) / spacing
    } else {
        (at(k + 1) - at(k - 1)) / (2.0 * spacing)
    }
}

/// The radar geometry of every node of `heights` (row-major on `grid`, at least 2 x 2).
pub fn node_geometry(heights: &[f64], grid: Grid, view: Viewing) -> Result<NodeGeometry> {
    grid.check("heights", heights.len())?;
    if grid.rows < 2 || grid.cols < 2 {
        return Err(CoreError::Shape(format!(
            "the grid must be at least 2 x 2, got {} x {}",
            grid.rows, grid.cols
        )));
    }
    let (rows, cols) = (grid.rows, grid.cols);
    let n = rows * cols;
    let mut g = NodeGeometry {
        azimuth: vec![0.0; n],
        ground_range: vec![0.0; n],
        slant_range: vec![0.0; n],
        look_angle: vec![0.0; n],
        cos_local: vec![0.0; n],
        local_incidence: vec![0.0; n],
        foreshortening: vec![0.0; n],
        norm: vec![0.0; n],
        projected: vec![0.0; n],
        valid: vec![false; n],
    };
    let NodeGeometry {
        azimuth,
        ground_range,
        slant_range,
        look_angle,
        cos_local,
        local_incidence,
        foreshortening,
        norm,
        projected,
        valid,
    } = &mut g;
    azimuth
        .par_chunks_mut(cols)
        .zip(ground_range.par_chunks_mut(cols))
        .zip(slant_range.par_chunks_mut(cols))
        .zip(look_angle.par_chunks_mut(cols))
        .zip(cos_local.par_chunks_mut(cols))
        .zip(local_incidence.par_chunks_mut(cols))
        .zip(foreshortening.par_chunks_mut(cols))
        .zip(norm.par_chunks_mut(cols))
        .zip(projected.par_chunks_mut(cols))
        .zip(valid.par_chunks_mut(cols))
        .enumerate()
        .for_each(
            |(i, (((((((((az, gr), sl), la), cl), li), fs), nm), pr), va))| {
                let row = &heights[i * cols..(i + 1) * cols];
                for j in 0..cols {
                    let zx = difference(|k| row[k], j, cols, grid.dx);
                    let zy = difference(|k| heights[k * cols + j], i, rows, grid.dy);
                    let node = node_at::<true>(&view, grid.xy(i, j), row[j], zx, zy);
                    az[j] = node.azimuth;
                    gr[j] = node.ground;
                    va[j] = node.valid;
                    sl[j] = node.slant;
                    la[j] = node.look_angle();
                    cl[j] = node.cos_local;
                    li[j] = node.local_incidence();
                    fs[j] = node.foreshortening;
                    nm[j] = node.norm;
                    pr[j] = node.projected;
                }
            },
        );
    Ok(g)
}

/// Layover and shadow of one range line, near range first (`look` any increasing function of
/// the look angle, NaN where missing): shadow where the look does not exceed the largest look
/// nearer to the sensor; layover where the slant range is not larger than that of some nearer
/// sample or not smaller than that of some farther one; 0 where missing.
pub fn scan_line(look: &[f64], slant: &[f64], mask: &mut [u8]) {
    let n = look.len();
    let mut top = f64::NEG_INFINITY;
    let mut far = f64::NEG_INFINITY;
    for k in 0..n {
        let l = if look[k].is_nan() {
            f64::NEG_INFINITY
        } else {
            look[k]
        };
        let mut m = if l <= top { SHADOW } else { 0 };
        if slant[k] <= far {
            m |= LAYOVER;
        }
        top = top.max(l);
        if !slant[k].is_nan() {
            far = far.max(slant[k]);
        }
        mask[k] = m;
    }
    let mut near = f64::INFINITY;
    for k in (0..n).rev() {
        if slant[k] >= near {
            mask[k] |= LAYOVER;
        }
        if !slant[k].is_nan() {
            near = near.min(slant[k]);
        }
        if look[k].is_nan() {
            mask[k] = 0;
        }
    }
}

/// Masks of `n_lines` range lines of `len` nodes each: sample `t` of line `l` (near range
/// first) is node `node(l, t)` of a grid of `nodes` nodes, its (look, slant) `look_slant(node)`.
pub fn line_masks(
    n_lines: usize,
    len: usize,
    nodes: usize,
    node: impl Fn(usize, usize) -> usize + Sync,
    look_slant: impl Fn(usize) -> (f64, f64) + Sync,
) -> Vec<u8> {
    const BLOCK: usize = 64;
    let blocks: Vec<Vec<u8>> = (0..n_lines.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let (l0, l1) = (b * BLOCK, ((b + 1) * BLOCK).min(n_lines));
            let (mut l, mut s, mut m) = (vec![0.0; len], vec![0.0; len], vec![0u8; len]);
            let mut out = vec![0u8; len * (l1 - l0)];
            for line in l0..l1 {
                for t in 0..len {
                    (l[t], s[t]) = look_slant(node(line, t));
                }
                scan_line(&l, &s, &mut m);
                out[(line - l0) * len..(line - l0 + 1) * len].copy_from_slice(&m);
            }
            out
        })
        .collect();
    let mut mask = vec![0u8; nodes];
    for (b, block) in blocks.iter().enumerate() {
        for (k, &value) in block.iter().enumerate() {
            mask[node(b * BLOCK + k / len.max(1), k % len.max(1))] = value;
        }
    }
    mask
}

/// Masks of a grid whose range lines are its columns (`rows` x `cols`, row-major), near range
/// at row 0, or at the last row when `reverse`.
pub fn column_masks(
    look: &[f64],
    slant: &[f64],
    rows: usize,
    cols: usize,
    reverse: bool,
) -> Result<Vec<u8>> {
    if look.len() != rows * cols || slant.len() != rows * cols {
        return Err(CoreError::Shape(format!(
            "look and slant must have {rows} x {cols} values, got {} and {}",
            look.len(),
            slant.len()
        )));
    }
    let node = |c: usize, r: usize| (if reverse { rows - 1 - r } else { r }) * cols + c;
    Ok(line_masks(cols, rows, rows * cols, node, |n| {
        (look[n], slant[n])
    }))
}

/// Range lines resampled on the DEM for a look along no grid axis: line `l` at azimuth
/// `s0 + l step_s`, sample `k` at ground range `g0 + k step_g`; the grid's (azimuth, ground
/// range) of node (row, col) is `origin + forward (col, row)`, and `inverse` is that matrix's
/// inverse.
#[derive(Debug, Clone, Copy)]
pub struct RangeLines {
    /// Azimuth of the first line, meters.
    pub s0: f64,
    /// Ground range of the first sample, meters.
    pub g0: f64,
    /// Line spacing in azimuth, meters.
    pub step_s: f64,
    /// Sample spacing in ground range, meters.
    pub step_g: f64,
    /// Number of lines.
    pub n_s: usize,
    /// Samples per line.
    pub n_g: usize,
    /// (azimuth, ground range) of node (0, 0).
    pub origin: (f64, f64),
    /// Inverse of [[ds/dcol, ds/drow], [dg/dcol, dg/drow]].
    pub inverse: [[f64; 2]; 2],
}

/// Bilinear height at fractional (row, col) of `height(i, j)`; NaN outside the grid or next
/// to a NaN node.
#[inline(always)]
fn bilinear(
    height: &impl Fn(usize, usize) -> f64,
    rows: usize,
    cols: usize,
    row: f64,
    col: f64,
) -> f64 {
    if !(row >= 0.0 && col >= 0.0 && row <= (rows - 1) as f64 && col <= (cols - 1) as f64) {
        return f64::NAN;
    }
    // row, col >= 0 here: truncation is their floor, without a call to libm's floor
    let i = (row as usize).min(rows - 2);
    let j = (col as usize).min(cols - 2);
    let (fr, fc) = (row - i as f64, col - j as f64);
    (1.0 - fr) * ((1.0 - fc) * height(i, j) + fc * height(i, j + 1))
        + fr * ((1.0 - fc) * height(i + 1, j) + fc * height(i + 1, j + 1))
}

/// The samples of the line at azimuth `s` (from `lines.origin`) that may fall on a `shape`
/// grid: outside it they are NaN, which [`scan_line`] passes over without a trace, so only
/// this span is resampled and scanned (empty when none can).
fn line_span(lines: &RangeLines, s: f64, (rows, cols): (usize, usize)) -> std::ops::Range<usize> {
    let (inverse, n) = (&lines.inverse, lines.n_g);
    let dg0 = lines.g0 - lines.origin.1;
    let along = |axis: usize, top: usize| {
        let (a, b) = (
            inverse[axis][0] * s + inverse[axis][1] * dg0,
            inverse[axis][1] * lines.step_g,
        );
        affine_span(a, b, (top - 1) as f64, n)
    };
    match (along(0, cols), along(1, rows)) {
        (Some(c), Some(r)) if c.start.max(r.start) < c.end.min(r.end) => {
            c.start.max(r.start)..c.end.min(r.end)
        }
        _ => 0..0,
    }
}

/// The samples k in 0..n of the line `a + b k` that may lie in [0, top], one sample wider on
/// each side than exact arithmetic gives (the resampling computes `a + b k` in another order);
/// None when none can.
fn affine_span(a: f64, b: f64, top: f64, n: usize) -> Option<std::ops::Range<usize>> {
    if b == 0.0 {
        // every sample is `a` exactly (its term in k is a product with zero)
        return (0.0..=top).contains(&a).then_some(0..n);
    }
    let (lo, hi) = if b > 0.0 {
        (-a / b, (top - a) / b)
    } else {
        ((top - a) / b, -a / b)
    };
    if !(lo.is_finite() && hi.is_finite()) {
        return Some(0..n);
    }
    let first = (lo.floor() - 1.0).max(0.0);
    let last = (hi.ceil() + 2.0).min(n as f64);
    (first < last).then_some(first as usize..last as usize)
}

/// Masks for an oblique look: every range line of `lines` is resampled from `heights`
/// (NaN where missing), scanned near to far, and every node takes the mask of the sample
/// nearest to its own (azimuth, ground range).
pub fn oblique_masks(
    heights: &[f64],
    rows: usize,
    cols: usize,
    altitude: f64,
    lines: RangeLines,
    azimuth: &[f64],
    ground: &[f64],
) -> Result<Vec<u8>> {
    let n = rows * cols;
    if heights.len() != n || azimuth.len() != n || ground.len() != n || rows < 2 || cols < 2 {
        return Err(CoreError::Shape(format!(
            "heights, azimuth and ground must have {rows} x {cols} values (at least 2 x 2)"
        )));
    }
    let height = |i: usize, j: usize| heights[i * cols + j];
    Ok(oblique_masks_by(
        (rows, cols),
        altitude,
        lines,
        height,
        |node| (azimuth[node], ground[node]),
    ))
}

/// [`oblique_masks`] of a `shape` = (rows, cols) grid (at least 2 x 2) whose heights are
/// `height(row, col)` (NaN where missing) and whose nodes lie at `horizontal(node)` =
/// (azimuth, ground range).
pub fn oblique_masks_by(
    (rows, cols): (usize, usize),
    altitude: f64,
    lines: RangeLines,
    height: impl Fn(usize, usize) -> f64 + Sync,
    horizontal: impl Fn(usize) -> (f64, f64) + Sync,
) -> Vec<u8> {
    let RangeLines {
        s0,
        g0,
        step_s,
        step_g,
        n_s,
        n_g,
        origin,
        inverse,
    } = lines;
    let mut samples = vec![0u8; n_s * n_g];
    samples.par_chunks_mut(n_g).enumerate().for_each_init(
        || (vec![0.0; n_g], vec![0.0; n_g]),
        |(look, slant), (l, mask)| {
            let s = s0 + l as f64 * step_s - origin.0;
            let span = line_span(&lines, s, (rows, cols));
            for k in span.clone() {
                let g = g0 + k as f64 * step_g;
                let dg = g - origin.1;
                let col = inverse[0][0] * s + inverse[0][1] * dg;
                let row = inverse[1][0] * s + inverse[1][1] * dg;
                let depth = altitude - bilinear(&height, rows, cols, row, col);
                look[k] = g / depth;
                slant[k] = (g * g + depth * depth).sqrt();
            }
            mask.fill(0);
            scan_line(&look[span.clone()], &slant[span.clone()], &mut mask[span]);
        },
    );
    let mut mask = vec![0u8; rows * cols];
    mask.par_iter_mut().enumerate().for_each(|(node, m)| {
        let (azimuth, ground) = horizontal(node);
        let j = ((azimuth - s0) / step_s)
            .round_ties_even()
            .clamp(0.0, (n_s - 1) as f64) as usize;
        let k = ((ground - g0) / step_g)
            .round_ties_even()
            .clamp(0.0, (n_g - 1) as f64) as usize;
        *m = samples[j * n_g + k];
    });
    mask
}

/// The (azimuth, slant range) cells: cell (i, k) is centred at azimuth `azimuth0 + i
/// azimuth_spacing` and slant range `range0 + k range_spacing`.
#[derive(Debug, Clone, Copy)]
pub struct SlantGrid {
    /// Azimuth of the first cell, meters.
    pub azimuth0: f64,
    /// Slant range of the first cell, meters.
    pub range0: f64,
    /// Cell size in azimuth, meters.
    pub azimuth_spacing: f64,
    /// Cell size in slant range, meters.
    pub range_spacing: f64,
    /// Cells in azimuth.
    pub n_azimuth: usize,
    /// Cells in range.
    pub n_range: usize,
}

/// `x.floor() as i64` without a call to libm's floor (the x86-64 baseline has no rounding
/// instruction): the same for every x, NaN giving 0 and the infinities saturating.
#[inline(always)]
pub(crate) fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// `x.ceil() as i64` as [`floor_i64`] does it.
#[inline(always)]
pub(crate) fn ceil_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) < x {
        t.saturating_add(1)
    } else {
        t
    }
}

/// Footprints narrower than this (in cells) get point bilinear weights.
const POINT: f64 = 1e-6;

/// Integral of the tent max(0, 1 - |t|) from -inf to x.
#[inline(always)]
fn tent_cdf(x: f64) -> f64 {
    let x = x.clamp(-1.0, 1.0);
    if x < 0.0 {
        0.5 * (1.0 + x) * (1.0 + x)
    } else {
        1.0 - 0.5 * (1.0 - x) * (1.0 - x)
    }
}

/// Weight of cell `k` for the uniform footprint [lo, hi] (in cells): the tent's mean over the
/// footprint, or the tent at its centre for a point footprint. The weights of all cells sum to 1.
#[inline(always)]
pub fn footprint_weight(lo: f64, hi: f64, k: f64) -> f64 {
    let width = hi - lo;
    if width < POINT {
        (1.0 - (0.5 * (lo + hi) - k).abs()).max(0.0)
    } else {
        (tent_cdf(hi - k) - tent_cdf(lo - k)) / width
    }
}

/// [min, max] of the four corners of facet (i, j) in `corners` ((rows + 1) x (cols + 1)).
#[inline(always)]
fn corner_extent(corners: &[f64], ccols: usize, i: usize, j: usize) -> (f64, f64) {
    let (a, b) = (corners[i * ccols + j], corners[(i + 1) * ccols + j]);
    let (c, d) = (corners[i * ccols + j + 1], corners[(i + 1) * ccols + j + 1]);
    if (a + b + c + d).is_nan() {
        return (f64::NAN, f64::NAN); // as np.minimum and np.maximum: a missing corner spreads
    }
    (a.min(b).min(c.min(d)), a.max(b).max(c.max(d)))
}

/// The facet arrays' shapes: corners (rows + 1) x (cols + 1), `valid` and each of `values`
/// rows x cols.
fn check_facet_shapes(
    rows: usize,
    cols: usize,
    corner_azimuth: &[f64],
    corner_range: &[f64],
    valid: &[bool],
    values: &[&[f64]],
) -> Result<()> {
    let (ccols, nf) = (cols + 1, rows * cols);
    let corners = (rows + 1) * ccols;
    if corner_azimuth.len() != corners
        || corner_range.len() != corners
        || valid.len() != nf
        || values.iter().any(|v| v.len() != nf)
    {
        return Err(CoreError::Shape(format!(
            "corners must have {} x {ccols} values, valid and values {rows} x {cols}",
            rows + 1
        )));
    }
    Ok(())
}

/// Sum every facet's `values` into the slant cells with its footprint weights.
///
/// `corner_azimuth` and `corner_range` ((rows + 1) x (cols + 1)) are the facets' corners;
/// `valid` and each of `values` are rows x cols. A facet takes part when valid with finite
/// range corners. The result is row-major (n_azimuth, values.len(), n_range): the totals of
/// value `v` in azimuth row `i` are `out[(i * values.len() + v) * n_range ..][..n_range]`.
pub fn accumulate(
    rows: usize,
    cols: usize,
    corner_azimuth: &[f64],
    corner_range: &[f64],
    valid: &[bool],
    values: &[&[f64]],
    grid: SlantGrid,
) -> Result<Vec<f64>> {
    check_facet_shapes(rows, cols, corner_azimuth, corner_range, valid, values)?;
    let (ccols, nf) = (cols + 1, rows * cols);
    let (n_a, n_r, nv) = (grid.n_azimuth, grid.n_range, values.len());
    // the azimuth rows each facet touches: first[f] .. first[f] + count[f] (count 0: none)
    let mut first = vec![0usize; nf];
    let mut count = vec![0u32; nf];
    first
        .par_chunks_mut(cols)
        .zip(count.par_chunks_mut(cols))
        .enumerate()
        .for_each(|(i, (f, c))| {
            for j in 0..cols {
                let facet = i * cols + j;
                let (r_lo, r_hi) = corner_extent(corner_range, ccols, i, j);
                if !(valid[facet] && r_lo.is_finite() && r_hi.is_finite()) {
                    continue;
                }
                let (s_lo, s_hi) = corner_extent(corner_azimuth, ccols, i, j);
                let lo = (s_lo - grid.azimuth0) / grid.azimuth_spacing;
                let hi = (s_hi - grid.azimuth0) / grid.azimuth_spacing;
                if !(lo.is_finite() && hi.is_finite()) {
                    continue;
                }
                let a = (lo.floor() as i64).max(0);
                let b = (hi.ceil() as i64).min(n_a as i64 - 1);
                if b >= a {
                    f[j] = a as usize;
                    c[j] = (b - a + 1) as u32;
                }
            }
        });
    let reach = count.iter().copied().max().unwrap_or(0) as usize;
    // facets bucketed by their first azimuth row, in facet order (a counting sort)
    let mut start = vec![0usize; n_a + 1];
    for facet in 0..nf {
        if count[facet] > 0 {
            start[first[facet] + 1] += 1;
        }
    }
    for i in 0..n_a {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut members = vec![0u32; start[n_a]];
    for facet in 0..nf {
        if count[facet] > 0 {
            members[fill[first[facet]]] = facet as u32;
            fill[first[facet]] += 1;
        }
    }
    drop(fill);
    // every block of CHUNK azimuth rows is summed by one task, from the buckets that reach it
    // in bucket order and each bucket in facet order: a fixed order whatever the threads
    const CHUNK: usize = 16;
    let row_len = nv * n_r;
    let mut out = vec![0.0f64; n_a * row_len];
    out.par_chunks_mut(CHUNK * row_len)
        .enumerate()
        .for_each_init(
            Vec::new,
            |range_weights: &mut Vec<(usize, f64)>, (c, totals)| {
                let i0 = c * CHUNK;
                let i1 = i0 + totals.len() / row_len;
                for bucket in i0.saturating_sub(reach.saturating_sub(1))..i1 {
                    for &facet in &members[start[bucket]..start[bucket + 1]] {
                        let facet = facet as usize;
                        let rows_lo = first[facet].max(i0);
                        let rows_hi = (first[facet] + count[facet] as usize).min(i1);
                        if rows_lo >= rows_hi {
                            continue;
                        }
                        let (fi, fj) = (facet / cols, facet % cols);
                        let (r_lo, r_hi) = corner_extent(corner_range, ccols, fi, fj);
                        let lo = (r_lo - grid.range0) / grid.range_spacing;
                        let hi = (r_hi - grid.range0) / grid.range_spacing;
                        range_weights.clear();
                        for k in (lo.floor() as i64).max(0)..=(hi.ceil() as i64).min(n_r as i64 - 1)
                        {
                            range_weights.push((k as usize, footprint_weight(lo, hi, k as f64)));
                        }
                        let (s_lo, s_hi) = corner_extent(corner_azimuth, ccols, fi, fj);
                        let lo = (s_lo - grid.azimuth0) / grid.azimuth_spacing;
                        let hi = (s_hi - grid.azimuth0) / grid.azimuth_spacing;
                        for i in rows_lo..rows_hi {
                            let w_a = footprint_weight(lo, hi, i as f64);
                            if w_a <= 0.0 {
                                continue;
                            }
                            let row = &mut totals[(i - i0) * row_len..(i - i0 + 1) * row_len];
                            for &(k, w_r) in range_weights.iter() {
                                let w = w_a * w_r;
                                if w > 0.0 {
                                    for (v, value) in values.iter().enumerate() {
                                        row[v * n_r + k] += w * value[facet];
                                    }
                                }
                            }
                        }
                    }
                }
            },
        );
    Ok(out)
}

/// [`accumulate`] for facets whose azimuth footprint depends on their row alone (an
/// axis-aligned look, the arrays arranged so that a row is one azimuth line): every line is
/// first summed in range, sum(w_r value) over its facets in order, then spread over the
/// azimuth cells with the line's weights. Same arguments and result layout as [`accumulate`];
/// the task that owns a block of azimuth rows sums the lines that reach it, so the result is
/// the same for any number of threads.
pub fn accumulate_lines(
    rows: usize,
    cols: usize,
    corner_azimuth: &[f64],
    corner_range: &[f64],
    valid: &[bool],
    values: &[&[f64]],
    grid: SlantGrid,
) -> Result<Vec<f64>> {
    check_facet_shapes(rows, cols, corner_azimuth, corner_range, valid, values)?;
    let ccols = cols + 1;
    let (n_a, n_r, nv) = (grid.n_azimuth, grid.n_range, values.len());
    // each line's azimuth footprint (in cells) and the rows it touches
    let footprint: Vec<Option<(f64, f64, usize, usize)>> = (0..rows)
        .into_par_iter()
        .map(|i| {
            let j = (0..cols).find(|&j| valid[i * cols + j])?;
            let (s_lo, s_hi) = corner_extent(corner_azimuth, ccols, i, j);
            let lo = (s_lo - grid.azimuth0) / grid.azimuth_spacing;
            let hi = (s_hi - grid.azimuth0) / grid.azimuth_spacing;
            if !(lo.is_finite() && hi.is_finite()) {
                return None;
            }
            let a = (lo.floor() as i64).max(0);
            let b = (hi.ceil() as i64).min(n_a as i64 - 1);
            (b >= a).then_some((lo, hi, a as usize, b as usize + 1))
        })
        .collect();
    const CHUNK: usize = 16;
    let row_len = nv * n_r;
    let mut out = vec![0.0f64; n_a * row_len];
    out.par_chunks_mut(CHUNK * row_len)
        .enumerate()
        .for_each_init(
            || vec![0.0f64; row_len],
            |line_sum, (c, totals)| {
                let i0 = c * CHUNK;
                let i1 = i0 + totals.len() / row_len;
                for (line, fp) in footprint.iter().enumerate() {
                    let Some((lo, hi, a, b)) = *fp else { continue };
                    if b <= i0 || a >= i1 {
                        continue;
                    }
                    line_sum.fill(0.0);
                    for j in 0..cols {
                        let facet = line * cols + j;
                        if !valid[facet] {
                            continue;
                        }
                        let (r_lo, r_hi) = corner_extent(corner_range, ccols, line, j);
                        if !(r_lo.is_finite() && r_hi.is_finite()) {
                            continue;
                        }
                        let rlo = (r_lo - grid.range0) / grid.range_spacing;
                        let rhi = (r_hi - grid.range0) / grid.range_spacing;
                        for k in
                            (rlo.floor() as i64).max(0)..=(rhi.ceil() as i64).min(n_r as i64 - 1)
                        {
                            let w_r = footprint_weight(rlo, rhi, k as f64);
                            if w_r > 0.0 {
                                for (v, value) in values.iter().enumerate() {
                                    line_sum[v * n_r + k as usize] += w_r * value[facet];
                                }
                            }
                        }
                    }
                    for i in a.max(i0)..b.min(i1) {
                        let w_a = footprint_weight(lo, hi, i as f64);
                        if w_a > 0.0 {
                            let row = &mut totals[(i - i0) * row_len..(i - i0 + 1) * row_len];
                            for (t, &x) in row.iter_mut().zip(line_sum.iter()) {
                                *t += w_a * x;
                            }
                        }
                    }
                }
            },
        );
    Ok(out)
}

/// Bilinear sample of `cells` (n_azimuth x n_range, NaN where empty) at (azimuth, slant),
/// renormalized over the filled cells; NaN where none is, or when not `valid`.
#[inline(always)]
pub fn sample_at<T: Copy + Into<f64>>(
    cells: &[T],
    grid: &SlantGrid,
    azimuth: f64,
    slant: f64,
    valid: bool,
) -> f64 {
    let (n_a, n_r) = (grid.n_azimuth, grid.n_range);
    let step_a = if n_a > 1 { n_r } else { 0 };
    let step_r = usize::from(n_r > 1);
    let a = ((azimuth - grid.azimuth0) / grid.azimuth_spacing).clamp(0.0, n_a as f64 - 1.0);
    let r = if valid {
        let s = if slant.is_nan() { 0.0 } else { slant };
        (s - grid.range0) / grid.range_spacing
    } else {
        0.0
    };
    let r = r.clamp(0.0, n_r as f64 - 1.0);
    // a, r >= 0 (or NaN, which both make 0): truncation is their floor, without libm
    let a0 = (a as usize).min(n_a.saturating_sub(2));
    let r0 = (r as usize).min(n_r.saturating_sub(2));
    let (fa, fr) = (a - a0 as f64, r - r0 as f64);
    let base = a0 * n_r + r0;
    let pairs = [
        (base, (1.0 - fa) * (1.0 - fr)),
        (base + step_r, (1.0 - fa) * fr),
        (base + step_a, fa * (1.0 - fr)),
        (base + step_a + step_r, fa * fr),
    ];
    let (mut value, mut weight) = (0.0, 0.0);
    for (index, w) in pairs {
        let c: f64 = cells[index].into();
        if c.is_finite() {
            value += w * c;
            weight += w;
        }
    }
    if valid && weight > 1e-9 {
        value / weight
    } else {
        f64::NAN
    }
}

/// Bilinear samples of `cells` (n_azimuth x n_range, NaN where empty) at every node's own
/// (azimuth, slant range); empty cells take no part (the others' weights are renormalized)
/// and a node with no filled cell around it, or not valid, gets NaN.
pub fn sample_cells(
    azimuth: &[f64],
    slant: &[f64],
    valid: &[bool],
    grid: SlantGrid,
    cells: &[f64],
) -> Result<Vec<f64>> {
    let (n_a, n_r) = (grid.n_azimuth, grid.n_range);
    if cells.len() != n_a * n_r
        || n_a == 0
        || n_r == 0
        || slant.len() != azimuth.len()
        || valid.len() != azimuth.len()
    {
        return Err(CoreError::Shape(format!(
            "cells must have {n_a} x {n_r} values (at least one) and the nodes' arrays one length"
        )));
    }
    let mut out = vec![0.0; azimuth.len()];
    out.par_iter_mut().enumerate().for_each(|(node, o)| {
        *o = sample_at(cells, &grid, azimuth[node], slant[node], valid[node]);
    });
    Ok(out)
}

/// The Gamma(L, 1/L) speckle factor of node (col, row) (`scale` = 1 / (2 L)).
#[inline(always)]
pub fn speckle_factor(
    cache: &mut BlockCache,
    normal: &Normal,
    (col, row): (i64, i64),
    looks: usize,
    scale: f64,
) -> f64 {
    let mut stream = cache.stream(col, row);
    let mut sum = 0.0;
    for _ in 0..2 * looks {
        let g = normal.sample(&mut stream);
        sum += g * g;
    }
    sum * scale
}

/// Check a number of looks (in [1, 32768]).
pub fn check_looks(looks: usize) -> Result<()> {
    if looks == 0 || looks > 1 << 15 {
        return Err(CoreError::invalid("looks", "in [1, 32768]", looks));
    }
    Ok(())
}

/// Gamma(L, 1/L) speckle factors of `window`: for every node, the mean of the squares of the
/// first 2L standard normals of its stream of `process`, divided by 2 (see
/// `anisoterrain.sar.speckle`).
pub fn speckle_factors(seed: u64, process: u64, window: Region, looks: usize) -> Result<Vec<f64>> {
    check_looks(looks)?;
    let normal = Normal::new();
    let key = key_for_seed(seed);
    let mut out = vec![0.0f64; window.len()];
    let scale = 1.0 / (2 * looks) as f64;
    out.par_chunks_mut(window.cols())
        .enumerate()
        .for_each(|(r, row)| {
            let mut cache = BlockCache::new(key, process);
            for (c, value) in row.iter_mut().enumerate() {
                let (col, row) = (window.col0() + c as i64, window.row0() + r as i64);
                *value = speckle_factor(&mut cache, &normal, (col, row), looks, scale);
            }
        });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oblique_masks_scan_only_what_falls_on_the_grid_and_lose_nothing() {
        // a ridge across a rotated look, with a hole: every line resampled over all its
        // samples and scanned whole must give the same masks
        let (rows, cols, angle, offset) = (40usize, 30usize, 0.52f64, 900.0);
        let height = |i: usize, j: usize| {
            if (i, j) == (12, 7) {
                f64::NAN
            } else {
                let ridge = 200.0 * (-((i as f64 - 20.0).powi(2)) / 8.0).exp();
                ridge + 3.0 * ((i * 7 + j * 3) % 5) as f64
            }
        };
        let (c, s) = (angle.cos(), angle.sin());
        let horizontal = |node: usize| {
            let (x, y) = ((node % cols) as f64, (node / cols) as f64);
            (c * x + s * y, offset - s * x + c * y)
        };
        let det = c * c + s * s;
        let inverse = [[c / det, -s / det], [s / det, c / det]];
        let corners: Vec<_> = (0..rows * cols).map(horizontal).collect();
        let (lo_s, hi_s) = corners
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let (lo_g, hi_g) = corners
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        let step = 0.5;
        let lines = RangeLines {
            s0: lo_s - step,
            g0: lo_g - step,
            step_s: step,
            step_g: step,
            n_s: ((hi_s - lo_s) / step).ceil() as usize + 3,
            n_g: ((hi_g - lo_g) / step).ceil() as usize + 3,
            origin: (0.0, offset),
            inverse,
        };
        let altitude = 1000.0;
        let masks = oblique_masks_by((rows, cols), altitude, lines, height, horizontal);
        let whole = |l: usize| {
            let s = lines.s0 + l as f64 * step - lines.origin.0;
            let (mut look, mut slant) = (vec![0.0; lines.n_g], vec![0.0; lines.n_g]);
            for k in 0..lines.n_g {
                let g = lines.g0 + k as f64 * step;
                let dg = g - lines.origin.1;
                let col = inverse[0][0] * s + inverse[0][1] * dg;
                let row = inverse[1][0] * s + inverse[1][1] * dg;
                let depth = altitude - bilinear(&height, rows, cols, row, col);
                (look[k], slant[k]) = (g / depth, (g * g + depth * depth).sqrt());
            }
            let mut mask = vec![0u8; lines.n_g];
            scan_line(&look, &slant, &mut mask);
            mask
        };
        let scanned: Vec<Vec<u8>> = (0..lines.n_s).map(whole).collect();
        let expected: Vec<u8> = (0..rows * cols)
            .map(|node| {
                let (a, g) = horizontal(node);
                let j = ((a - lines.s0) / step)
                    .round_ties_even()
                    .clamp(0.0, (lines.n_s - 1) as f64) as usize;
                let k = ((g - lines.g0) / step)
                    .round_ties_even()
                    .clamp(0.0, (lines.n_g - 1) as f64) as usize;
                scanned[j][k]
            })
            .collect();
        assert_eq!(masks, expected);
        for bit in [LAYOVER, SHADOW] {
            assert!(
                masks.iter().any(|m| m & bit > 0),
                "the ridge makes no mask {bit}"
            );
        }
    }

    #[test]
    fn floor_and_ceil_without_libm_agree_with_it() {
        let special = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.5,
            -2.5,
            1e-300,
            -1e-300,
            4503599627370495.5,
        ];
        let more = [
            9.3e18,
            -9.3e18,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let mut x = -1000.37f64;
        let walk = std::iter::from_fn(move || {
            x += 0.173;
            (x < 1000.0).then_some(x)
        });
        for v in special.into_iter().chain(more).chain(walk) {
            assert_eq!(floor_i64(v), v.floor() as i64, "floor of {v}");
            assert_eq!(ceil_i64(v), v.ceil() as i64, "ceil of {v}");
        }
    }

    #[test]
    fn affine_span_holds_every_sample_on_the_segment() {
        for (a, b) in [
            (-3.2, 0.7),
            (10.0, -0.45),
            (2.0, 0.0),
            (-1.0, 0.0),
            (0.0, 1e-3),
        ] {
            let span = affine_span(a, b, 9.0, 50).unwrap_or(0..0);
            for k in 0..50 {
                let x = a + b * k as f64;
                if (0.0..=9.0).contains(&x) {
                    assert!(
                        span.contains(&k),
                        "a {a} b {b}: sample {k} at {x} left out of {span:?}"
                    );
                }
            }
            assert!(span.len() <= 50);
        }
    }

    #[test]
    fn footprint_weights_sum_to_one() {
        for (lo, hi) in [(2.5, 3.5), (0.2, 0.2), (1.1, 4.7), (3.0, 3.0000001)] {
            let total: f64 = (-2..10).map(|k| footprint_weight(lo, hi, k as f64)).sum();
            assert!((total - 1.0).abs() < 1e-12, "{lo} {hi} {total}");
        }
        assert_eq!(footprint_weight(2.5, 3.5, 3.0), 0.75);
    }

    #[test]
    fn scan_line_marks_shadow_and_layover() {
        // a wall: sample 2 is nearer in slant range than sample 1, sample 3 hides behind it
        let look = [1.0, 2.0, 5.0, 4.0, 6.0];
        let slant = [10.0, 12.0, 11.5, 13.0, 14.0];
        let mut mask = [0u8; 5];
        scan_line(&look, &slant, &mut mask);
        assert_eq!(mask, [0, LAYOVER, LAYOVER, SHADOW, 0]);
    }

    #[test]
    fn accumulation_is_the_same_on_any_number_of_threads() {
        let (rows, cols) = (40, 30);
        let corner =
            |i: usize, j: usize| (i as f64 * 0.9 + (j as f64 * 0.37).sin(), j as f64 * 1.1);
        let mut ca = vec![0.0; (rows + 1) * (cols + 1)];
        let mut cr = vec![0.0; (rows + 1) * (cols + 1)];
        for i in 0..=rows {
            for j in 0..=cols {
                let (r, a) = corner(i, j);
                ca[i * (cols + 1) + j] = a;
                cr[i * (cols + 1) + j] = r;
            }
        }
        let valid = vec![true; rows * cols];
        let ones = vec![1.0; rows * cols];
        let grid = SlantGrid {
            azimuth0: 0.0,
            range0: 0.0,
            azimuth_spacing: 1.0,
            range_spacing: 1.0,
            n_azimuth: 34,
            n_range: 38,
        };
        let run = |threads| {
            crate::threads::with_threads(Some(threads), || {
                accumulate(rows, cols, &ca, &cr, &valid, &[&ones], grid).unwrap()
            })
            .unwrap()
        };
        let one = run(1);
        assert_eq!(one, run(3));
        // facets well inside the grid give all their weight: the total is at most the facet count
        let total: f64 = one.iter().sum();
        assert!(total <= (rows * cols) as f64 + 1e-9 && total > 0.8 * (rows * cols) as f64);
    }
}
