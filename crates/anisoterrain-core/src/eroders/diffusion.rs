//! Hillslope diffusion, dh/dt = div(Kd grad h), by the alternating-direction implicit (ADI)
//! scheme of Peaceman & Rachford (1955), with fixed-value borders: linear
//! ([`LinearDiffusion`]), and nonlinear with a critical slope ([`NonlinearDiffusion`], whose
//! documentation gives its scheme).
//!
//! One step of `dt` years is two half steps of `dt / 2`, each implicit along one axis and
//! explicit along the other:
//!
//! ```text
//!   (1 - dt/2 Lx) h* = (1 + dt/2 Ly) h       every interior row: a tridiagonal system along it
//!   (1 - dt/2 Ly) h' = (1 + dt/2 Lx) h*      every interior column: one along it
//! ```
//!
//! where `Lx h = [Kd(c+1/2) (h(c+1) - h(c)) - Kd(c-1/2) (h(c) - h(c-1))] / dx^2` (likewise `Ly`
//! with `dy`), and the face diffusivities are the means of the two nodes' `Kd(c+1/2) =
//! (Kd(c) + Kd(c+1)) / 2`; with a uniform `Kd` this is `Kd` times the 5-point Laplacian. The
//! tridiagonal systems are solved by the Thomas algorithm. The first and last row and column
//! keep their heights (Dirichlet borders).
//!
//! The scheme is second order in time and space and unconditionally stable: for uniform `Kd`
//! the Fourier mode of discrete-Laplacian eigenvalues `lx`, `ly` is multiplied by
//!
//! ```text
//!   g = (1 + dt/2 Kd lx) (1 + dt/2 Kd ly) / ((1 - dt/2 Kd lx) (1 - dt/2 Kd ly)),  |g| < 1,
//! ```
//!
//! (`lx = -4 sin^2(theta_x / 2) / dx^2 < 0`). The modes whose `dt/2 Kd |l|` exceeds 1 change
//! sign each step while they decay: very long steps damp the shortest wavelengths slowly.
//!
//! # Conventions
//!
//! The coefficients, their order of operations and the Thomas recurrence are those of
//! fastscapelib's `DiffusionADIEroder`, so the two agree to rounding.
//!
//! # Determinism and memory
//!
//! Each row's (each column's) system is solved by one task with the same operations whatever
//! the number of threads: the result is the same bits for any thread count. Beyond the heights
//! (updated in place) the step uses one more DEM-sized array, and small per-task buffers.

use rayon::prelude::*;

use super::field::{Domain, Field};
use super::raster::Raster;
use crate::error::{CoreError, Result};

/// Rows whose systems one task solves together, interleaved so that their recurrences overlap.
const ROW_GROUP: usize = 4;
/// Columns per task of the column sweep.
const COLUMN_BLOCK: usize = 256;

/// Linear diffusion on a raster: its geometry and diffusivity `Kd` (m^2/yr, >= 0).
#[derive(Debug, Clone, Copy)]
pub struct LinearDiffusion<'a> {
    raster: Raster,
    k: Field<'a>,
}

impl<'a> LinearDiffusion<'a> {
    /// Diffusivity `k` (m^2/yr, finite and >= 0, uniform or one per node) on `raster`.
    pub fn new(raster: Raster, k: Field<'a>) -> Result<Self> {
        k.check("k", raster.nodes(), Domain::NonNegative)?;
        Ok(LinearDiffusion { raster, k })
    }

    /// One ADI step of `dt` years (finite, >= 0) on `heights` (m, row-major, updated in place;
    /// finite). On error `heights` is untouched.
    pub fn erode(&self, heights: &mut [f64], dt: f64) -> Result<()> {
        self.raster.check_len("heights", heights.len())?;
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(CoreError::invalid("dt", "finite and >= 0", dt));
        }
        Field::per_node(heights).check_values("heights", Domain::Finite)?;
        let (rows, cols) = (self.raster.rows(), self.raster.cols());
        if rows < 3 || cols < 3 {
            // Every node is on the border.
            return Ok(());
        }
        let (dx, dy) = (self.raster.dx(), self.raster.dy());
        let mut scratch = vec![0.0f64; heights.len()];
        match self.k.as_uniform() {
            Some(k) => {
                let f = Uniform {
                    fy: k * 0.5 / (dy * dy),
                    fx: k * 0.5 / (dx * dx),
                };
                adi_step(&f, rows, cols, dt, heights, &mut scratch);
            }
            None => {
                let f = PerNode {
                    k: self.k,
                    cols,
                    fy: 0.25 / (dy * dy),
                    fx: 0.25 / (dx * dx),
                };
                adi_step(&f, rows, cols, dt, heights, &mut scratch);
            }
        }
        Ok(())
    }
}

/// The largest `(S / Sc)^2` the nonlinear diffusivity uses: slopes at or above
/// `sqrt(MAX_RATIO) Sc` diffuse with `Kd / (1 - MAX_RATIO)`, 100 times the linear `Kd`.
pub const MAX_RATIO: f64 = 0.99;

/// Nonlinear hillslope diffusion (Roering, Kirchner & Dietrich 1999): the flux across each face
/// is `q = Kd S / (1 - (S / Sc)^2)`, `S` the slope across the face, `Sc` the critical slope.
///
/// Scheme: one ADI step (the same two half steps as [`LinearDiffusion`]) with the face
/// diffusivities `Kd_face / (1 - min((S / Sc)^2, MAX_RATIO))` frozen at the heights of the
/// step's start (a lagged-coefficient, semi-implicit step: one Picard iteration), where
/// `Kd_face` is the mean of the two nodes' `Kd` and `S = |h_j - h_i| / d` is the slope along
/// the face's axis. With the coefficients frozen the step is the linear ADI step of a
/// positive, variable diffusivity: it stays stable at long steps, and the cap keeps the
/// systems well conditioned where slopes reach `Sc` (there the flux grows 100-fold instead of
/// without bound). A uniform slope is a steady state, as for the continuous equation.
///
/// Memory: three DEM-sized arrays beyond the heights (the two axes' face diffusivities and
/// the ADI scratch).
#[derive(Debug, Clone, Copy)]
pub struct NonlinearDiffusion<'a> {
    raster: Raster,
    k: Field<'a>,
    critical_slope: f64,
}

impl<'a> NonlinearDiffusion<'a> {
    /// Diffusivity `k` (m^2/yr, finite and >= 0, uniform or per node) and critical slope
    /// `critical_slope` (dimensionless, finite and > 0) on `raster`.
    pub fn new(raster: Raster, k: Field<'a>, critical_slope: f64) -> Result<Self> {
        k.check("k", raster.nodes(), Domain::NonNegative)?;
        if !(critical_slope.is_finite() && critical_slope > 0.0) {
            return Err(CoreError::invalid(
                "critical_slope",
                "finite and > 0",
                critical_slope,
            ));
        }
        Ok(NonlinearDiffusion {
            raster,
            k,
            critical_slope,
        })
    }

    /// One step of `dt` years (finite, >= 0) on `heights` (m, row-major, finite; updated in
    /// place; borders fixed). On error `heights` is untouched.
    pub fn erode(&self, heights: &mut [f64], dt: f64) -> Result<()> {
        self.raster.check_len("heights", heights.len())?;
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(CoreError::invalid("dt", "finite and >= 0", dt));
        }
        Field::per_node(heights).check_values("heights", Domain::Finite)?;
        let (rows, cols) = (self.raster.rows(), self.raster.cols());
        if rows < 3 || cols < 3 {
            return Ok(());
        }
        let (dx, dy) = (self.raster.dx(), self.raster.dy());
        // kx[i]: the face between node i and its right neighbour; ky[i]: between i and the
        // node below.
        let mut kx = vec![0.0f64; heights.len()];
        let mut ky = vec![0.0f64; heights.len()];
        let h: &[f64] = heights;
        let inverse_sc2 = 1.0 / (self.critical_slope * self.critical_slope);
        let face = |ka: f64, kb: f64, drop: f64, d: f64| {
            let slope = drop / d;
            let ratio = (slope * slope * inverse_sc2).min(MAX_RATIO);
            0.5 * (ka + kb) / (1.0 - ratio)
        };
        kx.par_chunks_mut(cols)
            .zip(ky.par_chunks_mut(cols))
            .enumerate()
            .for_each(|(r, (kxr, kyr))| {
                for c in 0..cols {
                    let i = r * cols + c;
                    if c + 1 < cols {
                        kxr[c] = face(self.k.at(i), self.k.at(i + 1), h[i + 1] - h[i], dx);
                    }
                    if r + 1 < rows {
                        kyr[c] = face(self.k.at(i), self.k.at(i + cols), h[i + cols] - h[i], dy);
                    }
                }
            });
        let f = Faces {
            kx: &kx,
            ky: &ky,
            cols,
            fx: 0.5 / (dx * dx),
            fy: 0.5 / (dy * dy),
        };
        let mut scratch = vec![0.0f64; heights.len()];
        adi_step(&f, rows, cols, dt, heights, &mut scratch);
        Ok(())
    }
}

/// Diffusivities given per face: `kx[i]` between node `i` and `i + 1`, `ky[i]` between `i`
/// and `i + cols` (`fx = 1 / (2 dx^2)`, `fy = 1 / (2 dy^2)`).
struct Faces<'a> {
    kx: &'a [f64],
    ky: &'a [f64],
    cols: usize,
    fx: f64,
    fy: f64,
}

impl Factors for Faces<'_> {
    #[inline(always)]
    fn x(&self, r: usize, c: usize) -> [f64; 3] {
        let i = r * self.cols + c;
        let (lo, hi) = (self.kx[i - 1] * self.fx, self.kx[i] * self.fx);
        [lo, 0.5 * (lo + hi), hi]
    }

    #[inline(always)]
    fn y(&self, r: usize, c: usize) -> [f64; 3] {
        let i = r * self.cols + c;
        let (lo, hi) = (self.ky[i - self.cols] * self.fy, self.ky[i] * self.fy);
        [lo, 0.5 * (lo + hi), hi]
    }
}

/// The three coefficients `(f0, f1, f2)` of an interior node along each axis: `Kd / (2 d^2)`
/// at the lower face, the mean of the two faces, the upper face.
trait Factors: Sync {
    /// Along the columns' axis (x, between columns `c - 1`, `c`, `c + 1`).
    fn x(&self, r: usize, c: usize) -> [f64; 3];
    /// Along the rows' axis (y, between rows `r - 1`, `r`, `r + 1`).
    fn y(&self, r: usize, c: usize) -> [f64; 3];
}

/// Uniform `Kd`: every coefficient is `Kd / (2 d^2)`.
struct Uniform {
    fx: f64,
    fy: f64,
}

impl Factors for Uniform {
    #[inline(always)]
    fn x(&self, _: usize, _: usize) -> [f64; 3] {
        [self.fx; 3]
    }

    #[inline(always)]
    fn y(&self, _: usize, _: usize) -> [f64; 3] {
        [self.fy; 3]
    }
}

/// `Kd` per node: face values are node means (`fx = 1 / (4 dx^2)`, `fy = 1 / (4 dy^2)`).
struct PerNode<'a> {
    k: Field<'a>,
    cols: usize,
    fx: f64,
    fy: f64,
}

impl PerNode<'_> {
    #[inline(always)]
    fn three(f: f64, lo: f64, mid: f64, hi: f64) -> [f64; 3] {
        [
            f * (lo + mid),
            f / 2.0 * (lo + 2.0 * mid + hi),
            f * (mid + hi),
        ]
    }
}

impl Factors for PerNode<'_> {
    #[inline(always)]
    fn x(&self, r: usize, c: usize) -> [f64; 3] {
        let i = r * self.cols + c;
        Self::three(self.fx, self.k.at(i - 1), self.k.at(i), self.k.at(i + 1))
    }

    #[inline(always)]
    fn y(&self, r: usize, c: usize) -> [f64; 3] {
        let i = r * self.cols + c;
        let w = self.cols;
        Self::three(self.fy, self.k.at(i - w), self.k.at(i), self.k.at(i + w))
    }
}

/// The tridiagonal row `(lower, diag, upper)` of an interior node from its implicit-axis
/// coefficients.
#[inline(always)]
fn implicit(f: [f64; 3], dt: f64) -> (f64, f64, f64) {
    (-(f[0] * dt), 1.0 + 2.0 * f[1] * dt, -(f[2] * dt))
}

/// The explicit half step at a node from its explicit-axis coefficients and its two
/// neighbours along that axis.
#[inline(always)]
fn explicit(f: [f64; 3], dt: f64, lo: f64, mid: f64, hi: f64) -> f64 {
    (1.0 - 2.0 * f[1] * dt) * mid + f[0] * lo * dt + f[2] * hi * dt
}

/// Both half steps: rows into `scratch`, then columns back into `heights`.
fn adi_step<F: Factors>(
    f: &F,
    rows: usize,
    cols: usize,
    dt: f64,
    heights: &mut [f64],
    scratch: &mut [f64],
) {
    sweep_rows(f, rows, cols, dt, heights, scratch);
    explicit_x(f, rows, cols, dt, scratch, heights);
    sweep_columns(f, rows, cols, dt, heights, scratch);
}

/// First half step: `out` = the solution of every interior row's system (implicit in x,
/// explicit in y from `h`); the border rows and columns of `out` are those of `h`.
fn sweep_rows<F: Factors>(f: &F, rows: usize, cols: usize, dt: f64, h: &[f64], out: &mut [f64]) {
    let last = (rows - 1) * cols;
    out[..cols].copy_from_slice(&h[..cols]);
    out[last..].copy_from_slice(&h[last..]);
    out[cols..last]
        .par_chunks_mut(ROW_GROUP * cols)
        .enumerate()
        .for_each(|(g, out)| {
            let r0 = 1 + g * ROW_GROUP;
            let lanes = out.len() / cols;
            let mut gam = vec![0.0f64; lanes * cols];
            // Column 0 is fixed: lower = upper = 0, diag = 1, so bet = 1 and the solution is h.
            let mut bet = [1.0f64; ROW_GROUP];
            let mut upper = [0.0f64; ROW_GROUP];
            for l in 0..lanes {
                out[l * cols] = h[(r0 + l) * cols];
            }
            for c in 1..cols {
                for l in 0..lanes {
                    let r = r0 + l;
                    let i = r * cols + c;
                    let (lower, diag, up, rhs) = if c == cols - 1 {
                        (0.0, 1.0, 0.0, h[i])
                    } else {
                        let (lower, diag, up) = implicit(f.x(r, c), dt);
                        let rhs = explicit(f.y(r, c), dt, h[i - cols], h[i], h[i + cols]);
                        (lower, diag, up, rhs)
                    };
                    let gm = upper[l] / bet[l];
                    gam[l * cols + c] = gm;
                    bet[l] = diag - lower * gm;
                    out[l * cols + c] = (rhs - lower * out[l * cols + c - 1]) / bet[l];
                    upper[l] = up;
                }
            }
            for c in (0..cols - 1).rev() {
                for l in 0..lanes {
                    out[l * cols + c] -= gam[l * cols + c + 1] * out[l * cols + c + 1];
                }
            }
        });
}

/// The explicit part of the second half step: `rhs` (which holds `h*`'s border values
/// already, being the heights) gets `(1 + dt/2 Lx) h*` at every interior node.
fn explicit_x<F: Factors>(f: &F, rows: usize, cols: usize, dt: f64, star: &[f64], rhs: &mut [f64]) {
    let last = (rows - 1) * cols;
    rhs[cols..last]
        .par_chunks_mut(cols)
        .zip(star[cols..last].par_chunks(cols))
        .enumerate()
        .for_each(|(j, (out, s))| {
            let r = j + 1;
            for c in 1..cols - 1 {
                out[c] = explicit(f.x(r, c), dt, s[c - 1], s[c], s[c + 1]);
            }
        });
}

/// Second half step: every interior column's system (implicit in y), solved in place in `h`
/// (which holds the right-hand sides); `gam` is scratch for the Thomas multipliers. Columns are
/// split in blocks, one task each; within a block the recurrence runs down the rows with the
/// block's columns side by side.
fn sweep_columns<F: Factors>(
    f: &F,
    rows: usize,
    cols: usize,
    dt: f64,
    h: &mut [f64],
    gam: &mut [f64],
) {
    let interior = cols - 2;
    let blocks = interior.div_ceil(COLUMN_BLOCK);
    let mut h_parts: Vec<Vec<&mut [f64]>> = (0..blocks).map(|_| Vec::with_capacity(rows)).collect();
    let mut g_parts: Vec<Vec<&mut [f64]>> = (0..blocks).map(|_| Vec::with_capacity(rows)).collect();
    for (hr, gr) in h.chunks_mut(cols).zip(gam.chunks_mut(cols)) {
        let (mut hr, mut gr) = (&mut hr[1..cols - 1], &mut gr[1..cols - 1]);
        for b in 0..blocks {
            let w = COLUMN_BLOCK.min(hr.len());
            let (hp, ht) = std::mem::take(&mut hr).split_at_mut(w);
            let (gp, gt) = std::mem::take(&mut gr).split_at_mut(w);
            h_parts[b].push(hp);
            g_parts[b].push(gp);
            hr = ht;
            gr = gt;
        }
    }
    h_parts
        .into_par_iter()
        .zip(g_parts)
        .enumerate()
        .for_each(|(b, (mut hs, mut gs))| {
            let c0 = 1 + b * COLUMN_BLOCK;
            let w = hs[0].len();
            // Row 0 is fixed: bet = 1, the solution is the right-hand side, upper = 0.
            let mut bet = vec![1.0f64; w];
            let mut upper = vec![0.0f64; w];
            for r in 1..rows {
                let (done, rest) = hs.split_at_mut(r);
                let (prev, cur) = (&done[r - 1], &mut rest[0]);
                let g = &mut gs[r];
                for j in 0..w {
                    let (lower, diag, up) = if r == rows - 1 {
                        (0.0, 1.0, 0.0)
                    } else {
                        implicit(f.y(r, c0 + j), dt)
                    };
                    let gm = upper[j] / bet[j];
                    g[j] = gm;
                    bet[j] = diag - lower * gm;
                    cur[j] = (cur[j] - lower * prev[j]) / bet[j];
                    upper[j] = up;
                }
            }
            for r in (0..rows - 1).rev() {
                let (head, tail) = hs.split_at_mut(r + 1);
                let (cur, next) = (&mut head[r], &tail[0]);
                let g = &gs[r + 1];
                for j in 0..w {
                    cur[j] -= g[j] * next[j];
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The sine mode sin(p pi r / (R-1)) sin(q pi c / (C-1)) with zero borders is an
    /// eigenvector of both half steps: one step multiplies it by the exact ADI factor.
    #[test]
    fn sine_mode_decays_by_the_adi_factor() {
        let (rows, cols, dx, dy, k) = (33, 41, 7.0, 11.0, 3.0);
        let raster = Raster::new(rows, cols, dx, dy).unwrap();
        for (p, q, dt) in [(1.0, 1.0, 10.0), (3.0, 5.0, 100.0), (7.0, 2.0, 1.0e5)] {
            let mode = |r: usize, c: usize| {
                if r == 0 || c == 0 || r == rows - 1 || c == cols - 1 {
                    0.0
                } else {
                    (p * PI * r as f64 / (rows - 1) as f64).sin()
                        * (q * PI * c as f64 / (cols - 1) as f64).sin()
                }
            };
            let mut h: Vec<f64> = (0..rows * cols).map(|i| mode(i / cols, i % cols)).collect();
            LinearDiffusion::new(raster, Field::uniform(k))
                .unwrap()
                .erode(&mut h, dt)
                .unwrap();
            let lx = -4.0 / (dx * dx) * (q * PI / (2.0 * (cols - 1) as f64)).sin().powi(2);
            let ly = -4.0 / (dy * dy) * (p * PI / (2.0 * (rows - 1) as f64)).sin().powi(2);
            let (ax, ay) = (0.5 * dt * k * lx, 0.5 * dt * k * ly);
            let g = (1.0 + ax) * (1.0 + ay) / ((1.0 - ax) * (1.0 - ay));
            assert!(g.abs() < 1.0);
            // Rounding grows with the systems' condition number, about 1 + |ax| + |ay|.
            let tol = 1e-14 * (1.0 + ax.abs() + ay.abs());
            for (i, &v) in h.iter().enumerate() {
                let expect = g * mode(i / cols, i % cols);
                assert!(
                    (v - expect).abs() < tol,
                    "p {p} q {q} dt {dt} node {i}: {v} vs {expect}"
                );
            }
        }
    }

    /// Borders keep their heights; a plane (harmonic) is a steady state; a uniform per-node Kd
    /// gives the uniform result to rounding.
    #[test]
    fn borders_fixed_planes_steady_per_node_consistent() {
        let (rows, cols) = (20, 300);
        let raster = Raster::new(rows, cols, 2.0, 3.0).unwrap();
        let plane: Vec<f64> = (0..rows * cols)
            .map(|i| 5.0 + 0.3 * (i / cols) as f64 - 0.2 * (i % cols) as f64)
            .collect();
        let mut h = plane.clone();
        LinearDiffusion::new(raster, Field::uniform(2.0))
            .unwrap()
            .erode(&mut h, 50.0)
            .unwrap();
        for (a, b) in h.iter().zip(&plane) {
            assert!((a - b).abs() < 1e-11);
        }
        let rough: Vec<f64> = (0..rows * cols)
            .map(|i| ((i * 7919) % 101) as f64)
            .collect();
        let ks = vec![2.0; rows * cols];
        let mut a = rough.clone();
        let mut b = rough.clone();
        LinearDiffusion::new(raster, Field::uniform(2.0))
            .unwrap()
            .erode(&mut a, 7.0)
            .unwrap();
        LinearDiffusion::new(raster, Field::per_node(&ks))
            .unwrap()
            .erode(&mut b, 7.0)
            .unwrap();
        for i in 0..rows * cols {
            let (r, c) = (i / cols, i % cols);
            if r == 0 || c == 0 || r == rows - 1 || c == cols - 1 {
                assert_eq!(a[i], rough[i]);
                assert_eq!(b[i], rough[i]);
            }
            assert!((a[i] - b[i]).abs() < 1e-12 * 100.0, "{i}");
        }
        assert!(a != rough);
    }

    /// With a critical slope far above every slope the nonlinear step is the linear one (to
    /// rounding: the face means are formed in another order).
    #[test]
    fn nonlinear_tends_to_linear_for_a_large_critical_slope() {
        let (rows, cols) = (23, 31);
        let raster = Raster::new(rows, cols, 4.0, 6.0).unwrap();
        let start: Vec<f64> = (0..rows * cols)
            .map(|i| ((i * 2654435761) % 997) as f64 * 0.01)
            .collect();
        let ks: Vec<f64> = (0..rows * cols)
            .map(|i| 0.5 + (i % 7) as f64 * 0.1)
            .collect();
        for k in [Field::uniform(0.8), Field::per_node(&ks)] {
            let mut a = start.clone();
            let mut b = start.clone();
            LinearDiffusion::new(raster, k)
                .unwrap()
                .erode(&mut a, 30.0)
                .unwrap();
            NonlinearDiffusion::new(raster, k, 1e9)
                .unwrap()
                .erode(&mut b, 30.0)
                .unwrap();
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-12, "{x} {y}");
            }
        }
    }

    /// A uniform slope below, near and above the critical slope is a steady state; steep
    /// relief relaxes faster than linearly and stays bounded at long steps.
    #[test]
    fn nonlinear_keeps_planes_and_speeds_up_steep_slopes() {
        let (rows, cols, dx) = (15, 40, 2.0);
        let raster = Raster::new(rows, cols, dx, dx).unwrap();
        let sc = 0.6;
        for slope in [0.1, 0.55, 0.8] {
            let plane: Vec<f64> = (0..rows * cols)
                .map(|i| slope * dx * (i % cols) as f64)
                .collect();
            let mut h = plane.clone();
            NonlinearDiffusion::new(raster, Field::uniform(0.3), sc)
                .unwrap()
                .erode(&mut h, 1e4)
                .unwrap();
            for (a, b) in h.iter().zip(&plane) {
                assert!((a - b).abs() < 1e-9, "slope {slope}: {a} vs {b}");
            }
        }
        // A tent: ridge in the middle column, slopes 0.5 on both sides.
        let tent: Vec<f64> = (0..rows * cols)
            .map(|i| 40.0 - 0.5 * dx * ((i % cols) as f64 - 20.0).abs())
            .collect();
        let mut linear = tent.clone();
        let mut nonlinear = tent.clone();
        LinearDiffusion::new(raster, Field::uniform(0.3))
            .unwrap()
            .erode(&mut linear, 5.0)
            .unwrap();
        NonlinearDiffusion::new(raster, Field::uniform(0.3), sc)
            .unwrap()
            .erode(&mut nonlinear, 5.0)
            .unwrap();
        let ridge = 7 * cols + 20;
        assert!(tent[ridge] - nonlinear[ridge] > 1.5 * (tent[ridge] - linear[ridge]));
        let mut long = tent.clone();
        NonlinearDiffusion::new(raster, Field::uniform(0.3), sc)
            .unwrap()
            .erode(&mut long, 1e7)
            .unwrap();
        assert!(long.iter().all(|v| v.is_finite() && *v > -1.0 && *v < 41.0));
        assert!(NonlinearDiffusion::new(raster, Field::uniform(0.3), 0.0).is_err());
    }

    /// Kd = 0 everywhere (per node) leaves every height as it was, however long the step.
    #[test]
    fn zero_diffusivity_freezes_its_region() {
        let (rows, cols) = (9, 12);
        let raster = Raster::new(rows, cols, 1.0, 1.0).unwrap();
        let ks = vec![0.0; rows * cols];
        let start: Vec<f64> = (0..rows * cols).map(|i| (i % 5) as f64).collect();
        let mut h = start.clone();
        LinearDiffusion::new(raster, Field::per_node(&ks))
            .unwrap()
            .erode(&mut h, 1e3)
            .unwrap();
        assert_eq!(h, start);
    }

    /// Same bits for every thread count, including blocks of the column sweep that are not
    /// full.
    #[test]
    fn thread_count_does_not_change_the_bits() {
        let (rows, cols) = (67, 601);
        let raster = Raster::new(rows, cols, 1.5, 1.0).unwrap();
        let start: Vec<f64> = (0..rows * cols)
            .map(|i| ((i * 2654435761) % 1000) as f64 * 0.01)
            .collect();
        let ks: Vec<f64> = (0..rows * cols).map(|i| 0.5 + (i % 3) as f64).collect();
        for k in [Field::uniform(1.3), Field::per_node(&ks)] {
            let run = |threads| {
                let mut h = start.clone();
                crate::threads::with_threads(Some(threads), || {
                    LinearDiffusion::new(raster, k).unwrap().erode(&mut h, 20.0)
                })
                .unwrap()
                .unwrap();
                h
            };
            let one = run(1);
            assert_eq!(one, run(2));
            assert_eq!(one, run(5));
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let raster = Raster::new(4, 5, 1.0, 1.0).unwrap();
        let d = LinearDiffusion::new(raster, Field::uniform(1.0)).unwrap();
        let mut h = vec![1.0; 20];
        assert!(d.erode(&mut h[..19], 1.0).is_err());
        assert!(d.erode(&mut h, f64::NAN).is_err());
        h[3] = f64::NAN;
        assert!(d
            .erode(&mut h, 1.0)
            .unwrap_err()
            .to_string()
            .contains("at node 3"));
        assert!(LinearDiffusion::new(raster, Field::uniform(-1.0)).is_err());
        assert!(LinearDiffusion::new(raster, Field::per_node(&[1.0; 3])).is_err());
    }
}
