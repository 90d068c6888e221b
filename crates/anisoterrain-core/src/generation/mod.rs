//! Generation: heights of a model on a window of its unbounded, world-anchored lattice.
//!
//! | module      | one job                                                              |
//! |-------------|----------------------------------------------------------------------|
//! | [`mpd2d`]   | 2D random midpoint displacement: triangle, quad, diamond-square nets |
//! | [`mpd1d`]   | 1D random midpoint displacement (the CFBS's two processes)           |
//! | [`bands`]   | K-band fields: sums of 1D processes along integer directions         |
//! | [`compose`] | the CFBS surface p Bx(u) + (1 - p) By(w) from its processes          |
//! | [`region`]  | rectangles of lattice nodes                                          |
//! | [`height`]  | the element types a terrain is computed in (`f32`, `f64`)            |
//! | [`buffer`]  | output buffers backed by transparent huge pages                      |
//! | [`finite`]  | the one check of a result: no NaN, no infinity, read once in parallel |

pub mod bands;
pub mod buffer;
pub mod compose;
pub mod finite;
pub mod height;
pub mod mpd1d;
pub mod mpd2d;
pub mod region;
