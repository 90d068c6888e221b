//! The flat-earth SAR image of a DEM in fused passes that read the heights directly (float32
//! or float64) and keep no per-node array of the geometry: the extents of the DEM's nodes,
//! their layover and shadow masks, the facet accumulation into (azimuth, slant range) cells with
//! each facet's geometry, backscatter and corners computed where it is summed, and the layers
//! sampled back at the nodes (speckle and dB in the same pass), written as float32.
//!
//! The formulas are those of [`super::node_geometry`], [`super::accumulate`] and
//! [`super::sample_cells`] (documented in `anisoterrain.sar.image`); the border beyond the DEM
//! is its odd reflection (NumPy's `np.pad(mode="reflect", reflect_type="odd")`), read through
//! [`Dem::at`] instead of being stored. Every block of azimuth rows of cells is summed by one
//! task, its facets in row-major order, so every result is the same for any number of threads.

use rayon::prelude::*;

use super::{
    ceil_i64, floor_i64, footprint_weight, line_masks, node_at, oblique_masks_by, sample_at,
    speckle_factor, Node, RangeLines, SlantGrid, Viewing, LAYOVER, SHADOW,
};
use crate::error::{CoreError, Result};
use crate::rng::{key_for_seed, BlockCache, Normal};

/// A height sample type the passes read: f32 or f64.
pub trait Height: Copy + Send + Sync + Into<f64> {
    /// Not a number, in this type.
    const NAN: Self;
}
impl Height for f32 {
    const NAN: Self = f32::NAN;
}
impl Height for f64 {
    const NAN: Self = f64::NAN;
}

/// A DEM of `rows` x `cols` nodes stored with `border` nodes already added on every side
/// (0 for the bare DEM), spacings `dx`, `dy` in meters; node (i, j) sits at (j dx, i dy).
#[derive(Debug, Clone, Copy)]
pub struct Dem<'a, T> {
    z: &'a [T],
    acols: usize,
    arows: usize,
    border: usize,
    /// DEM rows.
    pub rows: usize,
    /// DEM columns.
    pub cols: usize,
    /// Column spacing, meters.
    pub dx: f64,
    /// Row spacing, meters.
    pub dy: f64,
}

/// The terms `(weight, index)` of index `p` of an axis of `n` samples: itself inside, the odd
/// reflection `2 a[edge] - a[mirror]` outside (the mirror clamped into the axis).
#[inline(always)]
fn reflect(p: i64, n: usize) -> [(f64, usize); 2] {
    let last = n as i64 - 1;
    if p < 0 {
        [(2.0, 0), (-1.0, (-p).min(last) as usize)]
    } else {
        [(2.0, last as usize), (-1.0, (2 * last - p).max(0) as usize)]
    }
}

impl<'a, T: Height> Dem<'a, T> {
    /// The DEM in `z` ((rows + 2 border) x (cols + 2 border), row-major).
    pub fn new(
        z: &'a [T],
        shape: (usize, usize),
        border: usize,
        spacing: (f64, f64),
    ) -> Result<Self> {
        let (arows, acols) = shape;
        if z.len() != arows * acols || arows < 2 * border + 2 || acols < 2 * border + 2 {
            return Err(CoreError::Shape(format!(
                "heights must hold {arows} x {acols} values, at least 2 x 2 inside a border of {border}"
            )));
        }
        Ok(Dem {
            z,
            arows,
            acols,
            border,
            rows: arows - 2 * border,
            cols: acols - 2 * border,
            dx: spacing.0,
            dy: spacing.1,
        })
    }

    #[inline(always)]
    fn raw(&self, r: usize, c: usize) -> f64 {
        self.z[r * self.acols + c].into()
    }

    /// The heights of the 3 x 3 nodes around node (i, j), rows first.
    #[inline(always)]
    fn window3(&self, i: i64, j: i64) -> [[f64; 3]; 3] {
        let (r, c) = (i + self.border as i64 - 1, j + self.border as i64 - 1);
        let mut h = [[0.0; 3]; 3];
        if r >= 0 && c >= 0 && (r as usize) + 3 <= self.arows && (c as usize) + 3 <= self.acols {
            for (a, row) in h.iter_mut().enumerate() {
                let start = (r as usize + a) * self.acols + c as usize;
                for (value, &z) in row.iter_mut().zip(&self.z[start..start + 3]) {
                    *value = z.into();
                }
            }
        } else {
            for (a, row) in h.iter_mut().enumerate() {
                for (b, value) in row.iter_mut().enumerate() {
                    *value = self.at(i + a as i64 - 1, j + b as i64 - 1);
                }
            }
        }
        h
    }

    /// Height of node (i, j) of the DEM, inside or in its odd reflection beyond the stored array.
    #[inline(always)]
    pub fn at(&self, i: i64, j: i64) -> f64 {
        let (r, c) = (i + self.border as i64, j + self.border as i64);
        let (r_in, c_in) = (
            r >= 0 && (r as usize) < self.arows,
            c >= 0 && (c as usize) < self.acols,
        );
        if r_in && c_in {
            return self.raw(r as usize, c as usize);
        }
        let rows = if r_in {
            [(1.0, r as usize), (0.0, 0)]
        } else {
            reflect(r, self.arows)
        };
        let cols = if c_in {
            [(1.0, c as usize), (0.0, 0)]
        } else {
            reflect(c, self.acols)
        };
        let mut sum = 0.0;
        for (wr, rr) in rows {
            for (wc, cc) in cols {
                if wr * wc != 0.0 {
                    sum += wr * wc * self.raw(rr, cc);
                }
            }
        }
        sum
    }
}

/// A DEM seen by a sensor.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a, T> {
    /// The heights.
    pub dem: Dem<'a, T>,
    /// The sensor and the DEM's place under it.
    pub view: Viewing,
}

impl<T: Height> Scene<'_, T> {
    #[inline(always)]
    fn xy(&self, i: f64, j: f64) -> (f64, f64) {
        (j * self.dem.dx, i * self.dem.dy)
    }

    /// The geometry of node (i, j) (central differences, across the edges into the reflection).
    #[inline(always)]
    pub fn node(&self, i: i64, j: i64) -> Node {
        let d = &self.dem;
        let zx = (d.at(i, j + 1) - d.at(i, j - 1)) / (2.0 * d.dx);
        let zy = (d.at(i + 1, j) - d.at(i - 1, j)) / (2.0 * d.dy);
        node_at::<true>(&self.view, self.xy(i as f64, j as f64), d.at(i, j), zx, zy)
    }

    /// (azimuth, ground range, slant range, valid) of node (i, j): the part of [`Self::node`]
    /// the placing of a node needs (the slant range NaN where not valid).
    #[inline(always)]
    pub fn locate(&self, i: i64, j: i64) -> (f64, f64, f64, bool) {
        let (d, h) = (&self.dem, self.dem.window3(i, j));
        let z = h[1][1];
        let zx = (h[1][2] - h[1][0]) / (2.0 * d.dx);
        let zy = (h[2][1] - h[0][1]) / (2.0 * d.dy);
        let (x, y) = self.xy(i as f64, j as f64);
        let (azimuth, ground) = self.view.horizontal(x, y);
        let valid = z.is_finite() && zx.is_finite() && zy.is_finite();
        let above = self.view.altitude - z;
        let slant = if valid {
            (ground * ground + above * above).sqrt()
        } else {
            f64::NAN
        };
        (azimuth, ground, slant, valid)
    }

    /// Whether every DEM node is valid, row-major.
    fn valid(&self) -> Vec<bool> {
        let cols = self.dem.cols;
        let mut valid = vec![false; self.dem.rows * cols];
        valid.par_chunks_mut(cols).enumerate().for_each(|(i, row)| {
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.locate(i as i64, j as i64).3;
            }
        });
        valid
    }
}

/// (min, max) of the azimuth, the ground range and the slant range over the DEM's valid nodes,
/// as [azimuth min, azimuth max, ground min, ground max, slant min, slant max] (infinite when
/// none is valid).
pub fn extents<T: Height>(scene: &Scene<T>) -> [f64; 6] {
    let start = [f64::INFINITY, f64::NEG_INFINITY];
    let start = [start[0], start[1], start[0], start[1], start[0], start[1]];
    let merge = |a: [f64; 6], b: [f64; 6]| {
        [
            a[0].min(b[0]),
            a[1].max(b[1]),
            a[2].min(b[2]),
            a[3].max(b[3]),
            a[4].min(b[4]),
            a[5].max(b[5]),
        ]
    };
    (0..scene.dem.rows)
        .into_par_iter()
        .map(|i| {
            let mut e = start;
            for j in 0..scene.dem.cols {
                let (s, g, r, valid) = scene.locate(i as i64, j as i64);
                if valid {
                    e = merge(e, [s, s, g, g, r, r]);
                }
            }
            e
        })
        .reduce(|| start, merge)
}

/// How the layover and shadow of the DEM's nodes are scanned.
#[derive(Debug, Clone, Copy)]
pub enum Lines {
    /// Range lines along a grid axis: the columns (`along_y`) or the rows, near range at
    /// index 0 or (`reverse`) at the last.
    Axis {
        /// Lines are the columns.
        along_y: bool,
        /// Near range at the last index.
        reverse: bool,
    },
    /// Range lines resampled on the DEM (see [`super::oblique_masks`]).
    Oblique(RangeLines),
}

/// Layover (1) and shadow (2) of every DEM node (0 where not valid), row-major.
pub fn masks<T: Height>(scene: &Scene<T>, lines: Lines) -> Vec<u8> {
    let (rows, cols) = (scene.dem.rows, scene.dem.cols);
    let valid = scene.valid();
    let mut mask = match lines {
        Lines::Axis { along_y, reverse } => {
            let look_slant = |node: usize| {
                let n = scene.node((node / cols) as i64, (node % cols) as i64);
                (n.look_angle(), n.slant)
            };
            let (n_lines, len) = if along_y { (cols, rows) } else { (rows, cols) };
            let at = |line: usize, t: usize| {
                let t = if reverse { len - 1 - t } else { t };
                if along_y {
                    t * cols + line
                } else {
                    line * cols + t
                }
            };
            line_masks(n_lines, len, rows * cols, at, look_slant)
        }
        Lines::Oblique(spec) => {
            // the heights where valid, NaN elsewhere: read many times by the resampling
            let mut source = vec![T::NAN; rows * cols];
            source
                .par_chunks_mut(cols)
                .enumerate()
                .for_each(|(i, row)| {
                    for (j, z) in row.iter_mut().enumerate() {
                        if valid[i * cols + j] {
                            *z = scene.dem.z
                                [(i + scene.dem.border) * scene.dem.acols + j + scene.dem.border];
                        }
                    }
                });
            let height = |i: usize, j: usize| source[i * cols + j].into();
            let horizontal = |node: usize| {
                let (i, j) = ((node / cols) as f64, (node % cols) as f64);
                let (x, y) = scene.xy(i, j);
                scene.view.horizontal(x, y)
            };
            oblique_masks_by((rows, cols), scene.view.altitude, spec, height, horizontal)
        }
    };
    mask.par_iter_mut()
        .zip(valid.par_iter())
        .for_each(|(m, &v)| *m = if v { *m } else { 0 });
    mask
}

/// A backscatter law sigma0(theta) of the local incidence (radians; 0 for |theta| >= pi/2).
#[derive(Debug, Clone, Copy)]
pub enum Backscatter {
    /// Muhleman (1964): 0.0118 cos(t) / (sin(t) + 0.111 cos(t))^3.
    Muhleman,
    /// The cosine law k cos(t)^n.
    Cosine {
        /// sigma0 at normal incidence.
        k: f64,
        /// Exponent.
        n: f64,
    },
}

impl Backscatter {
    /// sigma0 at a local incidence theta of cosine `c` (the facet faces the sensor when
    /// c > 0; 0 otherwise), linear.
    #[inline(always)]
    pub fn of_cos(&self, c: f64) -> f64 {
        if c.is_nan() || c <= 0.0 {
            return 0.0;
        }
        let s = ((1.0 - c) * (1.0 + c)).sqrt();
        match *self {
            Backscatter::Muhleman => 0.0118 * c / (s + 0.111 * c).powi(3),
            Backscatter::Cosine { k, n } => k * c.powf(n),
        }
    }
}

/// What the ground returns: the law, an optional per-node multiplier of sigma0 (the DEM's
/// shape, its edge values beyond it) and the DEM's masks.
#[derive(Debug, Clone, Copy)]
pub struct Ground<'a> {
    /// The backscatter law.
    pub law: Backscatter,
    /// Multiplier of every node's sigma0, row-major on the DEM, or none.
    pub strength: Option<&'a [f64]>,
    /// The DEM's masks ([`masks`]).
    pub mask: &'a [u8],
}

/// The facets: DEM nodes (i, j) for i in -border .. rows + border (the same for j), every one
/// a dx x dy facet around its node.
#[derive(Debug, Clone, Copy)]
pub struct Facets<'a, T> {
    /// The DEM and the sensor.
    pub scene: Scene<'a, T>,
    /// What the ground returns.
    pub ground: Ground<'a>,
    /// Facets added beyond every edge of the DEM.
    pub border: usize,
    /// Values summed per facet: 3 (sigma0 A, A_gamma, ground area) or 6 (with the incidence
    /// times the area, the layover area and the shadow area).
    pub values: usize,
}

/// One facet's footprint in cells ((lo, hi) in azimuth and in range) and its values.
struct Facet {
    azimuth: (f64, f64),
    range: (f64, f64),
    values: [f64; 6],
}

impl<T: Height> Facets<'_, T> {
    /// Facet (i, j) in `grid`'s cells, or None when it takes no part.
    #[inline(always)]
    fn facet(&self, i: i64, j: i64, grid: &SlantGrid) -> Option<Facet> {
        let (scene, dem) = (&self.scene, &self.scene.dem);
        let h = dem.window3(i, j);
        let node = node_at::<false>(
            &scene.view,
            scene.xy(i as f64, j as f64),
            h[1][1],
            (h[1][2] - h[1][0]) / (2.0 * dem.dx),
            (h[2][1] - h[0][1]) / (2.0 * dem.dy),
        );
        if !node.valid {
            return None;
        }
        // the corners: the mean height of the four nodes around each, in NumPy's order
        let (mut s_lo, mut s_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut r_lo, mut r_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut any_nan = false;
        for (a, b) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let z = 0.25 * (h[a][b] + h[a + 1][b] + h[a][b + 1] + h[a + 1][b + 1]);
            let (x, y) = scene.xy(i as f64 + a as f64 - 0.5, j as f64 + b as f64 - 0.5);
            let (s, g) = scene.view.horizontal(x, y);
            let above = scene.view.altitude - z;
            let r = (g * g + above * above).sqrt();
            any_nan |= r.is_nan();
            (s_lo, s_hi, r_lo, r_hi) = (s_lo.min(s), s_hi.max(s), r_lo.min(r), r_hi.max(r));
        }
        if any_nan || !(r_lo.is_finite() && r_hi.is_finite()) {
            return None;
        }
        let (ci, cj) = (
            i.clamp(0, dem.rows as i64 - 1) as usize,
            j.clamp(0, dem.cols as i64 - 1) as usize,
        );
        let own = self.ground.mask[ci * dem.cols + cj];
        let lit = own & SHADOW == 0 && node.cos_local > 0.0;
        let strength = self.ground.strength.map_or(1.0, |s| s[ci * dem.cols + cj]);
        let area = dem.dx * dem.dy;
        let (power, projected) = if lit {
            let sigma0 = self.ground.law.of_cos(node.cos_local.min(1.0)) * strength;
            (sigma0 * (area * node.norm), area * node.projected)
        } else {
            (0.0, 0.0)
        };
        let share = |bit: u8| if own & bit > 0 { area } else { 0.0 };
        let mut values = [power, projected, area, 0.0, 0.0, 0.0];
        if self.values == 6 {
            values[3..].copy_from_slice(&[
                node.local_incidence() * area,
                share(LAYOVER),
                share(SHADOW),
            ]);
        }
        let cells = |lo: f64, hi: f64, origin: f64, spacing: f64| {
            ((lo - origin) / spacing, (hi - origin) / spacing)
        };
        Some(Facet {
            azimuth: cells(s_lo, s_hi, grid.azimuth0, grid.azimuth_spacing),
            range: cells(r_lo, r_hi, grid.range0, grid.range_spacing),
            values,
        })
    }

    /// The facet columns of facet row `i` whose azimuth footprint may reach the cell rows
    /// [i0, i1) of `grid`.
    fn reaching(&self, i: i64, i0: usize, i1: usize, grid: &SlantGrid) -> std::ops::Range<i64> {
        let (scene, b) = (&self.scene, self.border as i64);
        let (j_lo, j_hi) = (-b, scene.dem.cols as i64 + b);
        let (x, y) = scene.xy(i as f64, 0.0);
        let s0 = scene.view.horizontal(x, y).0;
        let step = scene.dem.dx * scene.view.flight.0;
        let half = 0.5
            * (scene.dem.dx * scene.view.flight.0.abs() + scene.dem.dy * scene.view.flight.1.abs());
        let lo = grid.azimuth0 + (i0 as f64 - 2.0) * grid.azimuth_spacing - half;
        let hi = grid.azimuth0 + (i1 as f64 + 1.0) * grid.azimuth_spacing + half;
        if step.abs() < 1e-12 * grid.azimuth_spacing {
            return if s0 >= lo && s0 <= hi {
                j_lo..j_hi
            } else {
                0..0
            };
        }
        let (a, b) = ((lo - s0) / step, (hi - s0) / step);
        let (a, b) = (a.min(b).floor() as i64 - 1, a.max(b).ceil() as i64 + 2);
        a.max(j_lo)..b.min(j_hi).max(a.max(j_lo))
    }

    /// Add every facet's values into `totals`, the cell rows [i0, i1) laid out as
    /// (row, value, range cell), facets in row-major order.
    fn sum_block(
        &self,
        grid: &SlantGrid,
        i0: usize,
        i1: usize,
        totals: &mut [f64],
        weights: &mut Vec<(usize, f64)>,
    ) {
        let (n_r, nv, b) = (grid.n_range, self.values, self.border as i64);
        let row_len = nv * n_r;
        for i in -b..self.scene.dem.rows as i64 + b {
            for j in self.reaching(i, i0, i1, grid) {
                let Some(f) = self.facet(i, j, grid) else {
                    continue;
                };
                let (lo, hi) = f.azimuth;
                let a = floor_i64(lo).max(i0 as i64);
                let z = ceil_i64(hi)
                    .min(i1 as i64 - 1)
                    .min(grid.n_azimuth as i64 - 1);
                if a > z {
                    continue;
                }
                weights.clear();
                let (rlo, rhi) = f.range;
                for k in floor_i64(rlo).max(0)..=ceil_i64(rhi).min(n_r as i64 - 1) {
                    weights.push((k as usize, footprint_weight(rlo, rhi, k as f64)));
                }
                for row in a..=z {
                    let w_a = footprint_weight(lo, hi, row as f64);
                    if w_a <= 0.0 {
                        continue;
                    }
                    let cells = &mut totals[(row as usize - i0) * row_len..][..row_len];
                    for &(k, w_r) in weights.iter() {
                        let w = w_a * w_r;
                        if w > 0.0 {
                            for (v, value) in f.values[..nv].iter().enumerate() {
                                cells[v * n_r + k] += w * value;
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Azimuth rows of cells summed by one task.
const CHUNK: usize = 16;

/// The facet sums into `grid`'s cells, row-major (n_azimuth, values, n_range) as
/// [`super::accumulate`]'s.
pub fn accumulate<T: Height>(facets: &Facets<T>, grid: SlantGrid) -> Vec<f64> {
    let row_len = facets.values * grid.n_range;
    let mut out = vec![0.0f64; grid.n_azimuth * row_len];
    out.par_chunks_mut(CHUNK * row_len)
        .enumerate()
        .for_each_init(Vec::new, |weights, (c, totals)| {
            let i0 = c * CHUNK;
            facets.sum_block(&grid, i0, i0 + totals.len() / row_len, totals, weights);
        });
    out
}

/// The radiometric normalization of the cells (see `anisoterrain.sar.image`).
#[derive(Debug, Clone, Copy)]
pub enum Radiometry {
    /// sum(sigma0 A) / A_beta.
    Beta0,
    /// beta0 sin(phi_ref), phi_ref the look angle of the cell on the reference plane.
    Sigma0 {
        /// Altitude above the reference plane, meters.
        depth: f64,
    },
    /// sum(sigma0 A) / sum(A_gamma).
    Gamma0,
}

/// The cells of the image in `radiometry` and their illuminated area sum(A_gamma) / A_beta, as
/// float32 (n_azimuth x n_range, NaN where no facet falls), from 3-value [`Facets`]: every block
/// is summed in float64 and only its results are stored.
pub fn image_cells<T: Height>(
    facets: &Facets<T>,
    grid: SlantGrid,
    radiometry: Radiometry,
) -> (Vec<f32>, Vec<f32>) {
    let n_r = grid.n_range;
    let a_beta = grid.azimuth_spacing * grid.range_spacing;
    let sine: Vec<f64> = (0..n_r)
        .map(|k| match radiometry {
            Radiometry::Sigma0 { depth } => {
                let slant = grid.range0 + k as f64 * grid.range_spacing;
                (depth / slant).clamp(-1.0, 1.0).acos().sin()
            }
            _ => 1.0,
        })
        .collect();
    let facets = Facets {
        values: 3,
        ..*facets
    };
    let mut image = vec![0.0f32; grid.n_azimuth * n_r];
    let mut area = vec![0.0f32; grid.n_azimuth * n_r];
    image
        .par_chunks_mut(CHUNK * n_r)
        .zip(area.par_chunks_mut(CHUNK * n_r))
        .enumerate()
        .for_each_init(
            || (Vec::new(), vec![0.0f64; CHUNK * 3 * n_r]),
            |(weights, totals), (c, (image, area))| {
                let (i0, rows) = (c * CHUNK, image.len() / n_r);
                totals.fill(0.0);
                facets.sum_block(&grid, i0, i0 + rows, totals, weights);
                for r in 0..rows {
                    let t = &totals[r * 3 * n_r..][..3 * n_r];
                    for k in 0..n_r {
                        let (power, projected, cover) = (t[k], t[n_r + k], t[2 * n_r + k]);
                        let (value, lit) = if cover > 0.0 {
                            let value = match radiometry {
                                Radiometry::Beta0 => power / a_beta,
                                Radiometry::Sigma0 { .. } => power / a_beta * sine[k],
                                Radiometry::Gamma0 if projected > 0.0 => power / projected,
                                Radiometry::Gamma0 => 0.0,
                            };
                            (value, projected / a_beta)
                        } else {
                            (f64::NAN, f64::NAN)
                        };
                        image[r * n_r + k] = value as f32;
                        area[r * n_r + k] = lit as f32;
                    }
                }
            },
        );
    (image, area)
}

/// Speckle of the sampled image: the seed, the looks and the (row, col) of the DEM's node
/// (0, 0) in its world.
#[derive(Debug, Clone, Copy)]
pub struct Speckle {
    /// Seed of the speckle.
    pub seed: u64,
    /// Process number of the speckle streams.
    pub process: u64,
    /// Number of looks.
    pub looks: usize,
    /// (row, col) of node (0, 0).
    pub origin: (i64, i64),
}

/// `cells` (float32, NaN where empty) sampled at every DEM node into `out`, times the speckle
/// factor of the node when `speckle` is given; with `db`, also 10 log10 of the result into it
/// (NaN where not positive). Row-major float32 of the DEM's shape, written in place.
pub fn sample_nodes<T: Height>(
    scene: &Scene<T>,
    grid: SlantGrid,
    cells: &[f32],
    speckle: Option<Speckle>,
    (out, db): (&mut [f32], Option<&mut [f32]>),
) -> Result<()> {
    let (rows, cols) = (scene.dem.rows, scene.dem.cols);
    if cells.len() != grid.n_azimuth * grid.n_range
        || cells.is_empty()
        || out.len() != rows * cols
        || db.as_ref().is_some_and(|d| d.len() != rows * cols)
    {
        return Err(CoreError::Shape(format!(
            "cells must have {} x {} values (at least one), the outputs {rows} x {cols}",
            grid.n_azimuth, grid.n_range
        )));
    }
    if let Some(s) = speckle {
        super::check_looks(s.looks)?;
    }
    let normal = Normal::new();
    let write = |i: usize, row: &mut [f32], db_row: Option<&mut [f32]>| {
        let mut cache = speckle.map(|s| BlockCache::new(key_for_seed(s.seed), s.process));
        let mut db_row = db_row;
        for j in 0..cols {
            let (azimuth, _, slant, valid) = scene.locate(i as i64, j as i64);
            let mut value = sample_at(cells, &grid, azimuth, slant, valid);
            if let (Some(s), Some(cache)) = (speckle, cache.as_mut()) {
                let at = (s.origin.1 + j as i64, s.origin.0 + i as i64);
                value *= speckle_factor(cache, &normal, at, s.looks, 1.0 / (2 * s.looks) as f64);
            }
            row[j] = value as f32;
            if let Some(d) = db_row.as_deref_mut() {
                d[j] = if value > 0.0 {
                    (10.0 * value.log10()) as f32
                } else {
                    f32::NAN
                };
            }
        }
    };
    match db {
        Some(db) => out
            .par_chunks_mut(cols)
            .zip(db.par_chunks_mut(cols))
            .enumerate()
            .for_each(|(i, (row, db_row))| write(i, row, Some(db_row))),
        None => out
            .par_chunks_mut(cols)
            .enumerate()
            .for_each(|(i, row)| write(i, row, None)),
    }
    Ok(())
}

/// The local incidence (degrees), the slant range and the foreshortening of every DEM node,
/// row-major float32 (NaN where not valid).
pub fn node_layers<T: Height>(scene: &Scene<T>) -> [Vec<f32>; 3] {
    let (rows, cols) = (scene.dem.rows, scene.dem.cols);
    let mut layers = [
        vec![0.0f32; rows * cols],
        vec![0.0f32; rows * cols],
        vec![0.0f32; rows * cols],
    ];
    let [incidence, slant, foreshortening] = &mut layers;
    incidence
        .par_chunks_mut(cols)
        .zip(slant.par_chunks_mut(cols))
        .zip(foreshortening.par_chunks_mut(cols))
        .enumerate()
        .for_each(|(i, ((a, b), c))| {
            for j in 0..cols {
                let h = scene.dem.window3(i as i64, j as i64);
                let (zx, zy) = (
                    (h[1][2] - h[1][0]) / (2.0 * scene.dem.dx),
                    (h[2][1] - h[0][1]) / (2.0 * scene.dem.dy),
                );
                let n =
                    node_at::<false>(&scene.view, scene.xy(i as f64, j as f64), h[1][1], zx, zy);
                (a[j], b[j], c[j]) = (
                    n.local_incidence().to_degrees() as f32,
                    n.slant as f32,
                    n.foreshortening as f32,
                );
            }
        });
    layers
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(z: &[f64], n: usize) -> Scene<'_, f64> {
        Scene {
            dem: Dem::new(z, (n, n), 0, (2.0, 2.0)).unwrap(),
            view: Viewing {
                altitude: 700e3,
                look: (-0.5, 0.75f64.sqrt()),
                flight: (-(0.75f64.sqrt()), -0.5),
                centre: ((n - 1) as f64, (n - 1) as f64),
                nadir_distance: 490e3,
            },
        }
    }

    #[test]
    fn odd_reflection_is_numpys() {
        // np.pad([[0, 1, 3], [2, 5, 4], [7, 6, 9]], 1, mode="reflect", reflect_type="odd")
        let z = [0.0, 1.0, 3.0, 2.0, 5.0, 4.0, 7.0, 6.0, 9.0];
        let dem = Dem::new(&z[..], (3, 3), 0, (1.0, 1.0)).unwrap();
        assert_eq!(dem.at(-1, 1), -3.0); // 2 * 1 - 5
        assert_eq!(dem.at(1, 3), 3.0); // 2 * 4 - 5
        assert_eq!(dem.at(-1, -1), -1.0); // 2 (2 * 0 - 2) - (2 * 1 - 5)
        assert_eq!(dem.at(3, 3), 21.0); // 2 (2 * 9 - 6) - (2 * 4 - 5)
    }

    #[test]
    fn fused_accumulation_is_the_same_on_any_number_of_threads() {
        let n = 40;
        let z: Vec<f64> = (0..n * n)
            .map(|k| 30.0 * ((k % n) as f64 * 0.3).sin() + 20.0 * ((k / n) as f64 * 0.2).cos())
            .collect();
        let scene = scene(&z, n);
        let mask = vec![0u8; n * n];
        let facets = Facets {
            scene,
            ground: Ground {
                law: Backscatter::Muhleman,
                strength: None,
                mask: &mask,
            },
            border: 3,
            values: 3,
        };
        let e = extents(&scene);
        let grid = SlantGrid {
            azimuth0: e[0],
            range0: e[4],
            azimuth_spacing: 2.0,
            range_spacing: 1.1,
            n_azimuth: ((e[1] - e[0]) / 2.0) as usize + 1,
            n_range: ((e[5] - e[4]) / 1.1) as usize + 1,
        };
        let run = |threads| {
            crate::threads::with_threads(Some(threads), || accumulate(&facets, grid)).unwrap()
        };
        let one = run(1);
        assert_eq!(one, run(3));
        // the ground areas of the facets: every cell inside the scene is fully covered
        let covered: f64 = one.chunks(grid.n_range).skip(2).step_by(3).flatten().sum();
        assert!(covered > 0.9 * (n * n) as f64 * 4.0, "{covered}");
    }
}
