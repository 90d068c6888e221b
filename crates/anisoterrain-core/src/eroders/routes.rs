//! A single-flow drainage graph given as plain slices, checked once.
//!
//! Nodes are numbered by their flat row-major index `i = row * cols + col` (any numbering
//! works, as long as every slice uses the same one). The graph is three slices:
//!
//! * `receivers[i]`: the node that `i` drains to; an **outlet** (a base-level node, or a pit
//!   that no depression filling routed out) is its own receiver;
//! * `receiver_distance[i]`: the distance from `i` to its receiver, in metres (ignored at
//!   outlets);
//! * `stack`: every node once, ordered from the outlets upstream, so that every node comes
//!   after its receiver (Braun & Willett 2013's "stack").
//!
//! # Invariants (checked by [`Routes::new`])
//!
//! * the three slices describe the same number of nodes, fewer than `u32::MAX`;
//! * every receiver is a node; every non-outlet's distance is finite and > 0;
//! * `stack` is a permutation of the nodes in which every non-outlet comes after its
//!   receiver (so following receivers from any node reaches an outlet: the graph is a forest
//!   rooted at the outlets).
//!
//! The check is one pass over the stack with one bit per node.

use rayon::prelude::*;

use crate::error::{CoreError, Result};

/// Nodes per parallel task of the receiver check.
const CHECK_CHUNK: usize = 1 << 16;

/// A checked single-flow graph (see the module documentation for its invariants).
#[derive(Debug, Clone, Copy)]
pub struct Routes<'a> {
    receivers: &'a [u32],
    receiver_distance: &'a [f64],
    stack: &'a [u32],
}

impl<'a> Routes<'a> {
    /// Check the slices and wrap them.
    pub fn new(
        receivers: &'a [u32],
        receiver_distance: &'a [f64],
        stack: &'a [u32],
    ) -> Result<Self> {
        let n = receivers.len();
        if n == 0 {
            return Err(CoreError::invalid("routes", "at least one node", 0));
        }
        if n >= u32::MAX as usize {
            return Err(CoreError::Shape(format!(
                "routes hold at most {} nodes, got {n}",
                u32::MAX - 1
            )));
        }
        if receiver_distance.len() != n || stack.len() != n {
            return Err(CoreError::Shape(format!(
                "receivers, receiver_distance and stack must have the same length, got {n}, {} and {}",
                receiver_distance.len(),
                stack.len()
            )));
        }
        // Receivers and distances, in parallel; the first bad node is reported.
        let bad = receivers
            .par_chunks(CHECK_CHUNK)
            .zip(receiver_distance.par_chunks(CHECK_CHUNK))
            .enumerate()
            .find_map_first(|(c, (rec, dist))| {
                rec.iter().zip(dist).enumerate().find_map(|(k, (&r, &d))| {
                    let i = c * CHECK_CHUNK + k;
                    if r as usize >= n {
                        Some(CoreError::invalid(
                            "receivers",
                            format!("node indices below {n}"),
                            format!("{r} at node {i}"),
                        ))
                    } else if r as usize != i && !(d.is_finite() && d > 0.0) {
                        Some(CoreError::invalid(
                            "receiver_distance",
                            "finite and > 0 (except at outlets)",
                            format!("{d} at node {i}"),
                        ))
                    } else {
                        None
                    }
                })
            });
        if let Some(err) = bad {
            return Err(err);
        }
        // The stack: a permutation, receivers first.
        let mut seen = vec![0u64; n.div_ceil(64)];
        let is_seen = |seen: &[u64], i: usize| seen[i >> 6] >> (i & 63) & 1 == 1;
        for (k, &node) in stack.iter().enumerate() {
            let i = node as usize;
            if i >= n {
                return Err(CoreError::invalid(
                    "stack",
                    format!("node indices below {n}"),
                    format!("{node} at position {k}"),
                ));
            }
            if is_seen(&seen, i) {
                return Err(CoreError::invalid(
                    "stack",
                    "a permutation of the nodes",
                    format!("node {i} twice (again at position {k})"),
                ));
            }
            let r = receivers[i] as usize;
            if r != i && !is_seen(&seen, r) {
                return Err(CoreError::invalid(
                    "stack",
                    "ordered so that every node comes after its receiver",
                    format!("node {i} at position {k} before its receiver {r}"),
                ));
            }
            seen[i >> 6] |= 1 << (i & 63);
        }
        Ok(Routes {
            receivers,
            receiver_distance,
            stack,
        })
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.receivers.len()
    }

    /// Always `false`: routes have at least one node.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The receiver of every node.
    pub fn receivers(&self) -> &'a [u32] {
        self.receivers
    }

    /// The distance from every node to its receiver (metres; unused at outlets).
    pub fn receiver_distance(&self) -> &'a [f64] {
        self.receiver_distance
    }

    /// The nodes from the outlets upstream.
    pub fn stack(&self) -> &'a [u32] {
        self.stack
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D channel 0 <- 1 <- 2 <- 3 with node 0 the outlet.
    fn channel() -> (Vec<u32>, Vec<f64>, Vec<u32>) {
        (vec![0, 0, 1, 2], vec![0.0, 1.0, 1.0, 1.0], vec![0, 1, 2, 3])
    }

    #[test]
    fn accepts_a_valid_graph() {
        let (r, d, s) = channel();
        let routes = Routes::new(&r, &d, &s).unwrap();
        assert_eq!(routes.len(), 4);
        assert_eq!(routes.stack(), &[0, 1, 2, 3]);
    }

    #[test]
    fn rejects_every_broken_invariant() {
        let (r, d, s) = channel();
        let msg = |r: &[u32], d: &[f64], s: &[u32]| Routes::new(r, d, s).unwrap_err().to_string();
        assert!(msg(&r, &d[..3], &s).contains("same length"));
        assert_eq!(
            msg(&[0, 0, 9, 2], &d, &s),
            "receivers must be node indices below 4, got 9 at node 2"
        );
        assert!(msg(&r, &[0.0, 1.0, 0.0, 1.0], &s).contains("0 at node 2"));
        assert!(msg(&r, &[f64::NAN, 1.0, 1.0, f64::NAN], &s).contains("NaN at node 3"));
        assert!(msg(&r, &d, &[0, 1, 1, 3]).contains("node 1 twice"));
        assert!(msg(&r, &d, &[0, 2, 1, 3]).contains("node 2 at position 1 before its receiver 1"));
        assert!(msg(&r, &d, &[0, 1, 2, 7]).contains("7 at position 3"));
        assert!(msg(&[], &[], &[]).contains("at least one node"));
        // A cycle 1 <-> 2 can never be ordered.
        assert!(msg(&[0, 2, 1, 2], &d, &[0, 1, 2, 3]).contains("before its receiver"));
    }
}
