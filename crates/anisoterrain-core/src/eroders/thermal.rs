//! Thermal erosion: material steeper than its angle of repose slides to lower neighbours
//! (Musgrave, Kolb & Mace 1989), in Jacobi iterations.
//!
//! Between a node `i` and each of its 8 neighbours `j` (distance `L_ij`: `dx`, `dy` or the
//! diagonal `sqrt(dx^2 + dy^2)`), the **excess** is the height difference above the talus
//! slope `T` (dimensionless, the tangent of the angle of repose):
//!
//! ```text
//!   e_ij = max(h_i - h_j - T L_ij, 0)      (metres)
//! ```
//!
//! One iteration moves `kappa e_ij` from every node to every lower neighbour at once, from the
//! heights at the start of the iteration:
//!
//! ```text
//!   h_i' = h_i + kappa sum_j (e_ji - e_ij),     kappa = rate / 16,  0 < rate <= 1.
//! ```
//!
//! # Invariants
//!
//! * **Mass**: every transfer leaves one node and enters another (the two ends compute the
//!   same excess with the same operations), and nothing crosses the raster's outer edge
//!   (closed borders): the sum of the heights is conserved up to rounding.
//! * **Convergence**: the update is gradient descent with step `kappa` on the convex potential
//!   `P = 1/2 sum_pairs max(|h_i - h_j| - T L_ij, 0)^2`, whose gradient is `sum_j (e_ij - e_ji)`
//!   and is Lipschitz with constant at most 16 (twice the 8 neighbours). With `kappa <= 1/16`
//!   the potential decreases at every iteration and the heights converge to a surface with no
//!   slope above the talus slope. (An isolated steep pair loses `2 kappa` of its excess per
//!   iteration.)
//! * **No new extremes**: with `8 kappa <= 1/2` a node never drops below the lowest of its
//!   neighbours or rises above the highest.
//! * **Determinism**: each new height is computed from the old heights alone, its neighbours
//!   visited in a fixed order: the same bits for any number of threads.
//!
//! Memory: one DEM-sized array beyond the heights (the two alternate between iterations).

use rayon::prelude::*;

use super::field::{Domain, Field};
use super::raster::Raster;
use crate::error::{CoreError, Result};

/// The 8 neighbours (row offset, column offset), in the fixed order every sum visits them.
const NEIGHBOURS: [(isize, isize); 8] = [
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, -1),
    (0, 1),
    (1, -1),
    (1, 0),
    (1, 1),
];

/// Thermal erosion's parameters on a raster.
#[derive(Debug, Clone, Copy)]
pub struct Thermal {
    raster: Raster,
    /// Talus threshold times the distance to each neighbour, in [`NEIGHBOURS`] order (m).
    threshold: [f64; 8],
    kappa: f64,
}

/// The state after the iterations.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ThermalReport {
    /// The largest remaining excess over all neighbour pairs, `max(|h_i - h_j| - T L_ij, 0)`
    /// (m): 0 when no slope is above the talus slope.
    pub max_excess: f64,
}

impl Thermal {
    /// Talus slope `talus` (finite, >= 0: the tangent of the angle of repose) and `rate` in
    /// (0, 1] (the fraction of the largest stable step, `kappa = rate / 16`) on `raster`.
    pub fn new(raster: Raster, talus: f64, rate: f64) -> Result<Self> {
        if !(talus.is_finite() && talus >= 0.0) {
            return Err(CoreError::invalid("talus", "finite and >= 0", talus));
        }
        if !(rate > 0.0 && rate <= 1.0) {
            return Err(CoreError::invalid("rate", "in (0, 1]", rate));
        }
        let (dx, dy) = (raster.dx(), raster.dy());
        let diagonal = dx.hypot(dy);
        let threshold = NEIGHBOURS.map(|(dr, dc)| {
            talus
                * match (dr != 0, dc != 0) {
                    (true, true) => diagonal,
                    (true, false) => dy,
                    _ => dx,
                }
        });
        Ok(Thermal {
            raster,
            threshold,
            kappa: rate / 16.0,
        })
    }

    /// `iterations` Jacobi iterations on `heights` (m, row-major, finite; updated in place).
    /// On error `heights` is untouched.
    pub fn erode(&self, heights: &mut [f64], iterations: usize) -> Result<ThermalReport> {
        self.raster.check_len("heights", heights.len())?;
        Field::per_node(heights).check_values("heights", Domain::Finite)?;
        if iterations > 0 {
            let mut other = vec![0.0f64; heights.len()];
            for k in 0..iterations {
                if k % 2 == 0 {
                    self.iterate(heights, &mut other);
                } else {
                    self.iterate(&other, heights);
                }
            }
            if iterations % 2 == 1 {
                heights.copy_from_slice(&other);
            }
        }
        Ok(ThermalReport {
            max_excess: self.max_excess(heights),
        })
    }

    /// One iteration from `h` into `out`.
    fn iterate(&self, h: &[f64], out: &mut [f64]) {
        let (rows, cols) = (self.raster.rows(), self.raster.cols());
        out.par_chunks_mut(cols).enumerate().for_each(|(r, out)| {
            for (c, o) in out.iter_mut().enumerate() {
                let i = r * cols + c;
                let hi = h[i];
                let mut flow = 0.0;
                for (k, &(dr, dc)) in NEIGHBOURS.iter().enumerate() {
                    let (nr, nc) = (r as isize + dr, c as isize + dc);
                    if nr < 0 || nc < 0 || nr >= rows as isize || nc >= cols as isize {
                        continue;
                    }
                    let hj = h[nr as usize * cols + nc as usize];
                    flow += excess(hj, hi, self.threshold[k]) - excess(hi, hj, self.threshold[k]);
                }
                *o = hi + self.kappa * flow;
            }
        });
    }

    /// The largest excess over every neighbour pair (each pair once: the right, lower-left,
    /// lower and lower-right neighbours of each node).
    fn max_excess(&self, h: &[f64]) -> f64 {
        let (rows, cols) = (self.raster.rows(), self.raster.cols());
        (0..rows)
            .into_par_iter()
            .map(|r| {
                let mut worst = 0.0f64;
                for c in 0..cols {
                    let hi = h[r * cols + c];
                    for (k, &(dr, dc)) in NEIGHBOURS.iter().enumerate().skip(4) {
                        let (nr, nc) = (r as isize + dr, c as isize + dc);
                        if nc < 0 || nr >= rows as isize || nc >= cols as isize {
                            continue;
                        }
                        let hj = h[nr as usize * cols + nc as usize];
                        worst = worst.max((hi - hj).abs() - self.threshold[k]);
                    }
                }
                worst
            })
            .reduce(|| 0.0, f64::max)
    }
}

/// How far `high` stands above `low` beyond `threshold` (0 when not): the same operations
/// whichever of the two nodes computes it.
#[inline(always)]
fn excess(high: f64, low: f64, threshold: f64) -> f64 {
    (high - low - threshold).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rough(rows: usize, cols: usize, seed: u64) -> Vec<f64> {
        let key = crate::rng::key_for_seed(seed);
        (0..rows * cols)
            .map(|i| {
                let w = crate::rng::philox4x64_10([i as u64, 0, 0, 0], key)[0];
                100.0 + 50.0 * (w >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect()
    }

    /// Mass is conserved to rounding, no height leaves the initial range, and enough
    /// iterations bring every slope below the talus slope (dx != dy, diagonals included).
    #[test]
    fn conserves_mass_and_ends_below_talus() {
        let (rows, cols) = (40, 57);
        let raster = Raster::new(rows, cols, 2.0, 3.0).unwrap();
        let start = rough(rows, cols, 3);
        let thermal = Thermal::new(raster, 0.8, 1.0).unwrap();
        let mut h = start.clone();
        let first = thermal.erode(&mut h.clone(), 0).unwrap();
        assert!(first.max_excess > 10.0);
        let report = thermal.erode(&mut h, 5000).unwrap();
        let (m0, m1): (f64, f64) = (start.iter().sum(), h.iter().sum());
        assert!((m1 - m0).abs() <= 1e-12 * m0, "{m0} -> {m1}");
        let (lo, hi) = start
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(h.iter().all(|&v| v >= lo && v <= hi));
        assert!(report.max_excess < 1e-9, "{}", report.max_excess);
        // Check the slopes directly.
        for r in 0..rows {
            for c in 0..cols {
                for (k, &(dr, dc)) in NEIGHBOURS.iter().enumerate() {
                    let (nr, nc) = (r as isize + dr, c as isize + dc);
                    if nr < 0 || nc < 0 || nr >= rows as isize || nc >= cols as isize {
                        continue;
                    }
                    let d = h[r * cols + c] - h[nr as usize * cols + nc as usize];
                    assert!(d - thermal.threshold[k] < 1e-9);
                }
            }
        }
    }

    /// A surface with no slope above talus is left exactly as it was.
    #[test]
    fn stable_slopes_do_not_move() {
        let raster = Raster::new(10, 12, 1.0, 1.0).unwrap();
        let plane: Vec<f64> = (0..120).map(|i| 0.3 * (i % 12) as f64).collect();
        let mut h = plane.clone();
        let report = Thermal::new(raster, 0.5, 1.0)
            .unwrap()
            .erode(&mut h, 7)
            .unwrap();
        assert_eq!(h, plane);
        assert_eq!(report.max_excess, 0.0);
    }

    /// An isolated step between two nodes loses 2 kappa of its excess per iteration.
    #[test]
    fn an_isolated_pair_relaxes_geometrically() {
        let raster = Raster::new(1, 2, 1.0, 1.0).unwrap();
        let (talus, rate) = (0.25, 0.5);
        let mut h = vec![3.0, 0.0];
        Thermal::new(raster, talus, rate)
            .unwrap()
            .erode(&mut h, 3)
            .unwrap();
        let kappa = rate / 16.0;
        let excess = (3.0 - talus) * (1.0 - 2.0 * kappa).powi(3);
        assert!((h[0] - h[1] - talus - excess).abs() < 1e-14, "{h:?}");
        assert!((h[0] + h[1] - 3.0).abs() < 1e-15);
    }

    #[test]
    fn thread_count_does_not_change_the_bits() {
        let raster = Raster::new(33, 70, 1.0, 1.5).unwrap();
        let start = rough(33, 70, 8);
        let run = |threads| {
            let mut h = start.clone();
            crate::threads::with_threads(Some(threads), || {
                Thermal::new(raster, 0.6, 0.9).unwrap().erode(&mut h, 25)
            })
            .unwrap()
            .unwrap();
            h
        };
        assert_eq!(run(1), run(3));
    }

    #[test]
    fn bad_input_is_an_error() {
        let raster = Raster::new(3, 3, 1.0, 1.0).unwrap();
        assert!(Thermal::new(raster, -0.1, 1.0).is_err());
        assert!(Thermal::new(raster, 0.5, 0.0).is_err());
        assert!(Thermal::new(raster, 0.5, 1.5).is_err());
        let t = Thermal::new(raster, 0.5, 1.0).unwrap();
        assert!(t.erode(&mut [0.0; 8], 1).is_err());
        let mut h = [0.0; 9];
        h[4] = f64::NAN;
        assert!(t
            .erode(&mut h, 1)
            .unwrap_err()
            .to_string()
            .contains("at node 4"));
    }
}
