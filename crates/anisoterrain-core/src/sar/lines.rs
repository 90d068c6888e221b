//! Layover and shadow seen from an orbit: range lines (lines of constant zero-Doppler time)
//! resampled on the DEM and scanned near to far (Kropatsch & Strobl 1990), every node taking
//! the mask of its nearest sample.
//!
//! The lines are laid in the grid's index space (row, col): the zero-Doppler time `t` and the
//! slant range `R` of the nodes are fitted by planes `t ~ t0 + g_t . p`, `R ~ R0 + g_R . p`
//! (least squares over the valid nodes); a range line runs along `b`, perpendicular to `g_t`
//! and pointing to increasing range, and the lines follow each other along `a`, perpendicular
//! to `g_R`; both steps are half a node. Sample `(k, m)` sits at `p = k a + m b`; its ECEF
//! position is the bilinear mean of the four nodes around it (NaN outside the grid or next to a
//! missing node). Every line is seen from the sensor at the zero-Doppler time of its middle
//! valid sample: the slant range `R = |x - P|` and the look angle at the sensor
//! `acos(-P . (x - P) / (|P| R))` of each sample feed [`super::scan_line`].

use rayon::prelude::*;

use super::orbit::{dot, sub, zero_doppler, Orbit};
use super::scan_line;
use crate::error::{CoreError, Result};

/// Least-squares plane `v ~ c + g_r row + g_c col` over the finite values: (g_r, g_c).
fn plane_gradient(values: &[f64], rows: usize, cols: usize) -> Option<(f64, f64)> {
    let mut s = [0.0f64; 9]; // n, r, c, rr, cc, rc, v, rv, cv
    for i in 0..rows {
        for j in 0..cols {
            let v = values[i * cols + j];
            if v.is_finite() {
                let (r, c) = (i as f64, j as f64);
                for (acc, add) in
                    s.iter_mut()
                        .zip([1.0, r, c, r * r, c * c, r * c, v, r * v, c * v])
                {
                    *acc += add;
                }
            }
        }
    }
    let n = s[0];
    if n < 3.0 {
        return None;
    }
    let (mr, mc, mv) = (s[1] / n, s[2] / n, s[6] / n);
    let (srr, scc, src) = (s[3] - n * mr * mr, s[4] - n * mc * mc, s[5] - n * mr * mc);
    let (srv, scv) = (s[7] - n * mr * mv, s[8] - n * mc * mv);
    let det = srr * scc - src * src;
    if det.abs() <= 0.0 || det.is_nan() {
        return None;
    }
    Some(((srv * scc - scv * src) / det, (scv * srr - srv * src) / det))
}

fn half_step(direction: (f64, f64)) -> (f64, f64) {
    let norm = direction.0.hypot(direction.1);
    (0.5 * direction.0 / norm, 0.5 * direction.1 / norm)
}

fn bilinear3(ecef: &[f64], rows: usize, cols: usize, row: f64, col: f64) -> [f64; 3] {
    if !(row >= 0.0 && col >= 0.0 && row <= (rows - 1) as f64 && col <= (cols - 1) as f64) {
        return [f64::NAN; 3];
    }
    let i = (row.floor() as usize).min(rows - 2);
    let j = (col.floor() as usize).min(cols - 2);
    let (fr, fc) = (row - i as f64, col - j as f64);
    let mut out = [0.0; 3];
    for (a, b, w) in [
        (i, j, (1.0 - fr) * (1.0 - fc)),
        (i, j + 1, (1.0 - fr) * fc),
        (i + 1, j, fr * (1.0 - fc)),
        (i + 1, j + 1, fr * fc),
    ] {
        for axis in 0..3 {
            out[axis] += w * ecef[3 * (a * cols + b) + axis];
        }
    }
    out
}

/// Layover (1) and shadow (2) mask of every node of a `rows` x `cols` grid, from the nodes'
/// ECEF positions (`3 n`, NaN where missing) and their zero-Doppler times and slant ranges.
pub fn orbit_masks(
    ecef: &[f64],
    azimuth_time: &[f64],
    slant_range: &[f64],
    rows: usize,
    cols: usize,
    orbit: &Orbit,
) -> Result<Vec<u8>> {
    let n = rows * cols;
    if rows < 2
        || cols < 2
        || ecef.len() != 3 * n
        || azimuth_time.len() != n
        || slant_range.len() != n
    {
        return Err(CoreError::Shape(format!(
            "ecef, azimuth_time and slant_range must cover a grid of at least 2 x 2 nodes, {rows} x {cols} here"
        )));
    }
    let (Some(gt), Some(gr)) = (
        plane_gradient(azimuth_time, rows, cols),
        plane_gradient(slant_range, rows, cols),
    ) else {
        return Err(CoreError::Shape(
            "the masks need at least 3 valid nodes not on one line".into(),
        ));
    };
    let mut b = half_step((gt.1, -gt.0));
    if b.0 * gr.0 + b.1 * gr.1 < 0.0 {
        b = (-b.0, -b.1);
    }
    let mut a = half_step((gr.1, -gr.0));
    if a.0 * gt.0 + a.1 * gt.1 < 0.0 {
        a = (-a.0, -a.1);
    }
    // p = k a + m b  =>  (k, m) = inverse [a b] p
    let det = a.0 * b.1 - a.1 * b.0;
    if det.abs() <= 1e-12 || det.is_nan() {
        return Err(CoreError::Shape(
            "range and azimuth are parallel on this grid".into(),
        ));
    }
    let inverse = |p: (f64, f64)| ((b.1 * p.0 - b.0 * p.1) / det, (a.0 * p.1 - a.1 * p.0) / det);
    let corners = [
        (0.0, 0.0),
        ((rows - 1) as f64, 0.0),
        (0.0, (cols - 1) as f64),
        ((rows - 1) as f64, (cols - 1) as f64),
    ];
    let (mut k0, mut k1, mut m0, mut m1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in corners {
        let (k, m) = inverse(p);
        (k0, k1, m0, m1) = (k0.min(k), k1.max(k), m0.min(m), m1.max(m));
    }
    let (k0, m0) = (k0.floor() - 1.0, m0.floor() - 1.0);
    let n_k = (k1.ceil() + 1.0 - k0) as usize + 1;
    let n_m = (m1.ceil() + 1.0 - m0) as usize + 1;
    let mut samples = vec![0u8; n_k * n_m];
    samples.par_chunks_mut(n_m).enumerate().for_each_init(
        || (vec![[0.0; 3]; n_m], vec![0.0; n_m], vec![0.0; n_m]),
        |(xs, look, range), (line, mask)| {
            let k = k0 + line as f64;
            let mut valid = Vec::new();
            for (s, x) in xs.iter_mut().enumerate() {
                let m = m0 + s as f64;
                *x = bilinear3(ecef, rows, cols, k * a.0 + m * b.0, k * a.1 + m * b.1);
                if x[0].is_finite() {
                    valid.push(s);
                }
            }
            if valid.is_empty() {
                return;
            }
            let middle = xs[valid[valid.len() / 2]];
            let guess = {
                let (lo, hi) = orbit.span();
                0.5 * (lo + hi)
            };
            let (_, state) = zero_doppler(orbit, middle, guess);
            let p = state.position;
            let pn = dot(p, p).sqrt();
            for s in 0..n_m {
                let d = sub(xs[s], p);
                let r = dot(d, d).sqrt();
                range[s] = r;
                look[s] = (-dot(p, d) / (pn * r)).clamp(-1.0, 1.0).acos();
            }
            scan_line(look, range, mask);
        },
    );
    let mut mask = vec![0u8; n];
    mask.par_iter_mut().enumerate().for_each(|(node, m)| {
        if !azimuth_time[node].is_finite() {
            return;
        }
        let (k, s) = inverse(((node / cols) as f64, (node % cols) as f64));
        let line = (k - k0).round_ties_even().clamp(0.0, (n_k - 1) as f64) as usize;
        let sample = (s - m0).round_ties_even().clamp(0.0, (n_m - 1) as f64) as usize;
        *m = samples[line * n_m + sample];
    });
    Ok(mask)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_gradient_recovers_a_plane() {
        let (rows, cols) = (4, 5);
        let v: Vec<f64> = (0..rows * cols)
            .map(|k| 3.0 + 0.5 * (k / cols) as f64 - 2.0 * (k % cols) as f64)
            .collect();
        let (gr, gc) = plane_gradient(&v, rows, cols).unwrap();
        assert!((gr - 0.5).abs() < 1e-12 && (gc + 2.0).abs() < 1e-12);
    }
}
