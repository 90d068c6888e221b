//! The raster a flow graph lives on: its shape, its node spacing and the status of its four
//! edges.
//!
//! Nodes are numbered row-major, `node = row * cols + col`, with row 0 the northern edge and
//! column 0 the western edge (a north-up raster). The eight neighbours are visited in one fixed
//! order, the direction index `k` of [`DIRECTIONS`]: E, SE, S, SW, W, NW, N, NE, which is also
//! the bit of the ESRI D8 code `1 << k` (see [`super::codes`]).
//!
//! Edges:
//! - [`Edge::Fixed`]: a fixed-value (open) edge. Every node on it is an outlet: it receives
//!   flow and passes it out of the raster (its receiver is itself).
//! - [`Edge::Closed`]: no flow leaves through it; its nodes are ordinary nodes.
//! - [`Edge::Periodic`]: the raster wraps around; the opposite edge must be periodic too.
//!
//! A corner belongs to two edges and is an outlet when either of them is fixed. Nodes whose
//! height is not finite (NaN) are nodata; a valid node with a nodata neighbour is an outlet
//! too, so a hole in the data drains its rim like an open edge.

use crate::error::{CoreError, Result};

/// Row and column offsets of the eight directions, in direction-index order
/// E, SE, S, SW, W, NW, N, NE (row grows southwards, column eastwards).
pub const DIRECTIONS: [(isize, isize); 8] = [
    (0, 1),
    (1, 1),
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
    (-1, 0),
    (-1, 1),
];

/// The status of one edge of the raster.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edge {
    /// Fixed value (open boundary): its nodes are outlets.
    Fixed,
    /// Closed: no flow crosses it.
    Closed,
    /// Periodic: wraps around to the opposite edge, which must be periodic too.
    Periodic,
}

impl Edge {
    /// Parse "fixed", "closed" or "periodic".
    pub fn parse(name: &str) -> Result<Edge> {
        match name {
            "fixed" => Ok(Edge::Fixed),
            "closed" => Ok(Edge::Closed),
            "periodic" => Ok(Edge::Periodic),
            other => Err(CoreError::invalid(
                "boundary",
                "'fixed', 'closed' or 'periodic'",
                format!("{other:?}"),
            )),
        }
    }
}

/// The status of the four edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Boundaries {
    /// Row 0.
    pub north: Edge,
    /// The last column.
    pub east: Edge,
    /// The last row.
    pub south: Edge,
    /// Column 0.
    pub west: Edge,
}

impl Boundaries {
    /// The same status on all four edges.
    pub fn all(edge: Edge) -> Self {
        Boundaries {
            north: edge,
            east: edge,
            south: edge,
            west: edge,
        }
    }
}

/// A validated raster description: `rows x cols` nodes spaced `dx` metres along a row
/// (west-east) and `dy` metres along a column (north-south).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Raster {
    rows: usize,
    cols: usize,
    dx: f64,
    dy: f64,
    boundaries: Boundaries,
    wrap_rows: bool,
    wrap_cols: bool,
    distances: [f64; 8],
    offsets: [isize; 8],
}

impl Raster {
    /// Check and build. `rows * cols` must fit the `u32` node indices, the spacings must be
    /// finite and > 0, periodic edges must come in opposite pairs, and a periodic direction
    /// needs at least 3 nodes (so that the two neighbours across it are distinct).
    pub fn new(rows: usize, cols: usize, dx: f64, dy: f64, boundaries: Boundaries) -> Result<Self> {
        if rows == 0 || cols == 0 {
            return Err(CoreError::invalid(
                "raster shape",
                "at least 1 x 1",
                format!("{rows} x {cols}"),
            ));
        }
        match rows.checked_mul(cols) {
            Some(n) if n < u32::MAX as usize => {}
            _ => {
                return Err(CoreError::invalid(
                    "raster shape",
                    format!("fewer than {} nodes", u32::MAX),
                    format!("{rows} x {cols}"),
                ))
            }
        }
        for (name, value) in [("dx", dx), ("dy", dy)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(CoreError::invalid(name, "finite and > 0", value));
            }
        }
        let b = boundaries;
        let wrap_rows = pair("north", b.north, "south", b.south)?;
        let wrap_cols = pair("west", b.west, "east", b.east)?;
        if wrap_rows && rows < 3 {
            return Err(CoreError::invalid(
                "rows",
                "at least 3 with periodic north and south edges",
                rows,
            ));
        }
        if wrap_cols && cols < 3 {
            return Err(CoreError::invalid(
                "cols",
                "at least 3 with periodic west and east edges",
                cols,
            ));
        }
        let diag = dx.hypot(dy);
        let distances = [dx, diag, dy, diag, dx, diag, dy, diag];
        let w = cols as isize;
        let offsets = DIRECTIONS.map(|(dr, dc)| dr * w + dc);
        Ok(Raster {
            rows,
            cols,
            dx,
            dy,
            boundaries,
            wrap_rows,
            wrap_cols,
            distances,
            offsets,
        })
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Number of nodes, `rows * cols`.
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    /// Always false: a raster has at least one node (kept for the `len` convention).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Spacing along a row (west-east), metres.
    pub fn dx(&self) -> f64 {
        self.dx
    }

    /// Spacing along a column (north-south), metres.
    pub fn dy(&self) -> f64 {
        self.dy
    }

    /// The area of one cell, `dx * dy`.
    pub fn cell_area(&self) -> f64 {
        self.dx * self.dy
    }

    /// The edge statuses.
    pub fn boundaries(&self) -> Boundaries {
        self.boundaries
    }

    /// The distance to the neighbour in direction `k` (0..8): `dx`, `dy` or
    /// `sqrt(dx^2 + dy^2)`.
    #[inline(always)]
    pub fn distance(&self, k: usize) -> f64 {
        self.distances[k]
    }

    /// Check that `values` holds one value per node.
    pub fn check_len(&self, name: &str, len: usize) -> Result<()> {
        if len == self.len() {
            Ok(())
        } else {
            Err(CoreError::Shape(format!(
                "{name} must hold {} values ({} x {}), got {len}",
                self.len(),
                self.rows,
                self.cols
            )))
        }
    }

    /// The neighbour of the node at `(row, col)` in direction `k`, or `None` across a
    /// non-periodic edge.
    #[inline(always)]
    pub fn neighbour_rc(&self, row: usize, col: usize, k: usize) -> Option<usize> {
        let (dr, dc) = DIRECTIONS[k];
        let r = wrap(row, dr, self.rows, self.wrap_rows)?;
        let c = wrap(col, dc, self.cols, self.wrap_cols)?;
        Some(r * self.cols + c)
    }

    /// The neighbour of `node` in direction `k`, or `None` across a non-periodic edge.
    #[inline(always)]
    pub fn neighbour(&self, node: usize, k: usize) -> Option<usize> {
        self.neighbour_rc(node / self.cols, node % self.cols, k)
    }

    /// Whether every neighbour of `(row, col)` is `node + offset` (no edge nearby).
    #[inline(always)]
    fn is_interior(&self, row: usize, col: usize) -> bool {
        row > 0 && col > 0 && row + 1 < self.rows && col + 1 < self.cols
    }

    /// The neighbours of a node known to be off the four edges, in direction order.
    #[inline(always)]
    pub(crate) fn interior_neighbours(&self, node: usize) -> [usize; 8] {
        self.offsets.map(|o| node.wrapping_add_signed(o))
    }

    /// Call `f(k, neighbour)` for each neighbour of `node` that exists, in direction order.
    #[inline(always)]
    pub fn for_each_neighbour(&self, node: usize, mut f: impl FnMut(usize, usize)) {
        let (row, col) = (node / self.cols, node % self.cols);
        self.for_each_neighbour_rc(node, row, col, &mut f);
    }

    /// [`Raster::for_each_neighbour`] for a node whose row and column are known.
    #[inline(always)]
    pub fn for_each_neighbour_rc(
        &self,
        node: usize,
        row: usize,
        col: usize,
        mut f: impl FnMut(usize, usize),
    ) {
        if self.is_interior(row, col) {
            for k in 0..8 {
                f(k, node.wrapping_add_signed(self.offsets[k]));
            }
        } else {
            for k in 0..8 {
                if let Some(n) = self.neighbour_rc(row, col, k) {
                    f(k, n);
                }
            }
        }
    }

    /// The direction index `k` for which `neighbour(node, k) == Some(other)`, if any.
    pub fn direction_to(&self, node: usize, other: usize) -> Option<usize> {
        let (row, col) = (node / self.cols, node % self.cols);
        (0..8).find(|&k| self.neighbour_rc(row, col, k) == Some(other))
    }

    /// Whether `(row, col)` lies on a fixed edge.
    #[inline(always)]
    pub fn on_fixed_edge(&self, row: usize, col: usize) -> bool {
        let b = &self.boundaries;
        (row == 0 && b.north == Edge::Fixed)
            || (row + 1 == self.rows && b.south == Edge::Fixed)
            || (col == 0 && b.west == Edge::Fixed)
            || (col + 1 == self.cols && b.east == Edge::Fixed)
    }

    /// Whether node `(row, col)` of `heights` is an outlet: valid, and on a fixed edge or
    /// next to a nodata node.
    #[inline]
    pub fn is_outlet(&self, heights: &[f64], row: usize, col: usize) -> bool {
        let node = row * self.cols + col;
        heights[node].is_finite()
            && (self.on_fixed_edge(row, col)
                || (0..8).any(|k| {
                    self.neighbour_rc(row, col, k)
                        .is_some_and(|n| !heights[n].is_finite())
                }))
    }
}

/// Whether the edge pair wraps; an error when only one of the two is periodic.
fn pair(a_name: &str, a: Edge, b_name: &str, b: Edge) -> Result<bool> {
    match (a == Edge::Periodic, b == Edge::Periodic) {
        (true, true) => Ok(true),
        (false, false) => Ok(false),
        _ => Err(CoreError::invalid(
            "boundaries",
            format!("periodic on both {a_name} and {b_name} edges or on neither"),
            format!("{a_name} {a:?}, {b_name} {b:?}"),
        )),
    }
}

#[inline(always)]
fn wrap(i: usize, d: isize, n: usize, periodic: bool) -> Option<usize> {
    let j = i as isize + d;
    if j >= 0 && (j as usize) < n {
        Some(j as usize)
    } else if periodic {
        Some(j.rem_euclid(n as isize) as usize)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(rows: usize, cols: usize) -> Raster {
        Raster::new(rows, cols, 2.0, 3.0, Boundaries::all(Edge::Fixed)).unwrap()
    }

    #[test]
    fn rejects_bad_input() {
        let b = Boundaries::all(Edge::Fixed);
        assert!(Raster::new(0, 3, 1.0, 1.0, b).is_err());
        assert!(Raster::new(3, 3, 0.0, 1.0, b).is_err());
        assert!(Raster::new(3, 3, 1.0, f64::NAN, b).is_err());
        let half = Boundaries {
            west: Edge::Periodic,
            ..b
        };
        assert!(Raster::new(3, 3, 1.0, 1.0, half).is_err());
        let cols = Boundaries {
            west: Edge::Periodic,
            east: Edge::Periodic,
            ..b
        };
        assert!(Raster::new(3, 2, 1.0, 1.0, cols).is_err());
        assert!(Raster::new(3, 3, 1.0, 1.0, cols).is_ok());
        assert!(Edge::parse("open").is_err());
    }

    #[test]
    fn neighbours_and_distances() {
        let r = fixed(3, 4);
        // Node 5 = (1, 1): E 6, SE 10, S 9, SW 8, W 4, NW 0, N 1, NE 2.
        let got: Vec<_> = (0..8).map(|k| r.neighbour(5, k).unwrap()).collect();
        assert_eq!(got, [6, 10, 9, 8, 4, 0, 1, 2]);
        assert_eq!(r.neighbour(0, 6), None);
        assert_eq!(r.distance(0), 2.0);
        assert_eq!(r.distance(2), 3.0);
        assert_eq!(r.distance(1), 13f64.sqrt());
        assert_eq!(r.direction_to(5, 2), Some(7));
        assert_eq!(r.direction_to(5, 7), None);
    }

    #[test]
    fn periodic_wraps() {
        let b = Boundaries {
            north: Edge::Fixed,
            south: Edge::Fixed,
            west: Edge::Periodic,
            east: Edge::Periodic,
        };
        let r = Raster::new(3, 4, 1.0, 1.0, b).unwrap();
        // (1, 0): W wraps to (1, 3), NW to (0, 3).
        assert_eq!(r.neighbour(4, 4), Some(7));
        assert_eq!(r.neighbour(4, 5), Some(3));
        assert_eq!(r.neighbour(7, 0), Some(4));
        assert!(!r.on_fixed_edge(1, 0));
        assert!(r.on_fixed_edge(0, 0));
    }

    #[test]
    fn outlets_are_fixed_edges_and_nodata_rims() {
        let r = Raster::new(4, 4, 1.0, 1.0, Boundaries::all(Edge::Closed)).unwrap();
        let mut h = vec![1.0; 16];
        h[15] = f64::NAN;
        assert!(r.is_outlet(&h, 2, 2));
        assert!(!r.is_outlet(&h, 1, 1));
        assert!(!r.is_outlet(&h, 3, 3));
        assert!(!r.is_outlet(&h, 0, 0));
    }
}
