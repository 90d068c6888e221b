//! Routing across flats: the gradients of Barnes, Lehman & Mulla (2014b).
//!
//! After a flat fill ([`super::condition::Conditioning::Flat`]) depressions are flat and their
//! nodes have no lower neighbour. A *flat node* is a valid node that is not an outlet and is
//! its own D8 receiver. Its flat drains through *low edges*: nodes of the same height that do
//! have a receiver (or are outlets). Two breadth-first distances are measured inside each
//! flat, stepping only between flat nodes of exactly the same height:
//!
//! - `t`: towards lower terrain, 1 at flat nodes next to a low edge, growing inwards;
//! - `a`: away from higher terrain, 1 at flat nodes next to a strictly higher node (0 where a
//!   flat has no higher neighbour at all).
//!
//! Barnes et al. combine them into the mask `2 t + (A - a)`, `A` the largest `a` of the flat;
//! flow follows the mask downwards, so it leaves the flat by the shortest way while bending
//! away from the higher rim (no parallel flow lines). Within one connected flat the constant
//! `A` cancels, so the key compared here is `2 t - a`. A flat node drains to the neighbour of
//! the same height with the smallest key below its own, a low edge counting as smaller than
//! any flat node (first in direction order on a tie). A flat node with `t = 1` has a low edge
//! next to it; one with `t > 1` has a flat neighbour with `t - 1`, whose `a` is at least
//! `a - 1` (breadth-first distances of neighbours differ by at most 1), so that neighbour's
//! key is at most `2 t - a - 1`: the key strictly decreases along the routing, which
//! therefore has no cycle and ends at a low edge.

use std::collections::VecDeque;

use rayon::prelude::*;

use super::raster::Raster;
use crate::error::Result;

/// Give every flat node of `h` a receiver inside its flat (see the module documentation).
/// `receivers` and `distances` are the D8 result for `h` and are updated in place.
pub fn resolve(
    raster: &Raster,
    h: &[f64],
    receivers: &mut [u32],
    distances: &mut [f64],
) -> Result<()> {
    raster.check_len("heights", h.len())?;
    raster.check_len("receivers", receivers.len())?;
    raster.check_len("distances", distances.len())?;
    let cols = raster.cols();
    let recv: &[u32] = receivers;
    let is_flat = |node: usize| -> bool {
        recv[node] as usize == node
            && h[node].is_finite()
            && !raster.is_outlet(h, node / cols, node % cols)
    };
    let flats: Vec<u32> = (0..raster.rows())
        .into_par_iter()
        .flat_map_iter(|row| {
            (row * cols..(row + 1) * cols)
                .filter(|&i| is_flat(i))
                .map(|i| i as u32)
        })
        .collect();
    if flats.is_empty() {
        return Ok(());
    }
    // 0 = not a flat node; flat nodes are numbered 1.. in `flats` order for the distances.
    let mut t = vec![0u32; raster.len()];
    let mut a = vec![0u32; raster.len()];
    let mut flat_id = vec![u32::MAX; raster.len()];
    for (j, &i) in flats.iter().enumerate() {
        flat_id[i as usize] = j as u32;
    }
    let mut queue: VecDeque<u32> = VecDeque::new();
    // Towards lower terrain: seeds next to a low edge.
    for &i in &flats {
        let i = i as usize;
        let mut low = false;
        raster.for_each_neighbour(i, |_, n| {
            low |= h[n] == h[i] && flat_id[n] == u32::MAX;
        });
        if low {
            t[i] = 1;
            queue.push_back(i as u32);
        }
    }
    bfs(raster, h, &flat_id, &mut t, &mut queue);
    // Away from higher terrain: seeds next to a strictly higher node.
    for &i in &flats {
        let i = i as usize;
        let mut high = false;
        raster.for_each_neighbour(i, |_, n| high |= h[n] > h[i]);
        if high {
            a[i] = 1;
            queue.push_back(i as u32);
        }
    }
    bfs(raster, h, &flat_id, &mut a, &mut queue);
    for &i in &flats {
        let i = i as usize;
        if t[i] == 0 {
            continue; // a flat with no way out (only without filling): stays a pit
        }
        let own = 2 * t[i] as i64 - a[i] as i64;
        let mut best = own;
        let mut choice: Option<(usize, usize)> = None;
        raster.for_each_neighbour(i, |k, n| {
            if h[n] != h[i] {
                return;
            }
            let key = if flat_id[n] == u32::MAX {
                i64::MIN
            } else if t[n] == 0 {
                return;
            } else {
                2 * t[n] as i64 - a[n] as i64
            };
            if key < best {
                best = key;
                choice = Some((k, n));
            }
        });
        if let Some((k, n)) = choice {
            receivers[i] = n as u32;
            distances[i] = raster.distance(k);
        }
    }
    Ok(())
}

/// Breadth-first distances through flat nodes of equal height, from the queued seeds.
fn bfs(raster: &Raster, h: &[f64], flat_id: &[u32], dist: &mut [u32], queue: &mut VecDeque<u32>) {
    while let Some(c) = queue.pop_front() {
        let c = c as usize;
        let next = dist[c] + 1;
        raster.for_each_neighbour(c, |_, n| {
            if flat_id[n] != u32::MAX && dist[n] == 0 && h[n] == h[c] {
                dist[n] = next;
                queue.push_back(n as u32);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landforms::condition::fill;
    use crate::landforms::d8;
    use crate::landforms::raster::{Boundaries, Edge};

    #[test]
    fn a_filled_lake_drains_through_its_outlet() {
        // A 5 x 7 basin: rim 9, the only low point of the rim at (2, 6) = 2 on the east
        // edge, a lake bed of 1 inside: the flat fill lifts the bed to 2.
        let r = Raster::new(5, 7, 1.0, 1.0, Boundaries::all(Edge::Fixed)).unwrap();
        let mut h = vec![9.0; 35];
        for row in 1..4 {
            for col in 1..6 {
                h[row * 7 + col] = 1.0;
            }
        }
        h[2 * 7 + 6] = 2.0;
        fill(&r, &mut h, None).unwrap();
        assert!((0..35).all(|i| h[i] == 9.0 || h[i] == 2.0));
        let (mut recv, mut dist) = d8::receivers(&r, &h).unwrap();
        resolve(&r, &h, &mut recv, &mut dist).unwrap();
        // Follow every lake node downstream: it reaches the outlet (2, 6) in at most 6 steps,
        // always to a neighbour.
        for (start, &height) in h.iter().enumerate() {
            let mut i = start;
            for _ in 0..16 {
                i = recv[i] as usize;
            }
            assert!(r.on_fixed_edge(i / 7, i % 7), "node {start} ends at {i}");
            // Lake nodes step between nodes of their own height, so they all end at the
            // outlet of the lake.
            if height == 2.0 {
                assert_eq!(i, 20);
            }
        }
        // The node next to the outlet drains straight into it.
        assert_eq!(recv[2 * 7 + 5], 20);
        assert_eq!(dist[2 * 7 + 5], 1.0);
    }
}
