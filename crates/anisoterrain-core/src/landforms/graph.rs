//! The single-flow (D8) graph: receivers, receiver distances, donors and the stack.
//!
//! - `receivers[i]`: the flat index of the node `i` drains to; an outlet, a pit and a nodata
//!   node are their own receivers (the roots of the graph), at distance 0.
//! - donors in compressed sparse rows: the donors of `i` are
//!   `donors[offsets[i] .. offsets[i + 1]]`, in increasing index order; a root is not its own
//!   donor.
//! - `stack`: every node once, each after its receiver (Braun & Willett 2013), so a loop over
//!   the stack visits a receiver before its donors (outlets upstream) and a loop over the
//!   reversed stack visits donors first (upstream to outlets, for accumulation). The stack is
//!   built breadth first from each root in increasing index order, the stack itself serving as
//!   the queue: each basin is one contiguous run of it, starting with its root.
//!
//! All indices are `u32`: a graph of `n` nodes holds `16 n + 4` bytes besides its distances.

use super::condition::{condition, Conditioning};
use super::d8;
use super::flats;
use super::raster::Raster;
use crate::error::{CoreError, Result};
use crate::height::Height;

/// A D8 flow graph (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct FlowGraph {
    receivers: Vec<u32>,
    distances: Vec<f64>,
    offsets: Vec<u32>,
    donors: Vec<u32>,
    stack: Vec<u32>,
}

impl FlowGraph {
    /// The D8 graph of conditioned heights `h` (NaN = nodata). With `resolve_flats`, flat
    /// nodes are routed across their flats ([`super::flats`]).
    pub fn d8(raster: &Raster, h: &[f64], resolve_flats: bool) -> Result<Self> {
        let (mut receivers, mut distances) = d8::receivers(raster, h)?;
        if resolve_flats {
            flats::resolve(raster, h, &mut receivers, &mut distances)?;
        }
        let (offsets, donors) = donors(&receivers)?;
        let stack = stack(&receivers, &offsets, &donors)?;
        Ok(FlowGraph {
            receivers,
            distances,
            offsets,
            donors,
            stack,
        })
    }

    /// The receiver of each node.
    pub fn receivers(&self) -> &[u32] {
        &self.receivers
    }

    /// The distance from each node to its receiver (0 at roots).
    pub fn distances(&self) -> &[f64] {
        &self.distances
    }

    /// The donor offsets, `n + 1` of them.
    pub fn donor_offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// The donors of every node, concatenated.
    pub fn donors(&self) -> &[u32] {
        &self.donors
    }

    /// The nodes from outlets upstream.
    pub fn stack(&self) -> &[u32] {
        &self.stack
    }

    /// The receivers and the stack as a [`Tree`], with no further check.
    pub fn tree(&self) -> Tree<'_> {
        Tree {
            receivers: &self.receivers,
            stack: &self.stack,
        }
    }

    /// The arrays, moved out.
    pub fn into_parts(self) -> GraphParts {
        GraphParts {
            receivers: self.receivers,
            distances: self.distances,
            donor_offsets: self.offsets,
            donors: self.donors,
            stack: self.stack,
        }
    }
}

/// The arrays of a [`FlowGraph`].
#[derive(Debug, Clone, PartialEq)]
pub struct GraphParts {
    /// The receiver of each node.
    pub receivers: Vec<u32>,
    /// The distance to it.
    pub distances: Vec<f64>,
    /// Donor offsets, `n + 1`.
    pub donor_offsets: Vec<u32>,
    /// Donors, concatenated.
    pub donors: Vec<u32>,
    /// Nodes from outlets upstream.
    pub stack: Vec<u32>,
}

/// Condition `dem` as `how` says and build its D8 graph: (conditioned heights, graph).
pub fn route<T: Height>(
    raster: &Raster,
    dem: &[T],
    how: Conditioning,
) -> Result<(Vec<f64>, FlowGraph)> {
    let h = condition(raster, dem, how)?;
    let graph = FlowGraph::d8(raster, &h, how == Conditioning::Flat)?;
    Ok((h, graph))
}

/// The donors of `receivers` in compressed sparse rows: (offsets, donors).
pub fn donors(receivers: &[u32]) -> Result<(Vec<u32>, Vec<u32>)> {
    let n = receivers.len();
    if n >= u32::MAX as usize {
        return Err(CoreError::invalid(
            "receivers",
            format!("fewer than {} nodes", u32::MAX),
            n,
        ));
    }
    let mut offsets = vec![0u32; n + 1];
    let mut roots = 0usize;
    for (i, &r) in receivers.iter().enumerate() {
        let r = r as usize;
        if r >= n {
            return Err(CoreError::invalid(
                "receivers",
                format!("node indices below {n}"),
                format!("{r} at node {i}"),
            ));
        }
        if r == i {
            roots += 1;
        } else {
            offsets[r] += 1;
        }
    }
    // Inclusive prefix sums: offsets[r] = end of r's run; filling backwards moves it to the
    // start, with the donors in increasing order.
    let mut sum = 0u32;
    for o in offsets.iter_mut().take(n) {
        sum += *o;
        *o = sum;
    }
    offsets[n] = sum;
    let mut donors = vec![0u32; n - roots];
    for i in (0..n).rev() {
        let r = receivers[i] as usize;
        if r != i {
            offsets[r] -= 1;
            donors[offsets[r] as usize] = i as u32;
        }
    }
    Ok((offsets, donors))
}

/// The stack of a graph given by its receivers and donors (see the module documentation).
/// An error when some node cannot be reached from a root (the receivers have a cycle).
pub fn stack(receivers: &[u32], offsets: &[u32], donors: &[u32]) -> Result<Vec<u32>> {
    let n = receivers.len();
    let mut stack: Vec<u32> = Vec::with_capacity(n);
    for (root, &r) in receivers.iter().enumerate() {
        if r as usize != root {
            continue;
        }
        let mut k = stack.len();
        stack.push(root as u32);
        while k < stack.len() {
            let x = stack[k] as usize;
            k += 1;
            stack.extend_from_slice(&donors[offsets[x] as usize..offsets[x + 1] as usize]);
        }
    }
    if stack.len() != n {
        return Err(CoreError::invalid(
            "receivers",
            "free of cycles (every node must drain to a node that is its own receiver)",
            format!("{} of {n} nodes on a cycle", n - stack.len()),
        ));
    }
    Ok(stack)
}

/// Receivers and a stack checked to belong together: every node once in the stack, after its
/// receiver. The input of accumulation, basins, Strahler orders and flow lengths.
#[derive(Debug, Clone, Copy)]
pub struct Tree<'a> {
    receivers: &'a [u32],
    stack: &'a [u32],
}

impl<'a> Tree<'a> {
    /// Check `receivers` and `stack` (`O(n)` time, `n` bytes of scratch).
    pub fn new(receivers: &'a [u32], stack: &'a [u32]) -> Result<Self> {
        let n = receivers.len();
        if stack.len() != n {
            return Err(CoreError::Shape(format!(
                "stack must hold one entry per node ({n}), got {}",
                stack.len()
            )));
        }
        let mut seen = vec![false; n];
        for (pos, &s) in stack.iter().enumerate() {
            let s = s as usize;
            if s >= n || seen[s] {
                return Err(CoreError::invalid(
                    "stack",
                    format!("a permutation of 0..{n}"),
                    format!("{s} at position {pos}"),
                ));
            }
            let r = receivers[s] as usize;
            if r >= n || (r != s && !seen[r]) {
                return Err(CoreError::invalid(
                    "stack",
                    "ordered with every node after its receiver",
                    format!("node {s} (receiver {r}) at position {pos}"),
                ));
            }
            seen[s] = true;
        }
        Ok(Tree { receivers, stack })
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.receivers.len()
    }

    /// Whether the graph has no node.
    pub fn is_empty(&self) -> bool {
        self.receivers.is_empty()
    }

    /// The receivers.
    pub fn receivers(&self) -> &'a [u32] {
        self.receivers
    }

    /// The stack.
    pub fn stack(&self) -> &'a [u32] {
        self.stack
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::landforms::condition::tests::noise;
    use crate::landforms::raster::{Boundaries, Edge};

    #[test]
    fn donors_and_stack_of_a_small_tree() {
        // 0 <- 1 <- 2, 0 <- 3, 4 root alone, 5 -> 4.
        let receivers = [0, 0, 1, 0, 4, 4];
        let (offsets, d) = donors(&receivers).unwrap();
        assert_eq!(offsets, [0, 2, 3, 3, 3, 4, 4]);
        assert_eq!(d, [1, 3, 2, 5]);
        let s = stack(&receivers, &offsets, &d).unwrap();
        assert_eq!(s, [0, 1, 3, 2, 4, 5]);
        assert!(Tree::new(&receivers, &s).is_ok());
        assert!(Tree::new(&receivers, &[1, 0, 3, 2, 4, 5]).is_err());
        assert!(Tree::new(&receivers, &[0, 1, 1, 2, 4, 5]).is_err());
        assert!(stack(&[1, 0], &[0, 1, 2], &[1, 0]).is_err());
        assert!(donors(&[0, 7]).is_err());
    }

    #[test]
    fn stack_order_and_basin_contiguity_on_noise() {
        let r = Raster::new(60, 45, 2.0, 1.0, Boundaries::all(Edge::Fixed)).unwrap();
        let dem = noise(r.len(), 3);
        let (h, g) = route(&r, &dem, Conditioning::Epsilon { epsilon: 0.0 }).unwrap();
        assert_eq!(h.len(), r.len());
        let mut position = vec![usize::MAX; r.len()];
        for (p, &s) in g.stack().iter().enumerate() {
            position[s as usize] = p;
        }
        for i in 0..r.len() {
            let rc = g.receivers()[i] as usize;
            assert!(position[rc] <= position[i]);
            // Every non-root drains to a strictly lower neighbour, at its distance.
            if rc != i {
                assert!(h[rc] < h[i]);
                let k = r.direction_to(i, rc).unwrap();
                assert_eq!(g.distances()[i], r.distance(k));
            } else {
                assert!(r.on_fixed_edge(i / 45, i % 45));
            }
        }
        // Donor lists are the inverse of the receivers.
        for i in 0..r.len() {
            let (a, b) = (
                g.donor_offsets()[i] as usize,
                g.donor_offsets()[i + 1] as usize,
            );
            for &d in &g.donors()[a..b] {
                assert_eq!(g.receivers()[d as usize] as usize, i);
            }
        }
        assert!(Tree::new(g.receivers(), g.stack()).is_ok());
    }
}
