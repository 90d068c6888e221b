//! Analysis: the kernels of the directional fractal-exponent estimator.
//!
//! | module       | one job                                                                 |
//! |--------------|-------------------------------------------------------------------------|
//! | [`estimate`] | directional sums of absolute increments (the eq 6-9 estimator's kernel) |

pub mod estimate;
