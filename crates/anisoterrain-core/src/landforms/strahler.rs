//! Strahler stream order (Strahler 1957) over the channels of a single-flow graph.
//!
//! The channels are the nodes of a mask (for instance drainage area above a threshold). A
//! channel node with no channel donor (a channel head) has order 1; otherwise, with `m` the
//! largest order among its channel donors, its order is `m + 1` when two or more channel
//! donors have order `m` and `m` otherwise. Nodes outside the mask have order 0. Flow that
//! leaves the mask ends its channel there: a channel node below a non-channel node starts
//! afresh. Computed over the reversed stack, donors first.

use super::graph::Tree;
use crate::error::{CoreError, Result};

/// The Strahler order of every node (0 off the channels).
pub fn strahler(tree: Tree<'_>, channels: &[bool]) -> Result<Vec<u8>> {
    if channels.len() != tree.len() {
        return Err(CoreError::Shape(format!(
            "channels must hold one flag per node ({}), got {}",
            tree.len(),
            channels.len()
        )));
    }
    let n = tree.len();
    let receivers = tree.receivers();
    let mut order = vec![0u8; n];
    // The largest order among a node's channel donors, and whether two of them have it.
    let mut best = vec![0u8; n];
    let mut twice = vec![false; n];
    for &i in tree.stack().iter().rev() {
        let i = i as usize;
        if !channels[i] {
            continue;
        }
        let o = match (best[i], twice[i]) {
            (0, _) => 1,
            (m, true) => m.saturating_add(1),
            (m, false) => m,
        };
        order[i] = o;
        let r = receivers[i] as usize;
        if r != i && channels[r] {
            if o > best[r] {
                best[r] = o;
                twice[r] = false;
            } else if o == best[r] {
                twice[r] = true;
            }
        }
    }
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landforms::graph::{donors, stack};

    #[test]
    fn orders_of_a_small_network() {
        // 0 is the outlet. Heads 5, 6 join at 3 (order 2); head 7 and 3 join at 1: the
        // larger order stays 2; heads 8, 9 join at 2 (order 2); 1 and 2 join at 0 (order 3).
        // Node 4 drains to 0 but is off the channels.
        let receivers = [0, 0, 0, 1, 0, 3, 3, 1, 2, 2];
        let (o, d) = donors(&receivers).unwrap();
        let s = stack(&receivers, &o, &d).unwrap();
        let tree = Tree::new(&receivers, &s).unwrap();
        let mut channels = [true; 10];
        channels[4] = false;
        let order = strahler(tree, &channels).unwrap();
        assert_eq!(order, [3, 2, 2, 2, 0, 1, 1, 1, 1, 1]);
        assert!(strahler(tree, &channels[..9]).is_err());
    }
}
