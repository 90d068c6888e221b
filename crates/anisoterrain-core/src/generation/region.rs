//! Rectangles of lattice nodes.

use crate::error::{CoreError, Result};

/// A rectangle of nodes of one lattice level: rows `row0 .. row0 + rows`, columns
/// `col0 .. col0 + cols`, in units of that level's spacing. Coordinates may be negative.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
///
/// The fields are private: every `Region` is checked once, by [`Region::new`] (or derived
/// from a checked one by [`Region::parents`]).
pub struct Region {
    row0: i64,
    col0: i64,
    rows: usize,
    cols: usize,
}

impl Region {
    /// The rectangle of `rows x cols` nodes whose first node is (`row0`, `col0`).
    ///
    /// Errors when it is empty, or reaches beyond +-2^52 nodes (so that every coordinate,
    /// and its multiple by a world scale, stays far from overflow).
    pub fn new(row0: i64, col0: i64, rows: usize, cols: usize) -> Result<Self> {
        if rows == 0 || cols == 0 {
            return Err(CoreError::invalid(
                "shape",
                "at least 1 x 1",
                format!("{rows} x {cols}"),
            ));
        }
        // Keep every coordinate, and its multiple by the world scale, far from overflow.
        const LIMIT: i64 = 1 << 52;
        let fits = |start: i64, len: usize| {
            start > -LIMIT && (len as i64) < LIMIT && start + (len as i64) < LIMIT
        };
        if !fits(row0, rows) || !fits(col0, cols) {
            return Err(CoreError::invalid(
                "window",
                "within +-2^52 nodes",
                format!("({row0}, {col0}, {rows}, {cols})"),
            ));
        }
        Ok(Region {
            row0,
            col0,
            rows,
            cols,
        })
    }

    /// First row.
    #[inline(always)]
    pub fn row0(&self) -> i64 {
        self.row0
    }

    /// First column.
    #[inline(always)]
    pub fn col0(&self) -> i64 {
        self.col0
    }

    /// Number of rows (at least 1).
    #[inline(always)]
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns (at least 1).
    #[inline(always)]
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Number of nodes, `rows * cols`.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    /// Always false: a `Region` has at least one node (kept for the `len` convention).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Last row index (inclusive).
    pub fn row_last(&self) -> i64 {
        self.row0 + self.rows as i64 - 1
    }

    /// Last column index (inclusive).
    pub fn col_last(&self) -> i64 {
        self.col0 + self.cols as i64 - 1
    }

    /// The nodes of the next coarser level (spacing doubled) that the nodes of `self` are
    /// interpolated from, widened by `margin` coarse nodes on every side.
    pub fn parents(&self, margin: i64) -> Region {
        let lo = |start: i64| start.div_euclid(2) - margin;
        let hi = |last: i64| (last + 1).div_euclid(2) + margin;
        let (r0, r1) = (lo(self.row0), hi(self.row_last()));
        let (c0, c1) = (lo(self.col0), hi(self.col_last()));
        Region {
            row0: r0,
            col0: c0,
            rows: (r1 - r0 + 1) as usize,
            cols: (c1 - c0 + 1) as usize,
        }
    }

    /// Flat index of node (`row`, `col`), which must lie inside.
    #[inline(always)]
    pub fn index(&self, row: i64, col: i64) -> usize {
        debug_assert!(row >= self.row0 && row <= self.row_last());
        debug_assert!(col >= self.col0 && col <= self.col_last());
        (row - self.row0) as usize * self.cols + (col - self.col0) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parents_cover_every_child() {
        for (r0, rows) in [(0i64, 1usize), (0, 2), (1, 1), (-3, 5), (7, 10), (-1, 1)] {
            let fine = Region::new(r0, r0, rows, rows).unwrap();
            let coarse = fine.parents(0);
            for r in fine.row0..=fine.row_last() {
                // A child at 2a needs a; at 2a + 1 needs a and a + 1.
                let a = r.div_euclid(2);
                let need_hi = if r.rem_euclid(2) == 1 { a + 1 } else { a };
                assert!(
                    coarse.row0 <= a && need_hi <= coarse.row_last(),
                    "{fine:?} {coarse:?}"
                );
            }
        }
    }

    #[test]
    fn rejects_empty() {
        assert!(Region::new(0, 0, 0, 3).is_err());
    }
}
