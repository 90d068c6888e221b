//! Drainage area and weighted flow accumulation over a flow graph.
//!
//! Each node produces `dx * dy * w[i]` (its cell area times a weight, 1 without weights: a
//! runoff rate in m/s gives a discharge in m^3/s) and passes everything it holds to its
//! receivers: `A[i] = dx dy w[i] + sum over donors d of A[d]` (single flow), or of
//! `p[d, i] A[d]` with the flow fractions `p` of a multiple-flow graph. The sum runs over the
//! reversed stack, donors before their receivers, in one fixed order: the result is the same
//! bits on every run. At a root the accumulated value is everything that drains to it, so the
//! roots' values sum to the whole production.
//!
//! Nodata nodes are roots with no donors; they hold their own production (mask them with the
//! heights, or give them weight 0).

use rayon::prelude::*;

use super::graph::Tree;
use super::mfd::MfdView;
use super::raster::Raster;
use crate::error::{CoreError, Result};

/// The production of each node, `dx dy w`.
fn production(raster: &Raster, n: usize, weights: Option<&[f64]>) -> Result<Vec<f64>> {
    raster.check_len("graph", n)?;
    let area = raster.cell_area();
    match weights {
        None => Ok(vec![area; n]),
        Some(w) => {
            raster.check_len("weights", w.len())?;
            Ok(w.par_iter().map(|&w| area * w).collect())
        }
    }
}

/// Single-flow accumulation of `dx dy w` (drainage area in m^2 without weights).
pub fn accumulate(raster: &Raster, tree: Tree<'_>, weights: Option<&[f64]>) -> Result<Vec<f64>> {
    let mut acc = production(raster, tree.len(), weights)?;
    let receivers = tree.receivers();
    for &i in tree.stack().iter().rev() {
        let i = i as usize;
        let r = receivers[i] as usize;
        if r != i {
            acc[r] += acc[i];
        }
    }
    Ok(acc)
}

/// Multiple-flow accumulation of `dx dy w` over `graph`.
pub fn accumulate_mfd(
    raster: &Raster,
    graph: MfdView<'_>,
    weights: Option<&[f64]>,
) -> Result<Vec<f64>> {
    let mut acc = production(raster, graph.len(), weights)?;
    let (offsets, receivers, fractions) = (graph.offsets(), graph.receivers(), graph.weights());
    for &i in graph.stack().iter().rev() {
        let i = i as usize;
        let a = acc[i];
        for k in offsets[i] as usize..offsets[i + 1] as usize {
            acc[receivers[k] as usize] += a * fractions[k];
        }
    }
    if acc.iter().any(|a| a.is_infinite()) {
        return Err(CoreError::invalid(
            "weights",
            "small enough for the accumulated sums to stay finite",
            "an overflow to infinity",
        ));
    }
    Ok(acc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landforms::condition::tests::noise;
    use crate::landforms::condition::Conditioning;
    use crate::landforms::graph::route;
    use crate::landforms::raster::{Boundaries, Edge};

    #[test]
    fn area_of_a_tilted_plane() {
        // Closed edges but a fixed west edge, dx = 2, dy = 3.
        let b = Boundaries {
            north: Edge::Closed,
            south: Edge::Closed,
            east: Edge::Closed,
            west: Edge::Fixed,
        };
        let r = Raster::new(3, 4, 2.0, 3.0, b).unwrap();
        // A steep west tilt (10 per column) and a gentle north-south valley at row 1.
        let dem: Vec<f64> = (0..12)
            .map(|i| 10.0 * (i % 4) as f64 + ((i / 4) as f64 - 1.0).abs())
            .collect();
        let (_, g) = route(&r, &dem, Conditioning::None).unwrap();
        let area = accumulate(&r, g.tree(), None).unwrap();
        // West slopes are 10 / 2 = 5; the diagonal into the valley row is at most
        // 11 / sqrt(13) = 3.05 and the north-south slope 1 / 3: every node drains west, each
        // row is a chain and its west node (an outlet) holds its 4 cells.
        let cell = 6.0;
        for row in 0..3 {
            for col in 0..4 {
                assert_eq!(area[row * 4 + col], (4 - col) as f64 * cell);
            }
        }
        let w: Vec<f64> = (0..12).map(|i| i as f64).collect();
        let q = accumulate(&r, g.tree(), Some(&w)).unwrap();
        assert_eq!(q[4], cell * (4.0 + 5.0 + 6.0 + 7.0));
    }

    #[test]
    fn roots_hold_the_whole_area() {
        for boundaries in [
            Boundaries::all(Edge::Fixed),
            Boundaries {
                north: Edge::Periodic,
                south: Edge::Periodic,
                west: Edge::Fixed,
                east: Edge::Closed,
            },
        ] {
            let r = Raster::new(70, 50, 1.5, 4.0, boundaries).unwrap();
            let mut dem = noise(r.len(), 5);
            dem[1234] = f64::NAN;
            for how in [
                Conditioning::Epsilon { epsilon: 0.0 },
                Conditioning::Flat,
                Conditioning::Breach { epsilon: 0.0 },
                Conditioning::None,
            ] {
                let (_, g) = route(&r, &dem, how).unwrap();
                let area = accumulate(&r, g.tree(), None).unwrap();
                let total: f64 = (0..r.len())
                    .filter(|&i| g.receivers()[i] as usize == i)
                    .map(|i| area[i])
                    .sum();
                let want = r.len() as f64 * 6.0;
                assert!((total - want).abs() < 1e-9 * want, "{how:?}");
                assert_eq!(area[1234], 6.0);
                assert!(area.iter().all(|&a| a >= 6.0));
            }
        }
    }
}
