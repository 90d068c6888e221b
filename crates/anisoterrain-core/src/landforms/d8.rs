//! D8 receivers: each node drains to the neighbour of steepest descent (O'Callaghan & Mark
//! 1984).
//!
//! The slope to neighbour `k` is `(h[i] - h[n]) / d_k` with `d_k` = `dx`, `dy` or
//! `sqrt(dx^2 + dy^2)`. The receiver is the neighbour of largest slope, which must be > 0
//! (strictly lower); on a tie the first in direction order E, SE, S, SW, W, NW, N, NE wins.
//! Outlets (fixed edges, nodes next to nodata), nodata nodes and nodes with no lower neighbour
//! (pits and flats) are their own receivers, at distance 0.
//!
//! Rows are computed in parallel; each node's result depends on its neighbours only, so the
//! output is the same for any number of threads.

use rayon::prelude::*;

use super::raster::Raster;
use crate::error::Result;

/// D8 receivers (flat node indices) and the distance to each, of the `f64` heights `h`
/// (NaN = nodata).
pub fn receivers(raster: &Raster, h: &[f64]) -> Result<(Vec<u32>, Vec<f64>)> {
    raster.check_len("heights", h.len())?;
    let n = raster.len();
    let cols = raster.cols();
    let mut receivers = vec![0u32; n];
    let mut distances = vec![0.0f64; n];
    receivers
        .par_chunks_mut(cols)
        .zip(distances.par_chunks_mut(cols))
        .enumerate()
        .for_each(|(row, (recv, dist))| {
            for col in 0..cols {
                let node = row * cols + col;
                let (r, d) = steepest(raster, h, node, row, col);
                recv[col] = r as u32;
                dist[col] = d;
            }
        });
    Ok((receivers, distances))
}

/// The receiver of one node and its distance.
#[inline(always)]
fn steepest(raster: &Raster, h: &[f64], node: usize, row: usize, col: usize) -> (usize, f64) {
    let z = h[node];
    if !z.is_finite() || raster.on_fixed_edge(row, col) {
        return (node, 0.0);
    }
    let mut best = 0.0;
    let mut receiver = node;
    let mut distance = 0.0;
    let mut nodata = false;
    raster.for_each_neighbour_rc(node, row, col, |k, nb| {
        let zn = h[nb];
        if zn.is_nan() {
            nodata = true;
            return;
        }
        let d = raster.distance(k);
        let slope = (z - zn) / d;
        if slope > best {
            best = slope;
            receiver = nb;
            distance = d;
        }
    });
    if nodata {
        (node, 0.0)
    } else {
        (receiver, distance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landforms::raster::{Boundaries, Edge};

    #[test]
    fn steepest_descent_with_unequal_spacing() {
        // dx = 1, dy = 4: the drop of 3 to the south (slope 0.75) loses to the drop of 1 to
        // the east (slope 1); the diagonal SE drop of 4 over sqrt(17) (0.970) too.
        let r = Raster::new(3, 3, 1.0, 4.0, Boundaries::all(Edge::Fixed)).unwrap();
        #[rustfmt::skip]
        let h = vec![
            9.0, 9.0, 9.0,
            9.0, 5.0, 4.0,
            9.0, 2.0, 1.0,
        ];
        let (recv, dist) = receivers(&r, &h).unwrap();
        assert_eq!(recv[4], 5);
        assert_eq!(dist[4], 1.0);
        // Edge nodes are outlets.
        assert!((0..9).filter(|&i| i != 4).all(|i| recv[i] == i as u32));
        // With dx = 4, dy = 1 the south wins (3 / 1).
        let r = Raster::new(3, 3, 4.0, 1.0, Boundaries::all(Edge::Fixed)).unwrap();
        let (recv, dist) = receivers(&r, &h).unwrap();
        assert_eq!((recv[4], dist[4]), (7, 1.0));
    }

    #[test]
    fn pits_nodata_and_periodic() {
        let b = Boundaries {
            north: Edge::Closed,
            south: Edge::Closed,
            west: Edge::Periodic,
            east: Edge::Periodic,
        };
        let r = Raster::new(3, 4, 1.0, 1.0, b).unwrap();
        #[rustfmt::skip]
        let h = vec![
            5.0, 6.0, 7.0, 8.0,
            1.0, 6.0, 7.0, 7.5,
            5.0, 6.0, 7.0, 8.0,
        ];
        let (recv, _) = receivers(&r, &h).unwrap();
        // (1, 0) is the lowest: a pit. (1, 3) drains east across the wrap to (1, 0).
        assert_eq!(recv[4], 4);
        assert_eq!(recv[7], 4);
        // (0, 3) = 8: E wraps to (0, 0) = 5 (slope 3), S is 7.5 (slope 0.5), SE wraps to
        // (1, 0) = 1 (slope 7 / sqrt 2 = 4.95) and wins.
        assert_eq!(recv[3], 4);
        let mut h2 = h.clone();
        h2[5] = f64::NAN;
        let (recv, dist) = receivers(&r, &h2).unwrap();
        assert_eq!((recv[5], dist[5]), (5, 0.0));
        assert_eq!((recv[6], dist[6]), (6, 0.0));
        assert_eq!(recv[0], 0);
    }
}
