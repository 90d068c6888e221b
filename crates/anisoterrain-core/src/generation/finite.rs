//! The one check of a computed terrain: every value finite.
//!
//! A generator whose inputs each lie within their bounds can still overflow in combination,
//! so every result is checked once before it is returned. NumPy's `min` and `max` (which
//! propagate NaN) cost two single-threaded passes, as much as writing the output again; this
//! is one pass, parallel over blocks, with a branch-free fold per block that the compiler
//! vectorises.
//!
//! Invariant: the answer is a pure function of the values (no early exit changes it, only
//! the time), so it is the same at any thread count.

use crate::height::Height;
use rayon::prelude::*;

/// Values per parallel block: large enough that scheduling costs nothing, small enough that
/// two threads share a few megabytes evenly.
const BLOCK: usize = 1 << 16;

/// Whether no value of `values` is NaN or infinite.
pub fn all_finite<T: Height>(values: &[T]) -> bool {
    values
        .par_chunks(BLOCK)
        .all(|block| block.iter().fold(true, |ok, &v| ok & v.is_finite()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_values_pass_and_any_nan_or_infinity_fails() {
        let mut values = vec![1.5f32; 3 * BLOCK + 17];
        assert!(all_finite(&values));
        assert!(all_finite::<f64>(&[]));
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            for at in [0, BLOCK - 1, 3 * BLOCK + 16] {
                values[at] = bad;
                assert!(!all_finite(&values), "{bad} at {at}");
                values[at] = f32::MAX;
            }
        }
        assert!(all_finite(&values), "the largest finite value is finite");
        assert!(!all_finite(&[0.0f64, f64::NAN]));
    }
}
