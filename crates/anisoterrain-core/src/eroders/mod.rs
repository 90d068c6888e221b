//! Eroders of the landforms layer: the processes that carve valleys and ridges into a
//! generated terrain, each in its own module.
//!
//! | module             | one job                                                                |
//! |--------------------|------------------------------------------------------------------------|
//! | [`field`]          | coefficients uniform or per node (erodibility, diffusivity, uplift)    |
//! | [`routes`]         | a single-flow drainage graph as plain slices, checked once             |
//! | [`raster`]         | the shape and node spacing of a raster of heights                      |
//! | [`stream_power`]   | detachment-limited stream-power incision, implicit along the stack     |
//! | [`diffusion`]      | hillslope diffusion, linear or nonlinear, by implicit ADI steps        |
//! | [`thermal`]        | thermal erosion: slopes above the talus angle relax, mass conserved    |
//! | [`droplets`]       | particle hydraulic erosion, parallel and reproducible for a seed       |
//!
//! Every eroder works on `f64` heights in metres, on nodes numbered by their flat row-major
//! index, with times in years. None depends on a particular flow router: the drainage graph is
//! the plain slices of [`routes::Routes`], so any router (this crate's or another library's)
//! can feed it. The equations, schemes and units are in the project's
//! `docs/landforms-erosion-theory.md`.

pub mod diffusion;
pub mod droplets;
pub mod field;
pub mod raster;
pub mod routes;
pub mod stream_power;
pub mod thermal;

pub use field::Field;
pub use raster::Raster;
pub use routes::Routes;
