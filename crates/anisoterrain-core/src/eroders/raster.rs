//! The geometry of a raster of heights: its shape and node spacings.
//!
//! Node `(row, col)` is the flat index `row * cols + col`; `dx` is the distance between two
//! columns and `dy` between two rows, in metres (they may differ). The border nodes (first and
//! last row and column) are the boundary of every raster eroder.

use crate::error::{CoreError, Result};

/// A checked raster shape and spacing: at least 1 x 1 nodes, spacings finite and > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Raster {
    rows: usize,
    cols: usize,
    dx: f64,
    dy: f64,
}

impl Raster {
    /// `rows x cols` nodes, `dx` metres between columns, `dy` metres between rows.
    pub fn new(rows: usize, cols: usize, dx: f64, dy: f64) -> Result<Self> {
        if rows == 0 || cols == 0 {
            return Err(CoreError::invalid(
                "raster shape",
                "at least 1 x 1",
                format!("{rows} x {cols}"),
            ));
        }
        let fits = matches!(rows.checked_mul(cols), Some(n) if n < u32::MAX as usize);
        if !fits {
            return Err(CoreError::Shape(format!(
                "a raster holds fewer than {} nodes, got {rows} x {cols}",
                u32::MAX
            )));
        }
        for (name, v) in [("dx", dx), ("dy", dy)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(CoreError::invalid(name, "finite and > 0", v));
            }
        }
        Ok(Raster { rows, cols, dx, dy })
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Distance between two columns (m).
    pub fn dx(&self) -> f64 {
        self.dx
    }

    /// Distance between two rows (m).
    pub fn dy(&self) -> f64 {
        self.dy
    }

    /// Number of nodes, `rows * cols`.
    pub fn nodes(&self) -> usize {
        self.rows * self.cols
    }

    /// The area a node stands for, `dx * dy` (m^2).
    pub fn cell_area(&self) -> f64 {
        self.dx * self.dy
    }

    /// An error unless `len` is the number of nodes (`name` names the array).
    pub(crate) fn check_len(&self, name: &str, len: usize) -> Result<()> {
        if len == self.nodes() {
            Ok(())
        } else {
            Err(CoreError::Shape(format!(
                "{name} must have {} x {} = {} values, got {len}",
                self.rows,
                self.cols,
                self.nodes()
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_shape_and_spacing() {
        let r = Raster::new(3, 4, 2.0, 5.0).unwrap();
        assert_eq!((r.rows(), r.cols(), r.nodes()), (3, 4, 12));
        assert_eq!(r.cell_area(), 10.0);
        assert!(r.check_len("heights", 12).is_ok());
        assert_eq!(
            r.check_len("heights", 11).unwrap_err().to_string(),
            "heights must have 3 x 4 = 12 values, got 11"
        );
        assert!(Raster::new(0, 4, 1.0, 1.0).is_err());
        assert!(Raster::new(3, 4, 0.0, 1.0).is_err());
        assert!(Raster::new(3, 4, 1.0, f64::NAN).is_err());
        assert!(Raster::new(1 << 20, 1 << 20, 1.0, 1.0).is_err());
    }
}
