//! Between DEM nodes and a radar grid of (azimuth line, range sample) cells: a node's value
//! spread onto the four cells around its fractional index with bilinear weights (the
//! accumulation of the simulated image and of the gamma areas, as sarsen's
//! `gamma_weights_bilinear`), and the bilinear sample of a radar image at each node's index
//! (geocoding, terrain flattening).
//!
//! The accumulation runs serially in node order, so its sums are the same bits on any
//! number of threads; the sampling computes every node in one task.

use rayon::prelude::*;

use crate::error::{CoreError, Result};

/// A radar grid of `lines` x `samples` cells.
#[derive(Debug, Clone, Copy)]
pub struct RadarGrid {
    /// Azimuth lines.
    pub lines: usize,
    /// Range samples per line.
    pub samples: usize,
}

fn check(n: usize, line: &[f64], sample: &[f64], grid: RadarGrid) -> Result<()> {
    if line.len() != n || sample.len() != n || grid.lines == 0 || grid.samples == 0 {
        return Err(CoreError::Shape(format!(
            "line and sample indices must have {n} values and the radar grid at least 1 x 1 cells, got {}, {} and \
             {} x {}",
            line.len(),
            sample.len(),
            grid.lines,
            grid.samples
        )));
    }
    Ok(())
}

/// Sums of `values` spread bilinearly at fractional cell indices (`line`, `sample`): a node at
/// `(l, s)` adds `(1 - fl)(1 - fs)`, `(1 - fl) fs`, `fl (1 - fs)` and `fl fs` of its value to
/// cells `(L, S)`, `(L, S + 1)`, `(L + 1, S)`, `(L + 1, S + 1)` (`L = floor(l)`, `fl = l - L`);
/// cells outside the grid and non-finite values are skipped. Returns `lines * samples` sums.
pub fn splat(values: &[f64], line: &[f64], sample: &[f64], grid: RadarGrid) -> Result<Vec<f64>> {
    check(values.len(), line, sample, grid)?;
    let mut out = vec![0.0; grid.lines * grid.samples];
    for ((&v, &l), &s) in values.iter().zip(line).zip(sample) {
        if !(v.is_finite() && l.is_finite() && s.is_finite()) {
            continue;
        }
        let (l0, s0) = (l.floor(), s.floor());
        let (fl, fs) = (l - l0, s - s0);
        for (dl, ds, w) in [
            (0, 0, (1.0 - fl) * (1.0 - fs)),
            (0, 1, (1.0 - fl) * fs),
            (1, 0, fl * (1.0 - fs)),
            (1, 1, fl * fs),
        ] {
            let (a, b) = (l0 as i64 + dl, s0 as i64 + ds);
            if a >= 0 && b >= 0 && (a as usize) < grid.lines && (b as usize) < grid.samples {
                out[a as usize * grid.samples + b as usize] += w * v;
            }
        }
    }
    Ok(out)
}

/// Bilinear samples of `image` (`lines * samples`, row-major) at fractional cell indices; NaN
/// outside the grid or where an index is not finite (a NaN cell spreads to its samples).
pub fn sample(image: &[f64], line: &[f64], sample: &[f64], grid: RadarGrid) -> Result<Vec<f64>> {
    check(line.len(), line, sample, grid)?;
    if image.len() != grid.lines * grid.samples {
        return Err(CoreError::Shape(format!(
            "the image must have {} x {} values, got {}",
            grid.lines,
            grid.samples,
            image.len()
        )));
    }
    let (nl, ns) = (grid.lines as f64, grid.samples as f64);
    let mut out = vec![f64::NAN; line.len()];
    out.par_iter_mut().enumerate().for_each(|(k, o)| {
        let (l, s) = (line[k], sample[k]);
        if !(l >= 0.0 && s >= 0.0 && l <= nl - 1.0 && s <= ns - 1.0) {
            return;
        }
        let l0 = (l.floor() as usize).min(grid.lines.saturating_sub(2));
        let s0 = (s.floor() as usize).min(grid.samples.saturating_sub(2));
        let (fl, fs) = (l - l0 as f64, s - s0 as f64);
        let at = |a: usize, b: usize| {
            if a < grid.lines && b < grid.samples {
                image[a * grid.samples + b]
            } else {
                0.0
            }
        };
        *o = (1.0 - fl) * ((1.0 - fs) * at(l0, s0) + fs * at(l0, s0 + 1))
            + fl * ((1.0 - fs) * at(l0 + 1, s0) + fs * at(l0 + 1, s0 + 1));
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splat_keeps_the_total_and_sample_inverts_a_linear_image() {
        let grid = RadarGrid {
            lines: 4,
            samples: 5,
        };
        let line = [0.25, 1.5, 2.75];
        let sample_at = [3.5, 0.0, 1.25];
        let sums = splat(&[1.0, 2.0, 4.0], &line, &sample_at, grid).unwrap();
        assert!((sums.iter().sum::<f64>() - 7.0).abs() < 1e-12);
        assert!((sums[3] - 0.75 * 0.5).abs() < 1e-12);
        // a linear image l + 10 s is reproduced exactly at any fractional index
        let image: Vec<f64> = (0..20)
            .map(|k| (k / 5) as f64 + 10.0 * (k % 5) as f64)
            .collect();
        let got = sample(&image, &line, &sample_at, grid).unwrap();
        for k in 0..3 {
            assert!((got[k] - (line[k] + 10.0 * sample_at[k])).abs() < 1e-12);
        }
        assert!(sample(&image, &[3.5], &[0.0], grid).unwrap()[0].is_nan());
    }
}
