//! Landforms, flow-routing half: depressions, flow directions, flow graphs and the
//! quantities measured over them (drainage area, basins, stream orders, flow lengths).
//!
//! Heights are a row-major raster (row 0 north, column 0 west), `f32` or `f64`; non-finite
//! values are nodata. Nodes are addressed by their flat index `row * cols + col`, stored as
//! `u32`. A typical pipeline:
//!
//! 1. describe the raster: [`raster::Raster`] (shape, `dx`, `dy`, edge statuses);
//! 2. condition the DEM and build its graph: [`graph::route`] (D8) or [`mfd::MfdGraph`];
//! 3. measure: [`accumulate`], [`basins`], [`strahler`], [`codes`].
//!
//! | module          | one job                                                              |
//! |-----------------|----------------------------------------------------------------------|
//! | [`raster`]      | shape, spacing, edge statuses, neighbours and outlets                |
//! | [`condition`]   | priority-flood filling (flat or +epsilon) and breaching              |
//! | [`flats`]       | routing across flats (towards lower, away from higher terrain)       |
//! | [`d8`]          | steepest-descent receivers                                           |
//! | [`graph`]       | the D8 graph: receivers, distances, donors, stack                    |
//! | [`mfd`]         | the multiple-flow graph (flow split by slope^p) and its stack        |
//! | [`accumulate`]  | drainage area and weighted accumulation, D8 and MFD                  |
//! | [`strahler`]    | Strahler stream order over a channel mask                            |
//! | [`basins`]      | basin labels and longest upstream flow path lengths                  |
//! | [`codes`]       | ESRI D8 direction codes                                              |
//!
//! # Example
//!
//! ```
//! use anisoterrain_core::landforms::accumulate::accumulate;
//! use anisoterrain_core::landforms::condition::Conditioning;
//! use anisoterrain_core::landforms::graph::route;
//! use anisoterrain_core::landforms::raster::{Boundaries, Edge, Raster};
//!
//! // A 3 x 4 valley draining west (fixed west edge, other edges closed), 10 m x 20 m cells,
//! // with a pit of 1 m at (1, 2) behind a 3 m sill at (1, 1).
//! let b = Boundaries { west: Edge::Fixed, ..Boundaries::all(Edge::Closed) };
//! let raster = Raster::new(3, 4, 10.0, 20.0, b)?;
//! let dem: Vec<f64> = vec![
//!     9.0, 9.0, 9.0, 9.0,
//!     0.0, 3.0, 1.0, 5.0,
//!     9.0, 9.0, 9.0, 9.0,
//! ];
//! let (filled, graph) = route(&raster, &dem, Conditioning::Epsilon { epsilon: 0.0 })?;
//! assert!(filled[6] > 3.0 && filled[6] < 3.0 + 1e-12); // the pit filled to the sill
//! let area = accumulate(&raster, graph.tree(), None)?;
//! // The valley's outlet (1, 0) drains every node off the west edge, and itself: 10 cells.
//! assert_eq!(area[4], 10.0 * 200.0);
//! # Ok::<(), anisoterrain_core::CoreError>(())
//! ```

pub mod accumulate;
pub mod basins;
pub mod codes;
pub mod condition;
pub mod d8;
pub mod flats;
pub mod graph;
pub mod mfd;
mod queue;
pub mod raster;
pub mod strahler;
