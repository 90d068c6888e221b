//! anisoterrain-core: the numerics of anisoterrain, with no Python in it.
//!
//! It generates fractional Brownian surfaces by random midpoint displacement (MPD) on
//! unbounded, world-anchored lattices, composes the anisotropic combined surface (CFBS,
//! eq 10) from two 1D processes, and computes the directional increment sums that the
//! fractal-exponent estimator fits. Every random number is a counter-based draw, a pure
//! function of (seed, process, node): any window of a terrain, computed alone, equals the same
//! window cut from a larger one, and no result depends on the number of threads.
//!
//! The modules, by concern (each folder's front page lists its modules):
//!
//! | folder / module  | what it holds                                                          |
//! |------------------|------------------------------------------------------------------------|
//! | [`random`]       | counter-based random numbers (Philox4x64-10), normal draws, powers     |
//! | [`generation`]   | midpoint displacement (1D, 2D nets), band fields, the CFBS composition |
//! | [`analysis`]     | directional increment sums (the eq 6-9 estimator's kernel)             |
//! | [`landforms`]    | flow routing: depression filling and breaching, D8/MFD graphs, accumulation |
//! | [`eroders`]      | landform eroders: stream power, hillslope diffusion, thermal, droplets |
//! | [`sar`]          | SAR kernels: node geometry, masks, facet accumulation; orbits, zero Doppler on the ellipsoid |
//! | [`threads`]      | running a call on a given number of threads                            |
//! | [`error`]        | the one error type, [`CoreError`]                                      |
//!
//! The modules of each folder are also reachable at the crate root (`anisoterrain_core::mpd2d`
//! is `anisoterrain_core::generation::mpd2d`), the paths the bindings use.
//!
//! There is no global state: every function takes its seed and parameters explicitly, and
//! every check on caller input returns a [`CoreError`] instead of panicking. The theory
//! behind the displacement deviations is in the project's `docs/theory.md`.
//!
//! # Example
//!
//! A Brownian (H = 1/2) surface on the quad net, a window of it computed alone, and the
//! mean absolute increment along the rows:
//!
//! ```
//! use anisoterrain_core::estimate::{lattice_increments, Grid, Moment};
//! use anisoterrain_core::mpd2d::{LevelSd, Mpd2d, Net};
//! use anisoterrain_core::region::Region;
//!
//! // World scale S = 16 pixels: log2(16) = 4 levels. With v(h) = h / S, the midpoint of an
//! // edge of h pixels gets the deviation sqrt(v(h/2) - v(h)/4) = sqrt(h / (4 S))
//! // (docs/theory.md#displacement-variance); for brevity the centres get the same here.
//! let levels: Vec<LevelSd> = (0..4)
//!     .map(|k| {
//!         let edge = ((16 >> k) as f64 / (4.0 * 16.0)).sqrt();
//!         LevelSd { horizontal: edge, vertical: edge, centre: edge }
//!     })
//!     .collect();
//! let world = Mpd2d::new(Net::Quad, 42, 16, 0.5f64.sqrt(), levels)?;
//!
//! let whole: Vec<f64> = world.generate(Region::new(0, 0, 33, 33)?);
//! let part: Vec<f64> = world.generate(Region::new(10, 5, 4, 6)?);
//! assert_eq!(&part[..6], &whole[10 * 33 + 5..10 * 33 + 11]);
//!
//! // Sum and count of |f(r, c + 1) - f(r, c)| over the 33 x 33 grid.
//! let stats = lattice_increments(Grid::new(&whole, 33, 33)?, &[(1, 0)], Moment::Abs)?;
//! assert_eq!(stats[0].count, 33 * 32);
//! assert!(stats[0].mean().unwrap() > 0.0);
//!
//! // Bad input is an error that says what failed, never a panic.
//! let err = Mpd2d::new(Net::Quad, 42, 12, 1.0, vec![]).unwrap_err();
//! assert!(err.to_string().starts_with("world_scale must be a power of two"));
//! # Ok::<(), anisoterrain_core::CoreError>(())
//! ```
#![deny(missing_docs)]

pub mod analysis;
pub mod eroders;
pub mod error;
pub mod generation;
pub mod landforms;
pub mod random;
pub mod sar;
pub mod threads;

pub use analysis::estimate;
pub use error::{CoreError, Result};
pub use generation::{bands, buffer, compose, finite, height, mpd1d, mpd2d, region};
pub use random::{philox32, power, rng, sample};
