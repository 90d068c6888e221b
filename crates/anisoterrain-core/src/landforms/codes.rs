//! D8 flow-direction codes in the ESRI / GDAL convention.
//!
//! For a north-up raster (row 0 the northern edge, column 0 the western edge) the code of a
//! node is the direction to its receiver: 1 = E, 2 = SE, 4 = S, 8 = SW, 16 = W, 32 = NW,
//! 64 = N, 128 = NE, that is `1 << k` with `k` the direction index of
//! [`super::raster::DIRECTIONS`]; 0 for a node that is its own receiver (outlets, pits,
//! nodata). Across a periodic edge the code is the direction of the step as seen on the
//! wrapped raster (the east neighbour of the last column is the first column: code 1).

use rayon::prelude::*;

use super::raster::Raster;
use crate::error::{CoreError, Result};

/// The ESRI D8 code of every node's receiver; an error when a receiver is not a neighbour.
pub fn d8_codes(raster: &Raster, receivers: &[u32]) -> Result<Vec<u8>> {
    raster.check_len("receivers", receivers.len())?;
    let cols = raster.cols();
    let mut codes = vec![0u8; receivers.len()];
    codes
        .par_chunks_mut(cols)
        .enumerate()
        .try_for_each(|(row, out)| {
            for (col, code) in out.iter_mut().enumerate() {
                let node = row * cols + col;
                let r = receivers[node] as usize;
                if r == node {
                    continue;
                }
                let k = (0..8)
                    .find(|&k| raster.neighbour_rc(row, col, k) == Some(r))
                    .ok_or_else(|| {
                        CoreError::invalid(
                            "receivers",
                            "the node itself or one of its eight neighbours",
                            format!("{r} at node {node}"),
                        )
                    })?;
                *code = 1 << k;
            }
            Ok(())
        })?;
    Ok(codes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landforms::raster::{Boundaries, Edge};

    #[test]
    fn codes_of_the_eight_directions() {
        let r = Raster::new(3, 3, 1.0, 1.0, Boundaries::all(Edge::Fixed)).unwrap();
        // The centre (4) towards each neighbour in turn.
        let targets = [5, 8, 7, 6, 3, 0, 1, 2];
        let want = [1, 2, 4, 8, 16, 32, 64, 128];
        for (t, w) in targets.iter().zip(want) {
            let mut recv: Vec<u32> = (0..9).collect();
            recv[4] = *t;
            assert_eq!(d8_codes(&r, &recv).unwrap()[4], w);
        }
        let mut bad: Vec<u32> = (0..9).collect();
        bad[0] = 8;
        assert!(d8_codes(&r, &bad).is_err());
        // Periodic: the last column's east neighbour is the first column.
        let b = Boundaries {
            west: Edge::Periodic,
            east: Edge::Periodic,
            ..Boundaries::all(Edge::Fixed)
        };
        let r = Raster::new(3, 3, 1.0, 1.0, b).unwrap();
        let mut recv: Vec<u32> = (0..9).collect();
        recv[5] = 3;
        assert_eq!(d8_codes(&r, &recv).unwrap()[5], 1);
    }
}
