//! Multiple flow directions (Freeman 1991; Quinn et al. 1991): a node passes its flow to all
//! its strictly lower neighbours, in proportion to `slope^p`.
//!
//! With `s_k = (h[i] - h[n_k]) / d_k` over the lower neighbours, the fraction sent to `n_k` is
//! `s_k^p / sum_j s_j^p`; `p` is the exponent (1: proportional to slope; Freeman uses 1.1;
//! large `p` tends to D8). Roots are as in D8: outlets, nodata and nodes with no lower
//! neighbour have no receiver. A flat node (after a flat fill) has no lower neighbour; it
//! takes its flat-routed D8 receiver ([`super::flats`]) with fraction 1. Powers use the
//! pure-Rust `libm`, so the fractions are the same bits on every machine.
//!
//! The graph is stored in compressed sparse rows: the receivers of `i` are
//! `receivers[offsets[i] .. offsets[i + 1]]` (in direction order), with their `fractions` and
//! `distances` alongside. The stack lists each node after all its receivers, built breadth
//! first (Kahn 1962) from the roots in increasing index order; it is a topological order of
//! the graph, so the reversed stack accumulates donors before receivers.

use rayon::prelude::*;

use super::raster::Raster;
use crate::error::{CoreError, Result};

/// A multiple-flow graph (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct MfdGraph {
    offsets: Vec<u32>,
    receivers: Vec<u32>,
    fractions: Vec<f64>,
    distances: Vec<f64>,
    stack: Vec<u32>,
}

impl MfdGraph {
    /// The MFD graph of conditioned heights `h` (NaN = nodata) with exponent `p` (finite and
    /// positive). `fallback`, when given, holds D8 receivers used for nodes with no lower
    /// neighbour whose fallback is another node (flat-routed nodes).
    pub fn new(raster: &Raster, h: &[f64], p: f64, fallback: Option<&[u32]>) -> Result<Self> {
        raster.check_len("heights", h.len())?;
        if let Some(f) = fallback {
            raster.check_len("fallback receivers", f.len())?;
        }
        if !(p.is_finite() && p > 0.0) {
            return Err(CoreError::invalid("exponent", "finite and > 0", p));
        }
        let cols = raster.cols();
        // Per row: (receiver count per node, receivers, fractions, distances).
        type Row = (Vec<u8>, Vec<u32>, Vec<f64>, Vec<f64>);
        let rows: Vec<Row> = (0..raster.rows())
            .into_par_iter()
            .map(|row| {
                let mut out: Row = (Vec::with_capacity(cols), vec![], vec![], vec![]);
                for col in 0..cols {
                    let node = row * cols + col;
                    let count = node_receivers(raster, h, p, fallback, node, row, col, &mut out);
                    out.0.push(count);
                }
                out
            })
            .collect();
        let m: usize = rows.iter().map(|r| r.1.len()).sum();
        if m >= u32::MAX as usize {
            return Err(CoreError::invalid(
                "raster shape",
                format!("small enough for fewer than {} receivers in all", u32::MAX),
                format!("{} x {} with {m} receivers", raster.rows(), raster.cols()),
            ));
        }
        let mut offsets = Vec::with_capacity(raster.len() + 1);
        let mut receivers = Vec::with_capacity(m);
        let mut fractions = Vec::with_capacity(m);
        let mut distances = Vec::with_capacity(m);
        offsets.push(0u32);
        let mut sum = 0u32;
        for (counts, r, f, d) in rows {
            for c in counts {
                sum += c as u32;
                offsets.push(sum);
            }
            receivers.extend_from_slice(&r);
            fractions.extend_from_slice(&f);
            distances.extend_from_slice(&d);
        }
        let stack = topological(&offsets, &receivers)?;
        Ok(MfdGraph {
            offsets,
            receivers,
            fractions,
            distances,
            stack,
        })
    }

    /// The graph as an [`MfdView`], with no further check.
    pub fn view(&self) -> MfdView<'_> {
        MfdView {
            offsets: &self.offsets,
            receivers: &self.receivers,
            weights: &self.fractions,
            stack: &self.stack,
        }
    }

    /// The distance from each node to each of its receivers, aligned with the receivers.
    pub fn distances(&self) -> &[f64] {
        &self.distances
    }

    /// The arrays, moved out.
    pub fn into_parts(self) -> MfdParts {
        MfdParts {
            offsets: self.offsets,
            receivers: self.receivers,
            fractions: self.fractions,
            distances: self.distances,
            stack: self.stack,
        }
    }
}

/// The arrays of an [`MfdGraph`].
#[derive(Debug, Clone, PartialEq)]
pub struct MfdParts {
    /// Receiver offsets, `n + 1`.
    pub offsets: Vec<u32>,
    /// Receivers, concatenated.
    pub receivers: Vec<u32>,
    /// Flow fractions, aligned with the receivers (summing to 1 per node).
    pub fractions: Vec<f64>,
    /// Distances to the receivers, aligned with them.
    pub distances: Vec<f64>,
    /// Nodes, each after all its receivers.
    pub stack: Vec<u32>,
}

/// Append node's receivers to `out`; returns how many.
#[allow(clippy::too_many_arguments)]
#[inline]
fn node_receivers(
    raster: &Raster,
    h: &[f64],
    p: f64,
    fallback: Option<&[u32]>,
    node: usize,
    row: usize,
    col: usize,
    out: &mut (Vec<u8>, Vec<u32>, Vec<f64>, Vec<f64>),
) -> u8 {
    let z = h[node];
    if !z.is_finite() || raster.is_outlet(h, row, col) {
        return 0;
    }
    let start = out.1.len();
    let mut steepest = 0.0f64;
    raster.for_each_neighbour_rc(node, row, col, |k, n| {
        let d = raster.distance(k);
        let s = (z - h[n]) / d;
        if s > 0.0 {
            steepest = steepest.max(s);
            out.1.push(n as u32);
            out.2.push(s);
            out.3.push(d);
        }
    });
    if out.1.len() == start {
        if let Some(f) = fallback {
            let r = f[node] as usize;
            if r != node {
                if let Some(k) = raster.direction_to(node, r) {
                    out.1.push(r as u32);
                    out.2.push(1.0);
                    out.3.push(raster.distance(k));
                    return 1;
                }
            }
        }
        return 0;
    }
    // (s / s_max)^p: the steepest term is 1, so no exponent under- or overflows the sum.
    let mut total = 0.0;
    for w in &mut out.2[start..] {
        let ratio = *w / steepest;
        *w = if p == 1.0 { ratio } else { libm::pow(ratio, p) };
        total += *w;
    }
    for w in &mut out.2[start..] {
        *w /= total;
    }
    (out.1.len() - start) as u8
}

/// Kahn's topological order: every node after all its receivers.
fn topological(offsets: &[u32], receivers: &[u32]) -> Result<Vec<u32>> {
    let n = offsets.len() - 1;
    let mut pending: Vec<u8> = (0..n)
        .map(|i| (offsets[i + 1] - offsets[i]) as u8)
        .collect();
    // Donors of each node (the transpose), in compressed rows.
    let mut doff = vec![0u32; n + 1];
    for &r in receivers {
        doff[r as usize] += 1;
    }
    let mut sum = 0u32;
    for o in doff.iter_mut().take(n) {
        sum += *o;
        *o = sum;
    }
    doff[n] = sum;
    let mut donors = vec![0u32; receivers.len()];
    for i in (0..n).rev() {
        for &r in &receivers[offsets[i] as usize..offsets[i + 1] as usize] {
            doff[r as usize] -= 1;
            donors[doff[r as usize] as usize] = i as u32;
        }
    }
    let mut stack: Vec<u32> = (0..n as u32)
        .filter(|&i| pending[i as usize] == 0)
        .collect();
    stack.reserve(n - stack.len());
    let mut k = 0;
    while k < stack.len() {
        let x = stack[k] as usize;
        k += 1;
        for &d in &donors[doff[x] as usize..doff[x + 1] as usize] {
            let d = d as usize;
            pending[d] -= 1;
            if pending[d] == 0 {
                stack.push(d as u32);
            }
        }
    }
    if stack.len() != n {
        return Err(CoreError::invalid(
            "flow graph",
            "free of cycles",
            format!("{} of {n} nodes on a cycle", n - stack.len()),
        ));
    }
    Ok(stack)
}

/// A multiple-flow graph given as arrays, checked: offsets increasing from 0 to the number of
/// receivers, receivers in range, fractions finite and >= 0, and the stack a permutation with
/// every node after all its receivers.
#[derive(Debug, Clone, Copy)]
pub struct MfdView<'a> {
    offsets: &'a [u32],
    receivers: &'a [u32],
    weights: &'a [f64],
    stack: &'a [u32],
}

impl<'a> MfdView<'a> {
    /// Check the arrays (`O(n + m)` time, `n` bytes of scratch).
    pub fn new(
        offsets: &'a [u32],
        receivers: &'a [u32],
        weights: &'a [f64],
        stack: &'a [u32],
    ) -> Result<Self> {
        let n = stack.len();
        if offsets.len() != n + 1 {
            return Err(CoreError::Shape(format!(
                "offsets must hold one more entry than the stack ({}), got {}",
                n + 1,
                offsets.len()
            )));
        }
        if weights.len() != receivers.len() {
            return Err(CoreError::Shape(format!(
                "fractions must be aligned with the receivers ({}), got {}",
                receivers.len(),
                weights.len()
            )));
        }
        if offsets[0] != 0
            || offsets[n] as usize != receivers.len()
            || offsets.windows(2).any(|w| w[0] > w[1])
        {
            return Err(CoreError::invalid(
                "offsets",
                format!("non-decreasing from 0 to {}", receivers.len()),
                "other values",
            ));
        }
        if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
            return Err(CoreError::invalid("fractions", "finite and >= 0", w));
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
            for &r in &receivers[offsets[s] as usize..offsets[s + 1] as usize] {
                if r as usize >= n || !seen[r as usize] {
                    return Err(CoreError::invalid(
                        "stack",
                        "ordered with every node after all its receivers",
                        format!("node {s} (receiver {r}) at position {pos}"),
                    ));
                }
            }
            seen[s] = true;
        }
        Ok(MfdView {
            offsets,
            receivers,
            weights,
            stack,
        })
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.stack.len()
    }

    /// Whether the graph has no node.
    pub fn is_empty(&self) -> bool {
        self.stack.is_empty()
    }

    /// The receiver offsets.
    pub fn offsets(&self) -> &'a [u32] {
        self.offsets
    }

    /// The receivers, concatenated.
    pub fn receivers(&self) -> &'a [u32] {
        self.receivers
    }

    /// The flow fractions, aligned with the receivers.
    pub fn weights(&self) -> &'a [f64] {
        self.weights
    }

    /// The stack.
    pub fn stack(&self) -> &'a [u32] {
        self.stack
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landforms::accumulate::{accumulate, accumulate_mfd};
    use crate::landforms::condition::tests::noise;
    use crate::landforms::condition::{condition, Conditioning};
    use crate::landforms::graph::FlowGraph;
    use crate::landforms::raster::{Boundaries, Edge};

    #[test]
    fn fractions_follow_slope_powers() {
        let r = Raster::new(3, 3, 1.0, 2.0, Boundaries::all(Edge::Fixed)).unwrap();
        #[rustfmt::skip]
        let h = vec![
            9.0, 9.0, 9.0,
            3.0, 5.0, 4.0,
            9.0, 1.0, 9.0,
        ];
        let g = MfdGraph::new(&r, &h, 2.0, None).unwrap();
        let v = g.view();
        let (a, b) = (v.offsets()[4] as usize, v.offsets()[5] as usize);
        // Lower neighbours of the centre: E 4 (slope 1), S 1 (slope 4 / 2 = 2), W 3 (slope 2).
        assert_eq!(&v.receivers()[a..b], &[5, 7, 3]);
        let f = &v.weights()[a..b];
        assert!((f[0] - 1.0 / 9.0).abs() < 1e-15);
        assert!((f[1] - 4.0 / 9.0).abs() < 1e-15 && (f[2] - 4.0 / 9.0).abs() < 1e-15);
        assert_eq!(&g.distances()[a..b], &[1.0, 2.0, 1.0]);
        assert!(MfdView::new(
            v.offsets(),
            v.receivers(),
            v.weights(),
            &[4, 0, 1, 2, 3, 5, 6, 7, 8]
        )
        .is_err());
    }

    #[test]
    fn mfd_conserves_area_and_tends_to_d8() {
        let r = Raster::new(40, 55, 1.0, 1.5, Boundaries::all(Edge::Fixed)).unwrap();
        let dem = noise(r.len(), 9);
        let h = condition(&r, &dem, Conditioning::Epsilon { epsilon: 0.0 }).unwrap();
        let g = MfdGraph::new(&r, &h, 1.0, None).unwrap();
        let v = g.view();
        let v = MfdView::new(v.offsets(), v.receivers(), v.weights(), v.stack()).unwrap();
        let area = accumulate_mfd(&r, v, None).unwrap();
        let roots: f64 = (0..r.len())
            .filter(|&i| v.offsets()[i] == v.offsets()[i + 1])
            .map(|i| area[i])
            .sum();
        let want = r.len() as f64 * 1.5;
        assert!((roots - want).abs() < 1e-9 * want);
        // Whatever the exponent, the D8 receiver gets the largest fraction (slopes that differ
        // by a few units in the last place, in filled depressions, may round to equal
        // fractions); a huge exponent neither underflows nor overflows.
        let d8 = FlowGraph::d8(&r, &h, false).unwrap();
        for p in [0.5, 1.1, 1e4] {
            let g = MfdGraph::new(&r, &h, p, None).unwrap();
            let v = g.view();
            for i in 0..r.len() {
                let (a, b) = (v.offsets()[i] as usize, v.offsets()[i + 1] as usize);
                if a == b {
                    assert_eq!(d8.receivers()[i] as usize, i);
                    continue;
                }
                let f = &v.weights()[a..b];
                assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                let top = f.iter().cloned().fold(0.0, f64::max);
                let k = (a..b)
                    .find(|&k| v.receivers()[k] == d8.receivers()[i])
                    .unwrap();
                assert_eq!(v.weights()[k], top);
            }
        }
        let steep = MfdGraph::new(&r, &h, 1e4, None).unwrap();
        let mfd = accumulate_mfd(&r, steep.view(), None).unwrap();
        let d8a = accumulate(&r, d8.tree(), None).unwrap();
        let raw_area: f64 = mfd.iter().sum();
        assert!(raw_area.is_finite() && d8a.iter().all(|a| a.is_finite()));
    }

    #[test]
    fn flat_nodes_take_their_flat_route() {
        let r = Raster::new(5, 7, 1.0, 1.0, Boundaries::all(Edge::Fixed)).unwrap();
        let mut dem = vec![9.0; 35];
        for row in 1..4 {
            for col in 1..6 {
                dem[row * 7 + col] = 1.0;
            }
        }
        dem[20] = 2.0;
        let h = condition(&r, &dem, Conditioning::Flat).unwrap();
        let d8 = FlowGraph::d8(&r, &h, true).unwrap();
        let g = MfdGraph::new(&r, &h, 1.0, Some(d8.receivers())).unwrap();
        let area = accumulate_mfd(&r, g.view(), None).unwrap();
        assert_eq!(area[20], 16.0);
        assert!(MfdGraph::new(&r, &h, 0.0, None).is_err());
    }
}
