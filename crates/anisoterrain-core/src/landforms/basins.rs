//! Drainage basins and longest upstream flow paths over a single-flow graph.
//!
//! - Basins: every node gets the label of the root it drains to (outlet, pit or nodata
//!   node). Labels are `0, 1, ...` in the order the roots appear in the stack (with
//!   [`super::graph`]'s stack: increasing root index).
//! - Flow length: the length of the longest flow path that ends at a node, measured along
//!   the receivers, `L[i] = max over donors d of (L[d] + dist(d -> i))`, 0 at nodes with no
//!   donor (ridges and channel heads).

use super::graph::Tree;
use crate::error::{CoreError, Result};

/// The basin label of every node.
pub fn basins(tree: Tree<'_>) -> Vec<u32> {
    let receivers = tree.receivers();
    let mut label = vec![0u32; tree.len()];
    let mut next = 0u32;
    for &i in tree.stack() {
        let i = i as usize;
        let r = receivers[i] as usize;
        if r == i {
            label[i] = next;
            next += 1;
        } else {
            label[i] = label[r];
        }
    }
    label
}

/// The longest upstream flow path length of every node; `distances[i]` is the distance from
/// `i` to its receiver (finite, >= 0).
pub fn flow_length(tree: Tree<'_>, distances: &[f64]) -> Result<Vec<f64>> {
    if distances.len() != tree.len() {
        return Err(CoreError::Shape(format!(
            "distances must hold one value per node ({}), got {}",
            tree.len(),
            distances.len()
        )));
    }
    if let Some(d) = distances.iter().find(|d| !(d.is_finite() && **d >= 0.0)) {
        return Err(CoreError::invalid("distances", "finite and >= 0", d));
    }
    let receivers = tree.receivers();
    let mut length = vec![0.0f64; tree.len()];
    for &i in tree.stack().iter().rev() {
        let i = i as usize;
        let r = receivers[i] as usize;
        if r != i {
            let l = length[i] + distances[i];
            if l > length[r] {
                length[r] = l;
            }
        }
    }
    Ok(length)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landforms::graph::{donors, stack};

    #[test]
    fn basins_and_lengths_of_two_trees() {
        // Roots 0 and 4; 1 -> 0, 2 -> 1, 3 -> 0, 5 -> 4.
        let receivers = [0, 0, 1, 0, 4, 4];
        let (o, d) = donors(&receivers).unwrap();
        let s = stack(&receivers, &o, &d).unwrap();
        let tree = Tree::new(&receivers, &s).unwrap();
        assert_eq!(basins(tree), [0, 0, 0, 0, 1, 1]);
        let dist = [0.0, 2.0, 3.0, 7.0, 0.0, 1.5];
        let l = flow_length(tree, &dist).unwrap();
        // At 0: via 3 (7) beats via 2 -> 1 (3 + 2 = 5).
        assert_eq!(l, [7.0, 3.0, 0.0, 0.0, 1.5, 0.0]);
        assert!(flow_length(tree, &[0.0; 5]).is_err());
        assert!(flow_length(tree, &[0.0, -1.0, 0.0, 0.0, 0.0, 0.0]).is_err());
    }
}
