//! Radar geometry of DEM nodes on the ellipsoid, seen from an orbit: geodetic to ECEF, the
//! zero-Doppler time of every node (Newton on the interpolated orbit), slant range, incidence
//! on the ellipsoid, local incidence and the facet's area projected perpendicular to the line
//! of sight (the gamma area of Small 2011).
//!
//! A node's facet is the quadrilateral between the four corners half a node away, each corner
//! the bilinear mean of its four nodes (linearly extrapolated on the border); its oriented area
//! is the sum of the two triangles' cross products `(dx1 x dy1 + dx2 x dy2) / 2`, each turned
//! outward (positive dot product with the node's ECEF position), as sarsen's
//! `scene.compute_dem_oriented_area`. The gamma area is `max(0, A . s)` with `s` the unit vector
//! from the node toward the sensor at its zero-Doppler time. Every node is computed by one task
//! from fixed inputs: the results do not depend on the number of threads.

use rayon::prelude::*;

use super::orbit::{cross, dot, sub, zero_doppler, Orbit};
use crate::error::{CoreError, Result};

/// An ellipsoid of revolution: semi-major axis `a` (m) and flattening `f`.
#[derive(Debug, Clone, Copy)]
pub struct Ellipsoid {
    /// Semi-major axis, meters.
    pub a: f64,
    /// Flattening.
    pub f: f64,
}

impl Ellipsoid {
    /// ECEF of geodetic longitude and latitude (radians) and ellipsoidal height `h` (m):
    /// `((N + h) cos(lat) cos(lon), (N + h) cos(lat) sin(lon), (N (1 - e^2) + h) sin(lat))`,
    /// `N = a / sqrt(1 - e^2 sin^2(lat))`, `e^2 = f (2 - f)`.
    pub fn ecef(&self, lon: f64, lat: f64, h: f64) -> [f64; 3] {
        let e2 = self.f * (2.0 - self.f);
        let (sl, cl) = lat.sin_cos();
        let n = self.a / (1.0 - e2 * sl * sl).sqrt();
        let (so, co) = lon.sin_cos();
        [
            (n + h) * cl * co,
            (n + h) * cl * so,
            (n * (1.0 - e2) + h) * sl,
        ]
    }
}

/// The outward normal of the ellipsoid at geodetic (lon, lat), radians.
fn normal(lon: f64, lat: f64) -> [f64; 3] {
    let (sl, cl) = lat.sin_cos();
    let (so, co) = lon.sin_cos();
    [cl * co, cl * so, sl]
}

/// Per-node radar geometry on the ellipsoid (row-major, NaN where a node or its facet is missing).
#[derive(Debug, Clone, Default)]
pub struct NodeRadar {
    /// ECEF position of every node, `3 * n` values (x, y, z per node), meters.
    pub ecef: Vec<f64>,
    /// Zero-Doppler time, seconds on the orbit's time axis.
    pub azimuth_time: Vec<f64>,
    /// Slant range, meters.
    pub slant_range: Vec<f64>,
    /// Incidence on the ellipsoid (angle between its normal and the line of sight), radians.
    pub incidence: Vec<f64>,
    /// Local incidence (angle between the facet's normal and the line of sight), radians.
    pub local_incidence: Vec<f64>,
    /// Facet area projected perpendicular to the line of sight, m^2 (0 facing away).
    pub gamma_area: Vec<f64>,
    /// Facet surface area, m^2.
    pub area: Vec<f64>,
}

/// Node indices and weights of corner `c` (0 ..= n) along an axis of `n >= 2` nodes: the mean
/// of the two neighbouring nodes inside, a linear extrapolation at the ends.
#[inline(always)]
fn corner_weights(c: usize, n: usize) -> ([usize; 2], [f64; 2]) {
    if c == 0 {
        ([0, 1], [1.5, -0.5])
    } else if c == n {
        ([n - 1, n - 2], [1.5, -0.5])
    } else {
        ([c - 1, c], [0.5, 0.5])
    }
}

fn corner(ecef: &[f64], rows: usize, cols: usize, cr: usize, cc: usize) -> [f64; 3] {
    let (ri, rw) = corner_weights(cr, rows);
    let (ci, cw) = corner_weights(cc, cols);
    let mut out = [0.0; 3];
    for a in 0..2 {
        for b in 0..2 {
            let w = rw[a] * cw[b];
            let k = 3 * (ri[a] * cols + ci[b]);
            for axis in 0..3 {
                out[axis] += w * ecef[k + axis];
            }
        }
    }
    out
}

/// The oriented (outward) area vector of node (i, j)'s facet.
fn oriented_area(
    ecef: &[f64],
    rows: usize,
    cols: usize,
    i: usize,
    j: usize,
    x: [f64; 3],
) -> [f64; 3] {
    let c = |a: usize, b: usize| corner(ecef, rows, cols, a, b);
    let (c00, c01, c10, c11) = (c(i, j), c(i, j + 1), c(i + 1, j), c(i + 1, j + 1));
    let half = |v: [f64; 3]| {
        let s = dot(v, x).signum() * 0.5;
        [v[0] * s, v[1] * s, v[2] * s]
    };
    let t1 = half(cross(sub(c11, c10), sub(c11, c01)));
    let t2 = half(cross(sub(c01, c00), sub(c10, c00)));
    [t1[0] + t2[0], t1[1] + t2[1], t1[2] + t2[2]]
}

/// ECEF of every node from geodetic `lon`, `lat` (degrees) and ellipsoidal heights `h` (m).
pub fn nodes_to_ecef(
    lon: &[f64],
    lat: &[f64],
    h: &[f64],
    ellipsoid: Ellipsoid,
) -> Result<Vec<f64>> {
    let n = h.len();
    if lon.len() != n || lat.len() != n {
        return Err(CoreError::Shape(format!(
            "lon, lat and h must have the same length, got {}, {} and {n}",
            lon.len(),
            lat.len()
        )));
    }
    let mut ecef = vec![0.0; 3 * n];
    ecef.par_chunks_mut(3).enumerate().for_each(|(k, out)| {
        out.copy_from_slice(&ellipsoid.ecef(lon[k].to_radians(), lat[k].to_radians(), h[k]));
    });
    Ok(ecef)
}

/// The radar geometry of a `rows` x `cols` grid of nodes (geodetic `lon`, `lat` in degrees,
/// ellipsoidal `h` in m, row-major) seen from `orbit`; every node's Newton iteration starts
/// from the previous node's time along its row, the row's first from `guess` (s).
#[allow(clippy::too_many_arguments)]
pub fn node_radar(
    lon: &[f64],
    lat: &[f64],
    h: &[f64],
    rows: usize,
    cols: usize,
    orbit: &Orbit,
    ellipsoid: Ellipsoid,
    guess: f64,
) -> Result<NodeRadar> {
    if rows < 2 || cols < 2 || h.len() != rows * cols {
        return Err(CoreError::Shape(format!(
            "the grid must be at least 2 x 2 with rows * cols heights, got {rows} x {cols} and {}",
            h.len()
        )));
    }
    let ecef = nodes_to_ecef(lon, lat, h, ellipsoid)?;
    let n = rows * cols;
    let mut out = NodeRadar {
        azimuth_time: vec![f64::NAN; n],
        slant_range: vec![f64::NAN; n],
        incidence: vec![f64::NAN; n],
        local_incidence: vec![f64::NAN; n],
        gamma_area: vec![f64::NAN; n],
        area: vec![f64::NAN; n],
        ecef: Vec::new(),
    };
    out.azimuth_time
        .par_chunks_mut(cols)
        .zip(out.slant_range.par_chunks_mut(cols))
        .zip(out.incidence.par_chunks_mut(cols))
        .zip(out.local_incidence.par_chunks_mut(cols))
        .zip(out.gamma_area.par_chunks_mut(cols))
        .zip(out.area.par_chunks_mut(cols))
        .enumerate()
        .for_each(|(i, (((((time, range), inc), local), gamma), area))| {
            let mut t_guess = guess;
            for j in 0..cols {
                let k = i * cols + j;
                let x = [ecef[3 * k], ecef[3 * k + 1], ecef[3 * k + 2]];
                if !x.iter().all(|v| v.is_finite()) {
                    continue;
                }
                let (t, state) = zero_doppler(orbit, x, t_guess);
                t_guess = t;
                let los = sub(state.position, x);
                let r = dot(los, los).sqrt();
                let s = [los[0] / r, los[1] / r, los[2] / r];
                time[j] = t;
                range[j] = r;
                let up = normal(lon[k].to_radians(), lat[k].to_radians());
                inc[j] = dot(up, s).clamp(-1.0, 1.0).acos();
                let facet = oriented_area(&ecef, rows, cols, i, j, x);
                let size = dot(facet, facet).sqrt();
                let projected = dot(facet, s);
                area[j] = size;
                gamma[j] = if projected.is_nan() {
                    f64::NAN
                } else {
                    projected.max(0.0)
                };
                local[j] = (projected / size).clamp(-1.0, 1.0).acos();
            }
        });
    out.ecef = ecef;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const WGS84: Ellipsoid = Ellipsoid {
        a: 6378137.0,
        f: 1.0 / 298.257223563,
    };

    #[test]
    fn ecef_of_known_points() {
        let p = WGS84.ecef(0.0, 0.0, 0.0);
        assert!((p[0] - 6378137.0).abs() < 1e-6 && p[1].abs() < 1e-6 && p[2].abs() < 1e-6);
        // the pole: b = a (1 - f)
        let q = WGS84.ecef(0.0, std::f64::consts::FRAC_PI_2, 100.0);
        assert!((q[2] - (6378137.0 * (1.0 - 1.0 / 298.257223563) + 100.0)).abs() < 1e-6);
    }

    #[test]
    fn a_flat_facet_seen_from_its_zenith_has_its_whole_area() {
        // a 3 x 3 grid of nodes 1e-4 degrees apart at the equator, a sensor 700 km straight
        // above the centre moving north: gamma area = surface area, local incidence 0
        let step = 1e-4;
        let (mut lon, mut lat) = (vec![], vec![]);
        for i in 0..3 {
            for j in 0..3 {
                lon.push((j as f64 - 1.0) * step);
                lat.push((i as f64 - 1.0) * step);
            }
        }
        let h = vec![0.0; 9];
        let r = 6378137.0 + 700e3;
        let times = [-10.0, 0.0, 10.0];
        let v = 7500.0;
        let mut p = vec![];
        let mut vel = vec![];
        for t in times {
            p.extend([r, 0.0, v * t]);
            vel.extend([0.0, 0.0, v]);
        }
        let orbit = Orbit::new(&times, &p, &vel).unwrap();
        let g = node_radar(&lon, &lat, &h, 3, 3, &orbit, WGS84, 0.0).unwrap();
        assert!(g.azimuth_time[4].abs() < 1e-9);
        assert!((g.slant_range[4] - 700e3).abs() < 1e-6);
        assert!(g.incidence[4].abs() < 1e-6 && g.local_incidence[4].abs() < 1e-3);
        // 1e-4 degrees of longitude and latitude at the equator: 11.132 m x 11.057 m
        let expected = (6378137.0 * step.to_radians()) * (6335439.327 * step.to_radians());
        assert!((g.area[4] / expected - 1.0).abs() < 1e-4, "{}", g.area[4]);
        assert!((g.gamma_area[4] / g.area[4] - 1.0).abs() < 1e-6);
    }
}
