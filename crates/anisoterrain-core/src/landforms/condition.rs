//! Depression handling: making every node of a DEM drain to an outlet.
//!
//! All variants start from the priority flood of Barnes, Lehman & Mulla (2014): the outlets
//! (every valid node on a fixed edge or next to a nodata node, see [`super::raster`]) are
//! seeded into a priority queue keyed on height; the lowest node is taken out and each of its
//! not yet reached neighbours is reached from it. A neighbour no higher than the node it is
//! reached from lies in a depression; it goes to a plain FIFO "pit" queue that is drained
//! before the priority queue (their "improved" variant), every other neighbour goes to the
//! priority queue. The flood reaches each node once, along a path whose highest point is as
//! low as possible: the spill height of the node. The priority queue is a radix heap (the
//! flood's queue is monotone: see `queue.rs`); a node higher than the node it is reached
//! from whose unreached neighbours are all strictly higher still skips it (Zhou, Sun & Fu
//! 2016), since its expansion reaches them at their own heights whenever it happens.
//!
//! - [`Conditioning::Flat`]: a node in a depression is raised to the height of the node it is
//!   reached from: depressions become flat at their spill height (the classic fill). Flats
//!   are routed afterwards by [`super::flats`].
//! - [`Conditioning::Epsilon`]: the "+epsilon" variant: a node in a depression is raised to
//!   the height it is reached from plus `epsilon` (at least one unit in the last place, the
//!   next representable `f64` when `epsilon` is 0). Every filled node is then strictly higher
//!   than the node it was reached from, so no node but an outlet lacks a lower neighbour.
//! - [`Conditioning::Breach`]: depressions are cut instead of filled. The flood is run on the
//!   unmodified heights, recording for each node the neighbour it was reached from; that
//!   chain of "flood parents" leads from any node to an outlet over the lowest possible pass
//!   (a minimax path). Every pit (a valid non-outlet node with no strictly lower neighbour),
//!   lowest first, is drained by walking its chain and lowering each node on it to
//!   `epsilon` below the previous one (at least one unit in the last place) until the chain
//!   reaches a node already lower than the carved level. A chain that reaches an outlet no
//!   lower than its level cannot drain by cutting (the pit lies below that outlet); when that
//!   happens the carved DEM is filled with the epsilon variant, which then raises only what
//!   cutting could not drain. This is a priority-flood based carve, simpler than the
//!   least-cost breaching of Lindsay (2016): the cut follows the flood path, with no cost limit.
//! - [`Conditioning::None`]: the heights are used as they are; pits stay pits (their
//!   own receivers).
//!
//! Heights are conditioned in `f64` whatever the input type; nodata (non-finite input) is NaN
//! in the output and is never modified.

use std::collections::VecDeque;

use rayon::prelude::*;

use super::queue::RadixHeap;
use super::raster::Raster;
use crate::error::{CoreError, Result};
use crate::height::Height;

/// How depressions are handled before routing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Conditioning {
    /// Route the heights as they are.
    None,
    /// Priority-flood fill, each filled node `epsilon` above the node it drains to (0: the
    /// next representable value).
    Epsilon {
        /// The increment, >= 0.
        epsilon: f64,
    },
    /// Priority-flood fill to flat surfaces, then flat resolution when routing.
    Flat,
    /// Priority-flood based carving, `epsilon` per step down the cut (0: one unit in the last
    /// place), then an epsilon fill of what a cut cannot drain.
    Breach {
        /// The decrement, >= 0.
        epsilon: f64,
    },
}

impl Conditioning {
    /// Parse "none", "epsilon", "flat" or "breach"; `epsilon` must be finite and >= 0.
    pub fn parse(name: &str, epsilon: f64) -> Result<Self> {
        if !(epsilon.is_finite() && epsilon >= 0.0) {
            return Err(CoreError::invalid("epsilon", "finite and >= 0", epsilon));
        }
        match name {
            "none" => Ok(Conditioning::None),
            "epsilon" => Ok(Conditioning::Epsilon { epsilon }),
            "flat" => Ok(Conditioning::Flat),
            "breach" => Ok(Conditioning::Breach { epsilon }),
            other => Err(CoreError::invalid(
                "fill",
                "'none', 'epsilon', 'flat' or 'breach'",
                format!("{other:?}"),
            )),
        }
    }
}

/// The heights of `dem` in `f64`, NaN for every non-finite value, conditioned as `how` says.
pub fn condition<T: Height>(raster: &Raster, dem: &[T], how: Conditioning) -> Result<Vec<f64>> {
    let mut heights = widen(raster, dem)?;
    match how {
        Conditioning::None => {}
        Conditioning::Epsilon { epsilon } => fill(raster, &mut heights, Some(epsilon))?,
        Conditioning::Flat => fill(raster, &mut heights, None)?,
        Conditioning::Breach { epsilon } => breach(raster, &mut heights, epsilon)?,
    }
    Ok(heights)
}

/// `dem` widened to `f64`, non-finite values as NaN.
pub fn widen<T: Height>(raster: &Raster, dem: &[T]) -> Result<Vec<f64>> {
    raster.check_len("dem", dem.len())?;
    let mut out = vec![0.0; dem.len()];
    out.par_chunks_mut(raster.cols())
        .zip(dem.par_chunks(raster.cols()))
        .for_each(|(o, d)| {
            for (o, &d) in o.iter_mut().zip(d) {
                let v = d.to_f64();
                *o = if v.is_finite() { v } else { f64::NAN };
            }
        });
    Ok(out)
}

/// A total order on finite `f64` as `u64` (monotone).
#[inline(always)]
fn key(v: f64) -> u64 {
    let b = v.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// The inverse of [`key`].
#[inline(always)]
fn unkey(k: u64) -> f64 {
    if k >> 63 == 1 {
        f64::from_bits(k & !(1 << 63))
    } else {
        f64::from_bits(!k)
    }
}

/// The smallest `f64` above the finite `v`.
#[inline]
pub(crate) fn next_up(v: f64) -> f64 {
    if v == 0.0 {
        f64::from_bits(1)
    } else if v > 0.0 {
        f64::from_bits(v.to_bits() + 1)
    } else {
        f64::from_bits(v.to_bits() - 1)
    }
}

/// The largest `f64` below the finite `v`.
#[inline]
pub(crate) fn next_down(v: f64) -> f64 {
    -next_up(-v)
}

/// `v + e`, at least one unit in the last place above `v`.
#[inline(always)]
fn raise(v: f64, e: f64) -> f64 {
    let w = v + e;
    if w > v {
        w
    } else {
        next_up(v)
    }
}

/// `v - e`, at least one unit in the last place below `v`.
#[inline(always)]
fn lower(v: f64, e: f64) -> f64 {
    let w = v - e;
    if w < v {
        w
    } else {
        next_down(v)
    }
}

/// One bit per node: 8 times denser than `bool`, so the flood's scattered look-ups hit the
/// cache far more often.
struct Bits(Vec<u64>);

impl Bits {
    fn from_bools(flags: &[bool]) -> Self {
        let mut words = vec![0u64; flags.len().div_ceil(64)];
        words
            .par_iter_mut()
            .zip(flags.par_chunks(64))
            .for_each(|(w, chunk)| {
                *w = chunk
                    .iter()
                    .enumerate()
                    .fold(0, |acc, (j, &f)| acc | ((f as u64) << j));
            });
        Bits(words)
    }

    #[inline(always)]
    fn get(&self, i: usize) -> bool {
        (self.0[i >> 6] >> (i & 63)) & 1 == 1
    }

    #[inline(always)]
    fn set(&mut self, i: usize) {
        self.0[i >> 6] |= 1 << (i & 63);
    }
}

/// The nodes on the four edges of the raster (whose neighbours need the edge rules).
fn border(raster: &Raster) -> Bits {
    let (rows, cols) = (raster.rows(), raster.cols());
    let mut b = Bits(vec![0u64; raster.len().div_ceil(64)]);
    for c in 0..cols {
        b.set(c);
        b.set((rows - 1) * cols + c);
    }
    for r in 0..rows {
        b.set(r * cols);
        b.set(r * cols + cols - 1);
    }
    b
}

/// The neighbours of `node` and how many, through the edge rules only on the border.
#[inline(always)]
fn around(raster: &Raster, border: &Bits, node: usize) -> ([(u8, u32); 8], usize) {
    if border.get(node) {
        neighbours(raster, node)
    } else {
        let n = raster.interior_neighbours(node);
        (std::array::from_fn(|k| (k as u8, n[k] as u32)), 8)
    }
}

/// The flood's start: `reached` set for nodata and outlets, and the outlets in index order.
fn seeds(raster: &Raster, heights: &[f64]) -> Result<(Bits, Vec<u32>)> {
    let cols = raster.cols();
    let mut reached = vec![false; heights.len()];
    // Without nodata the outlets are the fixed edges: no node needs its 8 neighbours looked at.
    let any_nodata = heights.par_iter().any(|h| !h.is_finite());
    let outlet = |row: usize, col: usize| {
        if any_nodata {
            raster.is_outlet(heights, row, col)
        } else {
            raster.on_fixed_edge(row, col)
        }
    };
    let outlets: Vec<u32> = reached
        .par_chunks_mut(cols)
        .enumerate()
        .flat_map_iter(|(row, flags)| {
            let mut found = Vec::new();
            for (col, flag) in flags.iter_mut().enumerate() {
                let node = row * cols + col;
                if !heights[node].is_finite() {
                    *flag = true;
                } else if outlet(row, col) {
                    *flag = true;
                    found.push(node as u32);
                }
            }
            found
        })
        .collect();
    if outlets.is_empty() && heights.iter().any(|h| h.is_finite()) {
        return Err(CoreError::invalid(
            "boundaries",
            "such that the DEM has an outlet (a fixed edge or a nodata node) to fill towards",
            "no fixed edge and no nodata",
        ));
    }
    Ok((Bits::from_bools(&reached), outlets))
}

/// The priority queue of a flood, seeded with the outlets.
fn queue(heights: &[f64], outlets: &[u32]) -> RadixHeap {
    let mut q = RadixHeap::new();
    for &i in outlets {
        q.push(key(heights[i as usize]), i);
    }
    q
}

/// The neighbours of `node`, and how many.
#[inline(always)]
fn neighbours(raster: &Raster, node: usize) -> ([(u8, u32); 8], usize) {
    let mut out = [(0u8, 0u32); 8];
    let mut count = 0;
    raster.for_each_neighbour(node, |k, n| {
        out[count] = (k as u8, n as u32);
        count += 1;
    });
    (out, count)
}

/// Whether every neighbour of `node` not reached yet is strictly higher than it: then its
/// expansion, whenever it happens, reaches them at their own heights, as the ordered flood
/// would (Zhou, Sun & Fu 2016), and it can skip the priority queue.
#[inline(always)]
fn only_higher_ahead(
    raster: &Raster,
    border: &Bits,
    heights: &[f64],
    reached: &Bits,
    node: usize,
) -> bool {
    let h = heights[node];
    let (nb, count) = around(raster, border, node);
    nb[..count]
        .iter()
        .all(|&(_, m)| reached.get(m as usize) || heights[m as usize] > h)
}

/// Priority-flood filling in place (Barnes, Lehman & Mulla 2014, with the pit queue):
/// `Some(epsilon)` for the "+epsilon" variant, `None` for flat fills.
pub fn fill(raster: &Raster, heights: &mut [f64], epsilon: Option<f64>) -> Result<()> {
    raster.check_len("heights", heights.len())?;
    let (mut reached, outlets) = seeds(raster, heights)?;
    let edge = border(raster);
    let mut open = queue(heights, &outlets);
    drop(outlets);
    let mut pit: VecDeque<u32> = VecDeque::new();
    let mut trace: Vec<u32> = Vec::new();
    loop {
        let c = match pit.pop_front().or_else(|| trace.pop()) {
            Some(c) => c as usize,
            None => match open.pop() {
                Some((_, c)) => c as usize,
                None => break,
            },
        };
        let level = heights[c];
        let (nb, count) = around(raster, &edge, c);
        for &(_, n) in &nb[..count] {
            let n = n as usize;
            if reached.get(n) {
                continue;
            }
            reached.set(n);
            if heights[n] <= level {
                heights[n] = match epsilon {
                    Some(e) => raise(level, e),
                    None => level,
                };
                pit.push_back(n as u32);
            } else if only_higher_ahead(raster, &edge, heights, &reached, n) {
                trace.push(n as u32);
            } else {
                open.push(key(heights[n]), n as u32);
            }
        }
    }
    Ok(())
}

/// No flood parent: an outlet, nodata, or (before the flood) not reached yet.
const NO_PARENT: u8 = u8::MAX;

/// Priority-flood based breaching in place (see the module documentation).
pub fn breach(raster: &Raster, heights: &mut [f64], epsilon: f64) -> Result<()> {
    raster.check_len("heights", heights.len())?;
    let parent = flood_parents(raster, heights)?;
    let mut pits = pits(raster, heights, &parent);
    pits.sort_unstable_by_key(|&i| (key(heights[i as usize]), i));
    let mut undrained = false;
    for &pit in &pits {
        let mut node = pit as usize;
        let mut level = heights[node];
        loop {
            let k = parent[node];
            if k == NO_PARENT {
                break;
            }
            let Some(next) = raster.neighbour(node, k as usize) else {
                break;
            };
            if heights[next] < level {
                break;
            }
            if parent[next] == NO_PARENT {
                // An outlet no lower than the cut: cutting cannot drain this pit.
                undrained = true;
                break;
            }
            level = lower(level, epsilon);
            heights[next] = level;
            node = next;
        }
    }
    if undrained {
        fill(raster, heights, Some(epsilon))?;
    }
    Ok(())
}

/// For each node, the direction of the neighbour the flood reached it from.
fn flood_parents(raster: &Raster, heights: &[f64]) -> Result<Vec<u8>> {
    let (mut reached, outlets) = seeds(raster, heights)?;
    let edge = border(raster);
    let mut parent = vec![NO_PARENT; heights.len()];
    let mut open = queue(heights, &outlets);
    drop(outlets);
    let mut pit: VecDeque<(u64, u32)> = VecDeque::new();
    let mut trace: Vec<u32> = Vec::new();
    loop {
        let (level, c) = match pit.pop_front() {
            Some(entry) => entry,
            None => match trace.pop() {
                Some(c) => (key(heights[c as usize]), c),
                None => match open.pop() {
                    Some(entry) => entry,
                    None => break,
                },
            },
        };
        let c = c as usize;
        let spill = unkey(level);
        let (nb, count) = around(raster, &edge, c);
        for &(k, n) in &nb[..count] {
            let n = n as usize;
            if reached.get(n) {
                continue;
            }
            reached.set(n);
            parent[n] = ((k as usize + 4) % 8) as u8;
            if heights[n] <= spill {
                pit.push_back((level, n as u32));
            } else if only_higher_ahead(raster, &edge, heights, &reached, n) {
                trace.push(n as u32);
            } else {
                open.push(key(heights[n]), n as u32);
            }
        }
    }
    Ok(parent)
}

/// Valid nodes that are not outlets (they have a flood parent) and have no strictly lower
/// valid neighbour.
fn pits(raster: &Raster, heights: &[f64], parent: &[u8]) -> Vec<u32> {
    let cols = raster.cols();
    (0..raster.rows())
        .into_par_iter()
        .flat_map_iter(|row| {
            let mut found = Vec::new();
            for col in 0..cols {
                let node = row * cols + col;
                let h = heights[node];
                if parent[node] == NO_PARENT || !h.is_finite() {
                    continue;
                }
                let mut lower = false;
                raster.for_each_neighbour_rc(node, row, col, |_, n| {
                    lower |= heights[n] < h;
                });
                if !lower {
                    found.push(node as u32);
                }
            }
            found
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::landforms::raster::{Boundaries, Edge};

    fn raster(rows: usize, cols: usize) -> Raster {
        Raster::new(rows, cols, 1.0, 1.0, Boundaries::all(Edge::Fixed)).unwrap()
    }

    /// A 5 x 5 bowl: rim at 10 with one notch at 4 on the north edge, a pit of 1 at the
    /// centre, 5 elsewhere inside.
    fn bowl() -> Vec<f64> {
        let mut z = vec![10.0; 25];
        for r in 1..4 {
            for c in 1..4 {
                z[r * 5 + c] = 5.0;
            }
        }
        z[12] = 1.0;
        z[2] = 4.0;
        z
    }

    /// A deterministic pseudo-random field (a 64-bit LCG), values in [0, 1).
    pub(crate) fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect()
    }

    fn has_interior_pit(r: &Raster, z: &[f64]) -> bool {
        (0..r.len()).any(|i| {
            let (row, col) = (i / r.cols(), i % r.cols());
            if !z[i].is_finite() || r.is_outlet(z, row, col) {
                return false;
            }
            let mut lower = false;
            r.for_each_neighbour(i, |_, n| lower |= z[n] < z[i]);
            !lower
        })
    }

    #[test]
    fn flat_fill_raises_the_bowl_to_its_spill_height() {
        let r = raster(5, 5);
        let mut z = bowl();
        fill(&r, &mut z, None).unwrap();
        // The interior at 5 drains over the notch at 4; only the pit at 1 lies below its
        // spill height, 5.
        let mut want = bowl();
        want[12] = 5.0;
        assert_eq!(z, want);
    }

    #[test]
    fn epsilon_fill_leaves_no_interior_pit() {
        let r = raster(5, 5);
        let mut z = bowl();
        fill(&r, &mut z, Some(0.0)).unwrap();
        assert!(z[12] > 5.0 && z[12] - 5.0 < 1e-12);
        assert!(!has_interior_pit(&r, &z));
        // The centre is reached from a node at 5 and lies eps above it.
        let mut z = bowl();
        fill(&r, &mut z, Some(0.01)).unwrap();
        assert!((z[12] - 5.01).abs() < 1e-12);
    }

    #[test]
    fn fill_of_noise_is_above_raw_and_drains() {
        for boundaries in [
            Boundaries::all(Edge::Fixed),
            Boundaries {
                north: Edge::Fixed,
                south: Edge::Closed,
                west: Edge::Periodic,
                east: Edge::Periodic,
            },
        ] {
            let r = Raster::new(40, 30, 1.5, 0.5, boundaries).unwrap();
            let raw = noise(r.len(), 7);
            let mut z = raw.clone();
            fill(&r, &mut z, Some(0.0)).unwrap();
            assert!(z.iter().zip(&raw).all(|(f, w)| f >= w));
            assert!(z.iter().zip(&raw).any(|(f, w)| f > w));
            assert!(!has_interior_pit(&r, &z));
            let mut flat = raw.clone();
            fill(&r, &mut flat, None).unwrap();
            // The epsilon fill exceeds the flat one by at most a few units in the last place
            // per node of the depression.
            assert!(z.iter().zip(&flat).all(|(e, f)| e >= f && e - f < 1e-9));
        }
    }

    #[test]
    fn nodata_drains_its_rim() {
        let r = Raster::new(5, 5, 1.0, 1.0, Boundaries::all(Edge::Closed)).unwrap();
        let mut z = bowl();
        z[12] = f64::NAN;
        let raw = z.clone();
        fill(&r, &mut z, Some(0.0)).unwrap();
        // The ring around the hole is its outlet; the 10s drain into it and the notch at 4,
        // on a closed edge now, is a pit behind the ring's 5s: it alone is filled.
        for i in (0..25).filter(|&i| i != 2 && i != 12) {
            assert_eq!(z[i], raw[i]);
        }
        assert!(z[2] > 5.0 && z[2] - 5.0 < 1e-12);
        assert!(z[12].is_nan());
        let mut closed = bowl();
        assert!(fill(&r, &mut closed, None).is_err());
    }

    #[test]
    fn breach_cuts_through_the_rim() {
        // A 3 x 5 valley: an outlet at 0 on the west edge, a dam of 9 at column 2, a pit of 1
        // behind it; north and south edges closed, east closed.
        let b = Boundaries {
            north: Edge::Closed,
            south: Edge::Closed,
            east: Edge::Closed,
            west: Edge::Fixed,
        };
        let r = Raster::new(3, 5, 1.0, 1.0, b).unwrap();
        #[rustfmt::skip]
        let raw = vec![
            20.0, 20.0, 20.0, 20.0, 20.0,
            0.0,  0.5,  9.0,  1.0,  3.0,
            20.0, 20.0, 20.0, 20.0, 20.0,
        ];
        let mut z = raw.clone();
        breach(&r, &mut z, 0.1).unwrap();
        // The dam is cut to 0.9 (the pit's 1 minus 0.1) and the rest is untouched.
        let mut want = raw.clone();
        want[7] = 0.9;
        assert_eq!(z, want);
        assert!(!has_interior_pit(&r, &z));
    }

    #[test]
    fn breach_fills_what_it_cannot_cut() {
        // A pit below the only outlet must be filled.
        let b = Boundaries {
            north: Edge::Closed,
            south: Edge::Closed,
            east: Edge::Closed,
            west: Edge::Fixed,
        };
        let r = Raster::new(3, 4, 1.0, 1.0, b).unwrap();
        #[rustfmt::skip]
        let raw = vec![
            20.0, 20.0, 20.0, 20.0,
            2.0,  5.0,  1.0,  3.0,
            20.0, 20.0, 20.0, 20.0,
        ];
        let mut z = raw.clone();
        breach(&r, &mut z, 0.0).unwrap();
        assert!(!has_interior_pit(&r, &z));
        // Pit and cut dam end just above the outlet's 2; the dam node was lowered below 5.
        assert!(z[6] > 2.0 && z[5] > 2.0 && z[5] < 5.0);
        assert!(z
            .iter()
            .zip(&raw)
            .all(|(a, b)| a >= b || (a - 2.0).abs() < 1e-12));
    }

    #[test]
    fn breach_of_noise_drains_and_only_lowers_where_it_cuts() {
        let r = Raster::new(50, 40, 1.0, 2.0, Boundaries::all(Edge::Fixed)).unwrap();
        let raw = noise(r.len(), 11);
        let mut z = raw.clone();
        breach(&r, &mut z, 0.0).unwrap();
        assert!(!has_interior_pit(&r, &z));
        assert!(z.iter().zip(&raw).any(|(a, b)| a < b));
    }

    #[test]
    fn parse_conditioning() {
        assert_eq!(
            Conditioning::parse("epsilon", 0.0).unwrap(),
            Conditioning::Epsilon { epsilon: 0.0 }
        );
        assert!(Conditioning::parse("epsilon", -1.0).is_err());
        assert!(Conditioning::parse("carve", 0.0).is_err());
    }

    #[test]
    fn key_orders_floats() {
        let v = [-3.5, -0.0, 0.0, 1e-300, 2.0, 1e300];
        for w in v.windows(2) {
            assert!(key(w[0]) <= key(w[1]));
            assert_eq!(unkey(key(w[0])), w[0]);
        }
        assert_eq!(next_up(1.0), 1.0 + f64::EPSILON);
        assert!(next_down(0.0) < 0.0);
    }
}
