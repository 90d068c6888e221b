//! Windows of standard normal draws, for the callers that draw outside the generators (the
//! exact references, SAR speckle and scatterer phases, the tests).
//!
//! Node (row, col) of `process` draws its normals from its own stream ([`crate::rng`]: its
//! lane of the block it shares with three horizontal neighbours, then its private stream),
//! so its first normal is the one the generators use at that node, and every value is a pure
//! function of (seed, process, node, index): a window equals the same window cut from a
//! larger one, and the result does not depend on the number of threads.

use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::philox32;
use crate::region::Region;
use crate::rng::{key_for_seed, NodeDraws, Normal, RowNormals, Stream, StreamCache};

/// The most normals a window may draw per node.
pub const MAX_COUNT: usize = 1 << 16;

/// The first `count` standard normals of every node of `window`, node-major: the value
/// `k` of node (`window.row0() + r`, `window.col0() + c`) is at `(r * cols + c) * count + k`.
///
/// `count` must be in `1 ..= MAX_COUNT`, and the output must have fewer than 2^48 values;
/// `stream` is the stream version (its first normals are the generators' under that version;
/// stream 2 takes a `process` below 2^8).
pub fn normals(
    stream: Stream,
    seed: u64,
    process: u64,
    window: Region,
    count: usize,
) -> Result<Vec<f64>> {
    stream.check_process(process)?;
    if count == 0 || count > MAX_COUNT {
        return Err(CoreError::invalid(
            "count",
            format!("in [1, {MAX_COUNT}]"),
            count,
        ));
    }
    let total = window
        .len()
        .checked_mul(count)
        .filter(|&n| (n as u64) < 1 << 48)
        .ok_or_else(|| {
            CoreError::invalid(
                "window",
                "fewer than 2^48 draws in all",
                format!("{} nodes x {count} draws", window.len()),
            )
        })?;
    let normal = Normal::new();
    let key = key_for_seed(seed);
    let (row0, col0) = (window.row0(), window.col0());
    let mut out = vec![0.0f64; total];
    if count == 1 {
        // A node's first normal is the generators' draw: whole rows at once, as they draw them.
        out.par_chunks_mut(window.cols()).enumerate().for_each_init(
            || RowNormals::with_stream(stream, key, process),
            |draws, (r, row)| {
                let values = draws.fill(&normal, row0 + r as i64, col0, 1, row.len());
                row.copy_from_slice(values);
            },
        );
        return Ok(out);
    }
    out.par_chunks_mut(window.cols() * count)
        .enumerate()
        .for_each_init(
            || (StreamCache::new(stream, key, process), Vec::new()),
            |(cache, firsts), (r, row)| {
                let row_px = row0 + r as i64;
                if let StreamCache::V2(key32, process32) = cache {
                    // The row's first words in SIMD lanes, then each node's private stream.
                    firsts.resize(window.cols(), 0u32);
                    philox32::first_words(*key32, *process32, row_px, col0, 1, firsts);
                }
                for (c, node) in row.chunks_mut(count).enumerate() {
                    let col = col0 + c as i64;
                    let mut draws = match cache {
                        StreamCache::V2(key32, process32) => NodeDraws::V2(
                            Some(firsts[c]),
                            philox32::PrivateStream::new(*key32, *process32, col, row_px),
                        ),
                        StreamCache::V1(_) => cache.node(col, row_px),
                    };
                    for value in node.iter_mut() {
                        *value = normal.next(&mut draws);
                    }
                }
            },
        );
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{philox4x64_10, NodeStream, EXTRA};
    use crate::threads::with_threads;

    fn window(row0: i64, col0: i64, rows: usize, cols: usize) -> Region {
        Region::new(row0, col0, rows, cols).unwrap()
    }

    #[test]
    fn window_equals_crop_of_a_larger_window() {
        // Negative coordinates and a crop that starts inside a shared block (col 5 = 4 + 1).
        let count = 3;
        let whole = normals(Stream::V1, 11, 5, window(-6, -9, 20, 30), count).unwrap();
        let part = normals(Stream::V1, 11, 5, window(-2, 5, 7, 9), count).unwrap();
        for r in 0..7 {
            for c in 0..9 {
                let at = ((r + 4) * 30 + (c + 14)) * count;
                let got = &part[(r * 9 + c) * count..][..count];
                assert_eq!(got, &whole[at..at + count], "node ({r}, {c})");
            }
        }
    }

    #[test]
    fn bit_identical_across_thread_counts() {
        let w = window(3, -17, 150, 61);
        let one = with_threads(Some(1), || normals(Stream::V1, 2, 7, w, 2))
            .unwrap()
            .unwrap();
        let three = with_threads(Some(3), || normals(Stream::V1, 2, 7, w, 2))
            .unwrap()
            .unwrap();
        assert_eq!(one, three);
    }

    /// Each node's values are the ziggurat's draws from the node's stream, whose words are
    /// Philox blocks (checked against Random123's known answers in `rng`): the first from the
    /// shared block, the rest from the private stream.
    #[test]
    fn values_are_the_node_streams_draws() {
        let (seed, process, count) = (99u64, 5u64, 6usize);
        let w = window(-3, 4, 3, 5);
        let got = normals(Stream::V1, seed, process, w, count).unwrap();
        let normal = Normal::new();
        let key = key_for_seed(seed);
        for r in 0..3i64 {
            for c in 0..5i64 {
                let (row, col) = (-3 + r, 4 + c);
                let mut stream = NodeStream::new(key, process, col, row);
                let lane = philox4x64_10([(col >> 2) as u64, row as u64, process, 0], key);
                let first = lane[(col & 3) as usize];
                let private = philox4x64_10([col as u64, row as u64, process | EXTRA, 0], key);
                let mut words = NodeStream::new(key, process, col, row);
                assert_eq!(words.next_u64(), first);
                assert_eq!(words.next_u64(), private[0]);
                let node = (r as usize * 5 + c as usize) * count;
                for k in 0..count {
                    assert_eq!(
                        got[node + k],
                        normal.sample(&mut stream),
                        "node ({row}, {col}) k {k}"
                    );
                }
            }
        }
        // The first normal is the generators' draw at that node.
        assert_eq!(got[0], normal.at(key, process, 4, -3));
    }

    /// One normal per node (whole rows through `RowNormals`) is the first of several (node by
    /// node), under both streams, on rows of every level.
    #[test]
    fn single_normals_are_the_first_of_several() {
        let w = window(-6, -9, 21, 77);
        for stream in [Stream::V1, Stream::V2] {
            let one = normals(stream, 3, 6, w, 1).unwrap();
            let two = normals(stream, 3, 6, w, 2).unwrap();
            for (k, &value) in one.iter().enumerate() {
                assert_eq!(value, two[2 * k], "{stream:?} node {k}");
            }
        }
    }

    #[test]
    fn count_out_of_range_is_an_error() {
        let w = window(0, 0, 2, 2);
        assert!(normals(Stream::V1, 0, 1, w, 0).is_err());
        assert!(normals(Stream::V1, 0, 1, w, MAX_COUNT + 1).is_err());
        assert_eq!(
            normals(Stream::V1, 0, 1, w, MAX_COUNT).unwrap().len(),
            4 * MAX_COUNT
        );
        let huge = window(0, 0, 1 << 20, 1 << 20);
        let err = normals(Stream::V1, 0, 1, huge, 1 << 10)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("window must be fewer than 2^48 draws"),
            "{err}"
        );
    }
}
