//! anisoterrain-core: the numerics of anisoterrain, with no Python in it.
//!
//! | module      | one job                                                            |
//! |-------------|--------------------------------------------------------------------|
//! | [`rng`]     | counter-based random numbers (Philox4x64-10) and normal draws       |
//! | [`region`]  | rectangles of lattice nodes                                         |
//! | [`mpd2d`]   | 2D random midpoint displacement: triangle, quad, diamond-square nets |
//! | [`mpd1d`]   | 1D random midpoint displacement (the CFBS's two processes)          |
//! | [`buffer`]  | output buffers backed by transparent huge pages                     |
//! | [`compose`] | the CFBS surface p Bx(u) + (1 - p) By(w) from its processes         |
//! | [`estimate`]| directional sums of absolute increments (the eq 6-9 estimator's kernel) |
//! | [`sar`]     | SAR kernels: node geometry, layover/shadow scans, facet accumulation |
//! | [`threads`] | running a call on a given number of threads                         |
//!
//! There is no global state: every function takes its seed and parameters explicitly.

pub mod buffer;
pub mod compose;
pub mod error;
pub mod estimate;
pub mod height;
pub mod mpd1d;
pub mod mpd2d;
pub mod region;
pub mod rng;
pub mod sar;
pub mod threads;

pub use error::{CoreError, Result};
